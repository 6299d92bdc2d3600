//! Cartesian tip paths to joint paths: one IK branch, joint limits, a bounded joint step between waypoints, and
//! collision checks; the first waypoint that fails is reported with the reason.

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use crate::collision::{CollisionModel, Contact};
use crate::ik::{IkError, IkGoal, IkSolver};

/// Settings of [`plan_path`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathOptions {
    /// Largest change of any joint between consecutive waypoints (rad or m). A larger step means a branch switch
    /// or a singularity on the way.
    pub max_joint_step: f64,
    /// Also bound the step from the start configuration to the first waypoint.
    pub bound_first_step: bool,
    /// Accept waypoints where an arm with fewer than 6 joints reaches only position and tool axis.
    pub accept_position_and_axis: bool,
}

impl Default for PathOptions {
    fn default() -> Self {
        PathOptions { max_joint_step: 0.25, bound_first_step: false, accept_position_and_axis: true }
    }
}

/// Why a waypoint failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FailureReason {
    /// No configuration near the previous one reaches the pose.
    Unreachable {
        /// Closest position error (m).
        position_error: f64,
        /// Closest orientation error (rad).
        orientation_error: f64,
    },
    /// Only position and tool axis are reachable and the options refuse that.
    OnlyPositionAndAxis {
        /// The orientation error left (rad).
        orientation_error: f64,
    },
    /// A joint would jump by more than the bound.
    JointStep {
        /// Joint index.
        joint: usize,
        /// Its change (rad or m).
        step: f64,
        /// The bound.
        max: f64,
    },
    /// The arm would touch the table or itself.
    Collision(Contact),
    /// The inputs were malformed (wrong seed length, non-finite pose).
    BadInput(String),
}

impl std::fmt::Display for FailureReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FailureReason::Unreachable { position_error, orientation_error } => write!(
                f,
                "unreachable (closest: {:.2} mm, {:.2} deg off)",
                position_error * 1e3,
                orientation_error.to_degrees()
            ),
            FailureReason::OnlyPositionAndAxis { orientation_error } => write!(
                f,
                "only position and tool axis reachable ({:.2} deg about the axis off)",
                orientation_error.to_degrees()
            ),
            FailureReason::JointStep { joint, step, max } => {
                write!(f, "joint {joint} would jump by {step:.3} (bound {max:.3}): branch switch or singularity")
            }
            FailureReason::Collision(c) => write!(f, "collision: {c}"),
            FailureReason::BadInput(m) => write!(f, "bad input: {m}"),
        }
    }
}

/// The first failing waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathFailure {
    /// Index of the waypoint in the given pose list.
    pub index: usize,
    /// Why.
    pub reason: FailureReason,
}

/// A joint path for the executable prefix of a pose list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointPath {
    /// One configuration per executed waypoint (the prefix before `failure`).
    pub q: Vec<Vec<f64>>,
    /// Largest orientation residual along the executed part (non-zero only for position + axis waypoints).
    pub max_orientation_error: f64,
    /// The first waypoint that failed, if any.
    pub failure: Option<PathFailure>,
}

impl JointPath {
    /// Whether every waypoint was executed.
    pub fn is_complete(&self) -> bool {
        self.failure.is_none()
    }

    /// Sum of absolute joint changes from `start` through every configuration of the path.
    pub fn joint_motion(&self, start: &[f64]) -> f64 {
        let mut prev = start;
        let mut total = 0.0;
        for q in &self.q {
            total += crate::ik::distance(prev, q);
            prev = q;
        }
        total
    }
}

/// Poses from `a` to `b` (excluding `a`, including `b`) with at most `max_translation` metres and
/// `max_rotation` radians between neighbours: linear in position, slerp in orientation.
pub fn interpolate(a: &Pose, b: &Pose, max_translation: f64, max_rotation: f64) -> Vec<Pose> {
    let dist = (b.translation.vector - a.translation.vector).norm();
    let ang = a.rotation.angle_to(&b.rotation);
    let steps_t = if max_translation > 0.0 { (dist / max_translation).ceil() } else { 1.0 };
    let steps_r = if max_rotation > 0.0 { (ang / max_rotation).ceil() } else { 1.0 };
    let n = steps_t.max(steps_r).clamp(1.0, 1e6) as usize;
    (1..=n)
        .map(|k| {
            if k == n {
                return *b;
            }
            let s = k as f64 / n as f64;
            let p = a.translation.vector.lerp(&b.translation.vector, s);
            let r: UnitQuaternion<f64> = a.rotation.try_slerp(&b.rotation, s, 1e-12).unwrap_or(b.rotation);
            Pose::from_parts(p.into(), r)
        })
        .collect()
}

