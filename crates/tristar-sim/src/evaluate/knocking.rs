//! Knocking: the tool's contact area strikes the target surface.
//!
//! The manipulandum stands still at its start pose. Walking the executed trajectory in order, the evaluator finds
//! the **first contact**: the first pose at which a sample of the tool lies within [`CONTACT_MARGIN`] of the
//! manipulandum (or a sample of the manipulandum within it of the tool; meshes are sampled both ways, see
//! [`crate::contact`]). The touching samples at that pose (those within 1 mm of the deepest) give the contact patch;
//! its centroid, projected on each surface, is the contact point on the manipulandum and on the tool.
//!
//! Figures:
//! - `contact_error_mm`: distance from the contact point on the manipulandum to its `target` feature;
//! - `strike_face_error_mm`: distance from the contact point on the tool to its `strike_face` feature, or to its
//!   `strike_face_back` when it has one and that is nearer (a head symmetric end for end strikes with either end);
//!   the knock must land with the tool's contact area, not with its handle;
//! - `strike_direction_error_deg`: angle between the motion of the tool's contact point over the last
//!   [`APPROACH_WINDOW`] before the contact and the target's inward normal (the reversed `target` direction);
//! - `approach_speed_mm_s`: the speed of the tool's contact point over that window, at the nominal timing of the
//!   executed path ([`super::bodies`]);
//! - `contact`: 1 when the tool touched the manipulandum at all; when it did not, the errors are left out and
//!   `closest_approach_mm` says how near the tool came.
//!
//! Success: a contact with `contact_error_mm <= 15`, `strike_face_error_mm <= 20`,
//! `strike_direction_error_deg <= 20` and an approach at [`MIN_STRIKE_SPEED`] or faster (a tool that creeps onto
//! the target presses it, it does not knock). 15 mm is a third of the source target block's half-width (a knock that
//! lands on the block's face but well off its centre still sounds; one on its edge does not); 20 mm is about the
//! gavel head's radius, so a blow with the side of the head fails; 20° keeps a glancing blow out (the paper's
//! sound measurement drops off quickly with a slanted strike).

use nalgebra::{Point3, Vector3};

use super::{EvalError, FeatureRef, MM, Outcome, Target, Trial, angle_between, checked_trajectory, metrics};
use crate::contact::{Body, touches};

/// A sample this close (m) counts as touching.
pub const CONTACT_MARGIN: f64 = 5e-4;
/// Tolerance on the contact point's distance from the target feature (m).
pub(crate) const CONTACT_TOLERANCE: f64 = 0.015;
/// Tolerance on the tool-side contact point's distance from the strike face feature (m).
pub(crate) const STRIKE_FACE_TOLERANCE: f64 = 0.02;
/// Tolerance on the strike direction (rad).
pub(crate) const DIRECTION_TOLERANCE: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// The strike direction is the contact point's motion over about this path length before the contact (m).
pub const APPROACH_WINDOW: f64 = 0.005;
/// The slowest approach that still knocks, m/s (two fifths of the records' nominal tool speed).
pub const MIN_STRIKE_SPEED: f64 = 0.02;
/// Sample spacing of the meshes (m).
const SPACING: f64 = 0.002;

