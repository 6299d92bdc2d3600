//! Generalized ICP (Segal, Haehnel, Thrun 2009): plane-to-plane with per-point covariances.
//!
//! Residual `e = T p − q` weighted by `(C_q + R C_p Rᵀ)⁻¹`. Use plane-regularised covariances
//! ([`crate::normals::estimate_normals_covariances`], ε = 1e-3) on both clouds.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::{IcpParams, Matcher, Normal6, RegistrationResult, RobustKernel, gauss_newton, target_tree};
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::kdtree::KdTree;

/// GICP: both clouds need covariances. `target_tree`, when given, must be built on `target`. Returns
/// `t_target_source`. A robust kernel acts on the Euclidean residual norm.
pub fn gicp(
    source: &PointCloud,
    target: &PointCloud,
    target_tree: Option<&KdTree>,
    init: &Isometry3<f64>,
    params: &IcpParams,
) -> Result<RegistrationResult> {
    let cs = source.covariances().ok_or(PerceptError::MissingAttribute { cloud: "source", what: "covariances" })?;
    let ct = target.covariances().ok_or(PerceptError::MissingAttribute { cloud: "target", what: "covariances" })?;
    params.validate()?;
    let mut owned = None;
    let tree = self::target_tree(target, target_tree, &mut owned)?;
    let matcher = Matcher::new(source.points(), tree);
    let cs = matcher.to_visit_order(cs);
    let ct = tree.to_slot_order(ct);
    let kernel = params.kernel;
    gauss_newton(matcher, init, params, |k, pm, rot, slot, acc: &mut Normal6| {
        let e = pm - tree.slot_point(slot);
        let c = ct[slot as usize] + rot * cs[k] * rot.transpose();
        let Some(m) = inverse_sym3(&c) else { return };
        let w = if kernel == RobustKernel::None { 1.0 } else { kernel.weight(e.norm()) };
        if w <= 0.0 {
            return;
        }
        add_factor(acc, &(m * w), &pm.coords, &e);
    })
}

/// Adds one GICP factor to the normal equations: residual `e = T p − q` with information `M`, Jacobian
/// `J = [−[p]×, I]` (left perturbation). With `B = M [p]×`, column j of `AᵀMA` (A = −[p]×) is `b_j × p`, the
/// off-diagonal block `AᵀM` is `−Bᵀ`, and `Jᵀ M e = [p × (M e), M e]`: written out, only the upper triangle is
/// formed, with half the multiplications of the matrix products.
#[inline(always)]
pub(crate) fn add_factor(acc: &mut Normal6, m: &Matrix3<f64>, p: &Vector3<f64>, e: &Vector3<f64>) {
    let (x, y, z) = (p.x, p.y, p.z);
    let (m0, m1, m2) = (m.column(0), m.column(1), m.column(2));
    // The columns of B = M [p]×, [p]× = [[0, −z, y], [z, 0, −x], [−y, x, 0]].
    let b0: Vector3<f64> = m1 * z - m2 * y;
    let b1: Vector3<f64> = m2 * x - m0 * z;
    let b2: Vector3<f64> = m0 * y - m1 * x;
    let c1 = b1.cross(p);
    let c2 = b2.cross(p);
    let h = &mut acc.h;
    h[(0, 0)] += b0.y * z - b0.z * y;
    h[(0, 1)] += c1.x;
    h[(1, 1)] += c1.y;
    h[(0, 2)] += c2.x;
    h[(1, 2)] += c2.y;
    h[(2, 2)] += c2.z;
    for (a, ba) in [b0, b1, b2].iter().enumerate() {
        h[(a, 3)] -= ba.x;
        h[(a, 4)] -= ba.y;
        h[(a, 5)] -= ba.z;
    }
    h[(3, 3)] += m[(0, 0)];
    h[(3, 4)] += m[(0, 1)];
    h[(3, 5)] += m[(0, 2)];
    h[(4, 4)] += m[(1, 1)];
    h[(4, 5)] += m[(1, 2)];
    h[(5, 5)] += m[(2, 2)];
    acc.add_gradient(p, e, &(m * e));
}

