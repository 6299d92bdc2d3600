//! Tool trajectories for substitute tools and manipulanda (paper 2.3.2), the mappings that feed them
//! ([`plan_substitution`], the three-step alignment of [`crate::alignment`]) and the Star 2 baseline
//! ([`random_substitution`]).
//!
//! With the mappings `t_srctool_subtool` and `t_srcman_subman`, a substitute manipulandum at `t_world_subman`
//! stands for the source manipulandum at `t_world_srcman = t_world_subman · t_srcman_subman⁻¹`; the source skill is
//! applied there, and every tool pose is post-multiplied by `t_srctool_subtool`:
//! `t_world_subtool = t_world_srctool · t_srctool_subtool`. For Non-Pose-Based tasks the functional component is
//! first rescaled by the ratio of the manipulanda's longest box sides (θ of translations, v of rotations), on a
//! copy: the stored skill is never changed (the authors' code rescaled it in place, compounding the scale).

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3, Vector4};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tristar_geom::{Pose, ScrewMotion, pose};
use tristar_percept::bbox::min_volume_obb;

use crate::alignment::{
    AlignmentError, AlignmentObject, AlignmentResult, ObjectRole, Placement, ThreeStepAlignment, lowest_along,
};
use crate::error::ApplyError;
use crate::{ApplyParams, Candidate, ContactAreas, ContactMeshes, ObjectGeometry, Skill, TaskCategory, TaskConfig};

