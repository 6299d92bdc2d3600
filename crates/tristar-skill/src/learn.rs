//! The learning entry point (paper 2.2.1): from demonstrations to a [`Skill`].

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use tristar_geom::{Pose, ToolLine};
use tristar_percept::KdTree;

use crate::contact::{ContactParams, ContactPoseClass, goal_based_frame, learn_contact_class};
use crate::error::{IdField, LearnError};
use crate::format::{self, FORMAT_VERSION};
use crate::proximity::{ContactAreas, ProximityParams, contact_area};
use crate::taxonomy::{Categorization, TaskCategory, TaxonomyParams, categorize};
use crate::trajectory::{
    DemoComponents, Exclusion, ScrewSegmentParams, TrajectoryTemplate, components, learn_template,
};
use crate::{Demonstration, FormatError, ObjectGeometry};

/// Every threshold of learning, each with the default documented on its field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LearnParams {
    /// The taxonomy.
    pub taxonomy: TaxonomyParams,
    /// Grouping keyframes into segments.
    pub segment: ScrewSegmentParams,
    /// The contact-pose class.
    pub contact: ContactParams,
    /// Contact areas by proximity.
    pub proximity: ProximityParams,
    /// The direction of gravity in the world frame, for the goal-based frame of Infinite-Goal tasks. Default
    /// (0, 0, −1): the world's z axis points up.
    pub gravity: Vector3<f64>,
}

impl Default for LearnParams {
    fn default() -> Self {
        Self {
            taxonomy: TaxonomyParams::default(),
            segment: ScrewSegmentParams::default(),
            contact: ContactParams::default(),
            proximity: ProximityParams::default(),
            gravity: -Vector3::z(),
        }
    }
}

/// What learning did with each demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LearnReport {
    /// How many demonstrations were given.
    pub demonstrations: usize,
    /// The taxonomy's evidence.
    pub taxonomy: Categorization,
    /// The demonstrations the trajectory template was averaged over.
    pub template_from: Vec<usize>,
    /// The demonstrations the contact-pose class was built from.
    pub contact_from: Vec<usize>,
    /// Every demonstration left out at some stage, and why.
    pub excluded: Vec<Exclusion>,
}

/// A learned tool-use skill (paper 2.1.2): the task's category, its trajectory template and its class of contact
/// poses, with the contact areas when the objects' geometry was given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skill {
    /// Format version; [`FORMAT_VERSION`] when written by this build.
    pub version: u32,
    /// The task's name.
    pub task: String,
    /// The tool's id.
    pub tool: String,
    /// The manipulandum's id.
    pub manipulandum: String,
    /// Where the task sits in the taxonomy.
    pub category: TaskCategory,
    /// The trajectory template.
    pub template: TrajectoryTemplate,
    /// The class of contact poses.
    pub contact: ContactPoseClass,
    /// The sampled surfaces the contact areas index into (fixed for the skill's lifetime).
    pub geometry: Option<ObjectGeometry>,
    /// The contact areas, when geometry was given.
    pub contact_areas: Option<ContactAreas>,
    /// The direction of gravity in the world the skill was learned in.
    pub gravity: Vector3<f64>,
    /// What learning did with each demonstration.
    pub report: LearnReport,
}

