//! Screw axes and screw motions (Modern Robotics, chapter 3; paper 2.1.2).
//!
//! Every rigid motion is a rotation about a line together with a translation along it (Chasles). A
//! [`ScrewAxis`] S = (ω, v) is that line and its pitch, normalised so that ‖ω‖ = 1 (a rotational screw), or ω = 0
//! and ‖v‖ = 1 (a pure translation). A [`ScrewMotion`] is (S, θ): θ radians about a rotational axis, or θ metres
//! along a translational one. Its twist is S θ, and its pose is exp(\[S\] θ).
//!
//! An axis has no frame of its own: it is expressed in some frame, and [`ScrewAxis::transformed`] moves it to
//! another. [`ScrewMotion::between_body`] gives the motion in the frame of the first pose (how the paper and the
//! authors' code describe segments between keyframes); [`ScrewMotion::between_space`] gives it in the world.

use nalgebra::{Point3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::{GeomError, Pose, se3};

/// Below this norm an ω (or v) counts as zero when a screw axis is normalised.
pub const ZERO_NORM: f64 = 1e-12;

/// How far from 1 the norm of a stored axis may be before it is refused.
const NORM_TOLERANCE: f64 = 1e-6;

/// A normalised screw axis S = (ω, v): ‖ω‖ = 1, or ω = 0 and ‖v‖ = 1.
///
/// For a rotational axis through a point q with direction ŝ and pitch h, ω = ŝ and v = −ŝ × q + h ŝ.
/// Deserialising refuses an axis that is not normalised, rather than silently changing it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawScrewAxis", into = "RawScrewAxis")]
pub struct ScrewAxis {
    omega: Vector3<f64>,
    v: Vector3<f64>,
}

/// The serialised form of a [`ScrewAxis`].
#[derive(Serialize, Deserialize)]
#[serde(rename = "ScrewAxis")]
struct RawScrewAxis {
    omega: [f64; 3],
    v: [f64; 3],
}

impl TryFrom<RawScrewAxis> for ScrewAxis {
    type Error = GeomError;
    fn try_from(raw: RawScrewAxis) -> Result<Self, GeomError> {
        let (omega, v) = (Vector3::from(raw.omega), Vector3::from(raw.v));
        if !omega.iter().chain(v.iter()).all(|x| x.is_finite()) {
            return Err(GeomError::NonFinite { what: "screw axis" });
        }
        let (wn, vn) = (omega.norm(), v.norm());
        let deviation = if wn > NORM_TOLERANCE { (wn - 1.0).abs() } else { (vn - 1.0).abs() };
        if deviation > NORM_TOLERANCE {
            return Err(GeomError::InvalidParameter {
                name: "screw axis",
                expected: "a normalised axis: |omega| = 1, or omega = 0 and |v| = 1",
            });
        }
        // An axis that is already normalised to rounding is kept bit for bit, so files round-trip exactly.
        let exact = |n: f64| (n - 1.0).abs() <= 4.0 * f64::EPSILON;
        if (wn > NORM_TOLERANCE && exact(wn)) || (wn == 0.0 && exact(vn)) {
            return Ok(ScrewAxis { omega, v });
        }
        ScrewAxis::new(omega, v)
    }
}

impl From<ScrewAxis> for RawScrewAxis {
    fn from(s: ScrewAxis) -> Self {
        RawScrewAxis { omega: s.omega.into(), v: s.v.into() }
    }
}

impl ScrewAxis {
    /// Normalises (ω, v) into a screw axis: divides by ‖ω‖, or by ‖v‖ when ω is zero.
    pub fn new(omega: Vector3<f64>, v: Vector3<f64>) -> Result<Self, GeomError> {
        if !omega.iter().chain(v.iter()).all(|x| x.is_finite()) {
            return Err(GeomError::NonFinite { what: "screw axis" });
        }
        let wn = omega.norm();
        if wn > ZERO_NORM {
            return Ok(Self { omega: omega / wn, v: v / wn });
        }
        let vn = v.norm();
        if vn > ZERO_NORM {
            return Ok(Self { omega: Vector3::zeros(), v: v / vn });
        }
        Err(GeomError::ZeroScrew)
    }

    /// The screw axis of a 6-vector (ω, v), normalised.
    pub fn from_vector(s: &Vector6<f64>) -> Result<Self, GeomError> {
        Self::new(se3::angular(s), se3::linear(s))
    }

    /// A rotational axis through `point` along `direction` (normalised here) with `pitch` metres per radian
    /// (Modern Robotics' ScrewToAxis).
    pub fn rotation(point: &Point3<f64>, direction: &Vector3<f64>, pitch: f64) -> Result<Self, GeomError> {
        if !pitch.is_finite() || !point.coords.iter().all(|x| x.is_finite()) {
            return Err(GeomError::NonFinite { what: "screw axis" });
        }
        let n = direction.norm();
        if !(n > ZERO_NORM && n.is_finite()) {
            return Err(GeomError::ZeroScrew);
        }
        let s = direction / n;
        Ok(Self { omega: s, v: -s.cross(&point.coords) + s * pitch })
    }

    /// A pure translation along `direction` (normalised here).
    pub fn translation(direction: &Vector3<f64>) -> Result<Self, GeomError> {
        Self::new(Vector3::zeros(), *direction)
    }

    /// The angular part ω (unit, or zero for a pure translation).
    pub fn omega(&self) -> &Vector3<f64> {
        &self.omega
    }

    /// The linear part v.
    pub fn v(&self) -> &Vector3<f64> {
        &self.v
    }

    /// The axis as the 6-vector (ω, v).
    pub fn to_vector(&self) -> Vector6<f64> {
        se3::twist(&self.omega, &self.v)
    }

    /// True for a pure translation (ω = 0).
    pub fn is_translation(&self) -> bool {
        self.omega == Vector3::zeros()
    }

    /// The unit direction of the axis: ω, or v for a pure translation.
    pub fn direction(&self) -> Vector3<f64> {
        if self.is_translation() { self.v } else { self.omega }
    }

    /// The pitch h = ω · v (metres per radian); `None` for a pure translation, whose pitch is infinite.
    pub fn pitch(&self) -> Option<f64> {
        (!self.is_translation()).then(|| self.omega.dot(&self.v))
    }

    /// The point of the axis closest to the frame's origin, ω × v; `None` for a pure translation, which has no
    /// line.
    pub fn point(&self) -> Option<Point3<f64>> {
        (!self.is_translation()).then(|| Point3::from(self.omega.cross(&self.v)))
    }

    /// The same line with the opposite direction: (−ω, −v).
    pub fn reversed(&self) -> Self {
        Self { omega: -self.omega, v: -self.v }
    }

    /// The axis expressed in frame a, given the axis in frame b and the pose `t_a_b`: Ad(t_a_b) S.
    pub fn transformed(&self, t_a_b: &Pose) -> Self {
        let s = se3::transform_twist(t_a_b, &self.to_vector());
        // A rotation and a cross product with a unit ω keep the axis normalised up to rounding.
        Self { omega: se3::angular(&s), v: se3::linear(&s) }
    }

    /// The angle (rad, in \[0, π\]) between the ω parts of two axes, or, when both are pure translations, between
    /// their v parts. Infinite when exactly one of them is a pure translation: they cannot agree.
    pub fn direction_angle(&self, other: &Self) -> f64 {
        match (self.is_translation(), other.is_translation()) {
            (false, false) => angle(&self.omega, &other.omega),
            (true, true) => angle(&self.v, &other.v),
            _ => f64::INFINITY,
        }
    }

    /// Whether two axes agree within `tol`, as the paper's merging of adjacent segments needs (2.1.2).
    ///
    /// Rotational axes agree when their ω parts are within `tol.omega_angle` and their v parts are either closer
    /// than `tol.zero_norm` as vectors, or both at least `tol.zero_norm` long and within `tol.v_angle` of each
    /// other (a zero and a long v do not agree: the axes are far apart). Pure translations agree when their directions are within `tol.translation_angle`. The test is
    /// directional: an axis and its reverse do not agree.
    pub fn agrees_with(&self, other: &Self, tol: &AxisTolerance) -> bool {
        match (self.is_translation(), other.is_translation()) {
            (true, true) => angle(&self.v, &other.v) <= tol.translation_angle,
            (false, false) => {
                if angle(&self.omega, &other.omega) > tol.omega_angle {
                    return false;
                }
                // v parts agree when they are close as vectors (which keeps the test continuous across
                // `zero_norm`: a v just below it and one just above agree), or both non-zero and within the angle.
                if (self.v - other.v).norm() < tol.zero_norm {
                    return true;
                }
                self.v.norm() >= tol.zero_norm
                    && other.v.norm() >= tol.zero_norm
                    && angle(&self.v, &other.v) <= tol.v_angle
            }
            _ => false,
        }
    }
}

/// The angle between two non-zero vectors, accurate near 0 and π (atan2 of the cross and dot products).
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Thresholds for deciding that two screw axes are the same (see [`ScrewAxis::agrees_with`]).
///
/// The defaults are those of the authors' code (`same_screw_axis_with_same_direction`, see
/// docs/decisions.md): the paper speaks of distances between axes but its code compares angles, which do not
/// depend on units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AxisTolerance {
    /// Largest angle between the ω parts of rotational axes (rad). Default 5°.
    pub omega_angle: f64,
    /// Largest angle between the v parts of rotational axes (rad). Default 20°.
    pub v_angle: f64,
    /// Largest angle between the directions of pure translations (rad). Default 5°.
    pub translation_angle: f64,
    /// A v part shorter than this counts as zero (m). Default 0.01.
    pub zero_norm: f64,
}

