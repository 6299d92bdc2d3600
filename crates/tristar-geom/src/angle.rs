//! Circular statistics of angles, for contact-pose classes whose angles wrap around at ±π (paper 2.2.1.1).

use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

use crate::GeomError;

/// The angle wrapped into (−π, π\].
pub fn wrap(angle: f64) -> f64 {
    let a = angle.rem_euclid(TAU); // [0, 2π)
    if a > PI { a - TAU } else { a }
}

/// The angle wrapped into (−π, π\] without rounding: the remainder by 2π is exact, and so is the one step of 2π
/// that follows, so an angle already in the range comes back unchanged. [`wrap`] rounds a negative angle through
/// \[0, 2π) and may move it by an ulp of 2π.
pub fn wrap_exact(angle: f64) -> f64 {
    let mut r = angle % TAU;
    if r > PI {
        r -= TAU;
    } else if r <= -PI {
        r += TAU;
    }
    r
}

/// The shortest angular distance between two angles, in \[0, π\].
pub fn distance(a: f64, b: f64) -> f64 {
    wrap(a - b).abs()
}

fn check(angles: &[f64], what: &'static str) -> Result<(f64, f64), GeomError> {
    if angles.is_empty() {
        return Err(GeomError::Empty { what });
    }
    if !angles.iter().all(|a| a.is_finite()) {
        return Err(GeomError::NonFinite { what: "angle" });
    }
    let (s, c) = angles.iter().fold((0.0, 0.0), |(s, c), a| (s + a.sin(), c + a.cos()));
    Ok((s, c))
}

/// The circular mean atan2(Σ sin, Σ cos), in (−π, π\]. Undefined when the angles balance out (resultant length
/// below 1e-12), as for {0, π}.
pub fn mean(angles: &[f64]) -> Result<f64, GeomError> {
    let (s, c) = check(angles, "circular mean")?;
    if (s * s + c * c).sqrt() / (angles.len() as f64) < 1e-12 {
        return Err(GeomError::Degenerate { what: "circular mean" });
    }
    Ok(wrap(s.atan2(c)))
}

/// The mean resultant length R̄ = ‖(Σ cos, Σ sin)‖ / n, in \[0, 1\]: 1 when all angles are equal.
pub fn mean_resultant_length(angles: &[f64]) -> Result<f64, GeomError> {
    let (s, c) = check(angles, "mean resultant length")?;
    Ok(((s * s + c * c).sqrt() / angles.len() as f64).min(1.0))
}

/// The circular standard deviation √(−2 ln R̄) (rad): 0 for equal angles, infinite for balanced ones.
pub fn std_dev(angles: &[f64]) -> Result<f64, GeomError> {
    let r = mean_resultant_length(angles)?;
    Ok((-2.0 * r.ln()).max(0.0).sqrt())
}

/// A closed arc of the circle, from `start` counter-clockwise through `width` radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AngleArc {
    /// Where the arc starts, in (−π, π\].
    pub start: f64,
    /// Its width, in \[0, 2π).
    pub width: f64,
}

impl AngleArc {
    /// The smallest arc that holds every angle of the set: it starts after the largest gap between consecutive
    /// angles around the circle, so it handles sets that straddle ±π.
    pub fn enclosing(angles: &[f64]) -> Result<Self, GeomError> {
        check(angles, "enclosing arc")?;
        let mut a: Vec<f64> = angles.iter().map(|x| x.rem_euclid(TAU)).collect();
        a.sort_by(f64::total_cmp);
        // The gap that wraps from the last angle to the first.
        let (mut gap, mut start) = (a[0] + TAU - a[a.len() - 1], a[0]);
        for w in a.windows(2) {
            if w[1] - w[0] > gap {
                gap = w[1] - w[0];
                start = w[1];
            }
        }
        Ok(Self { start: wrap(start), width: (TAU - gap).max(0.0) })
    }

    /// The end of the arc, `start + width`, wrapped into (−π, π\].
    pub fn end(&self) -> f64 {
        wrap(self.start + self.width)
    }