impl Skill {
    /// Learns a skill from demonstrations of one task with one tool and manipulandum (paper 2.2.1).
    ///
    /// Checks the input (at least two demonstrations, the same task, tool and manipulandum, finite poses with unit
    /// quaternions, keyframes that move), infers the category ([`categorize`]), finds each demonstration's
    /// components ([`components`]), averages the template over the majority ([`learn_template`]), learns the
    /// contact-pose class ([`learn_contact_class`]; Infinite-Goal tasks in the goal-based frame,
    /// [`goal_based_frame`]) and, with `geometry`, the contact areas by proximity. Finite-Goal demonstrations whose
    /// goal is off the common screw axis are excluded and reported.
    pub fn learn(
        demos: &[Demonstration],
        geometry: Option<&ObjectGeometry>,
        params: &LearnParams,
    ) -> Result<Skill, LearnError> {
        if demos.len() < 2 {
            return Err(LearnError::TooFewDemonstrations { found: demos.len() });
        }
        for (index, d) in demos.iter().enumerate().skip(1) {
            for (field, found, expected) in [
                (IdField::Task, &d.task, &demos[0].task),
                (IdField::Tool, &d.tool, &demos[0].tool),
                (IdField::Manipulandum, &d.manipulandum, &demos[0].manipulandum),
            ] {
                if found != expected {
                    return Err(LearnError::Mismatch {
                        index,
                        field,
                        found: found.clone(),
                        expected: expected.clone(),
                    });
                }
            }
        }
        params.segment.check()?;
        let t = &params.taxonomy;
        if ![t.still_translation, t.still_rotation, t.goal_tolerance.omega_angle, t.goal_tolerance.v_angle]
            .iter()
            .all(|x| x.is_finite() && *x >= 0.0)
        {
            return Err(LearnError::InvalidParameter { name: "taxonomy", expected: "finite thresholds >= 0" });
        }
        params.contact.check()?;
        if !(params.gravity.iter().all(|x| x.is_finite()) && params.gravity.norm() > 1e-9) {
            return Err(LearnError::InvalidParameter { name: "gravity", expected: "a finite non-zero direction" });
        }
        if let Some(g) = geometry {
            g.check()?;
        }
        let demos = demos.iter().enumerate().map(|(i, d)| d.validated(i)).collect::<Result<Vec<_>, _>>()?;
        let taxonomy = categorize(&demos, &params.taxonomy);
        let category = taxonomy.category;
        let mut excluded: Vec<Exclusion> = taxonomy
            .outliers
            .iter()
            .map(|&index| Exclusion {
                index,
                stage: "taxonomy".into(),
                reason: "its goal screw, in the manipulandum frame, is off the axis shared by the others".into(),
            })
            .collect();
        let mut comps: Vec<(usize, DemoComponents)> = Vec::new();
        for (i, d) in demos.iter().enumerate() {
            if taxonomy.outliers.contains(&i) {
                continue;
            }
            comps.push((i, components(d, i, category, &params.segment)?));
        }
        let (template, template_from) = learn_template(&comps, category, &mut excluded)?;

        // Contact poses: the manipulandum (or its goal-based frame) in the tool frame at the functional start, of the
        // demonstrations the template kept: one the template excluded has its components wrong (a preparation that
        // did not merge puts its functional start in mid-air), so its contact pose is wrong too.
        let mut frames: Vec<(usize, Pose)> = Vec::new();
        for (i, c) in comps.iter().filter(|(i, _)| template_from.contains(i)) {
            let d = &demos[*i];
            let t_world_manref = if category == TaskCategory::InfiniteGoal {
                goal_based_frame(&d.t_world_man_start, &d.t_world_man_goal, &params.gravity)
                    .ok_or(LearnError::NoMovingDirection { index: *i })?
            } else {
                d.t_world_man_start
            };
            frames.push((*i, c.t_world_funcstart.inverse() * t_world_manref));
        }
        let (contact, contact_from) = learn_contact_class(&frames, &params.contact, &mut excluded)?;

        let contact_areas = match geometry {
            None => None,
            Some(g) => {
                let cloud = KdTree::new(&g.manipulandum_points).map_err(|_| LearnError::InvalidGeometry {
                    object: "manipulandum",
                    problem: "no k-d tree could be built",
                })?;
                let (mut tool, mut man, mut dmin) = (Vec::new(), Vec::new(), Vec::new());
                for (i, c) in comps.iter().filter(|(i, _)| contact_from.contains(i)) {
                    let t_tool_man = c.t_world_funcstart.inverse() * demos[*i].t_world_man_start;
                    let (t, m, d) =
                        contact_area(&g.tool_points, &g.manipulandum_points, &cloud, &t_tool_man, &params.proximity);
                    tool.extend(t);
                    man.extend(m);
                    dmin.push(d);
                }
                tool.sort_unstable();
                tool.dedup();
                man.sort_unstable();
                man.dedup();
                dmin.sort_by(f64::total_cmp);
                let contact_distance = dmin.get(dmin.len() / 2).copied().unwrap_or(0.0);
                Some(ContactAreas { tool, manipulandum: man, contact_distance })
            }
        };
        excluded.sort_by_key(|e| e.index);
        Ok(Skill {
            version: FORMAT_VERSION,
            task: demos[0].task.clone(),
            tool: demos[0].tool.clone(),
            manipulandum: demos[0].manipulandum.clone(),
            category,
            template,
            contact,
            geometry: geometry.cloned(),
            contact_areas,
            gravity: params.gravity.normalize(),
            report: LearnReport { demonstrations: demos.len(), taxonomy, template_from, contact_from, excluded },
        })
    }