#[cfg(test)]
fn skew(v: &nalgebra::Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Inverse of a symmetric 3x3 matrix by cofactors; `None` when (near) singular.
#[inline]
pub(crate) fn inverse_sym3(c: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let (a, b, cc) = (c[(0, 0)], c[(0, 1)], c[(0, 2)]);
    let (d, e, f) = (c[(1, 1)], c[(1, 2)], c[(2, 2)]);
    let c00 = d * f - e * e;
    let c01 = cc * e - b * f;
    let c02 = b * e - cc * d;
    let det = a * c00 + b * c01 + cc * c02;
    if det.is_nan() || det.abs() <= 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let c11 = a * f - cc * cc;
    let c12 = b * cc - a * e;
    let c22 = a * d - b * b;
    Some(Matrix3::new(c00, c01, c02, c01, c11, c12, c02, c12, c22) * inv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normals::estimate_normals_covariances;
    use crate::registration::pose_error;
    use crate::registration::testutil::*;
    use approx::assert_relative_eq;

    #[test]
    fn written_out_factor_matches_the_matrix_products() {
        let m = Matrix3::new(2.0, 0.3, -0.1, 0.3, 1.5, 0.2, -0.1, 0.2, 0.9);
        let p = Vector3::new(0.12, -0.07, 0.31);
        let e = Vector3::new(0.004, -0.002, 0.001);
        let mut acc = Normal6::zero();
        add_factor(&mut acc, &m, &p, &e);
        let mut j = nalgebra::Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&-skew(&p));
        j.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
        let h = j.transpose() * m * j;
        let b = j.transpose() * m * e;
        for a in 0..6 {
            for c in a..6 {
                assert_relative_eq!(acc.h[(a, c)], h[(a, c)], epsilon = 1e-14);
            }
        }
        assert_relative_eq!(acc.b, b, epsilon = 1e-14);
        assert_relative_eq!(acc.err, e.dot(&(m * e)), epsilon = 1e-16);
    }

    #[test]
    fn sym3_inverse() {
        let c = Matrix3::new(2.0, 0.3, -0.1, 0.3, 1.5, 0.2, -0.1, 0.2, 0.9);
        assert_relative_eq!(inverse_sym3(&c).unwrap() * c, Matrix3::identity(), epsilon = 1e-12);
        assert!(inverse_sym3(&Matrix3::zeros()).is_none());
    }

    #[test]
    fn gicp_clean_noisy_partial() {
        for (noise, cut, max_rot_deg, max_t_mm) in [(0.0, 0.0, 0.1, 0.3), (1e-3, 0.0, 0.2, 0.5), (1e-3, 0.1, 0.5, 2.0)]
        {
            let (src, tgt, t) = hammer_pair(4000, noise, cut, 11);
            let src = estimate_normals_covariances(&src, 20, 1e-3).unwrap();
            let tgt = estimate_normals_covariances(&tgt, 20, 1e-3).unwrap();
            let r = gicp(&src, &tgt, None, &Isometry3::identity(), &IcpParams::default()).unwrap();
            let (er, et) = pose_error(&r.t_target_source, &t);
            assert!(
                er.to_degrees() < max_rot_deg && et * 1e3 < max_t_mm,
                "noise {noise} cut {cut}: rot {} deg trans {} mm",
                er.to_degrees(),
                et * 1e3
            );
            assert!(r.converged && r.iterations < 30);
            assert!(r.fitness > 0.85, "fitness {}", r.fitness);
        }
    }

    #[test]
    fn gicp_needs_covariances() {
        let (src, tgt, _) = hammer_pair(300, 0.0, 0.0, 12);
        assert!(matches!(
            gicp(&src, &tgt, None, &Isometry3::identity(), &IcpParams::default()),
            Err(PerceptError::MissingAttribute { cloud: "source", .. })
        ));
    }
}