    /// The middle of the arc, wrapped into (−π, π\].
    pub fn mid(&self) -> f64 {
        wrap(self.start + 0.5 * self.width)
    }

    /// Whether the arc holds `angle` (within 1e-12 rad of its ends).
    pub fn contains(&self, angle: f64) -> bool {
        (angle - self.start).rem_euclid(TAU) <= self.width + 1e-12 || (self.start - angle).rem_euclid(TAU) <= 1e-12
    }

    /// Angles from start to end, both included, in equal steps no larger than `step` (rad), as the paper samples a
    /// uniform contact-angle range at 1°. The angles are `start + k·width/n`, not wrapped.
    pub fn sample(&self, step: f64) -> Result<Vec<f64>, GeomError> {
        if !(step.is_finite() && step > 0.0) {
            return Err(GeomError::InvalidParameter { name: "angle step", expected: "a finite step > 0 rad" });
        }
        let n = (self.width / step).ceil() as usize;
        if n == 0 {
            return Ok(vec![self.start]);
        }
        Ok((0..=n).map(|k| self.start + self.width * k as f64 / n as f64).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn wrapping() {
        assert_eq!(wrap(PI), PI);
        assert_relative_eq!(wrap(-PI), PI, epsilon = 1e-15);
        assert_relative_eq!(wrap(3.0 * PI / 2.0), -PI / 2.0, epsilon = 1e-15);
        assert_relative_eq!(distance(PI - 0.1, -PI + 0.1), 0.2, epsilon = 1e-14);
    }

    #[test]
    fn exact_wrapping_keeps_angles_in_range() {
        for a in [0.1, -0.1, 1e-20, -1e-20, PI, -PI + 1e-15, 3.0, -3.0] {
            assert_eq!(wrap_exact(a).to_bits(), a.to_bits(), "{a}");
        }
        assert_eq!(wrap_exact(-PI), PI);
        assert_eq!(wrap_exact(3.0 * PI), PI);
        assert_relative_eq!(wrap_exact(3.0 * PI / 2.0), -PI / 2.0, epsilon = 1e-15);
        assert_relative_eq!(wrap_exact(-7.0), -7.0 + TAU, epsilon = 1e-15);
    }

    #[test]
    fn mean_across_the_cut() {
        let a = [PI - 0.2, -PI + 0.2, PI - 0.05, -PI + 0.05];
        let m = mean(&a).unwrap();
        assert_relative_eq!(distance(m, PI), 0.0, epsilon = 1e-12);
        assert!(mean(&[0.0, PI]).is_err());
        assert!(mean(&[]).is_err());
        assert!(std_dev(&[0.3, 0.3, 0.3]).unwrap() < 1e-7);
    }

    #[test]
    fn enclosing_arc_straddling_pi() {
        let arc = AngleArc::enclosing(&[PI - 0.2, -PI + 0.3, PI - 0.1, -PI + 0.05]).unwrap();
        assert_relative_eq!(arc.start, PI - 0.2, epsilon = 1e-12);
        assert_relative_eq!(arc.width, 0.5, epsilon = 1e-12);
        assert!(arc.contains(PI));
        assert!(arc.contains(-PI + 0.3));
        assert!(!arc.contains(0.0));
        assert_relative_eq!(arc.end(), -PI + 0.3, epsilon = 1e-12);
        let samples = arc.sample(0.1).unwrap();
        assert_eq!(samples.len(), 6);
        assert_relative_eq!(samples[5], PI + 0.3, epsilon = 1e-12);
    }

    #[test]
    fn enclosing_arc_of_one_angle_and_of_a_spread() {
        let one = AngleArc::enclosing(&[1.0]).unwrap();
        assert_eq!(one.width, 0.0);
        assert_eq!(one.sample(0.1).unwrap(), vec![1.0]);
        let spread = AngleArc::enclosing(&[-1.0, 0.0, 1.0, 2.0]).unwrap();
        assert_relative_eq!(spread.start, -1.0, epsilon = 1e-12);
        assert_relative_eq!(spread.width, 3.0, epsilon = 1e-12);
    }
}