impl Default for AxisTolerance {
    fn default() -> Self {
        Self {
            omega_angle: 5f64.to_radians(),
            v_angle: 20f64.to_radians(),
            translation_angle: 5f64.to_radians(),
            zero_norm: 0.01,
        }
    }
}

/// A screw motion (S, θ): θ radians about a rotational axis S, or θ metres along a translational one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScrewMotion {
    /// The screw axis, in whatever frame the motion is expressed in.
    pub axis: ScrewAxis,
    /// The angle (rad) or distance (m) along the axis; negative moves against it.
    pub theta: f64,
}

impl ScrewMotion {
    /// The motion θ along `axis`.
    pub fn new(axis: ScrewAxis, theta: f64) -> Self {
        Self { axis, theta }
    }

    /// Splits a twist ξ into (S, θ) with θ ≥ 0; `None` when ξ is zero (no motion, no axis).
    pub fn from_twist(xi: &Vector6<f64>) -> Option<Self> {
        let (w, v) = (se3::angular(xi), se3::linear(xi));
        let wn = w.norm();
        if wn > ZERO_NORM {
            return Some(Self { axis: ScrewAxis { omega: w / wn, v: v / wn }, theta: wn });
        }
        let vn = v.norm();
        (vn > ZERO_NORM).then(|| Self { axis: ScrewAxis { omega: Vector3::zeros(), v: v / vn }, theta: vn })
    }