/// Why a substitution could not be planned or applied.
#[derive(Debug, thiserror::Error)]
pub enum SubstituteError {
    /// The skill has no geometry or no contact areas, which the alignment needs.
    #[error("the skill has no {0}; learn it with ObjectGeometry to substitute objects")]
    MissingGeometry(&'static str),
    /// The alignment of one object failed.
    #[error("aligning the substitute {object}: {source}")]
    Alignment {
        /// `"tool"` or `"manipulandum"`.
        object: &'static str,
        /// Why.
        source: AlignmentError,
    },
    /// A field of the substitution is unusable.
    #[error("substitution, `{name}`: expected {expected}")]
    InvalidParameter {
        /// The field.
        name: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// Applying the source skill failed.
    #[error(transparent)]
    Apply(#[from] ApplyError),
}

/// Everything Star 2 needs to run a source skill with substitute objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Substitution {
    /// The substitute tool's frame in the source tool's.
    pub t_srctool_subtool: Pose,
    /// The substitute manipulandum's frame in the source manipulandum's (identity for Infinite-Goal tasks).
    pub t_srcman_subman: Pose,
    /// Non-Pose-Based tasks: the functional component is rescaled by this (the substitute manipulandum's longest
    /// box side over the source's). Ignored for Pose-Based tasks.
    pub functional_scale: f64,
    /// The substitutes' sampled surfaces, each in its own frame (`tool_points` in the substitute tool's frame,
    /// `manipulandum_points` in the substitute manipulandum's), for the touch adjustment of Pose-Based tasks.
    /// `None`: the source's geometry is used.
    pub geometry: Option<ObjectGeometry>,
    /// The substitutes' contact areas, indices into `geometry`.
    pub contact_areas: Option<ContactAreas>,
    /// When the skill's motion reaches the surface the manipulandum rests on ([`SupportReach`]): the direction of
    /// gravity in the source tool's frame at the functional start. The Non-Pose-Based rescale then scales the
    /// functional translations across it only: the motion towards the support ends where the demonstrations ended
    /// it (a cut at the table, which does not grow with the putty's footprint). `None`: scaled in full (the paper).
    #[serde(default)]
    pub support: Option<Vector3<f64>>,
}

impl Substitution {
    /// The identity substitution (the source objects themselves).
    pub fn identity() -> Self {
        Self {
            t_srctool_subtool: Pose::identity(),
            t_srcman_subman: Pose::identity(),
            functional_scale: 1.0,
            geometry: None,
            contact_areas: None,
            support: None,
        }
    }

    fn validated(&self) -> Result<Self, SubstituteError> {
        let t_srctool_subtool = pose::validated(&self.t_srctool_subtool)
            .map_err(|_| SubstituteError::InvalidParameter { name: "t_srctool_subtool", expected: "a finite pose" })?;
        let t_srcman_subman = pose::validated(&self.t_srcman_subman)
            .map_err(|_| SubstituteError::InvalidParameter { name: "t_srcman_subman", expected: "a finite pose" })?;
        if !(self.functional_scale.is_finite() && self.functional_scale > 0.0) {
            return Err(SubstituteError::InvalidParameter { name: "functional_scale", expected: "a finite scale > 0" });
        }
        if let (Some(g), Some(a)) = (&self.geometry, &self.contact_areas)
            && (a.tool.iter().any(|&i| i >= g.tool_points.len())
                || a.manipulandum.iter().any(|&i| i >= g.manipulandum_points.len()))
        {
            return Err(SubstituteError::InvalidParameter {
                name: "contact_areas",
                expected: "indices into the substitutes' points",
            });
        }
        if self.support.is_some_and(|g| !(g.iter().all(|x| x.is_finite()) && g.norm() > 1e-9)) {
            return Err(SubstituteError::InvalidParameter { name: "support", expected: "a finite non-zero direction" });
        }
        if self.geometry.is_some() != self.contact_areas.is_some() {
            return Err(SubstituteError::InvalidParameter {
                name: "geometry/contact_areas",
                expected: "both or neither",
            });
        }
        Ok(Self { t_srctool_subtool, t_srcman_subman, ..self.clone() })
    }
}

impl Skill {
    /// Candidate trajectories of the substitute tool acting on the substitute manipulandum (paper 2.3.2).
    ///
    /// `config` holds the *substitute* manipulandum's start and goal poses (and the task's parameters). Each
    /// candidate's trajectory is of the substitute tool (`t_world_subtool`), and its `t_tool_man` is
    /// `t_subtool_subman = t_srctool_subtool⁻¹ · t_srctool_srcman · t_srcman_subman`.
    pub fn substitute(
        &self,
        substitution: &Substitution,
        config: &TaskConfig,
        params: &ApplyParams,
    ) -> Result<Vec<Candidate>, SubstituteError> {
        self.substitute_with_meshes(substitution, config, params, None)
    }

    /// [`Skill::substitute`] with the touch adjustment of Pose-Based tasks on the substitutes' meshes (each in its
    /// own frame: the substitute tool's and the substitute manipulandum's), as [`Skill::apply_with_meshes`] does
    /// for the source objects: the contact pose slides until the meshes meet, instead of until the sampled points
    /// come as close as they did in the demonstrations. That median gap was measured between the *source* objects'
    /// samples, and a substitute sampled at another spacing (a larger can, 3,000 points) then starts its push a few
    /// millimetres inside the object and overshoots by as much. `None`: as [`Skill::substitute`].
    pub fn substitute_with_meshes(
        &self,
        substitution: &Substitution,
        config: &TaskConfig,
        params: &ApplyParams,
        meshes: Option<ContactMeshes>,
    ) -> Result<Vec<Candidate>, SubstituteError> {
        let sub = substitution.validated()?;
        let t_subman_srcman = sub.t_srcman_subman.inverse();
        let mut src_config = config.clone();
        src_config.t_world_man_start = config.t_world_man_start * t_subman_srcman;
        src_config.t_world_man_goal = config.t_world_man_goal * t_subman_srcman;
        let mut skill = self.clone();
        // Non-Pose-Based: the shift (tool frame) that brings the tool's working point to the rescaled circle.
        let mut circle_shift: Option<Vector3<f64>> = None;
        if self.category == TaskCategory::NonPoseBased && sub.functional_scale != 1.0 {
            match self.template.functional.as_slice() {
                [m] if !m.axis.is_translation() => {
                    let (axis, shift) = rescaled_circle(&m.axis, &self.working_point(), sub.functional_scale)?;
                    skill.template.functional = vec![ScrewMotion::new(axis, m.theta)];
                    circle_shift = Some(shift);
                }
                _ => {
                    skill.template.functional =
                        rescaled_functional(&self.template.functional, sub.functional_scale, sub.support.as_ref())?;
                }
            }
        }
        if let (Some(g), Some(a)) = (&sub.geometry, &sub.contact_areas) {
            // The substitutes' points in the source frames, so that the touch adjustment sees the substitutes.
            skill.geometry = Some(ObjectGeometry {
                tool_points: g.tool_points.iter().map(|p| sub.t_srctool_subtool * p).collect(),
                manipulandum_points: g.manipulandum_points.iter().map(|p| sub.t_srcman_subman * p).collect(),
            });
            skill.contact_areas = Some(a.clone());
        }
        // The substitutes' meshes in the source frames, where the source skill is applied.
        let moved = match meshes {
            Some(m) => Some((
                m.tool.transformed(&sub.t_srctool_subtool).map_err(|_| SubstituteError::InvalidParameter {
                    name: "meshes.tool",
                    expected: "a mesh that can be moved",
                })?,
                m.manipulandum.transformed(&sub.t_srcman_subman).map_err(|_| SubstituteError::InvalidParameter {
                    name: "meshes.manipulandum",
                    expected: "a mesh that can be moved",
                })?,
            )),
            None => None,
        };
        let candidates = skill.apply_with_meshes(
            &src_config,
            params,
            moved.as_ref().map(|(tool, manipulandum)| ContactMeshes { tool, manipulandum }),
        )?;
        candidates
            .into_iter()
            .map(|c| {
                // The rescaled circle's shift, in the world: the functional start's orientation turns it.
                let (shift, t_tool_man) = match circle_shift {
                    Some(d) => {
                        let r0 = c
                            .trajectory
                            .waypoints()
                            .iter()
                            .find(|w| w.component == crate::Component::Functional)
                            .map_or_else(UnitQuaternion::identity, |w| w.t_world_tool.rotation);
                        (
                            Translation3::from(r0 * d),
                            Pose::from_parts(Translation3::from(-d), UnitQuaternion::identity()) * c.t_tool_man,
                        )
                    }
                    None => (Translation3::identity(), c.t_tool_man),
                };
                let waypoints = c
                    .trajectory
                    .waypoints()
                    .iter()
                    .map(|w| crate::ToolWaypoint {
                        component: w.component,
                        t_world_tool: shift * w.t_world_tool * sub.t_srctool_subtool,
                    })
                    .collect();
                Ok(Candidate {
                    contact_angle: c.contact_angle,
                    t_tool_man: sub.t_srctool_subtool.inverse() * t_tool_man * sub.t_srcman_subman,
                    touch_offset: c.touch_offset,
                    trajectory: crate::ToolTrajectory::new(waypoints).map_err(ApplyError::from)?,
                })
            })
            .collect()
    }
}

impl Skill {
    /// The source tool's working point, in its frame: the centroid of its contact area when the skill has one,
    /// else the tool frame's origin.
    fn working_point(&self) -> Point3<f64> {
        match (&self.geometry, &self.contact_areas) {
            (Some(g), Some(a)) if !a.tool.is_empty() => {
                let pts: Vec<Point3<f64>> = a.tool.iter().filter_map(|&i| g.tool_points.get(i).copied()).collect();
                Point3::from(pts.iter().map(|p| p.coords).sum::<Vector3<f64>>() / pts.len().max(1) as f64)
            }
            _ => Point3::origin(),
        }
    }
}

/// The functional rotation of a Non-Pose-Based task (a stir) rescaled by `scale` about its own axis: the circle
/// that the tool's working point `c` (tool frame) runs keeps its axis (the container's) and has its radius times
/// `scale`. Returns the rotation axis in the frame of the shifted tool and the shift `δ` (tool frame): the
/// functional then starts at `t_world_tool · δ`.
///
/// Scaling v alone (the authors' code) scales the circle of the tool frame's *origin* about a point that moves
/// with it: the circle shrinks towards the start and no longer runs about the container's axis (a chopstick's
/// frame is 10 cm up its length from its tip: in a mug 0.45 × the bowl, its tip circled 3.5 mm about a point 27 mm
/// off the axis, into the wall).
fn rescaled_circle(
    axis: &tristar_geom::ScrewAxis,
    c: &Point3<f64>,
    scale: f64,
) -> Result<(tristar_geom::ScrewAxis, Vector3<f64>), SubstituteError> {
    let bad = || SubstituteError::InvalidParameter { name: "functional_scale", expected: "a finite scale > 0" };
    if !(scale.is_finite() && scale > 0.0) {
        return Err(bad());
    }
    let (Some(q), Some(_)) = (axis.point(), axis.pitch()) else { return Err(bad()) };
    let w = axis.omega();
    // The working point's offset from the axis, perpendicular to it; the shift moves it to `scale` times that.
    let r = c - q;
    let offset = r - w * r.dot(w);
    let shift = offset * (scale - 1.0);
    // The same world line, seen from the shifted tool frame (at δ in the old one).
    let moved = axis.transformed(&Pose::from_parts(Translation3::from(-shift), UnitQuaternion::identity()));
    Ok((moved, shift))
}

/// The functional segments (each in the body frame of the pose where it begins) rescaled by `scale`: θ of
/// translations, v of rotations ([`ScrewMotion::rescaled`]). With `support` (gravity in the body frame of the
/// functional start), a translation is scaled across it only, and its part along it kept: the footprint ratio of
/// two manipulanda says nothing of how far a motion towards the table may go (a cut pressed down to 1 mm above the
/// table, scaled by a putty 1.2 times as wide, went 12 mm into it).
fn rescaled_functional(
    motions: &[ScrewMotion],
    scale: f64,
    support: Option<&Vector3<f64>>,
) -> Result<Vec<ScrewMotion>, SubstituteError> {
    let bad = || SubstituteError::InvalidParameter { name: "functional_scale", expected: "a finite scale > 0" };
    let g = support.and_then(|g| g.try_normalize(1e-12));
    // The rotation of each segment's frame in the functional start's.
    let mut r = UnitQuaternion::identity();
    let mut out = Vec::with_capacity(motions.len());
    for m in motions {
        let scaled = match g {
            Some(g) if m.axis.is_translation() => {
                let g = r.inverse() * g;
                let d = m.axis.direction() * m.theta;
                let along = g * d.dot(&g);
                let d = along + (d - along) * scale;
                match d.try_normalize(1e-12) {
                    Some(u) => ScrewMotion::new(tristar_geom::ScrewAxis::translation(&u).map_err(|_| bad())?, d.norm()),
                    None => *m,
                }
            }
            _ => m.rescaled(scale).map_err(|_| bad())?,
        };
        r *= m.exp().rotation;
        out.push(scaled);
    }
    Ok(out)
}

/// How near (m) the source tool must come to the plane the source manipulandum rests on, at the functional start
/// or end, for the skill's motion to count as reaching that support ([`SupportReach::reaches`]): 5 mm. The
/// demonstrated cuts end with the edge 1 mm above the table and the scoops slide their cups 0.5 mm above it; a
/// knock ends with the gavel 17 mm above it, a stir with the spatula's tip 20 mm above it.
pub const SUPPORT_REACH: f64 = 5e-3;

/// Where a skill's motion stands against the surface the source manipulandum rests on (the table), from the
/// skill's own geometry: the source tool at the contact-pose class's origin (the functional start) and at the
/// functional end, against the source manipulandum's lowest point along gravity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SupportReach {
    /// Gravity in the source manipulandum's frame (unit).
    pub down_man: Vector3<f64>,
    /// Gravity in the source tool's frame at the functional start (unit).
    pub down_tool: Vector3<f64>,
    /// The source tool's least height above the support at the functional start and end (m; negative below it).
    pub clearance: f64,
}

impl SupportReach {
    /// Whether the motion reaches the support (within [`SUPPORT_REACH`]).
    pub fn reaches(&self) -> bool {
        self.clearance <= SUPPORT_REACH
    }
}

/// The skill's [`SupportReach`], for a source manipulandum that rests with `manipulandum_up` (its own frame) up.
/// `None` for Infinite-Goal tasks (whose contact poses are in the goal-based frame, and whose manipulandum is not
/// aligned), without geometry, or for a zero `manipulandum_up`.
pub fn support_reach(skill: &Skill, manipulandum_up: &Vector3<f64>) -> Option<SupportReach> {
    if skill.category == TaskCategory::InfiniteGoal {
        return None;
    }
    let g = skill.geometry.as_ref()?;
    let down_man = -manipulandum_up.try_normalize(1e-12)?;
    let t_tool_man = skill.contact.t_tool_man_origin;
    let t_man_start = t_tool_man.inverse();
    let t_man_end = t_man_start * skill.template.t_funcstart_funcend();
    let bottom = lowest_along(g.manipulandum_points.iter(), &down_man)?;
    let reach = [t_man_start, t_man_end]
        .iter()
        .filter_map(|t| {
            let pts: Vec<Point3<f64>> = g.tool_points.iter().map(|p| t * p).collect();
            lowest_along(pts.iter(), &down_man)
        })
        .fold(f64::NEG_INFINITY, f64::max);
    if !reach.is_finite() {
        return None;
    }
    Some(SupportReach { down_man, down_tool: t_tool_man.rotation * down_man, clearance: bottom - reach })
}

/// The substitutes to plan for: their sampled surfaces (each in its own frame), optionally segmented, and the
/// segment labels of the skill's source tool points when known.
#[derive(Debug, Clone, Copy)]
pub struct SubstituteObjects<'a> {
    /// The substitute tool.
    pub tool: AlignmentObject<'a>,
    /// The substitute manipulandum.
    pub manipulandum: AlignmentObject<'a>,
    /// A segment label per point of the skill's `geometry.tool_points`.
    pub source_tool_segments: Option<&'a [usize]>,
    /// Where the source tool is grasped, in its frame (see [`AlignmentObject::anchor`]); used with the
    /// substitute tool's anchor.
    pub source_tool_anchor: Option<Point3<f64>>,
}

