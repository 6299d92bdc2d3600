//! Applying a skill to a new configuration (paper 2.2.2): one candidate tool trajectory per contact pose.

use std::f64::consts::TAU;

use nalgebra::{Matrix3, Point3, SymmetricEigen, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::{InterpolationStep, Pose, ScrewMotion, interpolate};
use tristar_percept::KdTree;

use crate::contact::{goal_based_frame, twist_angle};
use crate::error::ApplyError;
use crate::proximity::{ContactMeshes, touch_offset, touch_offset_on_meshes};
use crate::{Component, Skill, TaskCategory, TaskConfig, ToolTrajectory};

/// How a skill is applied.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ApplyParams {
    /// The largest step between consecutive poses of every component. Default 1° and 1 mm (paper 2.2.2).
    pub step: InterpolationStep,
    /// The step at which a range of contact angles is sampled (rad). Default 1° (paper 2.2.2.2).
    pub range_step: f64,
    /// Pose-Based tasks: slide each contact pose along the tool's moving direction until the tool touches the
    /// manipulandum (paper 2.2.2.2). Needs the skill's geometry; default true.
    pub adjust_touch: bool,
    /// How far behind (and ahead of) the learned contact pose the touch is searched for (m). Default 0.05.
    pub touch_search: f64,
}

impl Default for ApplyParams {
    fn default() -> Self {
        Self {
            step: InterpolationStep::default(),
            range_step: 1f64.to_radians(),
            adjust_touch: true,
            touch_search: 0.05,
        }
    }
}

/// One candidate: a contact pose and the tool trajectory it gives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The angle about the contact class axis (rad).
    pub contact_angle: f64,
    /// The contact pose used, the manipulandum in the tool frame at the functional start (after the letter's
    /// rotation and the touch adjustment).
    pub t_tool_man: Pose,
    /// How far the touch adjustment slid the tool along its moving direction (m), when it ran and found a touch.
    pub touch_offset: Option<f64>,
    /// The tool trajectory, in the world frame.
    pub trajectory: ToolTrajectory,
}

/// The closed-form angle of a Finite-Goal segment (paper 2.2.2.1, "the length of the trajectory is adjusted
/// according to the goal"): the θ along the learned axis whose motion best matches `t_target`, the goal-implied
/// end relative to the segment's start.
///
/// A translation: the target's displacement projected on the axis. A rotation: the target's rotation angle about
/// ω (its swing–twist twist), which is known modulo one turn; the turn is chosen from the depth along the axis,
/// ω · p / h, when the pitch h moves the tool at least 1 mm per turn, and otherwise from the demonstrated angle.
pub fn finite_goal_theta(learned: &ScrewMotion, t_target: &Pose) -> f64 {
    finite_goal_theta_modulo(learned, t_target, 1)
}

/// As [`finite_goal_theta`] for a manipulandum that a turn of 2π/`order` about the axis leaves unchanged (a
/// slotted screw head: 2). Its start is perceived only modulo that turn, so the target's rotation says the angle
/// modulo 2π/`order`, and the depth (or, without pitch, the demonstrated angle) chooses among those: a screw seen
/// half a turn off is still driven to the depth asked, not half a turn (0.75 mm of a 1.5 mm lead) past it.
/// `order` 0 is taken as 1.
pub fn finite_goal_theta_modulo(learned: &ScrewMotion, t_target: &Pose, order: u32) -> f64 {
    let axis = &learned.axis;
    if axis.is_translation() {
        return axis.v().dot(&t_target.translation.vector);
    }
    let w = axis.omega();
    let theta_rot = twist_angle(&t_target.rotation, w);
    let pitch = axis.pitch().unwrap_or(0.0);
    let reference = if pitch.abs() * TAU >= 1e-3 { w.dot(&t_target.translation.vector) / pitch } else { learned.theta };
    let period = TAU / order.max(1) as f64;
    theta_rot + period * ((reference - theta_rot) / period).round()
}