    /// The screw motion of a pose, exp(\[S\] θ) = t, with θ ∈ \[0, π\] for rotations; `None` for the identity.
    pub fn log(t: &Pose) -> Option<Self> {
        Self::from_twist(&se3::log(t))
    }

    /// The motion, in the body frame of `t_w_a`, that takes `t_w_a` to `t_w_b`: `t_w_b == t_w_a * m.exp()`.
    pub fn between_body(t_w_a: &Pose, t_w_b: &Pose) -> Option<Self> {
        Self::from_twist(&se3::log_between_body(t_w_a, t_w_b))
    }

    /// The motion, in the space frame w, that takes `t_w_a` to `t_w_b`: `t_w_b == m.exp() * t_w_a`.
    pub fn between_space(t_w_a: &Pose, t_w_b: &Pose) -> Option<Self> {
        Self::from_twist(&se3::log_between_space(t_w_a, t_w_b))
    }

    /// The twist S θ.
    pub fn twist(&self) -> Vector6<f64> {
        self.axis.to_vector() * self.theta
    }

    /// The pose exp(\[S\] θ).
    pub fn exp(&self) -> Pose {
        se3::exp(&self.twist())
    }

    /// The pose exp(\[S\] θ s) reached after the fraction `s` of the motion.
    pub fn exp_fraction(&self, s: f64) -> Pose {
        se3::exp(&(self.twist() * s))
    }