/// A planned substitution and the alignments it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubstitutionPlan {
    /// What [`Skill::substitute`] takes.
    pub substitution: Substitution,
    /// The tool's alignment.
    pub tool: AlignmentResult,
    /// The manipulandum's alignment (`None` for Infinite-Goal tasks: the mapping is the identity).
    pub manipulandum: Option<AlignmentResult>,
    /// Where the skill's motion stands against the support ([`support_reach`]), when the alignment's
    /// `manipulandum_up` says where that is. When it [`reaches`](SupportReach::reaches) it, the tool is placed by
    /// [`Placement::ContactLowest`] and the manipulandum by [`Placement::SupportLowest`].
    #[serde(default)]
    pub support: Option<SupportReach>,
}

fn longest_side(points: &[Point3<f64>]) -> Result<f64, AlignmentError> {
    Ok(2.0 * min_volume_obb(points)?.half_extents.x)
}

fn source_geometry(skill: &Skill) -> Result<(&ObjectGeometry, &ContactAreas), SubstituteError> {
    let g = skill.geometry.as_ref().ok_or(SubstituteError::MissingGeometry("geometry"))?;
    let a = skill.contact_areas.as_ref().ok_or(SubstituteError::MissingGeometry("contact areas"))?;
    Ok((g, a))
}