/// The normal of the plane the functional path lies in, in the functional-start frame, pointing to the side the
/// tool comes from; `None` when the path does not span a plane.
fn letter_normal(skill: &Skill) -> Option<Vector3<f64>> {
    let mut pts: Vec<Vector3<f64>> = vec![Vector3::zeros()];
    let mut t = Pose::identity();
    for m in &skill.template.functional {
        for k in 1..=16 {
            pts.push((t * m.exp_fraction(k as f64 / 16.0)).translation.vector);
        }
        t *= m.exp();
    }
    let mean: Vector3<f64> = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let cov: Matrix3<f64> = pts.iter().map(|p| (p - mean) * (p - mean).transpose()).sum();
    let eig = SymmetricEigen::new(cov);
    let mut order = [0, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    if eig.eigenvalues[order[1]] < 1e-10 {
        return None;
    }
    let n = eig.eigenvectors.column(order[0]).into_owned();
    let side = skill.template.t_funcstart_prepstart.translation.vector;
    Some(if n.dot(&side) < 0.0 { -n } else { n })
}

fn sampled(component: Component, from: &Pose, to: &Pose, step: &InterpolationStep) -> Result<Vec<Pose>, ApplyError> {
    interpolate(from, to, step).map_err(|source| ApplyError::Interpolation { component, source })
}

/// Whether a unit direction of motion lifts against `gravity` (within [`LIFT_CONE`] of straight up).
fn is_lift(direction: &Vector3<f64>, gravity: &Vector3<f64>) -> bool {
    gravity.try_normalize(1e-12).is_some_and(|g| -direction.dot(&g) > LIFT_CONE.cos())
}

/// A translation within this angle of straight up is a lift, and gets no touch adjustment (rad).
pub const LIFT_CONE: f64 = std::f64::consts::FRAC_PI_4;

/// The poses of screw motions followed one after the other from `start` (each in the body frame of the pose where
/// it begins), `start` first.
fn along_path(
    component: Component,
    start: &Pose,
    motions: &[ScrewMotion],
    step: &InterpolationStep,
) -> Result<Vec<Pose>, ApplyError> {
    let mut out = vec![*start];
    for m in motions {
        let from = *out.last().expect("a path holds its start pose");
        let poses = m.sample_body(&from, step).map_err(|source| ApplyError::Interpolation { component, source })?;
        out.extend_from_slice(&poses[1..]);
    }
    Ok(out)
}

/// The most tool poses one application may give over all its candidates, [`tristar_geom::interpolation::MAX_SAMPLES`]
/// (about 0.6 GB of waypoints). Each candidate's poses are counted before they are sampled, so a skill or a
/// configuration that would give more (a motion kilometres long at a 1 mm step, or many such candidates: found by
/// the `learn` fuzz target, a demonstration keyframe 14.6 km away) is refused instead of exhausting memory.
pub const MAX_POSES: usize = tristar_geom::interpolation::MAX_SAMPLES;

/// The poses sampling `from` → `to` gives (as [`interpolate`] counts them), without sampling them.
fn poses_between(component: Component, from: &Pose, to: &Pose, step: &InterpolationStep) -> Result<usize, ApplyError> {
    let err = |source| ApplyError::Interpolation { component, source };
    match ScrewMotion::between_body(from, to) {
        None => Ok(2),
        Some(m) => step.intervals(&m).map(|n| n + 1).map_err(err),
    }
}

/// Refuses a running total of poses over [`MAX_POSES`], naming the component that went over.
fn within_budget(component: Component, total: usize) -> Result<(), ApplyError> {
    if total > MAX_POSES {
        return Err(ApplyError::Interpolation {
            component,
            source: tristar_geom::GeomError::InvalidParameter {
                name: "interpolation step",
                expected: "a step that gives at most 10,000,000 poses over all candidates",
            },
        });
    }
    Ok(())
}

/// How the touch adjustment measures the gap between tool and manipulandum: on their meshes when the caller has
/// them, else on the skill's point samples (the tool's contact area against the manipulandum's points, "touching"
/// being the demonstrations' median least distance).
enum Touch<'m> {
    Meshes(ContactMeshes<'m>),
    Samples { tool_contact: Vec<Point3<f64>>, manipulandum: Box<KdTree>, target: f64 },
}

impl Skill {
    /// Generates one candidate tool trajectory per contact pose for a new configuration (paper 2.2.2).
    ///
    /// Each contact pose of the class (2.2.2.2) places the functional start: `t_world_funcstart =
    /// t_world_man_start · t_tool_man⁻¹` (the goal-based frame for Infinite-Goal tasks). The functional component
    /// (2.2.2.1): Non-Pose-Based tasks follow the template (stirring with `circles` turns, writing scaled by
    /// `scale` and rotated by `rotation` about the letter's normal); Finite-Goal tasks keep the learned axis of the
    /// last segment and set its angle from the goal ([`finite_goal_theta`]); Infinite-Goal tasks interpolate from
    /// the start to `t_world_man_goal · t_world_man_start⁻¹ · t_world_funcstart`. For Pose-Based tasks with
    /// geometry the contact pose first slides along the tool's moving direction until it touches. Preparation and
    /// finishing are re-anchored on the functional start and end, and every component is sampled at
    /// [`ApplyParams::step`].
    ///
    /// Components share no pose: the preparation holds its start and end, the contact component the poses strictly
    /// between the preparation's end and the functional start, the functional component its start and end, the
    /// finishing component the poses after the functional end up to its own end.
    pub fn apply(&self, config: &TaskConfig, params: &ApplyParams) -> Result<Vec<Candidate>, ApplyError> {
        self.apply_with_meshes(config, params, None)
    }

    /// As [`Skill::apply`], with the objects' meshes for the touch adjustment when the caller has them (a robot
    /// that registers models to perceive has them): the touch is then where the meshes meet
    /// ([`touch_offset_on_meshes`]) instead of where the point samples come within the demonstrations' median
    /// least distance, which the samples' spacing blurs by a few tenths of a millimetre. The meshes must be in the
    /// frames of the skill's [`crate::ObjectGeometry`].
    pub fn apply_with_meshes(
        &self,
        config: &TaskConfig,
        params: &ApplyParams,
        meshes: Option<ContactMeshes>,
    ) -> Result<Vec<Candidate>, ApplyError> {
        let config = config.validated()?;
        self.check_apply_params(&config, params)?;
        let functional = FunctionalMotion {
            category: self.category,
            template: self.functional_template(&config)?,
            // The goal as a motion of the manipulandum, in the world: t_world_man_goal · t_world_man_start⁻¹.
            t_goal_motion: config.t_world_man_goal * config.t_world_man_start.inverse(),
            symmetry: config.symmetry.unwrap_or(1),
        };
        let letter_turn = self.letter_turn(&config)?;
        let t_world_manref = if self.category == TaskCategory::InfiniteGoal {
            goal_based_frame(&config.t_world_man_start, &config.t_world_man_goal, &self.gravity)
                .ok_or(ApplyError::NoMovingDirection)?
        } else {
            config.t_world_man_start
        };
        let touch = self.touch(params, meshes);
        let angles = self
            .contact
            .candidate_angles(params.range_step)
            .map_err(|_| ApplyError::InvalidParameter { name: "range_step", expected: "a finite step > 0 rad" })?;
        let mut out = Vec::with_capacity(angles.len());
        // Tool poses of the candidates so far, against MAX_POSES.
        let mut total = 0usize;
        for theta in angles {
            let t_tool_manref = self.contact.pose(theta);
            let mut t_world_funcstart = t_world_manref * t_tool_manref.inverse();
            if let Some(turn) = &letter_turn {
                t_world_funcstart *= turn;
            }
            let mut touch_offset_found = None;
            if let Some(touch) = &touch
                && let Some(first) = functional.from(&t_world_funcstart).first()
                && let Some((d, s)) = self.slide_to_touch(touch, first, &config, &t_world_funcstart, params)
            {
                t_world_funcstart = Translation3::from(d * s) * t_world_funcstart;
                touch_offset_found = Some(s);
            }
            let trajectory =
                self.sample_candidate(&functional.from(&t_world_funcstart), &t_world_funcstart, params, &mut total)?;
            out.push(Candidate {
                contact_angle: theta,
                t_tool_man: t_world_funcstart.inverse() * config.t_world_man_start,
                touch_offset: touch_offset_found,
                trajectory,
            });
        }
        Ok(out)
    }

    /// Refuses steps and task parameters the skill cannot apply.
    fn check_apply_params(&self, config: &TaskConfig, params: &ApplyParams) -> Result<(), ApplyError> {
        if !(params.range_step.is_finite() && params.range_step > 0.0) {
            return Err(ApplyError::InvalidParameter { name: "range_step", expected: "a finite step > 0 rad" });
        }
        if !(params.touch_search.is_finite() && params.touch_search >= 0.0) {
            return Err(ApplyError::InvalidParameter { name: "touch_search", expected: "a finite distance >= 0 m" });
        }
        if self.category != TaskCategory::NonPoseBased
            && (config.circles.is_some() || config.scale.is_some() || config.rotation.is_some())
        {
            return Err(ApplyError::InvalidParameter {
                name: "circles/scale/rotation",
                expected: "no circles, scale or rotation for a Pose-Based task, whose goal sets the motion",
            });
        }
        Ok(())
    }

    /// The functional template with the task's parameters: stirring's number of circles, writing's scale.
    fn functional_template(&self, config: &TaskConfig) -> Result<Vec<ScrewMotion>, ApplyError> {
        let mut functional = self.template.functional.clone();
        if let Some(circles) = config.circles {
            match functional.as_mut_slice() {
                [m] if !m.axis.is_translation() => m.theta = m.theta.signum() * circles * TAU,
                _ => {
                    return Err(ApplyError::InvalidParameter {
                        name: "circles",
                        expected: "a skill whose functional component is a single rotation (stirring)",
                    });
                }
            }
        }
        if let Some(scale) = config.scale {
            functional = functional
                .iter()
                .map(|m| m.rescaled(scale))
                .collect::<Result<_, _>>()
                .map_err(|_| ApplyError::InvalidParameter { name: "scale", expected: "a finite scale > 0" })?;
        }
        Ok(functional)
    }

    /// Writing's rotation about the letter's normal, when the configuration asks for one.
    fn letter_turn(&self, config: &TaskConfig) -> Result<Option<Pose>, ApplyError> {
        match config.rotation {
            Some(angle) if angle != 0.0 => {
                let n = letter_normal(self).ok_or(ApplyError::InvalidParameter {
                    name: "rotation",
                    expected: "a skill whose functional path spans a plane (writing)",
                })?;
                Ok(Some(Pose::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(&Unit::new_normalize(n), angle),
                )))
            }
            _ => Ok(None),
        }
    }

    /// How the touch adjustment will measure, if it applies: Pose-Based tasks of a skill with geometry.
    fn touch<'m>(&self, params: &ApplyParams, meshes: Option<ContactMeshes<'m>>) -> Option<Touch<'m>> {
        match (&self.geometry, &self.contact_areas) {
            (Some(g), Some(a))
                if params.adjust_touch
                    && self.category != TaskCategory::NonPoseBased
                    && !a.tool.is_empty()
                    && !g.manipulandum_points.is_empty() =>
            {
                match meshes {
                    Some(m) => Some(Touch::Meshes(m)),
                    None => KdTree::new(&g.manipulandum_points).ok().map(|manipulandum| Touch::Samples {
                        tool_contact: a.tool.iter().filter_map(|&i| g.tool_points.get(i).copied()).collect(),
                        manipulandum: Box::new(manipulandum),
                        target: a.contact_distance,
                    }),
                }
            }
            _ => None,
        }
    }

    /// The direction and distance (m) the functional start slides along its first motion until tool and
    /// manipulandum touch, or `None` when it keeps the learned contact pose.
    ///
    /// Only a translation has a direction to slide along (paper 2.2.2.2: "adjusted along the tool-moving
    /// direction"): a rotation (a screw driven, a scoop turned) would slide along the contact area's tangential
    /// velocity, sideways out of a slot, and a blade already in a slot touches its walls before its tip reaches the
    /// bottom. Nor does a lift (a translation within [`LIFT_CONE`] of straight up, against the skill's gravity):
    /// the object rides on the tool and gravity keeps them in contact, so the tool has nothing to slide into; a cup
    /// lifted from under an object would slide back, down through the table, until its walls clear the object's
    /// sides.
    fn slide_to_touch(
        &self,
        touch: &Touch,
        first: &ScrewMotion,
        config: &TaskConfig,
        t_world_funcstart: &Pose,
        params: &ApplyParams,
    ) -> Option<(Vector3<f64>, f64)> {
        let xi = first.twist();
        let (w, v) = (Vector3::new(xi[0], xi[1], xi[2]), Vector3::new(xi[3], xi[4], xi[5]));
        let velocity = if w.norm() > 1e-9 { Vector3::zeros() } else { t_world_funcstart.rotation * v };
        velocity.try_normalize(1e-12).filter(|d| !is_lift(d, &self.gravity)).and_then(|d| {
            let s = match touch {
                Touch::Meshes(m) => {
                    touch_offset_on_meshes(m, &config.t_world_man_start, t_world_funcstart, &d, params.touch_search)
                }
                Touch::Samples { tool_contact, manipulandum, target } => touch_offset(
                    tool_contact,
                    manipulandum,
                    &config.t_world_man_start,
                    t_world_funcstart,
                    &d,
                    *target + 1e-4,
                    params.touch_search,
                ),
            };
            s.map(|s| (d, s))
        })
    }

    /// One candidate's trajectory: the functional `motions` from `t_world_funcstart` and the peripheral
    /// components re-anchored on its start and end, sampled at [`ApplyParams::step`]. The poses are counted first
    /// (the functional motions, the preparation and the contact; the finishing once the functional end is known)
    /// and added to `total`, so that a skill that would give more than [`MAX_POSES`] is refused before they are
    /// sampled.
    fn sample_candidate(
        &self,
        motions: &[ScrewMotion],
        t_world_funcstart: &Pose,
        params: &ApplyParams,
        total: &mut usize,
    ) -> Result<ToolTrajectory, ApplyError> {
        let step = &params.step;
        let t_world_prepstart = t_world_funcstart * self.template.t_funcstart_prepstart;
        let t_world_prepend = t_world_funcstart * self.template.t_funcstart_prepend_of();
        let mut poses = 0usize;
        for m in motions {
            poses = poses.saturating_add(
                step.intervals(m)
                    .map_err(|source| ApplyError::Interpolation { component: Component::Functional, source })?,
            );
            within_budget(Component::Functional, total.saturating_add(poses))?;
        }
        poses =
            poses.saturating_add(poses_between(Component::Preparation, &t_world_prepstart, &t_world_prepend, step)?);
        if self.template.contact.is_empty() {
            poses = poses.saturating_add(poses_between(Component::Contact, &t_world_prepend, t_world_funcstart, step)?);
        }
        for m in &self.template.contact {
            poses = poses.saturating_add(
                step.intervals(m)
                    .map_err(|source| ApplyError::Interpolation { component: Component::Contact, source })?,
            );
        }
        within_budget(Component::Contact, total.saturating_add(poses))?;
        let func = along_path(Component::Functional, t_world_funcstart, motions, step)?;
        let t_world_funcend = *func.last().expect("a path holds its start pose");
        let prep = sampled(Component::Preparation, &t_world_prepstart, &t_world_prepend, step)?;
        let contact = if self.template.contact.is_empty() {
            sampled(Component::Contact, &t_world_prepend, t_world_funcstart, step)?
        } else {
            along_path(Component::Contact, &t_world_prepend, &self.template.contact, step)?
        };
        let contact = if contact.len() > 2 { contact[1..contact.len() - 1].to_vec() } else { Vec::new() };
        let t_world_finend = t_world_funcend * self.template.t_funcend_finend;
        poses = poses.saturating_add(poses_between(Component::Finishing, &t_world_funcend, &t_world_finend, step)?);
        *total = total.saturating_add(poses);
        within_budget(Component::Finishing, *total)?;
        let fin = sampled(Component::Finishing, &t_world_funcend, &t_world_finend, step)?;
        Ok(ToolTrajectory::from_components(&prep, &contact, &func, &fin[1..])?)
    }
}

