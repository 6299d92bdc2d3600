//! Sampling the screw motion between two poses (paper 2.2.2: "one pose every 1° or 1 mm").

use serde::{Deserialize, Serialize};

use crate::{GeomError, Pose, ScrewMotion};

/// The most poses one interpolation may return; a finer step is refused rather than exhausting memory.
pub const MAX_SAMPLES: usize = 10_000_000;

/// The largest step between consecutive interpolated poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InterpolationStep {
    /// Largest rotation between consecutive poses (rad). Default 1°.
    pub angular: f64,
    /// Largest distance the frame's origin travels between consecutive poses (m). Default 1 mm.
    pub linear: f64,
}

impl Default for InterpolationStep {
    fn default() -> Self {
        Self { angular: 1f64.to_radians(), linear: 1e-3 }
    }
}

impl InterpolationStep {
    fn check(&self) -> Result<(), GeomError> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !ok(self.angular) {
            return Err(GeomError::InvalidParameter { name: "angular step", expected: "a finite step > 0 rad" });
        }
        if !ok(self.linear) {
            return Err(GeomError::InvalidParameter { name: "linear step", expected: "a finite step > 0 m" });
        }
        Ok(())
    }

    /// The number of equal intervals that keeps a motion within this step: at least 1.
    pub fn intervals(&self, motion: &ScrewMotion) -> Result<usize, GeomError> {
        self.check()?;
        let n = (motion.rotation_angle() / self.angular).ceil().max((motion.origin_path_length() / self.linear).ceil());
        if !n.is_finite() || n >= MAX_SAMPLES as f64 {
            return Err(GeomError::InvalidParameter {
                name: "interpolation step",
                expected: "a step that gives at most 10,000,000 poses for this motion",
            });
        }
        Ok((n as usize).max(1))
    }
}

impl ScrewMotion {
    /// Samples the motion applied in the body frame of `t_w_start`, from `t_w_start` to
    /// `self.apply_body(t_w_start)`, both included exactly, in equal steps no larger than `step`.
    pub fn sample_body(&self, t_w_start: &Pose, step: &InterpolationStep) -> Result<Vec<Pose>, GeomError> {
        let n = step.intervals(self)?;
        let xi = self.twist();
        let mut poses = Vec::with_capacity(n + 1);
        poses.push(*t_w_start);
        for k in 1..n {
            poses.push(t_w_start * crate::se3::exp(&(xi * (k as f64 / n as f64))));
        }
        poses.push(self.apply_body(t_w_start));
        Ok(poses)
    }
}

/// Poses along the screw motion from `t_w_a` to `t_w_b`, both included exactly, in equal steps no larger than
/// `step`. Identical poses give `[t_w_a, t_w_b]`.
///
/// The path is the same whether the motion is written in the body frame of `t_w_a` or in the space frame:
/// t_w_a exp(s ξ_a) = exp(s ξ_w) t_w_a for every s, with ξ_w = Ad(t_w_a) ξ_a.
pub fn interpolate(t_w_a: &Pose, t_w_b: &Pose, step: &InterpolationStep) -> Result<Vec<Pose>, GeomError> {
    match ScrewMotion::between_body(t_w_a, t_w_b) {
        None => {
            step.check()?;
            Ok(vec![*t_w_a, *t_w_b])
        }
        Some(m) => {
            let mut poses = m.sample_body(t_w_a, step)?;
            // exp(log(T)) equals T to rounding; make the end exact.
            *poses.last_mut().expect("sample_body returns at least two poses") = *t_w_b;
            Ok(poses)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ScrewAxis;
    use approx::assert_relative_eq;
    use nalgebra::{Point3, Vector3};

    #[test]
    fn one_degree_steps_for_a_quarter_turn() {
        let m =
            ScrewMotion::new(ScrewAxis::rotation(&Point3::origin(), &Vector3::z(), 0.0).unwrap(), 90f64.to_radians());
        let poses = m.sample_body(&Pose::identity(), &InterpolationStep::default()).unwrap();
        assert_eq!(poses.len(), 91);
        let step = crate::so3::angle_between(&poses[10].rotation, &poses[11].rotation);
        assert_relative_eq!(step, 1f64.to_radians(), epsilon = 1e-12);
    }

    #[test]
    fn millimetre_steps_for_a_translation_and_exact_ends() {
        let a = Pose::translation(0.1, 0.0, 0.0);
        let b = Pose::translation(0.1, 0.0505, 0.0);
        let poses = interpolate(&a, &b, &InterpolationStep::default()).unwrap();
        assert_eq!(poses.len(), 52); // 50.5 mm in 51 intervals
        assert_eq!(poses[0], a);
        assert_eq!(*poses.last().unwrap(), b);
        for w in poses.windows(2) {
            assert!((w[1].translation.vector - w[0].translation.vector).norm() <= 1e-3 + 1e-15);
        }
    }

    #[test]
    fn identical_poses_and_bad_steps() {
        let a = Pose::translation(0.1, 0.2, 0.3);
        assert_eq!(interpolate(&a, &a, &InterpolationStep::default()).unwrap(), vec![a, a]);
        let zero = InterpolationStep { angular: 0.0, linear: 1e-3 };
        assert!(interpolate(&a, &a, &zero).is_err());
        let tiny = InterpolationStep { angular: 1e-3, linear: 1e-12 };
        let b = Pose::translation(10.0, 0.0, 0.0);
        assert!(matches!(interpolate(&a, &b, &tiny), Err(GeomError::InvalidParameter { .. })));
    }
}