/// The functional scale of Non-Pose-Based tasks: the substitute manipulandum's longest box side over the source's.
pub fn functional_scale(source_man: &[Point3<f64>], substitute_man: &[Point3<f64>]) -> Result<f64, SubstituteError> {
    let wrap = |source| SubstituteError::Alignment { object: "manipulandum", source };
    let a = longest_side(source_man).map_err(wrap)?;
    let b = longest_side(substitute_man).map_err(wrap)?;
    if !(a > 0.0 && b > 0.0) {
        return Err(SubstituteError::InvalidParameter { name: "manipulandum", expected: "objects with extent" });
    }
    Ok(b / a)
}

/// The three-step alignment of both substitutes against the skill's source objects (its geometry and contact
/// areas): `t_srctool_subtool`, `t_srcman_subman` (identity for Infinite-Goal tasks) and the substitutes' contact
/// areas, ready for [`Skill::substitute`].
pub fn plan_substitution(
    skill: &Skill,
    objects: &SubstituteObjects,
    params: &ThreeStepAlignment,
) -> Result<SubstitutionPlan, SubstituteError> {
    let (g, a) = source_geometry(skill)?;
    let source_tool = AlignmentObject {
        points: &g.tool_points,
        segments: objects.source_tool_segments,
        anchor: objects.source_tool_anchor,
    };
    // A skill whose motion reaches the table (a scoop, a cut) keeps the source's reach along gravity: the substitute
    // tool's contact area as low as the source's, the source manipulandum it stands for on the same table.
    let support = params.manipulandum_up.and_then(|up| support_reach(skill, &up));
    let reaching = support.filter(SupportReach::reaches);
    let (tool_placement, man_placement) = match reaching {
        Some(r) => (Placement::ContactLowest { down: r.down_tool }, Placement::SupportLowest { down: r.down_man }),
        None => (Placement::ContactCentroid, Placement::ContactCentroid),
    };
    let tool = params
        .align_placed(&source_tool, &a.tool, &objects.tool, ObjectRole::Tool, &tool_placement)
        .map_err(|source| SubstituteError::Alignment { object: "tool", source })?;
    let manipulandum = if skill.category == TaskCategory::InfiniteGoal {
        None
    } else {
        let src = AlignmentObject::new(&g.manipulandum_points);
        Some(
            params
                .align_placed(&src, &a.manipulandum, &objects.manipulandum, ObjectRole::Manipulandum, &man_placement)
                .map_err(|source| SubstituteError::Alignment { object: "manipulandum", source })?,
        )
    };
    let functional_scale = functional_scale(&g.manipulandum_points, objects.manipulandum.points)?;
    let substitution = Substitution {
        t_srctool_subtool: tool.t_src_sub,
        t_srcman_subman: manipulandum.as_ref().map(|m| m.t_src_sub).unwrap_or_else(Pose::identity),
        functional_scale,
        geometry: Some(ObjectGeometry {
            tool_points: objects.tool.points.to_vec(),
            manipulandum_points: objects.manipulandum.points.to_vec(),
        }),
        contact_areas: Some(ContactAreas {
            tool: tool.contact.clone(),
            manipulandum: manipulandum.as_ref().map(|m| m.contact.clone()).unwrap_or_default(),
            contact_distance: a.contact_distance,
        }),
        support: reaching.map(|r| r.down_tool),
    };
    Ok(SubstitutionPlan { substitution, tool, manipulandum, support })
}