/// Converts a tip path (poses in the chain's base frame) into a joint path from `q_start`.
///
/// Each waypoint is solved from the previous configuration on the same branch ([`IkSolver::track`]); it fails
/// when unreachable, when a joint would step by more than `max_joint_step`, or when `collision` reports a contact.
/// The path stops at the first failure and reports its index and reason.
pub fn plan_path(
    solver: &IkSolver,
    collision: Option<&CollisionModel>,
    poses: &[Pose],
    q_start: &[f64],
    options: &PathOptions,
) -> JointPath {
    plan_path_within(solver, collision, poses, None, q_start, options, f64::INFINITY)
        .expect("an infinite motion budget is never exceeded")
}

/// [`plan_path`] that gives up (`None`) as soon as the joint motion from `q_start` along the path exceeds
/// `budget`: the execution planner's branch and bound, which needs no path longer than the best found so far.
/// `axes`, one per pose, replace the solver's kept tool axis (tip frame) pose by pose (a line fixed in the world).
pub(crate) fn plan_path_within(
    solver: &IkSolver,
    collision: Option<&CollisionModel>,
    poses: &[Pose],
    axes: Option<&[nalgebra::Vector3<f64>]>,
    q_start: &[f64],
    options: &PathOptions,
    budget: f64,
) -> Option<JointPath> {
    let mut motion = 0.0;
    let chain = solver.chain();
    let mut out = JointPath { q: Vec::with_capacity(poses.len()), max_orientation_error: 0.0, failure: None };
    let mut prev = q_start.to_vec();
    let mut link_poses = vec![Pose::identity(); chain.links().len()];
    for (index, pose) in poses.iter().enumerate() {
        let fail = |reason| Some(PathFailure { index, reason });
        let tracked = match axes.and_then(|a| a.get(index)) {
            Some(axis) => solver.track_with_axis(pose, &prev, axis),
            None => solver.track(pose, &prev),
        };
        let sol = match tracked {
            Ok(s) => s,
            Err(IkError::Unreachable { best }) => {
                out.failure = fail(FailureReason::Unreachable {
                    position_error: best.position_error,
                    orientation_error: best.orientation_error,
                });
                return Some(out);
            }
            Err(e) => {
                out.failure = fail(FailureReason::BadInput(e.to_string()));
                return Some(out);
            }
        };
        if let IkGoal::PositionAndAxis { .. } = sol.goal
            && !options.accept_position_and_axis
        {
            out.failure = fail(FailureReason::OnlyPositionAndAxis { orientation_error: sol.orientation_error });
            return Some(out);
        }
        if (index > 0 || options.bound_first_step)
            && let Some((joint, step)) =
                sol.q.iter().zip(&prev).map(|(a, b)| (a - b).abs()).enumerate().max_by(|a, b| a.1.total_cmp(&b.1))
            && step > options.max_joint_step
        {
            out.failure = fail(FailureReason::JointStep { joint, step, max: options.max_joint_step });
            return Some(out);
        }
        if let Some(model) = collision {
            if let Err(e) = chain.link_poses_into(&sol.q, &mut link_poses) {
                out.failure = fail(FailureReason::BadInput(e.to_string()));
                return Some(out);
            }
            if let Some(c) = model.check_poses(chain, &link_poses) {
                out.failure = fail(FailureReason::Collision(c));
                return Some(out);
            }
        }
        motion += crate::ik::distance(&prev, &sol.q);
        if motion > budget {
            return None;
        }
        out.max_orientation_error = out.max_orientation_error.max(sol.orientation_error);
        prev.clone_from(&sol.q);
        out.q.push(sol.q);
    }
    Some(out)
}
