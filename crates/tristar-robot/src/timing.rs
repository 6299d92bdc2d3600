//! Time parameterisation of a joint path: when to be at each configuration so that a controller can play it,
//! within every joint's velocity and acceleration limits, starting and ending at rest.
//!
//! The limits are those of the iterative parabolic time parameterisation (IPTP) of MoveIt's
//! `IterativeParabolicTimeParameterization`, on the waypoints a `trajectory_msgs/JointTrajectory` consumer gets:
//! 1. each segment between consecutive configurations gets the least duration that keeps every joint within its
//!    velocity limit, `Δt_k = max_j |Δq_kj| / v_j`;
//! 2. at each waypoint the acceleration is the change of the segment velocities over the mean of the two
//!    durations (at the first and last waypoint, from and to rest over half the segment's duration). (a) Forward and
//!    backward passes, as a TOPP-style time parameterisation sweeps a path: each segment is made as fast as the
//!    acceleration limit allows given its neighbour's speed, so a run speeds up from rest and slows down to rest
//!    within the limits and a sharp corner is taken slowly. (b) Then, as IPTP, where a joint still exceeds its limit
//!    at a waypoint, both adjacent segments are stretched by `sqrt(|a| / a_max)`, which brings that waypoint exactly
//!    to the limit; those passes repeat until no waypoint exceeds it.
//!
//! A waypoint's velocity is the mean of its two segments' velocities (zero at the ends), its acceleration the value
//! of step 2. The limits then hold for every segment's velocity and every waypoint's acceleration as these finite
//! differences define them; between waypoints the trajectory is what the controller's interpolation makes of them.
//! On a straight run the result is the trapezoid's least time (tested); on a curved path it is not optimal in
//! general (each pass fixes one segment given its neighbour); it is deterministic and safe to send as it is.

use serde::{Deserialize, Serialize};

/// Velocity and acceleration limits of each joint (rad/s and rad/s², or m/s and m/s² for a prismatic joint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Velocity limit per joint, > 0.
    pub velocity: Vec<f64>,
    /// Acceleration limit per joint, > 0.
    pub acceleration: Vec<f64>,
}

/// A joint trajectory with times: the configurations and, per waypoint, its time from the start, velocity and
/// acceleration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimedTrajectory {
    /// Time of each waypoint from the first, s; strictly increasing after the first (0).
    pub times: Vec<f64>,
    /// The configurations.
    pub positions: Vec<Vec<f64>>,
    /// Joint velocities at each waypoint.
    pub velocities: Vec<Vec<f64>>,
    /// Joint accelerations at each waypoint.
    pub accelerations: Vec<Vec<f64>>,
}

