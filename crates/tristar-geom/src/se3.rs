//! The rigid-motion group SE(3) and its Lie algebra se(3).
//!
//! A twist ξ = (ω, v) ∈ ℝ⁶ is written angular part first, as in Modern Robotics: ω is the angular velocity and
//! v the linear one. Whether a twist is in the space or the body frame is a matter of how it is used, and every
//! function that uses one says which:
//! - `t_w_b * exp(ξ_b)` moves a frame by a twist ξ_b expressed in its own (body) frame;
//! - `exp(ξ_s) * t_w_b` moves it by a twist ξ_s expressed in the fixed (space) frame w;
//! - and ξ_s = Ad(t_w_b) ξ_b ([`adjoint`]).

use nalgebra::{Matrix3, Matrix4, Matrix6, Translation3, Vector3, Vector6};

use crate::{Pose, so3};

/// The angular part ω of a twist (ω, v).
pub fn angular(xi: &Vector6<f64>) -> Vector3<f64> {
    xi.fixed_rows::<3>(0).into_owned()
}

/// The linear part v of a twist (ω, v).
pub fn linear(xi: &Vector6<f64>) -> Vector3<f64> {
    xi.fixed_rows::<3>(3).into_owned()
}

/// The twist (ω, v) from its parts.
pub fn twist(omega: &Vector3<f64>, v: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(omega.x, omega.y, omega.z, v.x, v.y, v.z)
}

/// The 4×4 matrix \[ξ\] = \[\[\[ω\], v\], \[0, 0\]\] of se(3).
pub fn hat(xi: &Vector6<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&so3::hat(&angular(xi)));
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&linear(xi));
    m
}

/// The twist ξ of an se(3) matrix \[ξ\]; the bottom row and the symmetric part of the top-left block are ignored.
pub fn vee(m: &Matrix4<f64>) -> Vector6<f64> {
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    twist(&so3::vee(&r), &m.fixed_view::<3, 1>(0, 3).into_owned())
}

/// exp: se(3) → SE(3). The pose reached by following the twist ξ = (ω, v) for unit time.
///
/// Rotation exp(\[ω\]) and translation J(ω) v, with J the left Jacobian of SO(3) ([`so3::left_jacobian`]).
pub fn exp(xi: &Vector6<f64>) -> Pose {
    let omega = angular(xi);
    let t = so3::left_jacobian(&omega) * linear(xi);
    Pose::from_parts(Translation3::from(t), so3::exp(&omega))
}

/// log: SE(3) → se(3). The twist ξ with exp(ξ) = t and ‖ω‖ ∈ \[0, π\].
pub fn log(t: &Pose) -> Vector6<f64> {
    let omega = so3::log(&t.rotation);
    let v = so3::left_jacobian_inverse(&omega) * t.translation.vector;
    twist(&omega, &v)
}

/// The adjoint Ad(t_a_b) = \[\[R, 0\], \[\[p\] R, R\]\], which changes a twist from frame b to frame a:
/// ξ_a = Ad(t_a_b) ξ_b.
pub fn adjoint(t_a_b: &Pose) -> Matrix6<f64> {
    let r = t_a_b.rotation.to_rotation_matrix().into_inner();
    let pr = so3::hat(&t_a_b.translation.vector) * r;
    let mut ad = Matrix6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
    ad.fixed_view_mut::<3, 3>(3, 0).copy_from(&pr);
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
    ad
}

/// Changes a twist from frame b to frame a: Ad(t_a_b) ξ_b, without forming the 6×6 matrix.
pub fn transform_twist(t_a_b: &Pose, xi_b: &Vector6<f64>) -> Vector6<f64> {
    let omega = t_a_b.rotation * angular(xi_b);
    let v = t_a_b.rotation * linear(xi_b) + t_a_b.translation.vector.cross(&omega);
    twist(&omega, &v)
}

/// The small adjoint ad(ξ) = \[\[\[ω\], 0\], \[\[v\], \[ω\]\]\]: the Lie bracket, ad(ξ₁) ξ₂ = \[ξ₁, ξ₂\].
pub fn small_adjoint(xi: &Vector6<f64>) -> Matrix6<f64> {
    let w = so3::hat(&angular(xi));
    let v = so3::hat(&linear(xi));
    let mut ad = Matrix6::zeros();
    ad.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    ad.fixed_view_mut::<3, 3>(3, 0).copy_from(&v);
    ad.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    ad
}

/// The twist, in the body frame of `t_w_a`, that takes `t_w_a` to `t_w_b` in unit time:
/// `t_w_b == t_w_a * exp(ξ_a)`.
pub fn log_between_body(t_w_a: &Pose, t_w_b: &Pose) -> Vector6<f64> {
    log(&(t_w_a.inverse() * t_w_b))
}

