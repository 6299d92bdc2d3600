//! Pushing: quasi-static planar pushing of the manipulandum by the tool's mesh, scored against the goal pose.
//!
//! The manipulandum starts at its start pose and moves only as `crate::physics::PushedObject::step` resolves the
//! tool's penetration into it after each executed pose (contact normal projected on the table, a yaw from the
//! contact's offset from the centre by the ellipsoidal limit surface, sliding on the table, never pulled). Poses
//! further apart than [`MAX_STEP`] are subdivided (translation and rotation interpolated) so that a sparse
//! trajectory cannot tunnel through the object.
//!
//! Figures:
//! - `translation_error_cm`: planar distance between the manipulandum's final centre and the goal's;
//! - `yaw_error_deg`: the turn about the vertical between the final and the goal orientation, in \[0, 180\];
//! - `pushed_distance_cm`: how far the object moved from its start;
//! - `max_penetration_mm`: the deepest tool penetration met before it was resolved (a large figure means the tool
//!   pressed into the object from above, or the trajectory was too coarse);
//! - `residual_penetration_mm`: the largest horizontal penetration the resolution could not clear.
//!
//! Success: `translation_error_cm <= 1.0`. Pushing is an Infinite-Goal task in the paper's taxonomy: any
//! orientation at the goal position is a goal, so the yaw is reported but not judged. 1 cm is a quarter of the
//! source puck's radius and well above the paper's simulated 0.013 cm, so a correct push passes and a push that
//! stops short, overshoots or leaves sideways does not.

use nalgebra::Vector2;

use super::{EvalError, MM, Outcome, Target, Trial, checked_trajectory, metrics};
use crate::physics::{Body, PushedObject, yaw_relative};
use tristar_geom::Pose;

/// Success tolerance on the translation error (m).
pub(crate) const TRANSLATION_TOLERANCE: f64 = 0.01;
/// Executed poses further apart than this (m, at the tool's extremities) are subdivided.
pub const MAX_STEP: f64 = 0.0015;
/// Sample spacing of the meshes (m).
const SPACING: f64 = 0.002;

/// Scores a push. Errors: an empty or non-finite trajectory, a target other than [`Target::Push`], a mesh that
/// cannot be sampled.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let executed = checked_trajectory(trial)?;
    let Target::Push { t_world_man_goal } = trial.target else {
        return Err(super::wrong_target(task, "Push", trial.target));
    };
    let tool = Body::new(&trial.tool.mesh, SPACING, 21)
        .map_err(|source| EvalError::Mesh { object: trial.tool.spec.name.clone(), source })?;
    let mut object = PushedObject::new(&trial.manipulandum.mesh, trial.t_world_man_start, SPACING)
        .map_err(|source| EvalError::Mesh { object: trial.manipulandum.spec.name.clone(), source })?;
    let (deepest, residual) = push_along(&mut object, &tool, executed);
    let end = object.pose();
    let planar = |p: &Pose| Vector2::new(p.translation.vector.x, p.translation.vector.y);
    let translation_error = (planar(&end) - planar(t_world_man_goal)).norm();
    let yaw_error = yaw_relative(&end, t_world_man_goal).abs();
    let pushed = (planar(&end) - planar(&trial.t_world_man_start)).norm();
    Ok(Outcome {
        success: translation_error <= TRANSLATION_TOLERANCE,
        metrics: metrics([
            ("translation_error_cm", translation_error * 100.0),
            ("yaw_error_deg", yaw_error.to_degrees()),
            ("pushed_distance_cm", pushed * 100.0),
            ("max_penetration_mm", deepest * MM),
            ("residual_penetration_mm", residual * MM),
        ]),
    })
}

/// Steps `object` through the executed poses (subdivided to [`MAX_STEP`]); returns the deepest penetration met
/// and the largest residual, m.
pub(crate) fn push_along(object: &mut PushedObject, tool: &Body, executed: &[Pose]) -> (f64, f64) {
    let mut deepest: f64 = 0.0;
    let mut residual: f64 = 0.0;
    let (centre, radius) = tool.bounding_sphere();
    for_each_substep(&centre, radius, executed, |t| {
        let r = object.step(tool, t);
        deepest = deepest.max(r.deepest);
        residual = residual.max(r.residual);
    });
    (deepest, residual)
}

/// Calls `f` for every executed pose, with poses interpolated in between where consecutive ones move any point of
/// the tool's bounding sphere (`centre`, `radius`, tool frame) more than [`MAX_STEP`].
pub(crate) fn for_each_substep(
    centre: &nalgebra::Point3<f64>,
    radius: f64,
    executed: &[Pose],
    mut f: impl FnMut(&Pose),
) {
    f(&executed[0]);
    for w in executed.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let moved = (b * centre - a * centre).norm() + a.rotation.angle_to(&b.rotation) * radius;
        let n = ((moved / MAX_STEP).ceil() as usize).clamp(1, 10_000);
        for k in 1..n {
            f(&a.lerp_slerp(b, k as f64 / n as f64));
        }
        f(b);
    }
}
