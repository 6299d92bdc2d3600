//! Cutting: the blade's edge sweeps through the putty along the intended cut, at full depth.
//!
//! The intended cut ([`Target::Cut`], on the table, world frame) is sampled every millimetre; only the samples
//! inside the putty's footprint count (a point 1.5 mm above the putty's bottom, inside its mesh at its start pose;
//! the putty does not move). The blade's edge is the segment `edge_start`–`edge_end` of the tool. At every executed
//! pose (subdivided so that the edge moves at most 1.5 mm between poses) a cut sample is **cut** when
//! - the edge, seen from above, passes within [`LATERAL_TOLERANCE`] of it,
//! - the edge there is at most [`DEPTH_TOLERANCE`] above the putty's bottom (the table top): full depth, and
//! - the edge runs along the cut, within [`ALIGNMENT_TOLERANCE`] (mod 180°): a blade held across the line
//!   presses a notch across it, it does not cut along it.
//!
//! A blade symmetric side for side (a spatula) carries a second edge, `edge_back_start`–`edge_back_end`; a sample
//! is then cut when either edge cuts it (as a hammer head symmetric end for end strikes with either face).
//!
//! Figures: `cut_pct` (cut samples as % of the intended cut inside the putty), `cut_length_mm`,
//! `intended_length_mm` (the intended cut's length inside the putty), and `min_edge_height_mm` (the lowest the
//! edge came above the table over the intended cut, left out when it never passed over it).
//!
//! Success: `cut_pct >= 95`. The paper reports 98.6% for TRI-STAR; 95% leaves room for the rounded ends of a
//! stroke while a cut that stops short, or stays above the putty, fails.

use nalgebra::{Point3, Vector2};

use super::{EvalError, FeatureRef, MM, Outcome, Target, Trial, angle_between, checked_trajectory, metrics};
use crate::evaluate::for_each_substep;

/// The edge must pass this close to a cut sample, seen from above (m).
pub const LATERAL_TOLERANCE: f64 = 0.0015;
/// ... and be at most this high above the putty's bottom (m): full depth.
pub const DEPTH_TOLERANCE: f64 = 0.003;
/// ... running along the cut within this angle (rad, mod π).
pub const ALIGNMENT_TOLERANCE: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// Success: at least this share of the intended cut.
pub(crate) const MIN_CUT: f64 = 0.95;
const SAMPLE_STEP: f64 = 1e-3;
/// The longest intended cut accepted (m).
pub(crate) const MAX_CUT_LENGTH: f64 = 2.0;

/// Scores a cut. Errors: an empty or non-finite trajectory, a target other than [`Target::Cut`] or one that misses
/// the putty, a tool without `edge_start` and `edge_end`.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let executed = checked_trajectory(trial)?;
    let Target::Cut { start, end } = *trial.target else {
        return Err(super::wrong_target(task, "Cut", trial.target));
    };
    let edge_a = FeatureRef::get(task, trial.tool, "edge_start")?.point();
    let edge_b = FeatureRef::get(task, trial.tool, "edge_end")?.point();
    let mut edges = vec![(edge_a, edge_b)];
    if let (Some(a), Some(b)) = (trial.tool.spec.feature("edge_back_start"), trial.tool.spec.feature("edge_back_end")) {
        edges.push((a.point, b.point));
    }
    if (edge_b - edge_a).norm() < 1e-4 {
        return Err(EvalError::FeatureField {
            task,
            object: trial.tool.spec.name.clone(),
            feature: "edge_end",
            field: "point (the edge has no length)",
        });
    }
    if !(start.iter().chain(end.iter()).all(|x| x.is_finite())) {
        return Err(EvalError::InvalidTarget { task, message: "the cut's ends are not finite".into() });
    }
    let putty = &trial.manipulandum.mesh;
    let t_world_man = trial.t_world_man_start;
    let t_man_world = t_world_man.inverse();
    let bottom = crate::world::lowest_height(putty, &t_world_man);
    let line = Vector2::new(end.x - start.x, end.y - start.y);
    if line.norm() > MAX_CUT_LENGTH {
        return Err(EvalError::InvalidTarget {
            task,
            message: format!("the intended cut is {} m long (at most {MAX_CUT_LENGTH} m)", line.norm()),
        });
    }
    let n = (line.norm() / SAMPLE_STEP).ceil().max(1.0) as usize;
    let inside: Vec<Vector2<f64>> = (0..=n)
        .map(|k| Vector2::new(start.x, start.y) + line * (k as f64 / n as f64))
        .filter(|q| putty.contains(&(t_man_world * Point3::new(q.x, q.y, bottom + 0.0015))))
        .collect();
    if inside.is_empty() || line.norm() < 1e-4 {
        return Err(EvalError::InvalidTarget {
            task,
            message: format!(
                "the intended cut from {start} to {end} does not cross `{}`",
                trial.manipulandum.spec.name
            ),
        });
    }
    let step_len = line.norm() / n as f64;
    let mut cut = vec![false; inside.len()];
    let mut min_height = f64::INFINITY;
    // The sphere about every edge's ends, for the subdivision.
    let ends: Vec<Point3<f64>> = edges.iter().flat_map(|&(a, b)| [a, b]).collect();
    let centre = Point3::from(ends.iter().map(|p| p.coords).sum::<nalgebra::Vector3<f64>>() / ends.len() as f64);
    let radius = ends.iter().map(|p| (p - centre).norm()).fold(0.0, f64::max);
    let line3 = nalgebra::Vector3::new(line.x, line.y, 0.0);
    for_each_substep(&centre, radius, executed, |t_world_tool| {
        for &(edge_a, edge_b) in &edges {
            let a = t_world_tool * edge_a;
            let b = t_world_tool * edge_b;
            let e = Vector2::new(b.x - a.x, b.y - a.y);
            let l2 = e.norm_squared();
            if l2 < 1e-10 {
                continue; // the edge points straight down: no length seen from above
            }
            let angle = angle_between(&nalgebra::Vector3::new(e.x, e.y, 0.0), &line3);
            let aligned = angle.min(std::f64::consts::PI - angle) <= ALIGNMENT_TOLERANCE;
            for (q, done) in inside.iter().zip(cut.iter_mut()) {
                let s = ((q - Vector2::new(a.x, a.y)).dot(&e) / l2).clamp(0.0, 1.0);
                let lateral = (Vector2::new(a.x, a.y) + e * s - q).norm();
                if lateral > LATERAL_TOLERANCE {
                    continue;
                }
                let height = a.z + (b.z - a.z) * s - bottom;
                min_height = min_height.min(height);
                if aligned && height <= DEPTH_TOLERANCE {
                    *done = true;
                }
            }
        }
    });
    let count = cut.iter().filter(|c| **c).count();
    let share = count as f64 / inside.len() as f64;
    let mut m = metrics([
        ("cut_pct", share * 100.0),
        ("cut_length_mm", count as f64 * step_len * MM),
        ("intended_length_mm", inside.len() as f64 * step_len * MM),
    ]);
    if min_height.is_finite() {
        m.insert("min_edge_height_mm".into(), min_height * MM);
    }
    Ok(Outcome { success: share >= MIN_CUT, metrics: m })
}
