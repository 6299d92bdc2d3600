//! Screw-driving: the flat tip seated in the slot, driving the screw to the asked depth.
//!
//! The tool's `tip` feature gives the tip point, its direction (the tool's axis, pointing out of the tip) and its
//! secondary direction (the blade's width); the screw's `slot` feature gives the slot's bottom, the screw's axis
//! (pointing out of the head) and the slot's direction. At every executed pose (subdivided to at most 1.5 mm of
//! motion) the evaluator measures
//! - the **axis angle error**: the angle between the tool's axis and the screw's axis reversed;
//! - the **slot roll error**: the angle, about the screw's axis and modulo 180°, between the blade's width and the
//!   slot;
//! - the **lateral offset**: the tip's distance from the screw's axis;
//! - the **height**: the tip's height above the slot's bottom, along the screw's axis.
//!
//! The tip is **seated** when the axis error is at most [`AXIS_TOLERANCE`] (10°), the roll error at most
//! [`ROLL_TOLERANCE`] (15°), the offset at most [`LATERAL_TOLERANCE`] (1.5 mm) and the height within
//! \[−[`MAX_OVERDRIVE`], [`SEAT_HEIGHT`]\] (−3 mm, +1 mm). A blade 90° off cannot enter the slot, a tip beside it
//! rests on the head. The screw is threaded: it turns only under a seated blade, turning with it about its axis (so
//! the roll error stays what it was when the tip was seated), and each turn clockwise seen from above drives it
//! [`SCREW_LEAD`] deeper (counter-clockwise backs it out, never above where it started). Pressing does not drive
//! it, and a tip that does not follow the slot down as the screw sinks rises out of it and stops driving. **Depth
//! reached** is the lead times the turns driven.
//!
//! Figures: `axis_error_deg`, `roll_error_deg`, `lateral_offset_mm` (at the last seated pose, or, if the tip was
//! never seated, at the pose where the tip came closest to the slot's bottom), `seated` (1 or 0),
//! `depth_reached_mm`, `depth_asked_mm`, `depth_error_mm` (their difference, absolute).
//!
//! Success: seated (at some pose) and `depth_error_mm <= 0.5`, a third of a turn: a drive one turn short or long
//! fails. The slot is 2.6 mm wide for a 2 mm blade
//! and the blade 7 mm wide for a 16 mm head: 1.5 mm of offset and 15° of roll still engage it, 10° of axis
//! error is about where a real driver cams out.

use nalgebra::{Unit, UnitQuaternion, Vector3};

use super::{EvalError, FeatureRef, MM, Outcome, Target, Trial, angle_between, checked_trajectory, metrics};
use crate::evaluate::for_each_substep;

/// Seated only with the tool's axis within this of the screw's (rad).
pub const AXIS_TOLERANCE: f64 = 10.0 * std::f64::consts::PI / 180.0;
/// ... the blade within this of the slot, modulo 180° (rad).
pub const ROLL_TOLERANCE: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// ... the tip within this of the screw's axis (m).
pub const LATERAL_TOLERANCE: f64 = 0.0015;
/// ... the tip at most this high above the slot's bottom (m).
pub const SEAT_HEIGHT: f64 = 0.001;
/// ... and at most this deep below it (m): deeper, the tip went through the head.
pub const MAX_OVERDRIVE: f64 = 0.003;
/// Success: the depth within this of the asked one (m): a third of [`SCREW_LEAD`].
pub const DEPTH_TOLERANCE: f64 = 0.0005;
/// How far the screw's thread advances it per turn driven (m).
pub const SCREW_LEAD: f64 = 1.5e-3;