    /// The line a tool held by an arm with fewer than 6 joints keeps where the arm cannot reach a tool pose in full
    /// (the tool may turn about it: tristar-robot's execution rules), read off what the skill learned, in the tool
    /// frame:
    /// - one functional screw (a knock, a cut, a stir, a lift) and contact areas: the line through the centre of the
    ///   tool's contact area along the screw's direction. A knock turned about its strike line lands on the same
    ///   spot from the same direction; a stir turned about its vertical through the tip stirs the same circle; a
    ///   blade turned about its stroke cuts at another heading, which the contact class allows;
    /// - otherwise (Infinite-Goal, a push the goal sets; several screws, a letter's strokes): `handle`, the tool's
    ///   own axis. A pusher or a pen turned about it keeps its face or its tip where they were; turned about a line
    ///   through the contact area's centre a few millimetres off that axis, the youBot's letters went 1.3 mm off.
    ///
    /// The features an evaluator scores (a strike face, a blade's edge) never enter.
    pub fn kept_tool_line(&self, handle: &ToolLine) -> ToolLine {
        let [functional] = self.template.functional.as_slice() else { return *handle };
        let (Some(g), Some(a)) = (&self.geometry, &self.contact_areas) else { return *handle };
        let points: Vec<_> = a.tool.iter().filter_map(|&i| g.tool_points.get(i)).collect();
        let direction = functional.axis.direction();
        if points.is_empty() || !direction.iter().all(|x| x.is_finite()) {
            return *handle;
        }
        let centre = points.iter().map(|p| p.coords).sum::<Vector3<f64>>() / points.len() as f64;
        ToolLine::in_tool(nalgebra::Point3::from(centre), direction)
    }

    /// Reads a skill from RON, refusing an unknown format version and any pose that is not a valid pose.
    pub fn from_ron(text: &str) -> Result<Self, FormatError> {
        let mut skill: Skill = format::from_ron(text, "skill")?;
        let check = |field: &'static str, t: &Pose| {
            tristar_geom::pose::validated(t).map_err(|e| FormatError::Invalid {
                what: "skill",
                field,
                problem: e.to_string(),
            })
        };
        let tpl = &mut skill.template;
        tpl.t_funcstart_prepstart = check("template.t_funcstart_prepstart", &tpl.t_funcstart_prepstart)?;
        tpl.t_funcstart_prepend = check("template.t_funcstart_prepend", &tpl.t_funcstart_prepend)?;
        tpl.t_funcend_finend = check("template.t_funcend_finend", &tpl.t_funcend_finend)?;
        skill.contact.t_tool_man_origin = check("contact.t_tool_man_origin", &skill.contact.t_tool_man_origin)?;
        let finite = |x: &f64| x.is_finite();
        if tpl.functional.is_empty() && skill.category != TaskCategory::InfiniteGoal {
            // learning never writes this: only an Infinite-Goal functional component is set by the goal alone
            return Err(FormatError::Invalid {
                what: "skill",
                field: "template.functional",
                problem: format!("no screw motion, but a {:?} skill needs at least one", skill.category),
            });
        }
        if !tpl.functional.iter().all(|m| m.theta.is_finite()) {
            return Err(FormatError::Invalid {
                what: "skill",
                field: "template.functional",
                problem: "a NaN angle".into(),
            });
        }
        if !tpl.contact.iter().all(|m| m.theta.is_finite()) {
            return Err(FormatError::Invalid {
                what: "skill",
                field: "template.contact",
                problem: "a NaN angle".into(),
            });
        }
        if !tpl.contact.is_empty() && skill.category == TaskCategory::NonPoseBased {
            return Err(FormatError::Invalid {
                what: "skill",
                field: "template.contact",
                problem: "a contact path in a Non-Pose-Based skill, whose contact component has no motion".into(),
            });
        }
        if !(skill.gravity.iter().all(finite) && skill.gravity.norm() > 1e-9) {
            return Err(FormatError::Invalid {
                what: "skill",
                field: "gravity",
                problem: "not a finite non-zero direction".into(),
            });
        }
        if let Some(g) = &skill.geometry
            && g.check().is_err()
        {
            return Err(FormatError::Invalid {
                what: "skill",
                field: "geometry",
                problem: "empty or non-finite points".into(),
            });
        }
        if let (Some(g), Some(a)) = (&skill.geometry, &skill.contact_areas)
            && (a.tool.iter().any(|&i| i >= g.tool_points.len())
                || a.manipulandum.iter().any(|&i| i >= g.manipulandum_points.len()))
        {
            return Err(FormatError::Invalid {
                what: "skill",
                field: "contact_areas",
                problem: "an index past the point set".into(),
            });
        }
        Ok(skill)
    }

    /// Writes the skill as pretty RON.
    pub fn to_ron(&self) -> Result<String, FormatError> {
        format::to_ron(self, "skill")
    }
}
