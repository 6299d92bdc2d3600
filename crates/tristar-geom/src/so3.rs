//! The rotation group SO(3) and its Lie algebra so(3).
//!
//! A rotation vector ω ∈ ℝ³ (axis times angle, radians) is the coordinate form of an element of so(3);
//! [`hat`] maps it to the skew-symmetric matrix \[ω\] and [`vee`] back. [`exp`] and [`log`] go between so(3) and
//! SO(3) through unit quaternions, which stay accurate at every angle: the log of a rotation by 1e-9 rad and by π
//! are both exact to rounding (a trace-and-`acos` log is not).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Below this angle (rad) the closed forms are replaced by their Taylor series.
pub(crate) const SMALL_ANGLE: f64 = 1e-2;

/// The skew-symmetric matrix \[ω\] with \[ω\] x = ω × x.
pub fn hat(omega: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -omega.z, omega.y, omega.z, 0.0, -omega.x, -omega.y, omega.x, 0.0)
}

/// The vector ω of a skew-symmetric matrix \[ω\]; the symmetric part of `m`, if any, is ignored.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]) * 0.5
}

/// exp: so(3) → SO(3). The rotation by |ω| radians about ω / |ω|.
pub fn exp(omega: &Vector3<f64>) -> UnitQuaternion<f64> {
    let theta = omega.norm();
    let half = 0.5 * theta;
    // sin(θ/2)/θ, with its series below SMALL_ANGLE.
    let k = if theta < SMALL_ANGLE {
        let t2 = theta * theta;
        0.5 - t2 / 48.0 + t2 * t2 / 3840.0
    } else {
        half.sin() / theta
    };
    let v = omega * k;
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(half.cos(), v.x, v.y, v.z))
}

/// log: SO(3) → so(3). The rotation vector ω with |ω| ∈ \[0, π\].
///
/// At exactly π both ±ω are logs of the same rotation; the sign follows the quaternion's vector part.
pub fn log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (mut w, mut xyz) = (q.w, q.imag());
    if w < 0.0 {
        w = -w;
        xyz = -xyz;
    }
    let n = xyz.norm();
    // θ = 2 atan2(n, w); ω = xyz · θ / n, with the series of 2 atan(n/w)/n for small n.
    let k = if n < 1e-12 {
        // Here w ≈ 1: the series 2/w (1 − n²/(3w²)) avoids 0/0.
        (2.0 / w) * (1.0 - n * n / (3.0 * w * w))
    } else {
        2.0 * n.atan2(w) / n
    };
    xyz * k
}

/// The left Jacobian of SO(3), J(ω) = I + (1 − cos θ)/θ² \[ω\] + (θ − sin θ)/θ³ \[ω\]².
///
/// It is the matrix V of the SE(3) exponential: the translation of exp((ω, v)) is J(ω) v.
pub fn left_jacobian(omega: &Vector3<f64>) -> Matrix3<f64> {
    let (a, b) = jacobian_coefficients(omega.norm());
    let w = hat(omega);
    Matrix3::identity() + w * a + w * w * b
}

/// The inverse of [`left_jacobian`]: J(ω)⁻¹ = I − ½\[ω\] + (1 − (θ/2) cot(θ/2))/θ² \[ω\]², valid for θ < 2π.
pub fn left_jacobian_inverse(omega: &Vector3<f64>) -> Matrix3<f64> {
    let theta = omega.norm();
    let c = if theta < SMALL_ANGLE {
        let t2 = theta * theta;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    } else {
        let half = 0.5 * theta;
        (1.0 - half / half.tan()) / (theta * theta)
    };
    let w = hat(omega);
    Matrix3::identity() - w * 0.5 + w * w * c
}

/// (1 − cos θ)/θ² and (θ − sin θ)/θ³, accurate at small θ.
pub(crate) fn jacobian_coefficients(theta: f64) -> (f64, f64) {
    if theta < SMALL_ANGLE {
        let t2 = theta * theta;
        (0.5 - t2 / 24.0 + t2 * t2 / 720.0, 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0)
    } else {
        let half_sin = (0.5 * theta).sin();
        let t2 = theta * theta;
        (2.0 * half_sin * half_sin / t2, (theta - theta.sin()) / (t2 * theta))
    }
}

/// The twist angle of `q` about the unit `axis` (swing–twist decomposition): `q = swing * twist` with `twist` a
/// rotation about `axis` and `swing` about an axis perpendicular to it. Returns the twist's angle in (−π, π\];
/// 0 when `q` is a half turn about an axis perpendicular to `axis` (the twist is undefined there).
pub fn twist_angle(q: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> f64 {
    let p = q.imag().dot(axis);
    let (w, p) = if q.w < 0.0 { (-q.w, -p) } else { (q.w, p) };
    if w == 0.0 && p == 0.0 {
        return 0.0;
    }
    let a = 2.0 * p.atan2(w);
    if a > std::f64::consts::PI { a - 2.0 * std::f64::consts::PI } else { a }
}

/// The part of `q` that turns about `axis` (the twist of its swing–twist decomposition): the rotation about `axis`
/// nearest to `q`. A half turn about an axis perpendicular to `axis` has no twist; the identity then. `q` itself
/// for a zero `axis`.
pub fn twist_about(q: &UnitQuaternion<f64>, axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    let Some(a) = axis.try_normalize(1e-12) else { return *q };
    let v = q.imag();
    let t = nalgebra::Quaternion::from_parts(q.w, a * v.dot(&a));
    if t.norm() < 1e-9 { UnitQuaternion::identity() } else { UnitQuaternion::from_quaternion(t) }
}

/// The angle (rad, in \[0, π\]) of the rotation that takes `a` to `b`.
pub fn angle_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    log(&(a.inverse() * b)).norm()
}