impl TimedTrajectory {
    /// The duration, s.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// Why a path could not be timed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    /// The path has no configuration.
    #[error("the path is empty")]
    Empty,
    /// A configuration has another number of joints than the limits, or holds a non-finite value.
    #[error("configuration {index}: {message}")]
    BadConfiguration {
        /// Its index.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// A limit is not finite and > 0.
    #[error("joint {joint}: the {what} limit must be finite and > 0, got {value}")]
    BadLimit {
        /// The joint's index.
        joint: usize,
        /// `"velocity"` or `"acceleration"`.
        what: &'static str,
        /// The value given.
        value: f64,
    },
}

/// The passes of step 2 before giving up on exactness (each pass only lengthens segments, and a path of `n`
/// waypoints settles in far fewer); the last pass's durations are kept, then scaled so that no waypoint exceeds.
const MAX_PASSES: usize = 10_000;

/// The largest rate in (0, `high`] that `ok` accepts, looking first above `matching` (the rate at which the
/// segment's velocity is nearest its fixed neighbour's, where the change of velocity is least): `high` itself; else,
/// when `matching` is accepted, the bisection between it and `high`; else the first of `high` times 0.9, 0.81, ...
/// accepted, refined by bisection towards the last refused one. A small enough rate is always accepted (the span
/// over which the segments' velocities change grows without bound).
fn largest(high: f64, matching: f64, ok: impl Fn(f64) -> bool) -> f64 {
    if ok(high) {
        return high;
    }
    let mut refused = high;
    let mut accepted = high;
    if matching > 0.0 && matching < high && ok(matching) {
        accepted = matching;
    } else {
        for _ in 0..600 {
            accepted *= 0.9;
            if ok(accepted) {
                break;
            }
            refused = accepted;
        }
    }
    for _ in 0..40 {
        let mid = 0.5 * (accepted + refused);
        if ok(mid) { accepted = mid } else { refused = mid }
    }
    accepted
}

/// Times `path` within `limits` (module docs). Consecutive configurations that are equal (within 1e-12) are
/// merged. A path of one configuration is one waypoint at time 0.
pub fn time_parameterise(path: &[Vec<f64>], limits: &JointLimits) -> Result<TimedTrajectory, TimingError> {
    let n_joints = limits.velocity.len();
    for (what, values) in [("velocity", &limits.velocity), ("acceleration", &limits.acceleration)] {
        if values.len() != n_joints {
            return Err(TimingError::BadLimit { joint: values.len().min(n_joints), what, value: f64::NAN });
        }
        if let Some((joint, value)) = values.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v > 0.0)) {
            return Err(TimingError::BadLimit { joint, what, value: *value });
        }
    }
    if path.is_empty() {
        return Err(TimingError::Empty);
    }
    let mut q: Vec<&Vec<f64>> = Vec::with_capacity(path.len());
    for (index, c) in path.iter().enumerate() {
        if c.len() != n_joints {
            return Err(TimingError::BadConfiguration {
                index,
                message: format!("{} joint values, the limits are for {n_joints}", c.len()),
            });
        }
        if !c.iter().all(|x| x.is_finite()) {
            return Err(TimingError::BadConfiguration { index, message: "a non-finite joint value".into() });
        }
        if q.last().is_none_or(|p| p.iter().zip(c).any(|(a, b)| (a - b).abs() > 1e-12)) {
            q.push(c);
        }
    }
    let segments = q.len() - 1;
    let delta: Vec<Vec<f64>> = q.windows(2).map(|w| w[1].iter().zip(w[0]).map(|(b, a)| b - a).collect()).collect();
    // step 1: the velocity limits, as the highest rate (1 / duration) of each segment
    let rate_max: Vec<f64> = delta
        .iter()
        .map(|d| 1.0 / d.iter().zip(&limits.velocity).map(|(x, v)| x.abs() / v).fold(0.0, f64::max))
        .collect();
    // the acceleration at waypoint k (between segments k - 1 and k, rest before the first and after the last) with
    // the segments at `rate`, as a share of the limit, worst joint
    let share = |rate_before: f64, before: Option<&Vec<f64>>, rate_after: f64, after: Option<&Vec<f64>>| -> f64 {
        let span = 0.5 * (before.map_or(0.0, |_| 1.0 / rate_before) + after.map_or(0.0, |_| 1.0 / rate_after));
        (0..n_joints)
            .map(|j| {
                let vb = before.map_or(0.0, |d| d[j] * rate_before);
                let va = after.map_or(0.0, |d| d[j] * rate_after);
                (va - vb).abs() / span / limits.acceleration[j]
            })
            .fold(0.0, f64::max)
    };
    let mut rate = rate_max.clone();
    if segments > 0 {
        // step 2a: forward and backward passes, each segment as fast as its neighbour already fixed allows
        let seg = |k: usize| delta.get(k);
        // the rate of segment `k` whose velocity is nearest (weighted by the acceleration limits) the neighbour's
        let matching = |k: usize, neighbour: Option<&Vec<f64>>, r: f64| -> f64 {
            let Some(n) = neighbour else { return 0.0 };
            let w = |j: usize| 1.0 / (limits.acceleration[j] * limits.acceleration[j]);
            let (num, den) = (0..n_joints).fold((0.0, 0.0), |(a, b), j| {
                (a + w(j) * delta[k][j] * n[j] * r, b + w(j) * delta[k][j] * delta[k][j])
            });
            if den > 0.0 { num / den } else { 0.0 }
        };
        for _ in 0..4 {
            let before = rate.clone();
            for k in 0..segments {
                let prev = k.checked_sub(1);
                let (r0, d0) = (prev.map_or(0.0, |p| rate[p]), prev.and_then(seg));
                rate[k] = largest(rate[k], matching(k, d0, r0), |r| share(r0, d0, r, seg(k)) <= 1.0);
            }
            for k in (0..segments).rev() {
                let (r1, d1) = (rate.get(k + 1).copied().unwrap_or(0.0), seg(k + 1));
                rate[k] = largest(rate[k], matching(k, d1, r1), |r| share(r, seg(k), r1, d1) <= 1.0);
            }
            if before == rate {
                break;
            }
        }
    }
    let mut dt: Vec<f64> = rate.iter().map(|r| 1.0 / r).collect();
    // step 2b: what the passes left, waypoint by waypoint (IPTP)
    let excess = |dt: &[f64], k: usize| -> f64 {
        let before = k.checked_sub(1);
        let after = (k < segments).then_some(k);
        share(
            before.map_or(1.0, |b| 1.0 / dt[b]),
            before.map(|b| &delta[b]),
            after.map_or(1.0, |a| 1.0 / dt[a]),
            after.map(|a| &delta[a]),
        )
    };
    if segments > 0 {
        for _ in 0..MAX_PASSES {
            let mut changed = false;
            for k in 0..=segments {
                let e = excess(&dt, k);
                if e > 1.0 + 1e-9 {
                    let f = e.sqrt() * (1.0 + 1e-12);
                    if k > 0 {
                        dt[k - 1] *= f;
                    }
                    if k < segments {
                        dt[k] *= f;
                    }
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        // a path that did not settle within the passes: stretch all of it uniformly until it does (accelerations
        // scale with 1 / f², velocities with 1 / f)
        let worst = (0..=segments).map(|k| excess(&dt, k)).fold(0.0, f64::max);
        if worst > 1.0 + 1e-9 {
            let f = worst.sqrt() * (1.0 + 1e-12);
            dt.iter_mut().for_each(|t| *t *= f);
        }
    }
    let mut times = Vec::with_capacity(q.len());
    let mut t = 0.0;
    times.push(t);
    for d in &dt {
        t += d;
        times.push(t);
    }
    let seg_v = |s: usize| -> Vec<f64> { delta[s].iter().map(|x| x / dt[s]).collect() };
    let zero = vec![0.0; n_joints];
    let mut velocities = Vec::with_capacity(q.len());
    let mut accelerations = Vec::with_capacity(q.len());
    for k in 0..=segments {
        let before = if k == 0 { zero.clone() } else { seg_v(k - 1) };
        let after = if k == segments { zero.clone() } else { seg_v(k) };
        let span = 0.5 * (if k == 0 { 0.0 } else { dt[k - 1] } + if k == segments { 0.0 } else { dt[k] });
        let ends = k == 0 || k == segments;
        velocities.push(if ends {
            zero.clone()
        } else {
            before.iter().zip(&after).map(|(a, b)| 0.5 * (a + b)).collect()
        });
        accelerations.push(if segments == 0 {
            zero.clone()
        } else {
            before.iter().zip(&after).map(|(a, b)| (b - a) / span).collect()
        });
    }
    Ok(TimedTrajectory { times, positions: q.into_iter().cloned().collect(), velocities, accelerations })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(n: usize) -> JointLimits {
        JointLimits { velocity: vec![1.0; n], acceleration: vec![2.0; n] }
    }

    /// Every segment velocity and waypoint acceleration within the limits, times increasing, at rest at the ends.
    fn check(t: &TimedTrajectory, l: &JointLimits) {
        for (k, w) in t.times.windows(2).enumerate() {
            let dt = w[1] - w[0];
            assert!(dt > 0.0);
            for j in 0..l.velocity.len() {
                let v = (t.positions[k + 1][j] - t.positions[k][j]) / dt;
                assert!(v.abs() <= l.velocity[j] * (1.0 + 1e-9), "segment {k} joint {j}: {v}");
            }
        }
        for (k, a) in t.accelerations.iter().enumerate() {
            for (j, a) in a.iter().enumerate() {
                assert!(a.abs() <= l.acceleration[j] * (1.0 + 1e-6), "waypoint {k} joint {j}: {a}");
            }
        }
        assert!(t.velocities[0].iter().chain(t.velocities.last().unwrap()).all(|v| *v == 0.0));
    }

    #[test]
    fn a_straight_run_keeps_the_limits_and_is_near_the_trapezoid() {
        // one joint over 2 rad in 1 mrad steps: the trapezoid's least time is D / v + v / a = 2.5 s
        let path: Vec<Vec<f64>> = (0..=2000).map(|i| vec![i as f64 * 1e-3, 0.0]).collect();
        let t = time_parameterise(&path, &limits(2)).unwrap();
        check(&t, &limits(2));
        println!("2 rad at 1 rad/s and 2 rad/s²: {:.3} s (trapezoid 2.5 s)", t.duration());
        assert!(t.duration() >= 2.5 - 1e-9 && t.duration() < 1.02 * 2.5, "{}", t.duration());
    }

    #[test]
    fn corners_and_reversals_keep_the_limits() {
        let mut path = Vec::new();
        for i in 0..=300 {
            let s = i as f64 * 0.01;
            path.push(vec![s.sin(), (2.0 * s).cos(), if i % 50 < 25 { 0.1 * s } else { -0.1 * s }]);
        }
        path.push(path.last().unwrap().clone()); // a repeated configuration is merged
        let l = JointLimits { velocity: vec![1.0, 0.5, 2.0], acceleration: vec![3.0, 1.0, 0.5] };
        let t = time_parameterise(&path, &l).unwrap();
        assert_eq!(t.positions.len(), 301);
        check(&t, &l);
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        assert_eq!(time_parameterise(&[], &limits(1)), Err(TimingError::Empty));
        assert!(matches!(time_parameterise(&[vec![0.0, 1.0]], &limits(1)), Err(TimingError::BadConfiguration { .. })));
        assert!(matches!(
            time_parameterise(&[vec![f64::NAN]], &limits(1)),
            Err(TimingError::BadConfiguration { index: 0, .. })
        ));
        let zero = JointLimits { velocity: vec![0.0], acceleration: vec![1.0] };
        assert!(matches!(time_parameterise(&[vec![0.0]], &zero), Err(TimingError::BadLimit { what: "velocity", .. })));
        let one = time_parameterise(&[vec![0.3]], &limits(1)).unwrap();
        assert_eq!((one.times.as_slice(), one.duration()), (&[0.0][..], 0.0));
    }
}
