//! Pushing: the tool's motion played in the rigid-body world ([`super::bodies`]), the manipulandum a dynamic body
//! sliding on the table with friction, scored by where it comes to rest against the goal pose.
//!
//! The manipulandum starts at rest at its start pose; the tool follows the executed poses at their nominal times and
//! is then held still for [`super::bodies::HOLD_TIME`], so that the object stops sliding. Nothing but the contact
//! solver moves it: a tool pressing on it from above pushes it into the table, and friction keeps it there.
//!
//! Figures:
//! - `translation_error_cm`: planar distance between the manipulandum's final centre and the goal's;
//! - `yaw_error_deg`: the turn about the vertical between the final and the goal orientation, in \[0, 180\];
//! - `pushed_distance_cm`: how far the object moved from its start;
//! - `tilt_deg`: how far it tipped from its start orientation (a pushed object that fell over);
//! - `max_overlap_mm`: the deepest the tool and the object overlapped at any step (the solver's slack; a large
//!   figure means the tool was driven into the object faster than contacts could push it out);
//! - `crushed`: 1 when the tool crushed the object (it moved faster than [`super::bodies::CRUSH_SPEED`] or the
//!   tool went [`super::bodies::CRUSH_OVERLAP`] into it on the table: a failure whatever its end pose).
//!
//! Success: `translation_error_cm <= 1.0`, not crushed. Pushing is an Infinite-Goal task in the paper's taxonomy: any
//! orientation at the goal position is a goal, so the yaw is reported but not judged. 1 cm is a quarter of the
//! source puck's radius and well above the paper's simulated 0.013 cm, so a correct push passes and a push that
//! stops short, overshoots or leaves sideways does not.

use nalgebra::Vector2;

use super::bodies::play;
use super::{EvalError, MM, Outcome, Target, Trial, angle_between, checked_trajectory, metrics};
use crate::contact::yaw_relative;
use tristar_geom::Pose;

/// Success tolerance on the translation error (m).
pub(crate) const TRANSLATION_TOLERANCE: f64 = 0.01;

/// Scores a push. Errors: a target other than [`Target::Push`], a mesh that cannot be a rigid body.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let Target::Push { t_world_man_goal } = trial.target else {
        return Err(super::wrong_target(task, "Push", trial.target));
    };
    checked_trajectory(trial)?;
    let played = play(trial, |_| Ok(()), |_| {})?;
    let end = played.world.object_pose(played.object);
    let start = &trial.t_world_man_start;
    let planar = |p: &Pose| Vector2::new(p.translation.vector.x, p.translation.vector.y);
    let translation_error = (planar(&end) - planar(t_world_man_goal)).norm();
    let yaw_error = yaw_relative(&end, t_world_man_goal).abs();
    let pushed = (planar(&end) - planar(start)).norm();
    let up = |p: &Pose| p.rotation * nalgebra::Vector3::z();
    Ok(Outcome {
        success: translation_error <= TRANSLATION_TOLERANCE && !played.crushed(),
        metrics: metrics([
            ("translation_error_cm", translation_error * 100.0),
            ("yaw_error_deg", yaw_error.to_degrees()),
            ("pushed_distance_cm", pushed * 100.0),
            ("tilt_deg", angle_between(&up(&end), &up(start)).to_degrees()),
            ("max_overlap_mm", played.max_overlap * MM),
            ("crushed", if played.crushed() { 1.0 } else { 0.0 }),
        ]),
    })
}