/// A uniformly random rotation (a normalised 4-D Gaussian quaternion).
fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    loop {
        // Box–Muller normals.
        let mut n = [0.0; 4];
        for pair in n.chunks_mut(2) {
            let (u, v): (f64, f64) = (rng.random::<f64>().max(f64::MIN_POSITIVE), rng.random());
            let r = (-2.0 * u.ln()).sqrt();
            pair[0] = r * (std::f64::consts::TAU * v).cos();
            pair[1] = r * (std::f64::consts::TAU * v).sin();
        }
        let q = Vector4::new(n[0], n[1], n[2], n[3]);
        if q.norm() > 1e-6 {
            return UnitQuaternion::from_quaternion(nalgebra::Quaternion::from_vector(q));
        }
    }
}

/// A random mapping of one substitute object (the Star 2 baseline, the code's `get_random_contact_pnt`): a
/// uniformly random rotation, a random substitute point moved onto the mean source contact point, and as contact
/// area the substitute points within `radius` (the code: 1 cm) of that point. Returns (`t_src_sub`, contact).
pub fn random_mapping(
    source_contact: &[Point3<f64>],
    substitute: &[Point3<f64>],
    radius: f64,
    rng: &mut ChaCha8Rng,
) -> Result<(Pose, Vec<usize>), SubstituteError> {
    if source_contact.is_empty() || substitute.is_empty() {
        return Err(SubstituteError::InvalidParameter { name: "points", expected: "non-empty point sets" });
    }
    let r = random_rotation(rng);
    let k = rng.random_range(0..substitute.len());
    let p = substitute[k];
    let c = source_contact.iter().fold(Vector3::zeros(), |s, q| s + q.coords) / source_contact.len() as f64;
    let t = Pose::from_parts(Translation3::from(c - r * p.coords), r);
    let contact = (0..substitute.len()).filter(|&i| (substitute[i] - p).norm() <= radius).collect();
    Ok((t, contact))
}

