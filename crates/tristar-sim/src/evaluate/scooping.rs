//! Scooping: the tool's motion played in the rigid-body world ([`super::bodies`]); success only if, after the motion
//! and a hold of [`super::bodies::HOLD_TIME`] with the tool still, the object rests in the cavity, supported by the
//! tool alone.
//!
//! The object starts at rest on the table at its start pose. Nothing attaches it to the tool: the tool is a solid
//! that can only push it, slide under it and carry it on its surface, and it falls out again if the cavity tips or
//! it was never inside. At the end of the hold it is judged **held** when it touches the tool (within
//! [`super::bodies::CONTACT_TOLERANCE`]), does not touch the table and its lowest point is at least [`LIFT_HEIGHT`]
//! above the table top; **in the cavity** when its centre is inside the cylinder about the `cavity` feature's opening axis of
//! radius `size`, from `size` below the cavity point to `size` above it (the shipped scoops put the cavity point at
//! the cup's centre on its rim plane, the frying pan at its floor; the cylinder holds an object in either).
//!
//! Figures: `rating`, `held` (1 or 0 at the end), `final_tilt_deg` (the opening's angle from up at the end),
//! `lift_height_mm` (the object's height above its start at the end), `cavity_offset_mm` (its centre's
//! distance from the cavity point at the end), `lifted_by_tool` (1 when at some step it touched the tool and not the
//! table: the tool alone held it), `max_overlap_mm` (the deepest the tool and the object overlapped at any step),
//! `crushed` (1 when the object moved faster than [`super::bodies::CRUSH_SPEED`] or the tool went
//! [`super::bodies::CRUSH_OVERLAP`] into it on the table).
//!
//! Rating, as the paper's: 1 when at the end the object is held and in the cavity (scooped); 0.5 when the tool
//! lifted it off the table at some step but it slipped away (the paper's 0.5 is a duck that slipped away while
//! the packing material around it was scooped); 0 otherwise, and 0 when crushed. Success: rating 1.

use super::bodies::{CONTACT_TOLERANCE, play};
use super::{EvalError, FeatureRef, MM, Outcome, Target, Trial, angle_between, checked_trajectory, metrics};
use crate::rigid::Body;
use nalgebra::{Point3, Vector3};

/// A held object's lowest point is at least this far above the table top, m.
pub const LIFT_HEIGHT: f64 = 0.01;

/// Scores a scoop. Errors: a target other than [`Target::Scoop`], a tool without a `cavity` with its direction and
/// size, a mesh that cannot be a rigid body.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    if !matches!(trial.target, Target::Scoop) {
        return Err(super::wrong_target(task, "Scoop", trial.target));
    }
    let cavity = FeatureRef::get(task, trial.tool, "cavity")?;
    let (c, n, r) = (cavity.point(), cavity.direction()?, cavity.size()?);
    checked_trajectory(trial)?;
    let played = play(trial, |_| Ok(()), |_| {})?;
    let (world, object) = (&played.world, Body::Dynamic(played.object));
    let end = world.object_pose(played.object);
    let t_world_tool = world.tool_pose();
    // the object's centre relative to the cavity: (axial, radial) in the tool frame
    let d = t_world_tool.inverse() * (end * Point3::origin()) - c;
    let axial = d.dot(&n);
    let inside = (d - n * axial).norm() <= r && axial.abs() <= r;
    let lift = end.translation.vector.z - trial.t_world_man_start.translation.vector.z;
    let lowest = crate::world::lowest_height(&trial.manipulandum.mesh, &end);
    let held = world.touching(object, Body::Tool, CONTACT_TOLERANCE)
        && !world.touching(object, Body::Table, CONTACT_TOLERANCE)
        && lowest >= LIFT_HEIGHT;
    let rating = if played.crushed() {
        0.0
    } else if held && inside {
        1.0
    } else if played.lifted_by_tool {
        0.5
    } else {
        0.0
    };
    let flag = |b: bool| if b { 1.0 } else { 0.0 };
    Ok(Outcome {
        success: rating == 1.0,
        metrics: metrics([
            ("rating", rating),
            ("held", flag(held)),
            ("final_tilt_deg", angle_between(&(t_world_tool.rotation * n), &Vector3::z()).to_degrees()),
            ("lift_height_mm", lift * MM),
            ("cavity_offset_mm", (end * Point3::origin() - t_world_tool * c).norm() * MM),
            ("lifted_by_tool", flag(played.lifted_by_tool)),
            ("max_overlap_mm", played.max_overlap * MM),
            ("crushed", flag(played.crushed())),
        ]),
    })
}