/// The twist, in the space frame w, that takes `t_w_a` to `t_w_b` in unit time: `t_w_b == exp(ξ_w) * t_w_a`.
pub fn log_between_space(t_w_a: &Pose, t_w_b: &Pose) -> Vector6<f64> {
    log(&(t_w_b * t_w_a.inverse()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix6, UnitQuaternion};
    use std::f64::consts::FRAC_PI_2;

    /// The pose of the Modern Robotics worked examples for MatrixExp6, MatrixLog6 and Adjoint:
    /// T = \[\[1,0,0,0\],\[0,0,−1,0\],\[0,1,0,3\],\[0,0,0,1\]\].
    fn book_pose() -> Pose {
        Pose::from_parts(
            Translation3::new(0.0, 0.0, 3.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2),
        )
    }

    #[test]
    fn matrix_exp6_worked_example() {
        // \[ξ\] = \[\[0,0,0,0\],\[0,0,−1.5708,2.3562\],\[0,1.5708,0,2.3562\],\[0,0,0,0\]\] (π/2 and 3π/4).
        let xi = Vector6::new(FRAC_PI_2, 0.0, 0.0, 0.0, 3.0 * FRAC_PI_2 / 2.0, 3.0 * FRAC_PI_2 / 2.0);
        let t = exp(&xi);
        assert_relative_eq!(t.to_homogeneous(), book_pose().to_homogeneous(), epsilon = 1e-12);
    }

    #[test]
    fn matrix_log6_worked_example() {
        let xi = log(&book_pose());
        let expected = Vector6::new(FRAC_PI_2, 0.0, 0.0, 0.0, 3.0 * FRAC_PI_2 / 2.0, 3.0 * FRAC_PI_2 / 2.0);
        assert_relative_eq!(xi, expected, epsilon = 1e-12);
    }

    #[test]
    fn adjoint_worked_example() {
        #[rustfmt::skip]
        let expected = Matrix6::from_row_slice(&[
            1.0, 0.0,  0.0, 0.0, 0.0,  0.0,
            0.0, 0.0, -1.0, 0.0, 0.0,  0.0,
            0.0, 1.0,  0.0, 0.0, 0.0,  0.0,
            0.0, 0.0,  3.0, 1.0, 0.0,  0.0,
            3.0, 0.0,  0.0, 0.0, 0.0, -1.0,
            0.0, 0.0,  0.0, 0.0, 1.0,  0.0,
        ]);
        assert_relative_eq!(adjoint(&book_pose()), expected, epsilon = 1e-12);
    }

    #[test]
    fn hat_and_vee_invert() {
        let xi = Vector6::new(0.1, -0.2, 0.3, 1.0, 2.0, -3.0);
        assert_eq!(vee(&hat(&xi)), xi);
    }

    #[test]
    fn exp_of_hat_matches_matrix_exponential_series() {
        let xi = Vector6::new(0.3, -0.5, 0.2, 0.1, 0.4, -0.2);
        let m = hat(&xi);
        let (mut term, mut sum) = (Matrix4::identity(), Matrix4::identity());
        for k in 1..30 {
            term = term * m / k as f64;
            sum += term;
        }
        assert_relative_eq!(exp(&xi).to_homogeneous(), sum, epsilon = 1e-13);
    }

    #[test]
    fn pure_translation_twist() {
        let xi = Vector6::new(0.0, 0.0, 0.0, 0.1, -0.2, 0.3);
        let t = exp(&xi);
        assert_eq!(t.rotation, UnitQuaternion::identity());
        assert_relative_eq!(t.translation.vector, Vector3::new(0.1, -0.2, 0.3), epsilon = 1e-15);
        assert_relative_eq!(log(&t), xi, epsilon = 1e-15);
    }

    #[test]
    fn transform_twist_matches_adjoint() {
        let t = book_pose() * exp(&Vector6::new(0.2, 0.1, -0.4, 0.5, 0.0, 0.3));
        let xi = Vector6::new(0.3, -0.1, 0.2, 0.7, -0.6, 0.1);
        assert_relative_eq!(transform_twist(&t, &xi), adjoint(&t) * xi, epsilon = 1e-14);
    }

    #[test]
    fn body_and_space_logs_reach_the_target() {
        let a = book_pose();
        let b =
            exp(&Vector6::new(-0.3, 0.8, 0.1, 0.2, 0.2, -0.5)) * a * exp(&Vector6::new(0.1, 0.0, 0.9, 0.0, 0.3, 0.0));
        let xb = log_between_body(&a, &b);
        let xs = log_between_space(&a, &b);
        assert_relative_eq!((a * exp(&xb)).to_homogeneous(), b.to_homogeneous(), epsilon = 1e-12);
        assert_relative_eq!((exp(&xs) * a).to_homogeneous(), b.to_homogeneous(), epsilon = 1e-12);
        assert_relative_eq!(xs, adjoint(&a) * xb, epsilon = 1e-12);
    }

    #[test]
    fn small_adjoint_is_the_derivative_of_the_adjoint() {
        // d/dt Ad(exp(t ξ)) at t = 0 is ad(ξ).
        let xi = Vector6::new(0.3, -0.5, 0.2, 0.1, 0.4, -0.2);
        let h = 1e-6;
        let fd = (adjoint(&exp(&(xi * h))) - adjoint(&exp(&(xi * -h)))) / (2.0 * h);
        assert_relative_eq!(fd, small_adjoint(&xi), epsilon = 1e-8);
    }
}
