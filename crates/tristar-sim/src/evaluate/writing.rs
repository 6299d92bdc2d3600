//! Writing: the tool's tip traces the letter "R" on the board at the requested scale and rotation.
//!
//! The reference is [`crate::letter::strokes`] scaled by `scale` and turned by `rotation` about the letter frame's
//! z (the board normal) at its origin, in `t_world_letter`, sampled every 0.5 mm. The tip trace is the `tip`
//! feature of the tool at every executed pose. A trace point is **on the board** when its signed distance to the
//! board's mesh is within \[−3 mm, +2 mm\] ([`ON_BOARD_BELOW`], [`ON_BOARD_ABOVE`]): a brush or pen leaves a
//! mark within about 2 mm of the surface, and a tip pressed slightly into the (rigid, kinematic) board still draws.
//! Only on-board points count.
//!
//! Figures:
//! - `mean_deviation_mm`, `max_deviation_mm`: distance, in the letter plane, from each on-board trace point to the
//!   reference path (left out when nothing was drawn);
//! - `coverage_pct`: share of the reference path (1 mm samples) within [`COVERAGE_RADIUS`] of the drawn trace (the
//!   segments between consecutive on-board points): the share of the letter drawn;
//! - `on_board_share_pct`: share of the trace points that were on the board;
//! - `symmetric_twin`: 1 when the figures are those against the letter's twin (below), else 0.
//!
//! **Symmetric boards.** A board that a half turn about its z axis maps onto itself ([`half_turn_symmetric`]: a
//! plain rectangular board) has two frames no sensor can tell apart, and "the letter upright in the board's frame"
//! is then either. The letter is also scored in the twin frame (the target turned half a turn about the board's
//! centre line) and the better of the two is kept (success first, then the lower mean deviation). The check is
//! made on the mesh itself (its surface turned must lie on it); an asymmetric board (a handle on one side) has no twin.
//!
//! Success: `coverage_pct >= 90`, `mean_deviation_mm <= 2` and `max_deviation_mm <= 5`. 2.5 mm of coverage radius
//! is half the source brush's 5 mm blunt tip (its mark is that wide); a 2 mm mean keeps the letter's shape at its
//! 60 mm height, and 5 mm at most lets a stroke's end overshoot a little but not a stroke go astray.

use nalgebra::{Point2, Rotation2, Vector3};
use tristar_geom::Pose;

use super::{EvalError, FeatureRef, MM, Outcome, Target, Trial, checked_trajectory, metrics};
use crate::letter;

/// A trace point counts when it is at most this far above the board (m).
pub const ON_BOARD_ABOVE: f64 = 0.002;
/// ... or at most this far pressed into it (m).
pub const ON_BOARD_BELOW: f64 = 0.003;
/// A reference point counts as drawn when the trace passes this close (m).
pub const COVERAGE_RADIUS: f64 = 0.0025;
/// Success: at least this share of the letter drawn.
pub(crate) const MIN_COVERAGE: f64 = 0.9;
/// Success: mean deviation at most this (m).
pub(crate) const MEAN_TOLERANCE: f64 = 0.002;
/// Success: largest deviation at most this (m).
pub(crate) const MAX_TOLERANCE: f64 = 0.005;

/// The smallest letter scale accepted (a 3 mm letter).
pub const MIN_SCALE: f64 = 0.05;
/// The largest letter scale accepted (a 1.2 m letter).
pub const MAX_SCALE: f64 = 20.0;

/// Scores a letter. Errors: an empty or non-finite trajectory, a target other than [`Target::Write`], a scale outside
/// \[[`MIN_SCALE`], [`MAX_SCALE`]\], a tool without a `tip`.
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let task = trial.task;
    let executed = checked_trajectory(trial)?;
    let Target::Write { t_world_letter, scale, rotation } = *trial.target else {
        return Err(super::wrong_target(task, "Write", trial.target));
    };
    if !((MIN_SCALE..=MAX_SCALE).contains(&scale) && rotation.is_finite()) {
        return Err(EvalError::InvalidTarget {
            task,
            message: format!("scale {scale} must be in [{MIN_SCALE}, {MAX_SCALE}] and rotation {rotation} finite"),
        });
    }
    let tip = FeatureRef::get(task, trial.tool, "tip")?.point();
    let board = &trial.manipulandum.mesh;
    let mut best = score(trial, executed, &tip, &t_world_letter, scale, rotation);
    let mut twin = 0.0;
    if half_turn_symmetric(board) {
        // A board that a half turn about its normal leaves unchanged has two frames no one can tell apart, and a
        // letter upright in either is the letter asked for: score the twin too and keep the better.
        let start = trial.t_world_man_start;
        let t_world_twin =
            start * Pose::rotation(Vector3::z() * std::f64::consts::PI) * start.inverse() * t_world_letter;
        let other = score(trial, executed, &tip, &t_world_twin, scale, rotation);
        let key = |o: &Outcome| (o.success, -o.metric("mean_deviation_mm").unwrap_or(f64::INFINITY));
        if key(&other) > key(&best) {
            best = other;
            twin = 1.0;
        }
    }
    best.metrics.insert("symmetric_twin".into(), twin);
    Ok(best)
}

