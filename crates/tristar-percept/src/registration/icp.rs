//! Point-to-point ICP (closed-form SVD step, Arun/Kabsch) and point-to-plane ICP (Gauss–Newton).

use super::{IcpParams, Matcher, Normal6, RegistrationResult, RobustKernel, add_scalar, gauss_newton, target_tree};
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::kdtree::KdTree;
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

/// Point-to-point ICP: each iteration matches every source point to its nearest target point within the bound
/// and solves the weighted rigid fit in closed form (SVD of the cross-covariance, with the reflection fix).
///
/// `target_tree`, when given, must be built on `target` (reuse it across calls); otherwise it is built here.
/// Returns `t_target_source`.
pub fn icp_point_to_point(
    source: &PointCloud,
    target: &PointCloud,
    target_tree: Option<&KdTree>,
    init: &Isometry3<f64>,
    params: &IcpParams,
) -> Result<RegistrationResult> {
    params.validate()?;
    if source.is_empty() {
        return Err(PerceptError::Empty { what: "source cloud" });
    }
    let mut owned = None;
    let tree = self::target_tree(target, target_tree, &mut owned)?;
    let r2 = params.max_correspondence_distance.powi(2);
    let mut matcher = Matcher::new(source.points(), tree);
    let mut t = *init;
    let mut converged = false;
    let mut iterations = 0;
    type Sums = (f64, Vector3<f64>, Vector3<f64>, Matrix3<f64>, usize);
    let zero = || -> Sums { (0.0, Vector3::zeros(), Vector3::zeros(), Matrix3::zeros(), 0usize) };
    for _ in 0..params.max_iterations {
        iterations += 1;
        // Σw, Σw p, Σw q, Σw p qᵀ over chunks
        let parts = matcher.pass(&t, r2, zero, |acc: &mut Sums, _, pm, slot, d2| {
            let w = params.kernel.weight(d2.sqrt());
            if w <= 0.0 {
                return;
            }
            let q = tree.slot_point(slot).coords;
            acc.0 += w;
            acc.1 += pm.coords * w;
            acc.2 += q * w;
            acc.3 += pm.coords * q.transpose() * w;
            acc.4 += 1;
        });
        let (sw, sp, sq, spq, n) =
            parts.iter().fold(zero(), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2, a.3 + b.3, a.4 + b.4));
        if n < 3 || sw <= 0.0 {
            return Err(PerceptError::NoSolution(format!(
                "only {n} correspondences within {} m at iteration {iterations}",
                params.max_correspondence_distance
            )));
        }
        let inc = kabsch_from_sums(sw, &sp, &sq, &spq)
            .ok_or_else(|| PerceptError::NoSolution("degenerate cross-covariance".into()))?;
        t = inc * t;
        let dw = inc.rotation.angle();
        let dv = inc.translation.vector.norm();
        if dw < params.convergence.rotation_eps && dv < params.convergence.translation_eps {
            converged = true;
            break;
        }
    }
    let dist = params.fitness_distance.unwrap_or(params.max_correspondence_distance);
    Ok(matcher.finish(t, iterations, converged, dist))
}

