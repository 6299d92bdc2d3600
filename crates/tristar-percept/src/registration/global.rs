//! Global registration: FPFH feature matching + RANSAC with correspondence checkers (edge length, distance),
//! seeded and thread-count independent, then optional ICP refinement.

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use nalgebra::{Isometry3, Point3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::fpfh::{FPFH_BINS, Fpfh, FpfhParams, compute_fpfh};
use super::icp::{icp_point_to_plane, rigid_from_pairs};
use super::{IcpParams, RegistrationResult, finish};
use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::filter::voxel_down_sample;
use crate::kdtree::KdTree;
use crate::normals::{NormalOrientation, with_estimated_normals};

/// RANSAC over feature correspondences.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RansacParams {
    /// A correspondence is an inlier when the moved source point is within this distance of its target, m.
    pub max_correspondence_distance: f64,
    /// Correspondences sampled per hypothesis (≥ 3).
    pub sample_size: usize,
    /// Hypothesis cap.
    pub max_iterations: usize,
    /// Stop early once this confidence of having drawn an all-inlier sample is reached (1.0 = never).
    pub confidence: f64,
    /// Edge-length checker: every pair of sampled source points and their targets must have lengths within this
    /// ratio (0.9 = 10 %). `None` disables it.
    pub edge_length_ratio: Option<f64>,
    /// Distance checker: after fitting the sample, each sampled pair must be within
    /// `max_correspondence_distance`. Always on.
    pub mutual_filter: bool,
    /// Seed of the sampler.
    pub seed: u64,
}

impl Default for RansacParams {
    fn default() -> Self {
        Self {
            max_correspondence_distance: 0.0075,
            sample_size: 3,
            max_iterations: 100_000,
            confidence: 0.999,
            edge_length_ratio: Some(0.9),
            mutual_filter: false,
            seed: 0,
        }
    }
}

/// Nearest target feature for every source feature (and, with `mutual`, only pairs that are each other's nearest).
pub fn match_features(source: &[Fpfh], target: &[Fpfh], mutual: bool) -> Result<Vec<(usize, usize)>> {
    if source.is_empty() || target.is_empty() {
        return Err(PerceptError::Empty { what: "feature set" });
    }
    let tt = ImmutableKdTree::<f64, FPFH_BINS>::new_from_slice(target)
        .map_err(|e| PerceptError::InvalidParameter { name: "features", message: format!("{e:?}") })?;
    let fwd: Vec<usize> = source
        .par_iter()
        .with_min_len(64)
        .map(|f| tt.query(f).nearest_one::<SquaredEuclidean<f64>>().execute().item as usize)
        .collect();
    if !mutual {
        return Ok(fwd.into_iter().enumerate().collect());
    }
    let st = ImmutableKdTree::<f64, FPFH_BINS>::new_from_slice(source)
        .map_err(|e| PerceptError::InvalidParameter { name: "features", message: format!("{e:?}") })?;
    let back: Vec<usize> = target
        .par_iter()
        .with_min_len(64)
        .map(|f| st.query(f).nearest_one::<SquaredEuclidean<f64>>().execute().item as usize)
        .collect();
    Ok(fwd.into_iter().enumerate().filter(|&(i, j)| back[j] == i).collect())
}

const BLOCK: usize = 256;
const WAVE: usize = 16;

#[derive(Clone, Copy)]
struct Hyp {
    inliers: usize,
    sq: f64,
    t: Isometry3<f64>,
    order: usize,
}

fn better(a: &Hyp, b: &Hyp) -> bool {
    a.inliers > b.inliers || (a.inliers == b.inliers && (a.sq < b.sq || (a.sq == b.sq && a.order < b.order)))
}