/// Scores a knock. Errors: an empty or non-finite trajectory, a target other than [`Target::Knock`], a missing
/// `strike_face` (tool) or `target` (manipulandum) feature or its direction.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let executed = checked_trajectory(trial)?;
    if !matches!(trial.target, Target::Knock) {
        return Err(super::wrong_target(task, "Knock", trial.target));
    }
    let face = FeatureRef::get(task, trial.tool, "strike_face")?;
    let back = trial.tool.spec.feature("strike_face_back").map(|f| f.point);
    let target = FeatureRef::get(task, trial.manipulandum, "target")?;
    let target_normal = target.direction()?;
    let mesh_err = |object: &str| {
        let object = object.to_string();
        move |source| EvalError::Mesh { object, source }
    };
    let tool = Body::new(&trial.tool.mesh, SPACING, 11).map_err(mesh_err(&trial.tool.spec.name))?;
    let man = Body::new(&trial.manipulandum.mesh, SPACING, 12).map_err(mesh_err(&trial.manipulandum.spec.name))?;
    let t_world_man = trial.t_world_man_start;
    let t_man_world = t_world_man.inverse();

    let times = super::bodies::tool_times(executed);
    let mut closest = f64::INFINITY;
    for (k, t_world_tool) in executed.iter().enumerate() {
        let t_man_tool = t_man_world * t_world_tool;
        let t_tool_man = t_man_tool.inverse();
        let horizon = 0.01;
        let a = touches(&tool, &man, &t_man_tool, horizon);
        let b = touches(&man, &tool, &t_tool_man, horizon);
        // Each touch as (signed distance, point on the manipulandum, point on the tool), both in the
        // manipulandum's frame.
        let mut all: Vec<(f64, Point3<f64>, Point3<f64>)> =
            a.iter().map(|t| (t.signed_distance, t.surface, t.point)).collect();
        all.extend(b.iter().map(|t| (t.signed_distance, t_man_tool * t.point, t_man_tool * t.surface)));
        let Some(min_sd) = all.iter().map(|x| x.0).reduce(f64::min) else {
            continue;
        };
        closest = closest.min(min_sd.max(0.0));
        if min_sd > CONTACT_MARGIN {
            continue;
        }
        // The contact patch.
        let patch: Vec<_> = all.iter().filter(|x| x.0 <= min_sd + 1e-3).collect();
        let n = patch.len() as f64;
        let on_man = Point3::from(patch.iter().map(|x| x.1.coords).sum::<Vector3<f64>>() / n);
        let on_tool = Point3::from(patch.iter().map(|x| x.2.coords).sum::<Vector3<f64>>() / n);
        let contact_man = man.mesh().closest_point(&on_man).point;
        let contact_tool_local = tool.mesh().closest_point(&(t_tool_man * on_tool)).point;
        let contact_error = (contact_man - target.point()).norm();
        let face_error = back
            .iter()
            .map(|b| (contact_tool_local - b).norm())
            .fold((contact_tool_local - face.point()).norm(), f64::min);
        // Motion of the tool's contact point before the contact, in the world.
        let here = t_world_tool * contact_tool_local;
        let mut motion = Vector3::zeros();
        let mut elapsed = 0.0;
        for (t, time) in executed[..k].iter().zip(&times).rev() {
            motion = here - t * contact_tool_local;
            elapsed = times[k] - time;
            if motion.norm() >= APPROACH_WINDOW {
                break;
            }
        }
        let speed = if elapsed > 0.0 { motion.norm() / elapsed } else { 0.0 };
        let mut m = metrics([
            ("contact", 1.0),
            ("contact_error_mm", contact_error * MM),
            ("strike_face_error_mm", face_error * MM),
            ("contact_step", k as f64),
            ("approach_speed_mm_s", speed * MM),
        ]);
        let inward = t_world_man.rotation * (-target_normal);
        let direction_ok = if motion.norm() > 1e-9 {
            let err = angle_between(&motion, &inward);
            m.insert("strike_direction_error_deg".into(), err.to_degrees());
            err <= DIRECTION_TOLERANCE
        } else {
            false // touching from the first pose on: no strike at all
        };
        let success = direction_ok
            && contact_error <= CONTACT_TOLERANCE
            && face_error <= STRIKE_FACE_TOLERANCE
            && speed >= MIN_STRIKE_SPEED;
        return Ok(Outcome { success, metrics: m });
    }
    let mut m = metrics([("contact", 0.0)]);
    if closest.is_finite() {
        m.insert("closest_approach_mm".into(), closest * MM);
    }
    Ok(Outcome { success: false, metrics: m })
}