    /// Applies the motion in the body frame of `t_w_a`: `t_w_a * exp([S] θ)`.
    pub fn apply_body(&self, t_w_a: &Pose) -> Pose {
        t_w_a * self.exp()
    }

    /// Applies the motion in the space frame: `exp([S] θ) * t_w_a`.
    pub fn apply_space(&self, t_w_a: &Pose) -> Pose {
        self.exp() * t_w_a
    }

    /// The same motion expressed in frame a, given it in frame b: axis Ad(t_a_b) S, same θ.
    pub fn transformed(&self, t_a_b: &Pose) -> Self {
        Self { axis: self.axis.transformed(t_a_b), theta: self.theta }
    }

    /// The same motion written with θ ≥ 0 (reversing the axis when θ < 0).
    pub fn directed(&self) -> Self {
        if self.theta < 0.0 { Self { axis: self.axis.reversed(), theta: -self.theta } } else { *self }
    }

    /// Whether two motions turn or slide the same way about the same axis, within `tol`
    /// ([`ScrewAxis::agrees_with`] on the [`directed`](Self::directed) axes).
    pub fn agrees_with(&self, other: &Self, tol: &AxisTolerance) -> bool {
        self.directed().axis.agrees_with(&other.directed().axis, tol)
    }

    /// The rotation angle |θ| of a rotational motion; 0 for a translation.
    pub fn rotation_angle(&self) -> f64 {
        if self.axis.is_translation() { 0.0 } else { self.theta.abs() }
    }

    /// The length of the path that the frame's origin follows, |θ| ‖v‖ (a helix, an arc, or a segment).
    pub fn origin_path_length(&self) -> f64 {
        self.theta.abs() * self.axis.v.norm()
    }