/// RANSAC on given correspondences `(source index, target index)`. Returns `t_target_source` with the fitness
/// measured on the full clouds at `max_correspondence_distance`.
pub fn ransac_correspondences(
    source: &PointCloud,
    target: &PointCloud,
    corres: &[(usize, usize)],
    params: &RansacParams,
) -> Result<RegistrationResult> {
    crate::error::check_positive("max_correspondence_distance", params.max_correspondence_distance)?;
    let n = params.sample_size.max(3);
    if corres.len() < n {
        return Err(PerceptError::TooFewPoints { what: "RANSAC correspondences", needed: n, got: corres.len() });
    }
    let sp = source.points();
    let tp = target.points();
    if corres.iter().any(|&(i, j)| i >= sp.len() || j >= tp.len()) {
        return Err(PerceptError::InvalidParameter { name: "corres", message: "index out of range".into() });
    }
    let d2 = params.max_correspondence_distance.powi(2);
    let score = |t: &Isometry3<f64>| {
        let mut inl = 0usize;
        let mut sq = 0.0;
        for &(i, j) in corres {
            let e = (t * sp[i] - tp[j]).norm_squared();
            if e <= d2 {
                inl += 1;
                sq += e;
            }
        }
        (inl, sq)
    };
    let run_block = |b: usize| -> Option<Hyp> {
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        rng.set_stream(b as u64);
        let mut best: Option<Hyp> = None;
        let mut idx = vec![0usize; n];
        let mut s = vec![Point3::origin(); n];
        let mut d = vec![Point3::origin(); n];
        for it in 0..BLOCK {
            let order = b * BLOCK + it;
            if order >= params.max_iterations {
                break;
            }
            for k in 0..n {
                loop {
                    let c = rng.random_range(0..corres.len());
                    if !idx[..k].contains(&c) {
                        idx[k] = c;
                        break;
                    }
                }
                s[k] = sp[corres[idx[k]].0];
                d[k] = tp[corres[idx[k]].1];
            }
            if let Some(ratio) = params.edge_length_ratio {
                let mut ok = true;
                'e: for a in 0..n {
                    for c in a + 1..n {
                        let ls = (s[a] - s[c]).norm();
                        let lt = (d[a] - d[c]).norm();
                        if ls < lt * ratio || lt < ls * ratio {
                            ok = false;
                            break 'e;
                        }
                    }
                }
                if !ok {
                    continue;
                }
            }
            let Some(t) = rigid_from_pairs(&s, &d) else { continue };
            if (0..n).any(|k| (t * s[k] - d[k]).norm_squared() > d2) {
                continue;
            }
            let (inliers, sq) = score(&t);
            let h = Hyp { inliers, sq, t, order };
            if best.as_ref().is_none_or(|bb| better(&h, bb)) {
                best = Some(h);
            }
        }
        best
    };
    let blocks = params.max_iterations.div_ceil(BLOCK);
    let mut best: Option<Hyp> = None;
    let mut done = 0usize;
    let mut b0 = 0;
    while b0 < blocks {
        let b1 = (b0 + WAVE).min(blocks);
        let wave: Vec<Option<Hyp>> = (b0..b1).into_par_iter().map(run_block).collect();
        for h in wave.into_iter().flatten() {
            if best.as_ref().is_none_or(|bb| better(&h, bb)) {
                best = Some(h);
            }
        }
        done = (b1 * BLOCK).min(params.max_iterations);
        b0 = b1;
        if let Some(bh) = &best {
            let w = bh.inliers as f64 / corres.len() as f64;
            if params.confidence < 1.0 && w > 0.0 {
                let p_good = w.powi(n as i32);
                let needed = if p_good >= 1.0 { 0.0 } else { (1.0 - params.confidence).ln() / (1.0 - p_good).ln() };
                if (done as f64) >= needed {
                    break;
                }
            }
        }
    }
    let best = best.ok_or_else(|| PerceptError::NoSolution("RANSAC: no hypothesis passed the checkers".into()))?;
    // Refit on all inlier correspondences.
    let (s, d): (Vec<_>, Vec<_>) = corres
        .iter()
        .filter(|&&(i, j)| (best.t * sp[i] - tp[j]).norm_squared() <= d2)
        .map(|&(i, j)| (sp[i], tp[j]))
        .unzip();
    let t = rigid_from_pairs(&s, &d).unwrap_or(best.t);
    let t = if score(&t).0 >= best.inliers { t } else { best.t };
    let tree = KdTree::new(tp)?;
    Ok(finish(source, &tree, t, done, true, params.max_correspondence_distance))
}

/// RANSAC on FPFH feature matches of two clouds with normals.
pub fn register_ransac(
    source: &PointCloud,
    target: &PointCloud,
    source_features: &[Fpfh],
    target_features: &[Fpfh],
    params: &RansacParams,
) -> Result<RegistrationResult> {
    if source_features.len() != source.len() || target_features.len() != target.len() {
        return Err(PerceptError::LengthMismatch {
            what: "features",
            got: source_features.len(),
            expected: source.len(),
        });
    }
    let corres = match_features(source_features, target_features, params.mutual_filter)?;
    ransac_correspondences(source, target, &corres, params)
}

/// Parameters of the whole coarse-to-fine pipeline [`register_global`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GlobalParams {
    /// Voxel size of the down-sampled clouds the features are computed on, m.
    pub voxel_size: f64,
    /// RANSAC settings (the correspondence distance is usually 1.5 voxels).
    pub ransac: RansacParams,
    /// ICP refinement on the full clouds (point-to-plane; the target needs normals or gets k = 20 ones). `None`
    /// skips it.
    pub refine: Option<IcpParams>,
}

