//! Generalized ICP (Segal, Haehnel, Thrun 2009): plane-to-plane with per-point covariances.
//!
//! Residual `e = T p − q` weighted by `(C_q + R C_p Rᵀ)⁻¹`. Use plane-regularised covariances
//! ([`crate::normals::estimate_normals_covariances`], ε = 1e-3) on both clouds.

use nalgebra::{Isometry3, Matrix3};

use super::{IcpParams, Matcher, Normal6, RegistrationResult, gauss_newton, target_tree};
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
        let w = kernel.weight(e.norm());
        if w <= 0.0 {
            return;
        }
        let m = m * w;
        // J = [ -[pm]x , I ];  JᵀMJ = [[AᵀMA, AᵀM], [MA, M]] with A = -[pm]x, Aᵀ = [pm]x.
        let px = skew(&pm.coords);
        let ma = -(m * px); // M A
        let atm = ma.transpose(); // Aᵀ M  (M symmetric)
        let atma = px * ma; // Aᵀ M A = [pm]x (M A)
        let me = m * e;
        let atme = px * me; // Aᵀ M e
        for a in 0..3 {
            for b in a..3 {
                acc.h[(a, b)] += atma[(a, b)];
                acc.h[(a + 3, b + 3)] += m[(a, b)];
            }
            for b in 0..3 {
                acc.h[(a, b + 3)] += atm[(a, b)];
            }
            acc.b[a] += atme[a];
            acc.b[a + 3] += me[a];
        }
        acc.n += 1;
        acc.err += e.dot(&me);
    })
}

#[inline]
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