/// The 24 rotations that map the coordinate axes onto themselves (signed permutation matrices with determinant
/// +1), the identity first: every way to re-label a box's axes without mirroring it.
pub fn proper_axis_orderings() -> Vec<Rotation3<f64>> {
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    let mut out = Vec::with_capacity(24);
    for p in perms {
        for s in 0..8 {
            let mut m = Matrix3::zeros();
            for (col, &row) in p.iter().enumerate() {
                m[(row, col)] = if s >> col & 1 == 1 { -1.0 } else { 1.0 };
            }
            if m.determinant() > 0.0 {
                out.push(Rotation3::from_matrix_unchecked(m));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    #[test]
    fn hat_and_vee_invert() {
        let w = Vector3::new(1.0, -2.0, 3.0);
        assert_eq!(vee(&hat(&w)), w);
        let x = Vector3::new(0.3, 0.1, -0.7);
        assert_relative_eq!(hat(&w) * x, w.cross(&x), epsilon = 1e-15);
    }

    /// Modern Robotics, MatrixExp3 example: \[ω\]θ with ω θ = (1, 2, 3).
    #[test]
    fn matrix_exp3_worked_example() {
        let r = exp(&Vector3::new(1.0, 2.0, 3.0)).to_rotation_matrix();
        // The book prints four decimals.
        let expected = Matrix3::new(-0.6949, 0.7135, 0.0893, -0.1920, -0.3038, 0.9332, 0.6930, 0.6313, 0.3481);
        assert_relative_eq!(*r.matrix(), expected, epsilon = 1e-4);
    }

    /// Modern Robotics, MatrixLog3 example: R = \[\[0,0,1\],\[1,0,0\],\[0,1,0\]\] gives ω θ = 1.2092 (1, 1, 1).
    #[test]
    fn matrix_log3_worked_example() {
        let r = nalgebra::Rotation3::from_matrix_unchecked(Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0));
        let w = log(&UnitQuaternion::from_rotation_matrix(&r));
        let k = 2.0 * PI / (3.0 * 3f64.sqrt()); // 1.2092
        assert_relative_eq!(w, Vector3::new(k, k, k), epsilon = 1e-12);
    }

    #[test]
    fn log_is_exact_for_tiny_angles() {
        for &theta in &[1e-9, 1e-12, 1e-15, 3e-7, 1e-4, 0.0099, 0.0101] {
            let axis = Vector3::new(0.36, -0.48, 0.8);
            let w = log(&exp(&(axis * theta)));
            assert_relative_eq!(w, axis * theta, max_relative = 1e-14, epsilon = 0.0);
        }
    }

    #[test]
    fn log_is_exact_at_pi() {
        let axis = Vector3::new(0.0, 0.6, 0.8);
        let w = log(&exp(&(axis * PI)));
        assert_relative_eq!(w.norm(), PI, epsilon = 1e-15);
        assert_relative_eq!(w.normalize().dot(&axis).abs(), 1.0, epsilon = 1e-15);
        // Just below and above π the log stays on the short side.
        let below = log(&exp(&(axis * (PI - 1e-9))));
        assert_relative_eq!(below, axis * (PI - 1e-9), epsilon = 1e-14);
        let above = log(&exp(&(axis * (PI + 1e-6))));
        assert_relative_eq!(above, -axis * (PI - 1e-6), epsilon = 1e-12);
    }

    #[test]
    fn twist_about_an_axis() {
        let z = Vector3::z();
        let twist = exp(&(z * 0.7));
        let swing = exp(&(Vector3::new(1.0, 1.0, 0.0).normalize() * 0.4));
        assert_relative_eq!(twist_angle(&(swing * twist), &z), 0.7, epsilon = 1e-12);
        assert_relative_eq!(twist_angle(&exp(&(z * -2.5)), &z), -2.5, epsilon = 1e-12);
        assert_eq!(twist_angle(&exp(&(Vector3::x() * PI)), &z), 0.0);
    }

    #[test]
    fn log_of_identity_is_zero() {
        assert_eq!(log(&UnitQuaternion::identity()), Vector3::zeros());
    }

    #[test]
    fn jacobian_inverse_inverts_near_zero_and_pi() {
        for &theta in &[0.0, 1e-9, 1e-3, 0.5, 2.0, PI - 1e-6, PI] {
            let w = Vector3::new(0.2, 0.3, -0.93).normalize() * theta;
            let prod = left_jacobian(&w) * left_jacobian_inverse(&w);
            assert_relative_eq!(prod, Matrix3::identity(), epsilon = 1e-12);
        }
    }

    #[test]
    fn series_and_closed_forms_meet() {
        let (a0, b0) = jacobian_coefficients(SMALL_ANGLE * (1.0 - 1e-12));
        let (a1, b1) = jacobian_coefficients(SMALL_ANGLE * (1.0 + 1e-12));
        assert_relative_eq!(a0, a1, max_relative = 1e-12);
        assert_relative_eq!(b0, b1, max_relative = 1e-9);
    }
}