/// A board is half-turn symmetric when the turned surface lies on the surface: the mean distance of its turned
/// surface samples to it is at most this (m)...
pub const SYMMETRY_MEAN: f64 = 2.5e-4;
/// ... and 95 % of them are within this (m). The plain board's meshed corners differ by up to 2.4 mm (mean 0.11 mm,
/// 95 % within 0.73 mm), which no 2 mm sensor can see; a handle or a tab a centimetre out on one side moves a few
/// per cent of the surface by centimetres and fails both.
pub const SYMMETRY_P95: f64 = 1e-3;

/// Whether a half turn about the mesh frame's z axis maps the mesh onto itself, judged on 2,000 uniform surface
/// samples (fixed seed) by [`SYMMETRY_MEAN`] and [`SYMMETRY_P95`]. `false` when the mesh cannot be sampled.
pub fn half_turn_symmetric(mesh: &tristar_percept::TriangleMesh) -> bool {
    let Ok(samples) = tristar_percept::sampling::sample_uniform(mesh, 2000, 0x5e1f) else { return false };
    let turn = Pose::rotation(Vector3::z() * std::f64::consts::PI);
    let mut d: Vec<f64> = samples.points().iter().map(|p| mesh.signed_distance(&(turn * p)).abs()).collect();
    if d.is_empty() {
        return false;
    }
    d.sort_by(f64::total_cmp);
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    mean <= SYMMETRY_MEAN && d[d.len() * 95 / 100] <= SYMMETRY_P95
}

/// The figures of the trace against the letter in `t_world_letter`.
fn score(
    trial: &Trial,
    executed: &[Pose],
    tip: &nalgebra::Point3<f64>,
    t_world_letter: &Pose,
    scale: f64,
    rotation: f64,
) -> Outcome {
    let turn = Rotation2::new(rotation);
    let place = |p: Point2<f64>| turn * Point2::from(p.coords * scale);
    let reference: Vec<Point2<f64>> = letter::sample(5e-4 / scale).into_iter().map(place).collect();
    let checkpoints: Vec<Point2<f64>> = letter::sample(1e-3 / scale).into_iter().map(place).collect();

    let t_letter_world = t_world_letter.inverse();
    let t_man_world = trial.t_world_man_start.inverse();
    let board = &trial.manipulandum.mesh;
    // The trace in the letter plane, `None` where the tip is off the board.
    let trace: Vec<Option<Point2<f64>>> = executed
        .iter()
        .map(|t_world_tool| {
            let p = t_world_tool * tip;
            let sd = board.signed_distance(&(t_man_world * p));
            let q = t_letter_world * p;
            (-ON_BOARD_BELOW..=ON_BOARD_ABOVE).contains(&sd).then_some(Point2::new(q.x, q.y))
        })
        .collect();
    let drawn: Vec<Point2<f64>> = trace.iter().flatten().copied().collect();
    let on_board_share = drawn.len() as f64 / trace.len() as f64;
    // Segments of the drawn trace: consecutive on-board points, or a lone point.
    let mut segments: Vec<(Point2<f64>, Point2<f64>)> = Vec::new();
    for (k, p) in trace.iter().enumerate() {
        let Some(p) = p else { continue };
        match trace.get(k + 1).copied().flatten() {
            Some(q) => segments.push((*p, q)),
            None if k == 0 || trace[k - 1].is_none() => segments.push((*p, *p)),
            None => {}
        }
    }
    let covered =
        checkpoints.iter().filter(|c| segments.iter().any(|(a, b)| point_segment(c, a, b) <= COVERAGE_RADIUS)).count();
    let coverage = covered as f64 / checkpoints.len() as f64;
    let ref_segments: Vec<(Point2<f64>, Point2<f64>)> = reference.windows(2).map(|w| (w[0], w[1])).collect();
    let deviations: Vec<f64> = drawn
        .iter()
        .map(|p| ref_segments.iter().map(|(a, b)| point_segment(p, a, b)).fold(f64::INFINITY, f64::min))
        .collect();
    let mut m = metrics([("coverage_pct", coverage * 100.0), ("on_board_share_pct", on_board_share * 100.0)]);
    let mut success = false;
    if !deviations.is_empty() {
        let mean = deviations.iter().sum::<f64>() / deviations.len() as f64;
        let max = deviations.iter().copied().fold(0.0, f64::max);
        m.insert("mean_deviation_mm".into(), mean * MM);
        m.insert("max_deviation_mm".into(), max * MM);
        success = coverage >= MIN_COVERAGE && mean <= MEAN_TOLERANCE && max <= MAX_TOLERANCE;
    }
    Outcome { success, metrics: m }
}

/// Distance from `p` to the segment `a`–`b` (m).
pub(crate) fn point_segment(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let s = if l2 > 0.0 { ((p - a).dot(&ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * s)).norm()
}
