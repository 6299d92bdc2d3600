//! The letter "R" of the writing task: one continuous pen path on the board, in the letter's frame.
//!
//! The letter frame has x to the right, y up the letter and z out of the board; the letter is 60 mm tall at scale 1
//! with its stem's foot at the origin. The path goes up the stem, round the bowl, back to the stem at mid-height
//! and down the leg. The teacher writes it and the writing evaluator measures against it.

use nalgebra::{Point2, Vector2};

/// Height of the letter at scale 1 (m).
pub(crate) const HEIGHT: f64 = 0.06;

/// A piece of the pen path, in the letter frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stroke {
    /// A straight line.
    Line {
        /// Start.
        from: Point2<f64>,
        /// End.
        to: Point2<f64>,
    },
    /// A circular arc: from `start` angle (rad) through `sweep` (rad, negative clockwise) about `centre`.
    Arc {
        /// Centre.
        centre: Point2<f64>,
        /// Radius.
        radius: f64,
        /// Start angle.
        start: f64,
        /// Signed sweep.
        sweep: f64,
    },
}

impl Stroke {
    /// The point at the fraction `s` ∈ \[0, 1\] of the stroke.
    pub fn at(&self, s: f64) -> Point2<f64> {
        match *self {
            Stroke::Line { from, to } => from + (to - from) * s,
            Stroke::Arc { centre, radius, start, sweep } => {
                let a = start + sweep * s;
                centre + Vector2::new(a.cos(), a.sin()) * radius
            }
        }
    }

    /// Its length (m).
    pub fn length(&self) -> f64 {
        match *self {
            Stroke::Line { from, to } => (to - from).norm(),
            Stroke::Arc { radius, sweep, .. } => radius * sweep.abs(),
        }
    }
}

/// The strokes of "R" at scale 1, in order; each starts where the previous one ends.
pub fn strokes() -> Vec<Stroke> {
    let p = Point2::new;
    let bowl_r = 0.015;
    vec![
        Stroke::Line { from: p(0.0, 0.0), to: p(0.0, HEIGHT) },
        Stroke::Line { from: p(0.0, HEIGHT), to: p(0.02, HEIGHT) },
        Stroke::Arc {
            centre: p(0.02, HEIGHT - bowl_r),
            radius: bowl_r,
            start: std::f64::consts::FRAC_PI_2,
            sweep: -std::f64::consts::PI,
        },
        Stroke::Line { from: p(0.02, HEIGHT - 2.0 * bowl_r), to: p(0.0, HEIGHT - 2.0 * bowl_r) },
        Stroke::Line { from: p(0.0, HEIGHT - 2.0 * bowl_r), to: p(0.035, 0.0) },
    ]
}

/// Points along the whole path no more than `step` apart (m), both ends included.
pub fn sample(step: f64) -> Vec<Point2<f64>> {
    let mut out = vec![strokes()[0].at(0.0)];
    for s in strokes() {
        let n = ((s.length() / step).ceil() as usize).max(1);
        out.extend((1..=n).map(|k| s.at(k as f64 / n as f64)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strokes_join_up() {
        let s = strokes();
        for w in s.windows(2) {
            assert!((w[0].at(1.0) - w[1].at(0.0)).norm() < 1e-12);
        }
        let pts = sample(1e-3);
        assert!(pts.windows(2).all(|w| (w[1] - w[0]).norm() <= 1e-3 + 1e-12));
        let total: f64 = s.iter().map(Stroke::length).sum();
        assert!(
            (total - (0.06 + 0.02 + 0.015 * std::f64::consts::PI + 0.02 + (0.035f64.powi(2) + 0.03f64.powi(2)).sqrt()))
                .abs()
                < 1e-12
        );
    }
}
