//! Fast Point Feature Histograms (Rusu, Blodow, Beetz 2009), 33 bins, as Open3D computes them.

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::kdtree::KdTree;

/// Number of FPFH bins (3 angle features x 11 bins).
pub const FPFH_BINS: usize = 33;

/// One FPFH descriptor.
pub type Fpfh = [f64; FPFH_BINS];

/// Neighbourhood of the feature.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FpfhParams {
    /// Search radius, m (typically 5x the voxel size of the cloud).
    pub radius: f64,
    /// At most this many neighbours (nearest first).
    pub max_neighbors: usize,
}

impl Default for FpfhParams {
    fn default() -> Self {
        Self { radius: 0.025, max_neighbors: 100 }
    }
}

/// The pair feature (f1 = α-like angle, f2, f3, distance) of Open3D's `ComputePairFeatures`.
#[inline]
fn pair_features(p1: &Point3<f64>, n1: &Vector3<f64>, p2: &Point3<f64>, n2: &Vector3<f64>) -> Option<[f64; 3]> {
    let mut dp = p2 - p1;
    let f4 = dp.norm();
    if f4 == 0.0 {
        return None;
    }
    let a1 = n1.dot(&dp) / f4;
    let a2 = n2.dot(&dp) / f4;
    let (n1c, n2c, f3) = if a1.abs().acos() > a2.abs().acos() {
        dp = -dp;
        (n2, n1, -a2)
    } else {
        (n1, n2, a1)
    };
    let v = dp.cross(n1c);
    let vn = v.norm();
    if vn == 0.0 {
        return None;
    }
    let v = v / vn;
    let w = n1c.cross(&v);
    let f2 = v.dot(n2c);
    let f1 = w.dot(n2c).atan2(n1c.dot(n2c));
    Some([f1, f2, f3])
}

#[inline]
fn bin(x: f64, lo: f64, hi: f64) -> usize {
    let b = (11.0 * (x - lo) / (hi - lo)).floor();
    b.clamp(0.0, 10.0) as usize
}

/// FPFH descriptors for every point of a cloud with normals. Each point's neighbours come from one radius search
/// (`max_neighbors` nearest within `radius`).
pub fn compute_fpfh(cloud: &PointCloud, params: &FpfhParams) -> Result<Vec<Fpfh>> {
    crate::error::check_positive("fpfh radius", params.radius)?;
    let normals = cloud.normals().ok_or(PerceptError::MissingAttribute { cloud: "input", what: "normals" })?;
    if cloud.is_empty() {
        return Err(PerceptError::Empty { what: "cloud" });
    }
    let pts = cloud.points();
    let tree = KdTree::new(pts)?;
    let k = params.max_neighbors.max(2);
    let nbrs: Vec<Vec<(usize, f64)>> = pts
        .par_iter()
        .with_min_len(256)
        .map(|p| tree.knn_within(p, k, params.radius).into_iter().map(|n| (n.index, n.distance_squared)).collect())
        .collect();
    let spfh: Vec<Fpfh> = (0..pts.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let mut h = [0.0; FPFH_BINS];
            let others = nbrs[i].iter().filter(|(j, _)| *j != i).count();
            if others == 0 {
                return h;
            }
            let inc = 100.0 / others as f64;
            for &(j, _) in &nbrs[i] {
                if j == i {
                    continue;
                }
                if let Some(f) = pair_features(&pts[i], &normals[i], &pts[j], &normals[j]) {
                    h[bin(f[0], -std::f64::consts::PI, std::f64::consts::PI)] += inc;
                    h[11 + bin(f[1], -1.0, 1.0)] += inc;
                    h[22 + bin(f[2], -1.0, 1.0)] += inc;
                }
            }
            h
        })
        .collect();
    Ok((0..pts.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| {
            let mut f = [0.0; FPFH_BINS];
            let mut sum = [0.0; 3];
            for &(j, d2) in &nbrs[i] {
                if j == i || d2 == 0.0 {
                    continue;
                }
                for b in 0..FPFH_BINS {
                    let v = spfh[j][b] / d2;
                    sum[b / 11] += v;
                    f[b] += v;
                }
            }
            for s in &mut sum {
                if *s != 0.0 {
                    *s = 100.0 / *s;
                }
            }
            for b in 0..FPFH_BINS {
                f[b] = f[b] * sum[b / 11] + spfh[i][b];
            }
            f
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normals::{NormalOrientation, with_estimated_normals};
    use crate::registration::testutil::known_pose;
    use crate::sampling::sample_uniform;
    use crate::shapes::hammer_mesh;

    #[test]
    fn fpfh_is_rigid_invariant_and_normalised() {
        let c = sample_uniform(&hammer_mesh().unwrap(), 1500, 1).unwrap();
        let c = with_estimated_normals(&c, 15, NormalOrientation::AwayFromCentroid).unwrap();
        let p = FpfhParams { radius: 0.02, max_neighbors: 60 };
        let f = compute_fpfh(&c, &p).unwrap();
        let moved = c.transformed(&known_pose());
        let g = compute_fpfh(&moved, &p).unwrap();
        // identical up to neighbours exactly at the radius and values exactly at bin edges
        let (mut diff, mut total) = (0.0, 0.0);
        for (a, b) in f.iter().zip(&g) {
            for k in 0..FPFH_BINS {
                diff += (a[k] - b[k]).abs();
                total += a[k].abs();
            }
        }
        assert!(diff < 1e-3 * total, "{diff} / {total}");
        // each of the three 11-bin blocks sums to 200 (SPFH 100 + weighted neighbours 100) when neighbours exist
        let s: f64 = f[10][..11].iter().sum();
        assert!(s > 150.0 && s < 200.0 + 1e-6, "{s}");
    }
}