/// Scores a screw drive. Errors: an empty or non-finite trajectory, a target other than [`Target::Screw`] or a
/// negative depth, a tool without a `tip` with direction and secondary, a screw without a `slot` with direction and
/// secondary.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let executed = checked_trajectory(trial)?;
    let Target::Screw { depth: asked } = *trial.target else {
        return Err(super::wrong_target(task, "Screw", trial.target));
    };
    if !(asked.is_finite() && asked >= 0.0) {
        return Err(EvalError::InvalidTarget { task, message: format!("depth {asked} m asked") });
    }
    let tip = FeatureRef::get(task, trial.tool, "tip")?;
    let (p_tip, a_tip, w_tip) = (tip.point(), tip.direction()?, tip.secondary()?);
    let slot = FeatureRef::get(task, trial.manipulandum, "slot")?;
    let t_world_man = trial.t_world_man_start;
    let bottom0 = t_world_man * slot.point();
    let axis = Unit::new_normalize(t_world_man.rotation * slot.direction()?);
    let slot_dir0 = t_world_man.rotation * slot.secondary()?;
    let flat = |v: &Vector3<f64>| v - axis.into_inner() * v.dot(&axis);

    let mut driven = 0.0f64;
    // the turn driven, clockwise seen from where the axis points (rad)
    let mut roll = 0.0f64;
    let mut seated = false;
    let mut last_width: Option<Vector3<f64>> = None;
    // (axis error, roll error, lateral offset) at the last seated pose, and at the closest approach.
    let mut at_seat: Option<(f64, f64, f64)> = None;
    let mut closest: Option<(f64, (f64, f64, f64))> = None;
    let centre = p_tip;
    for_each_substep(&centre, 0.05, executed, |t_world_tool| {
        let bottom = bottom0 - axis.into_inner() * driven;
        let slot_dir = UnitQuaternion::from_axis_angle(&axis, roll) * slot_dir0;
        let p = t_world_tool * p_tip;
        let d = p - bottom;
        let height = d.dot(&axis);
        let lateral = flat(&d).norm();
        let axis_error = angle_between(&(t_world_tool.rotation * a_tip), &(-axis.into_inner()));
        let width = flat(&(t_world_tool.rotation * w_tip));
        let roll_error = if width.norm() < 1e-9 {
            std::f64::consts::FRAC_PI_2
        } else {
            let a = angle_between(&width, &slot_dir);
            a.min(std::f64::consts::PI - a)
        };
        let figures = (axis_error, roll_error, lateral);
        let distance = d.norm();
        if closest.is_none_or(|(c, _)| distance < c) {
            closest = Some((distance, figures));
        }
        let now = axis_error <= AXIS_TOLERANCE
            && roll_error <= ROLL_TOLERANCE
            && lateral <= LATERAL_TOLERANCE
            && (-MAX_OVERDRIVE..=SEAT_HEIGHT).contains(&height);
        if now {
            if let (true, Some(prev)) = (seated, last_width) {
                // The screw turns with the blade, and its thread drives it by the lead per turn.
                let turn = prev.cross(&width).dot(&axis).atan2(prev.dot(&width));
                roll += turn;
                driven = (-roll / std::f64::consts::TAU * SCREW_LEAD).max(0.0);
            }
            at_seat = Some(figures);
        }
        seated = now;
        last_width = (width.norm() >= 1e-9).then_some(width);
    });
    let ever_seated = at_seat.is_some();
    let (axis_error, roll_error, lateral) =
        at_seat.or(closest.map(|c| c.1)).expect("the trajectory is not empty, so some pose was measured");
    let depth_error = (driven - asked).abs();
    Ok(Outcome {
        success: ever_seated && depth_error <= DEPTH_TOLERANCE,
        metrics: metrics([
            ("axis_error_deg", axis_error.to_degrees()),
            ("roll_error_deg", roll_error.to_degrees()),
            ("lateral_offset_mm", lateral * MM),
            ("seated", if ever_seated { 1.0 } else { 0.0 }),
            ("depth_reached_mm", driven * MM),
            ("depth_asked_mm", asked * MM),
            ("depth_error_mm", depth_error * MM),
        ]),
    })
}
