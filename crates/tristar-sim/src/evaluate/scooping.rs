//! Scooping: at the end the object rests inside the tool's cavity, opening up.
//!
//! The object is never attached by decree. It starts **resting** on the table at its start pose and stays there
//! until the tool's cavity lifts it: it becomes **carried** (held fixed in the tool's frame from then on) at the
//! first pose at which all of these hold:
//! - its centre is inside the **cavity region**: the cylinder about the `cavity` feature's opening axis of radius
//!   `size`, from `size` below the cavity point to `size` above it (the shipped scoops put the cavity point at the
//!   cup's centre on its rim plane, the frying pan at its floor; the cylinder holds an object in either);
//! - the opening points up within [`LIFT_TILT`] (45°);
//! - the tool touches it (some sample within [`SUPPORT_GAP`], or inside), so that there is something to hold it.
//!
//! A resting object is not pushed: the quasi-static planar model of [`crate::physics`] cannot slide an object up a
//! scoop's lip (that needs friction and a third dimension), so the approach of a scoop under an object would only
//! shove it away. The tool may therefore pass through a resting object; `max_pierce_mm` reports how deep its
//! samples went inside the object while the opening was near the lifting tilt, so that a scoop that came down
//! through the object from above can be told from one that slid under it. It is reported, not judged (a weak
//! point: see the crate README).
//!
//! A carried object falls back to the table (straight down, back to its resting height and tilt, keeping its
//! heading) when the opening tips further than [`DROP_TILT`] (60°) from up, and rests there again.
//!
//! Figures: `rating` (1 scooped, 0.5 partly, 0 not), `carried` (1 or 0 at the end), `final_tilt_deg` (the
//! opening's angle from up at the end), `lift_height_mm` (the object's height above its rest height at the end),
//! `cavity_offset_mm` (its centre's distance from the cavity point at the end), `max_pierce_mm` (above).
//!
//! Rating: 1 when at the end the object is carried, its centre inside the cavity region and the opening within
//! [`REST_TILT`] (30°) of up, i.e. resting inside the cavity, opening up; 0.5 when it is carried but tipped further
//! (still held, about to spill), or rests on the table but is partly in the cavity (its centre in the cavity region)
//! or touches the tool; 0 otherwise. Success: rating 1. The paper rates its physical trials the same way (1, 0.5,
//! 0).

use super::{EvalError, FeatureRef, MM, Outcome, Target, Trial, angle_between, checked_trajectory, metrics};
use crate::evaluate::pushing::for_each_substep;
use crate::physics::{Body, PushedObject, fall_to_table, touches};
use nalgebra::{Point3, Vector3};
use tristar_geom::Pose;

/// The object can be lifted only while the opening is within this angle of up (rad).
pub const LIFT_TILT: f64 = 45.0 * std::f64::consts::PI / 180.0;
/// A carried object falls when the opening tips further than this from up (rad).
pub const DROP_TILT: f64 = 60.0 * std::f64::consts::PI / 180.0;
/// At the end, the object rests in the cavity only with the opening within this of up (rad).
pub const REST_TILT: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// The tool supports the object when a sample of one is this close to the other (m).
pub const SUPPORT_GAP: f64 = 0.002;
/// Sample spacing of the meshes (m).
const SPACING: f64 = 0.002;

/// Where the object is.
#[derive(Debug, Clone, Copy)]
enum Support {
    Resting,
    Carried { t_tool_man: Pose },
}

/// Scores a scoop. Errors: an empty or non-finite trajectory, a target other than [`Target::Scoop`], a tool without
/// a `cavity` with its direction and size.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let executed = checked_trajectory(trial)?;
    if !matches!(trial.target, Target::Scoop) {
        return Err(super::wrong_target(task, "Scoop", trial.target));
    }
    let cavity = FeatureRef::get(task, trial.tool, "cavity")?;
    let (c, n, r) = (cavity.point(), cavity.direction()?, cavity.size()?);
    let tool = Body::new(&trial.tool.mesh, SPACING, 41)
        .map_err(|source| EvalError::Mesh { object: trial.tool.spec.name.clone(), source })?;
    let rest = trial.t_world_man_start;
    let mut object = PushedObject::new(&trial.manipulandum.mesh, rest, SPACING)
        .map_err(|source| EvalError::Mesh { object: trial.manipulandum.spec.name.clone(), source })?;

    // The object's centre relative to the cavity: (axial, radial) in the tool frame.
    let in_region = |t_world_tool: &Pose, t_world_man: &Pose| {
        let p = t_world_tool.inverse() * (t_world_man * Point3::origin());
        let d = p - c;
        let axial = d.dot(&n);
        let radial = (d - n * axial).norm();
        radial <= r && axial.abs() <= r
    };
    let tilt = |t_world_tool: &Pose| angle_between(&(t_world_tool.rotation * n), &Vector3::z());
    // (closest gap or deepest penetration both ways, deepest tool sample inside the object), m.
    let contact = |t_world_tool: &Pose, object: &PushedObject| {
        let t_man_tool = object.pose().inverse() * t_world_tool;
        let a = touches(&tool, object.body(), &t_man_tool, SUPPORT_GAP);
        let b = touches(object.body(), &tool, &t_man_tool.inverse(), SUPPORT_GAP);
        let gap = a.iter().chain(b.iter()).map(|t| t.signed_distance).reduce(f64::min);
        let pierce = a.iter().map(|t| -t.signed_distance).fold(0.0, f64::max);
        (gap, pierce)
    };

    let mut support = Support::Resting;
    let mut max_pierce: f64 = 0.0;
    let (centre, radius) = tool.bounding_sphere();
    for_each_substep(&centre, radius, executed, |t_world_tool| match support {
        Support::Resting => {
            if tilt(t_world_tool) <= LIFT_TILT && in_region(t_world_tool, &object.pose()) {
                let (gap, pierce) = contact(t_world_tool, &object);
                max_pierce = max_pierce.max(pierce);
                if gap.is_some() {
                    support = Support::Carried { t_tool_man: t_world_tool.inverse() * object.pose() };
                }
            } else if tilt(t_world_tool) <= LIFT_TILT + 0.5 {
                max_pierce = max_pierce.max(contact(t_world_tool, &object).1);
            }
        }
        Support::Carried { t_tool_man } => {
            let t_world_man = t_world_tool * t_tool_man;
            if tilt(t_world_tool) > DROP_TILT {
                object.set_pose(fall_to_table(&t_world_man, &rest));
                support = Support::Resting;
            } else {
                object.set_pose(t_world_man);
            }
        }
    });
    let last = executed[executed.len() - 1];
    let end = object.pose();
    let final_tilt = tilt(&last);
    let inside = in_region(&last, &end);
    let carried = matches!(support, Support::Carried { .. });
    let rating = if carried && inside && final_tilt <= REST_TILT {
        1.0
    } else if carried || inside || contact(&last, &object).0.is_some() {
        0.5
    } else {
        0.0
    };
    let cavity_world = last * c;
    Ok(Outcome {
        success: rating == 1.0,
        metrics: metrics([
            ("rating", rating),
            ("carried", if carried { 1.0 } else { 0.0 }),
            ("final_tilt_deg", final_tilt.to_degrees()),
            ("lift_height_mm", (end.translation.vector.z - rest.translation.vector.z) * MM),
            ("cavity_offset_mm", (end * Point3::origin() - cavity_world).norm() * MM),
            ("max_pierce_mm", max_pierce * MM),
        ]),
    })
}