/// The rigid transform `T` minimising `Σ w |T p − q|²` from the sums `Σw`, `Σw p`, `Σw q`, `Σw p qᵀ`.
pub(crate) fn kabsch_from_sums(
    sw: f64,
    sp: &Vector3<f64>,
    sq: &Vector3<f64>,
    spq: &Matrix3<f64>,
) -> Option<Isometry3<f64>> {
    let mp = sp / sw;
    let mq = sq / sw;
    let cov = spq - mp * sq.transpose(); // Σ w (p - mp)(q - mq)ᵀ
    let svd = cov.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let v = vt.transpose();
    let mut d = Matrix3::identity();
    if (v * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = v * d * u.transpose();
    let rot = UnitQuaternion::from_matrix(&r);
    let tr = mq - rot * mp;
    Some(Isometry3::from_parts(Translation3::from(tr), rot))
}

/// The rigid transform best mapping `src[i]` onto `dst[i]` (least squares, closed form). `None` when fewer than 3
/// pairs or all collinear.
pub fn rigid_from_pairs(src: &[Point3<f64>], dst: &[Point3<f64>]) -> Option<Isometry3<f64>> {
    if src.len() < 3 || src.len() != dst.len() {
        return None;
    }
    let mut sp = Vector3::zeros();
    let mut sq = Vector3::zeros();
    let mut spq = Matrix3::zeros();
    for (p, q) in src.iter().zip(dst) {
        sp += p.coords;
        sq += q.coords;
        spq += p.coords * q.coords.transpose();
    }
    kabsch_from_sums(src.len() as f64, &sp, &sq, &spq)
}

/// Point-to-plane ICP: minimises `Σ w (n_q · (T p − q))²` over the target normals by Gauss–Newton. The target
/// must have normals. Returns `t_target_source`.
pub fn icp_point_to_plane(
    source: &PointCloud,
    target: &PointCloud,
    target_tree: Option<&KdTree>,
    init: &Isometry3<f64>,
    params: &IcpParams,
) -> Result<RegistrationResult> {
    let normals = target.normals().ok_or(PerceptError::MissingAttribute { cloud: "target", what: "normals" })?;
    params.validate()?;
    let mut owned = None;
    let tree = self::target_tree(target, target_tree, &mut owned)?;
    let normals = tree.to_slot_order(normals);
    let kernel = params.kernel;
    gauss_newton(Matcher::new(source.points(), tree), init, params, |_, pm, _, slot, acc: &mut Normal6| {
        let n = normals[slot as usize];
        let q = tree.slot_point(slot);
        let r = n.dot(&(pm - q));
        let w = kernel.weight(r.abs());
        if w <= 0.0 {
            return;
        }
        let c = pm.coords.cross(&n);
        add_scalar(acc, &[c.x, c.y, c.z, n.x, n.y, n.z], r, w);
    })
}

/// Point-to-plane ICP with small_gicp's element-wise residual (its `PLANE_ICP`): minimises
/// `Σ w ‖n_q ⊙ (T p − q)‖²` (the component-wise product with the target normal), i.e. a point-to-point residual
/// weighted per axis by `diag(n_q²)`. Unlike the projected residual of [`icp_point_to_plane`] it keeps a pull along
/// the surface wherever the normal is not axis-aligned, which converges in fewer iterations and, on partial
/// targets, biases the rotation less (see the crate README's accuracy table). The target must have normals.
/// Returns `t_target_source`; a robust kernel acts on `‖n_q ⊙ (T p − q)‖`.
pub fn icp_point_to_plane_elementwise(
    source: &PointCloud,
    target: &PointCloud,
    target_tree: Option<&KdTree>,
    init: &Isometry3<f64>,
    params: &IcpParams,
) -> Result<RegistrationResult> {
    let normals = target.normals().ok_or(PerceptError::MissingAttribute { cloud: "target", what: "normals" })?;
    params.validate()?;
    let mut owned = None;
    let tree = self::target_tree(target, target_tree, &mut owned)?;
    // diag(n²) per target slot: the information matrix of the element-wise residual.
    let info: Vec<Vector3<f64>> = tree.to_slot_order(normals).iter().map(|n| n.component_mul(n)).collect();
    let kernel = params.kernel;
    gauss_newton(Matcher::new(source.points(), tree), init, params, |_, pm, _, slot, acc: &mut Normal6| {
        let d = pm - tree.slot_point(slot);
        let m = info[slot as usize];
        let w = if kernel == RobustKernel::None { 1.0 } else { kernel.weight(d.dot(&m.component_mul(&d)).sqrt()) };
        if w <= 0.0 {
            return;
        }
        add_diagonal_factor(acc, &(m * w), &pm.coords, &d);
    })
}

/// [`super::gicp::add_factor`] for a diagonal information matrix `diag(m)`: residual `e = T p − q`, Jacobian
/// `J = [−[p]×, I]`; adds the upper triangle of `Jᵀ diag(m) J` and `Jᵀ diag(m) e`.
#[inline(always)]
fn add_diagonal_factor(acc: &mut Normal6, m: &Vector3<f64>, p: &Vector3<f64>, e: &Vector3<f64>) {
    let (x, y, z) = (p.x, p.y, p.z);
    let (a, b, c) = (m.x, m.y, m.z);
    // −[p]×ᵀ diag(m) (−[p]×) = [p]×ᵀ diag(m) [p]×, [p]× = [[0, −z, y], [z, 0, −x], [−y, x, 0]].
    let h = &mut acc.h;
    h[(0, 0)] += b * z * z + c * y * y;
    h[(0, 1)] -= c * x * y;
    h[(0, 2)] -= b * x * z;
    h[(1, 1)] += a * z * z + c * x * x;
    h[(1, 2)] -= a * y * z;
    h[(2, 2)] += a * y * y + b * x * x;
    // (−[p]×)ᵀ diag(m) = [p]× diag(m): row i of [p]× times m.
    h[(0, 4)] -= z * b;
    h[(0, 5)] += y * c;
    h[(1, 3)] += z * a;
    h[(1, 5)] -= x * c;
    h[(2, 3)] -= y * a;
    h[(2, 4)] += x * b;
    h[(3, 3)] += a;
    h[(4, 4)] += b;
    h[(5, 5)] += c;
    acc.add_gradient(p, e, &m.component_mul(e));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registration::testutil::*;
    use crate::registration::{RobustKernel, pose_error};

    #[test]
    fn rigid_from_pairs_is_exact() {
        let src = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 2.0, 0.0),
            Point3::new(0.0, 0.0, 3.0),
        ];
        let t = known_pose();
        let dst: Vec<_> = src.iter().map(|p| t * p).collect();
        let e = rigid_from_pairs(&src, &dst).unwrap();
        let (r, tr) = pose_error(&e, &t);
        assert!(r < 1e-12 && tr < 1e-12);
        assert!(rigid_from_pairs(&src[..2], &dst[..2]).is_none());
    }

    #[test]
    fn point_to_point_recovers_clean_pose() {
        let (src, tgt, t) = hammer_pair(3000, 0.0, 0.0, 1);
        // point-to-point converges slowly: run it to a tight convergence to check where it ends
        let p = IcpParams {
            max_iterations: 200,
            convergence: crate::registration::Convergence { rotation_eps: 1e-5, translation_eps: 1e-6 },
            ..Default::default()
        };
        let r = icp_point_to_point(&src, &tgt, None, &Isometry3::identity(), &p).unwrap();
        let (er, et) = pose_error(&r.t_target_source, &t);
        // clean, full overlap, but separately sampled clouds: sub-mm
        assert!(r.converged);
        assert!(er.to_degrees() < 0.2 && et < 1e-3, "rot {} deg, trans {} mm", er.to_degrees(), et * 1e3);
        assert!(r.fitness > 0.99);
    }

    #[test]
    fn point_to_plane_clean_noisy_partial() {
        for (noise, cut, max_rot_deg, max_t_mm) in [(0.0, 0.0, 0.1, 0.5), (1e-3, 0.0, 0.3, 1.0), (1e-3, 0.1, 3.0, 4.0)]
        {
            let (src, tgt, t) = hammer_pair(4000, noise, cut, 2);
            let tgt = with_normals(&tgt);
            let r = icp_point_to_plane(&src, &tgt, None, &Isometry3::identity(), &IcpParams::default()).unwrap();
            let (er, et) = pose_error(&r.t_target_source, &t);
            assert!(
                er.to_degrees() < max_rot_deg && et * 1e3 < max_t_mm,
                "noise {noise} cut {cut}: rot {} deg trans {} mm",
                er.to_degrees(),
                et * 1e3
            );
            assert!(r.converged);
        }
    }

    #[test]
    fn diagonal_factor_matches_the_general_one() {
        let m = Vector3::new(0.36, 0.64, 1e-3);
        let p = Vector3::new(0.12, -0.07, 0.31);
        let e = Vector3::new(0.004, -0.002, 0.001);
        let mut a = Normal6::zero();
        add_diagonal_factor(&mut a, &m, &p, &e);
        let mut b = Normal6::zero();
        crate::registration::gicp::add_factor(&mut b, &Matrix3::from_diagonal(&m), &p, &e);
        for i in 0..6 {
            for j in i..6 {
                assert!((a.h[(i, j)] - b.h[(i, j)]).abs() < 1e-15, "H[{i},{j}]: {} vs {}", a.h[(i, j)], b.h[(i, j)]);
            }
            assert!((a.b[i] - b.b[i]).abs() < 1e-16);
        }
        assert!((a.err - b.err).abs() < 1e-18);
    }

    #[test]
    fn elementwise_point_to_plane_clean_noisy_partial() {
        for (noise, cut, max_rot_deg, max_t_mm) in [(0.0, 0.0, 0.1, 0.5), (1e-3, 0.0, 0.3, 1.0), (1e-3, 0.1, 3.0, 4.0)]
        {
            let (src, tgt, t) = hammer_pair(4000, noise, cut, 2);
            let tgt = with_normals(&tgt);
            let r = icp_point_to_plane_elementwise(&src, &tgt, None, &Isometry3::identity(), &IcpParams::default())
                .unwrap();
            let (er, et) = pose_error(&r.t_target_source, &t);
            assert!(
                er.to_degrees() < max_rot_deg && et * 1e3 < max_t_mm,
                "noise {noise} cut {cut}: rot {} deg trans {} mm",
                er.to_degrees(),
                et * 1e3
            );
            assert!(r.converged && r.fitness > 0.85, "{r:?}");
        }
        let (src, tgt, _) = hammer_pair(500, 0.0, 0.0, 4);
        assert!(matches!(
            icp_point_to_plane_elementwise(&src, &tgt, None, &Isometry3::identity(), &IcpParams::default()),
            Err(PerceptError::MissingAttribute { .. })
        ));
    }

    #[test]
    fn tukey_kernel_reduces_partial_overlap_bias() {
        let (src, tgt, t) = hammer_pair(4000, 1e-3, 0.1, 3);
        let tgt = with_normals(&tgt);
        let plain = icp_point_to_plane(&src, &tgt, None, &Isometry3::identity(), &IcpParams::default()).unwrap();
        let p = IcpParams { kernel: RobustKernel::Tukey { c: 0.005 }, ..Default::default() };
        // robust kernels need a start near the basin; start from the plain solution
        let robust = icp_point_to_plane(&src, &tgt, None, &plain.t_target_source, &p).unwrap();
        let e_plain = pose_error(&plain.t_target_source, &t);
        let e_rob = pose_error(&robust.t_target_source, &t);
        assert!(e_rob.0 < 0.5 * e_plain.0, "robust {:?} plain {:?}", e_rob, e_plain);
        assert!(e_rob.0.to_degrees() < 0.5 && e_rob.1 < 1.5e-3, "robust {:?}", e_rob);
    }

    #[test]
    fn missing_normals_and_far_clouds_are_errors() {
        let (src, tgt, _) = hammer_pair(500, 0.0, 0.0, 4);
        let mut tn = tgt.clone();
        tn.clear_normals();
        assert!(matches!(
            icp_point_to_plane(&src, &tn, None, &Isometry3::identity(), &IcpParams::default()),
            Err(PerceptError::MissingAttribute { .. })
        ));
        let far = Isometry3::translation(10.0, 0.0, 0.0);
        assert!(matches!(
            icp_point_to_point(&src, &tgt, None, &far, &IcpParams::default()),
            Err(PerceptError::NoSolution(_))
        ));
    }

    #[test]
    fn same_result_with_one_and_two_threads() {
        let (src, tgt, _) = hammer_pair(5000, 1e-3, 0.1, 5);
        let tgt = with_normals(&tgt);
        let run = |n| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
            pool.install(|| icp_point_to_plane(&src, &tgt, None, &Isometry3::identity(), &IcpParams::default()))
                .unwrap()
        };
        let a = run(1);
        let b = run(2);
        assert_eq!(a.t_target_source, b.t_target_source);
        assert_eq!(a.fitness, b.fitness);
        assert_eq!(a.inlier_rmse, b.inlier_rmse);
    }
}