    /// Rescales the motion as the paper's writing task does (2.2.2): θ scaled for a translation, v scaled for a
    /// rotation (which scales the distance of the axis from the origin and the pitch, so a circle's radius).
    ///
    /// Refuses a scale that is not finite.
    pub fn rescaled(&self, scale: f64) -> Result<Self, GeomError> {
        if !scale.is_finite() {
            return Err(GeomError::NonFinite { what: "scale" });
        }
        Ok(if self.axis.is_translation() {
            Self { axis: self.axis, theta: self.theta * scale }
        } else {
            Self { axis: ScrewAxis { omega: self.axis.omega, v: self.axis.v * scale }, theta: self.theta }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Translation3, UnitQuaternion};
    use std::f64::consts::{FRAC_PI_2, PI};

    /// Modern Robotics, ScrewToAxis example: q = (3, 0, 0), ŝ = (0, 0, 1), h = 2 gives S = (0, 0, 1, 0, −3, 2).
    #[test]
    fn screw_to_axis_worked_example() {
        let s = ScrewAxis::rotation(&Point3::new(3.0, 0.0, 0.0), &Vector3::z(), 2.0).unwrap();
        assert_eq!(s.to_vector(), Vector6::new(0.0, 0.0, 1.0, 0.0, -3.0, 2.0));
        assert_eq!(s.pitch(), Some(2.0));
        assert_eq!(s.point(), Some(Point3::new(3.0, 0.0, 0.0)));
    }

    /// Modern Robotics, AxisAng6 example: S θ = (1, 0, 0, 1, 2, 3) gives S = (1, 0, 0, 1, 2, 3), θ = 1.
    #[test]
    fn axis_ang6_worked_example() {
        let m = ScrewMotion::from_twist(&Vector6::new(1.0, 0.0, 0.0, 1.0, 2.0, 3.0)).unwrap();
        assert_eq!(m.axis.to_vector(), Vector6::new(1.0, 0.0, 0.0, 1.0, 2.0, 3.0));
        assert_eq!(m.theta, 1.0);
    }

    #[test]
    fn normalisation() {
        let s = ScrewAxis::new(Vector3::new(0.0, 0.0, 2.0), Vector3::new(1.0, 0.0, 0.0)).unwrap();
        assert_eq!(*s.omega(), Vector3::z());
        assert_eq!(*s.v(), Vector3::new(0.5, 0.0, 0.0));
        let t = ScrewAxis::new(Vector3::zeros(), Vector3::new(0.0, 3.0, 4.0)).unwrap();
        assert!(t.is_translation());
        assert_eq!(*t.v(), Vector3::new(0.0, 0.6, 0.8));
        assert_eq!(t.pitch(), None);
        assert_eq!(ScrewAxis::new(Vector3::zeros(), Vector3::zeros()), Err(GeomError::ZeroScrew));
        assert_eq!(
            ScrewAxis::new(Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros()),
            Err(GeomError::NonFinite { what: "screw axis" })
        );
    }

    #[test]
    fn quarter_turn_about_an_offset_axis() {
        // Rotating by π/2 about the z axis through (1, 0, 0) takes the origin to (1, -1, 0).
        let s = ScrewAxis::rotation(&Point3::new(1.0, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        let t = ScrewMotion::new(s, FRAC_PI_2).exp();
        assert_relative_eq!(t.translation.vector, Vector3::new(1.0, -1.0, 0.0), epsilon = 1e-15);
        let back = ScrewMotion::log(&t).unwrap();
        assert_relative_eq!(back.theta, FRAC_PI_2, epsilon = 1e-15);
        assert_relative_eq!(back.axis.point().unwrap(), Point3::new(1.0, 0.0, 0.0), epsilon = 1e-14);
    }

    #[test]
    fn body_and_space_motions() {
        let t_w_a = Pose::from_parts(
            Translation3::new(0.4, -0.1, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.7),
        );
        let t_w_b = Pose::from_parts(
            Translation3::new(0.1, 0.2, 0.5),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -1.2),
        );
        let body = ScrewMotion::between_body(&t_w_a, &t_w_b).unwrap();
        let space = ScrewMotion::between_space(&t_w_a, &t_w_b).unwrap();
        assert_relative_eq!(body.apply_body(&t_w_a).to_homogeneous(), t_w_b.to_homogeneous(), epsilon = 1e-12);
        assert_relative_eq!(space.apply_space(&t_w_a).to_homogeneous(), t_w_b.to_homogeneous(), epsilon = 1e-12);
        // The body axis, moved to the world by the first pose, is the space axis.
        let moved = body.transformed(&t_w_a);
        assert_relative_eq!(moved.axis.to_vector(), space.axis.to_vector(), epsilon = 1e-12);
        assert_relative_eq!(moved.theta, space.theta, epsilon = 1e-12);
    }

    #[test]
    fn identical_poses_have_no_motion() {
        let t = Pose::translation(1.0, 2.0, 3.0);
        assert_eq!(ScrewMotion::between_body(&t, &t), None);
    }

    #[test]
    fn agreement_thresholds() {
        let tol = AxisTolerance::default();
        let z = ScrewAxis::rotation(&Point3::origin(), &Vector3::z(), 0.0).unwrap();
        let tilted = |deg: f64| {
            let d = Vector3::new(deg.to_radians().sin(), 0.0, deg.to_radians().cos());
            ScrewAxis::rotation(&Point3::origin(), &d, 0.0).unwrap()
        };
        assert!(z.agrees_with(&tilted(4.9), &tol));
        assert!(!z.agrees_with(&tilted(5.1), &tol));
        assert!(!z.agrees_with(&z.reversed(), &tol));
        // A small offset of the axis (v below zero_norm) still agrees; a large one does not.
        let near = ScrewAxis::rotation(&Point3::new(0.005, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        let far = ScrewAxis::rotation(&Point3::new(0.05, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        assert!(z.agrees_with(&near, &tol));
        assert!(!z.agrees_with(&far, &tol));
        // Continuous across zero_norm: offsets of 9.9 mm and 10.1 mm in the same direction agree.
        let below = ScrewAxis::rotation(&Point3::new(0.0099, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        let above = ScrewAxis::rotation(&Point3::new(0.0101, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        assert!(below.agrees_with(&above, &tol) && above.agrees_with(&below, &tol));
        // v parts compared by angle: the same offset direction, a different distance, agrees.
        let farther = ScrewAxis::rotation(&Point3::new(0.08, 0.0, 0.0), &Vector3::z(), 0.0).unwrap();
        assert!(far.agrees_with(&farther, &tol));
        let x = ScrewAxis::translation(&Vector3::x()).unwrap();
        assert!(!x.agrees_with(&z, &tol));
        assert_eq!(x.direction_angle(&z), f64::INFINITY);
        // Motions agree when a reversed axis comes with a reversed angle.
        let m1 = ScrewMotion::new(z, 0.3);
        let m2 = ScrewMotion::new(z.reversed(), -0.5);
        assert!(m1.agrees_with(&m2, &tol));
        assert!(!m1.agrees_with(&ScrewMotion::new(z, -0.5), &tol));
    }

    #[test]
    fn rescaling_scales_translations_and_radii() {
        let t = ScrewMotion::new(ScrewAxis::translation(&Vector3::x()).unwrap(), 0.1);
        assert_relative_eq!(t.rescaled(2.0).unwrap().exp().translation.vector.x, 0.2, epsilon = 1e-15);
        // A half turn about an axis at radius 0.1 moves the origin 0.2; at scale 3 the radius is 0.3 and it moves 0.6.
        let r = ScrewMotion::new(ScrewAxis::rotation(&Point3::new(0.1, 0.0, 0.0), &Vector3::z(), 0.0).unwrap(), PI);
        assert_relative_eq!(r.exp().translation.vector.norm(), 0.2, epsilon = 1e-14);
        let r3 = r.rescaled(3.0).unwrap();
        assert_relative_eq!(r3.exp().translation.vector.norm(), 0.6, epsilon = 1e-14);
        assert_eq!(r3.theta, PI);
        assert!(r.rescaled(f64::INFINITY).is_err());
    }

    #[test]
    fn ron_round_trip_and_refusal() {
        let s = ScrewAxis::rotation(&Point3::new(0.1, 0.2, 0.0), &Vector3::new(0.0, 0.6, 0.8), 0.01).unwrap();
        let m = ScrewMotion::new(s, 1.25);
        let text = ron::to_string(&m).unwrap();
        let back: ScrewMotion = ron::from_str(&text).unwrap();
        assert_eq!(back, m);
        // Bit for bit, even when the stored norm is one only to rounding.
        let odd = ScrewAxis::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(0.3, -0.7, 0.9)).unwrap();
        let again: ScrewAxis = ron::from_str(&ron::to_string(&odd).unwrap()).unwrap();
        assert_eq!(again.to_vector(), odd.to_vector());
        let bad = "(axis: (omega: (0.0, 0.0, 2.0), v: (0.0, 0.0, 0.0)), theta: 1.0)";
        let err = ron::from_str::<ScrewMotion>(bad).unwrap_err().to_string();
        assert!(err.contains("normalised"), "{err}");
    }
}