impl GlobalParams {
    /// The usual settings for a voxel size: normals radius 2 voxels, FPFH radius 5 voxels, RANSAC distance 1.5
    /// voxels, ICP refinement with a 2-voxel bound.
    pub fn for_voxel(voxel_size: f64, seed: u64) -> Self {
        Self {
            voxel_size,
            ransac: RansacParams { max_correspondence_distance: 1.5 * voxel_size, seed, ..Default::default() },
            refine: Some(IcpParams { max_correspondence_distance: 2.0 * voxel_size, ..Default::default() }),
        }
    }
}

/// Global registration from any start: voxel down-sampling, normals (k = 20, oriented away from the centroid),
/// FPFH (radius 5 voxels), RANSAC, then point-to-plane ICP on the full clouds. Returns `t_target_source`.
pub fn register_global(source: &PointCloud, target: &PointCloud, params: &GlobalParams) -> Result<RegistrationResult> {
    crate::error::check_positive("voxel_size", params.voxel_size)?;
    let prep = |c: &PointCloud| -> Result<(PointCloud, Vec<Fpfh>)> {
        let d = voxel_down_sample(c, params.voxel_size)?;
        let d = with_estimated_normals(&d, 20, NormalOrientation::AwayFromCentroid)?;
        let f = compute_fpfh(&d, &FpfhParams { radius: 5.0 * params.voxel_size, max_neighbors: 100 })?;
        Ok((d, f))
    };
    let (sd, sf) = prep(source)?;
    let (td, tf) = prep(target)?;
    let coarse = register_ransac(&sd, &td, &sf, &tf, &params.ransac)?;
    let Some(icp) = params.refine else {
        let tree = KdTree::new(target.points())?;
        return Ok(finish(
            source,
            &tree,
            coarse.t_target_source,
            coarse.iterations,
            true,
            params.ransac.max_correspondence_distance,
        ));
    };
    let tgt_n;
    let tgt = if target.normals().is_some() {
        target
    } else {
        tgt_n = with_estimated_normals(target, 20, NormalOrientation::Unoriented)?;
        &tgt_n
    };
    let fine = icp_point_to_plane(source, tgt, None, &coarse.t_target_source, &icp)?;
    Ok(RegistrationResult { iterations: coarse.iterations + fine.iterations, ..fine })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registration::pose_error;
    use crate::sampling::sample_uniform;
    use crate::shapes::hammer_mesh;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    #[test]
    fn ransac_on_exact_correspondences_with_outliers() {
        let c = sample_uniform(&hammer_mesh().unwrap(), 400, 3).unwrap();
        let t =
            Isometry3::from_parts(Translation3::new(0.3, -0.1, 0.2), UnitQuaternion::from_euler_angles(2.0, -1.0, 0.5));
        let moved = c.transformed(&t);
        // 60 % wrong correspondences
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let corres: Vec<(usize, usize)> =
            (0..400).map(|i| if i % 5 < 2 { (i, i) } else { (i, rng.random_range(0..400)) }).collect();
        let p = RansacParams { max_correspondence_distance: 1e-3, seed: 5, ..Default::default() };
        let r = ransac_correspondences(&c, &moved, &corres, &p).unwrap();
        let (er, et) = pose_error(&r.t_target_source, &t);
        assert!(er < 1e-6 && et < 1e-6, "{er} {et}");
        assert!(r.fitness > 0.99);
        // deterministic, and the same on one thread
        let again = ransac_correspondences(&c, &moved, &corres, &p).unwrap();
        assert_eq!(again.t_target_source, r.t_target_source);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let one = pool.install(|| ransac_correspondences(&c, &moved, &corres, &p)).unwrap();
        assert_eq!(one.t_target_source, r.t_target_source);
    }

    #[test]
    fn global_registration_from_arbitrary_starts_on_the_hammer() {
        let m = hammer_mesh().unwrap();
        let model = sample_uniform(&m, 6000, 1).unwrap();
        let scene0 = sample_uniform(&m, 6000, 2).unwrap();
        for (k, (rx, ry, rz)) in [(0.0, 0.0, 2.5), (1.2, -2.0, 0.4), (-2.8, 0.9, -1.7)].into_iter().enumerate() {
            let t = Isometry3::from_parts(
                Translation3::new(0.2 * k as f64, -0.1, 0.05),
                UnitQuaternion::from_euler_angles(rx, ry, rz),
            );
            let scene = scene0.transformed(&t);
            let r = register_global(&model, &scene, &GlobalParams::for_voxel(0.006, 42)).unwrap();
            let (er, et) = pose_error(&r.t_target_source, &t);
            assert!(er.to_degrees() < 1.0 && et < 2e-3, "start {k}: rot {} deg trans {} mm", er.to_degrees(), et * 1e3);
            assert!(r.fitness > 0.95);
        }
        let _ = Vector3::<f64>::zeros();
    }
}