/// The Star 2 baseline for a skill: random mappings of the substitute tool and (except for Infinite-Goal tasks)
/// manipulandum, seeded; the functional scale as TRI-STAR's.
pub fn random_substitution(
    skill: &Skill,
    tool_points: &[Point3<f64>],
    manipulandum_points: &[Point3<f64>],
    seed: u64,
) -> Result<Substitution, SubstituteError> {
    let (g, a) = source_geometry(skill)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let src_tool: Vec<Point3<f64>> = a.tool.iter().map(|&i| g.tool_points[i]).collect();
    let (t_srctool_subtool, tool) = random_mapping(&src_tool, tool_points, 0.01, &mut rng)?;
    let (t_srcman_subman, man) = if skill.category == TaskCategory::InfiniteGoal || a.manipulandum.is_empty() {
        (Pose::identity(), Vec::new())
    } else {
        let src_man: Vec<Point3<f64>> = a.manipulandum.iter().map(|&i| g.manipulandum_points[i]).collect();
        random_mapping(&src_man, manipulandum_points, 0.01, &mut rng)?
    };
    Ok(Substitution {
        t_srctool_subtool,
        t_srcman_subman,
        functional_scale: functional_scale(&g.manipulandum_points, manipulandum_points)?,
        geometry: Some(ObjectGeometry {
            tool_points: tool_points.to_vec(),
            manipulandum_points: manipulandum_points.to_vec(),
        }),
        contact_areas: Some(ContactAreas { tool, manipulandum: man, contact_distance: a.contact_distance }),
        support: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_rotations_are_uniform_enough() {
        // The mean of R·x over many uniform rotations is near zero.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 4000;
        let mean = (0..n).map(|_| random_rotation(&mut rng) * Vector3::x()).sum::<Vector3<f64>>() / n as f64;
        assert!(mean.norm() < 0.05, "{mean}");
    }

    #[test]
    fn random_mapping_puts_the_picked_point_on_the_source_centre() {
        let src = vec![Point3::new(0.1, 0.0, 0.0), Point3::new(0.1, 0.02, 0.0)];
        let sub: Vec<Point3<f64>> = (0..50).map(|i| Point3::new(0.0, 0.0, i as f64 * 0.004)).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let (t, contact) = random_mapping(&src, &sub, 0.01, &mut rng).unwrap();
        // The area is a 1 cm ball around one substitute point, which the mapping puts on (0.1, 0.01, 0).
        assert!((3..=5).contains(&contact.len()), "{}", contact.len());
        let hit = sub.iter().any(|p| (t * p - Point3::new(0.1, 0.01, 0.0)).norm() < 1e-12);
        assert!(hit);
    }
}