/// The functional component of a candidate from a given start: the template for Non-Pose-Based tasks, the
/// learned axis with the goal's angle for Finite-Goal tasks, the goal's motion for Infinite-Goal tasks.
struct FunctionalMotion {
    category: TaskCategory,
    template: Vec<ScrewMotion>,
    t_goal_motion: Pose,
    symmetry: u32,
}

impl FunctionalMotion {
    fn from(&self, start: &Pose) -> Vec<ScrewMotion> {
        match self.category {
            TaskCategory::NonPoseBased => self.template.clone(),
            TaskCategory::InfiniteGoal => {
                ScrewMotion::between_body(start, &(self.t_goal_motion * start)).into_iter().collect()
            }
            TaskCategory::FiniteGoal => {
                let mut motions = self.template.clone();
                if let Some((last, rest)) = motions.split_last_mut() {
                    let t_start_laststart = rest.iter().fold(Pose::identity(), |t, m| t * m.exp());
                    let t_start_target = start.inverse() * self.t_goal_motion * start;
                    last.theta =
                        finite_goal_theta_modulo(last, &(t_start_laststart.inverse() * t_start_target), self.symmetry);
                }
                motions
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tristar_geom::ScrewAxis;

    #[test]
    fn a_lift_is_a_translation_within_45_degrees_of_up() {
        let g = -Vector3::z();
        assert!(is_lift(&Vector3::z(), &g));
        assert!(is_lift(&Vector3::new(0.9, 0.0, 1.0).normalize(), &g));
        assert!(!is_lift(&Vector3::new(1.1, 0.0, 1.0).normalize(), &g));
        assert!(!is_lift(&Vector3::x(), &g) && !is_lift(&-Vector3::z(), &g));
        // gravity need not be unit; none at all lifts nothing
        assert!(is_lift(&Vector3::z(), &(g * 9.81)) && !is_lift(&Vector3::z(), &Vector3::zeros()));
    }

    #[test]
    fn finite_goal_angle_of_a_translation_is_its_projection() {
        let learned = ScrewMotion::new(ScrewAxis::translation(&Vector3::z()).unwrap(), 0.02);
        let target = Pose::translation(0.001, -0.002, 0.035);
        assert!((finite_goal_theta(&learned, &target) - 0.035).abs() < 1e-15);
    }

    #[test]
    fn finite_goal_angle_counts_turns_from_the_depth() {
        // A helix of 3 mm per turn; the goal: 3.3 turns. Its rotation alone says 0.3 turn (mod 1).
        let pitch = 0.003 / TAU;
        let axis = ScrewAxis::rotation(&Point3::origin(), &Vector3::z(), pitch).unwrap();
        let learned = ScrewMotion::new(axis, 2.0 * TAU);
        let target = ScrewMotion::new(axis, 3.3 * TAU).exp();
        assert!((finite_goal_theta(&learned, &target) - 3.3 * TAU).abs() < 1e-9);
        // Backwards too: −1.6 turns.
        let target = ScrewMotion::new(axis, -1.6 * TAU).exp();
        assert!((finite_goal_theta(&learned, &target) + 1.6 * TAU).abs() < 1e-9);
        // Depth off by 1 mm (a third of a turn) still picks the right turn.
        let target = Pose::translation(0.0, 0.0, 0.001) * ScrewMotion::new(axis, 3.3 * TAU).exp();
        assert!((finite_goal_theta(&learned, &target) - 3.3 * TAU).abs() < 1e-9);
    }

    #[test]
    fn finite_goal_angle_of_a_symmetric_head_counts_half_turns_from_the_depth() {
        // 1.5 mm per turn; the goal 1.2 turns, the start seen half a turn off (a slotted head's twin): the rotation
        // says 0.7 turn (mod 1). Without the symmetry the depth picks 0.7 or 1.7 turns, each 0.75 mm off; with it,
        // 1.2 turns.
        let pitch = 0.0015 / TAU;
        let axis = ScrewAxis::rotation(&Point3::origin(), &Vector3::z(), pitch).unwrap();
        let learned = ScrewMotion::new(axis, TAU);
        let twin = Pose::rotation(Vector3::z() * std::f64::consts::PI);
        let target = twin * ScrewMotion::new(axis, 1.2 * TAU).exp();
        let plain = finite_goal_theta(&learned, &target);
        assert!((plain - 1.2 * TAU).abs() > 0.4 * TAU, "{plain}");
        assert!((finite_goal_theta_modulo(&learned, &target, 2) - 1.2 * TAU).abs() < 1e-9);
        // a depth 0.3 mm off (a fifth of a turn) still picks the right half turn
        let target = Pose::translation(0.0, 0.0, 0.0003) * target;
        assert!((finite_goal_theta_modulo(&learned, &target, 2) - 1.2 * TAU).abs() < 1e-9);
    }

    #[test]
    fn finite_goal_angle_without_pitch_stays_near_the_demonstrated_turn() {
        // A scoop-like rotation about an offset axis, no pitch: the turn nearest the learned angle.
        let axis = ScrewAxis::rotation(&Point3::new(0.05, 0.0, 0.0), &Vector3::y(), 0.0).unwrap();
        let learned = ScrewMotion::new(axis, 1.2);
        let target = ScrewMotion::new(axis, 1.5).exp();
        assert!((finite_goal_theta(&learned, &target) - 1.5).abs() < 1e-12);
        let target = ScrewMotion::new(axis, -0.4).exp();
        assert!((finite_goal_theta(&learned, &target) + 0.4).abs() < 1e-12);
    }
}
