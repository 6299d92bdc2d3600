//! Distances between surfaces: Chamfer and Hausdorff, the figures a scanned model is judged by; and the Chamfer
//! distance of two point sets, point to point ([`symmetric_mean_distance`]).
//!
//! Both are measured from points spread over each surface (every vertex plus an area-uniform, seeded sample) to
//! the *other surface* (exact closest points on its triangles, through parry), not to the other's sample points,
//! so a finer sample converges to the continuous value instead of to the sample spacing.
//!
//! - `mean_a_to_b` is the mean distance of `a`'s points to `b`'s surface; `max_a_to_b` the largest.
//! - **Chamfer** = `(mean_a_to_b + mean_b_to_a) / 2`, the symmetric mean surface distance.
//! - **Hausdorff** = `max(max_a_to_b, max_b_to_a)`, the worst deviation either way (from below: a sample can only
//!   miss the farthest point).

use rayon::prelude::*;

use nalgebra::Point3;

use crate::error::{PerceptError, Result};
use crate::kdtree::KdTree;
use crate::mesh::TriangleMesh;
use crate::sampling::sample_uniform;

/// Distances between two surfaces, metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceDistance {
    /// Symmetric mean distance.
    pub chamfer: f64,
    /// Symmetric maximum distance.
    pub hausdorff: f64,
    /// Mean distance from `a`'s surface to `b`'s.
    pub mean_a_to_b: f64,
    /// Mean distance from `b`'s surface to `a`'s.
    pub mean_b_to_a: f64,
    /// Largest distance from `a`'s surface to `b`'s.
    pub max_a_to_b: f64,
    /// Largest distance from `b`'s surface to `a`'s.
    pub max_b_to_a: f64,
}

fn one_way(from: &TriangleMesh, to: &TriangleMesh, samples: usize, seed: u64) -> Result<(f64, f64)> {
    let mut pts = sample_uniform(from, samples, seed)?.points().to_vec();
    let n_sample = pts.len();
    pts.extend_from_slice(from.vertices());
    let d: Vec<f64> = pts.par_iter().with_min_len(256).map(|p| to.closest_point(p).distance).collect();
    // the mean over the area-uniform sample; the maximum over the sample and the vertices
    let mean = d[..n_sample].iter().sum::<f64>() / n_sample as f64;
    let max = d.iter().copied().fold(0.0, f64::max);
    Ok((mean, max))
}

/// Chamfer and Hausdorff distances between `a` and `b` from `samples` area-uniform points on each (plus their
/// vertices), seeded. Deterministic for any thread count.
pub fn surface_distance(a: &TriangleMesh, b: &TriangleMesh, samples: usize, seed: u64) -> Result<SurfaceDistance> {
    if samples == 0 {
        return Err(PerceptError::InvalidParameter { name: "samples", message: "need at least one".into() });
    }
    let (mean_a_to_b, max_a_to_b) = one_way(a, b, samples, seed)?;
    let (mean_b_to_a, max_b_to_a) = one_way(b, a, samples, seed.wrapping_add(1))?;
    Ok(SurfaceDistance {
        chamfer: 0.5 * (mean_a_to_b + mean_b_to_a),
        hausdorff: max_a_to_b.max(max_b_to_a),
        mean_a_to_b,
        mean_b_to_a,
        max_a_to_b,
        max_b_to_a,
    })
}

/// The mean distance from each of `from` to its nearest point in `to` (m; 0 for no points).
pub fn mean_nearest_distance(from: &[Point3<f64>], to: &KdTree) -> f64 {
    from.iter().map(|p| to.nearest(p).distance_squared.max(0.0).sqrt()).sum::<f64>() / from.len().max(1) as f64
}

/// The symmetric mean nearest-neighbour distance of two non-empty point sets (m): the mean of the two directions'
/// [`mean_nearest_distance`], the Chamfer distance measured point to point. Fails on an empty or non-finite set.
pub fn symmetric_mean_distance(a: &[Point3<f64>], b: &[Point3<f64>]) -> Result<f64> {
    let ta = KdTree::new(a)?;
    let tb = KdTree::new(b)?;
    Ok(0.5 * (mean_nearest_distance(a, &tb) + mean_nearest_distance(b, &ta)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reconstruction::sphere_mesh;
    use nalgebra::{Isometry3, Translation3, Vector3};

    #[test]
    fn symmetric_distance_sees_both_directions() {
        let a: Vec<Point3<f64>> = (0..11).map(|i| Point3::new(i as f64 * 0.1, 0.0, 0.0)).collect();
        // b covers only a's first half: a → b is large for the far half, b → a is zero.
        let b: Vec<Point3<f64>> = a[..6].to_vec();
        let d = symmetric_mean_distance(&a, &b).unwrap();
        // a → b: distances 0 ×6, 0.1, 0.2, 0.3, 0.4, 0.5 → 1.5 / 11; b → a: 0.
        assert!((d - 0.5 * 1.5 / 11.0).abs() < 1e-12, "{d}");
        assert!(symmetric_mean_distance(&a, &[]).is_err());
    }

    #[test]
    fn a_mesh_is_at_zero_distance_from_itself() {
        let s = sphere_mesh(0.05, 3).unwrap();
        let d = surface_distance(&s, &s, 2000, 1).unwrap();
        assert!(d.chamfer < 1e-12 && d.hausdorff < 1e-12, "{d:?}");
    }

    #[test]
    fn a_plate_shifted_along_its_normal_is_at_the_shift() {
        let v = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(0.1, 0.0, 0.0),
            Point3::new(0.1, 0.1, 0.0),
            Point3::new(0.0, 0.1, 0.0),
        ];
        let plate = TriangleMesh::new(v, vec![[0, 1, 2], [0, 2, 3]]).unwrap();
        let shifted = plate.transformed(&Isometry3::from(Translation3::new(0.0, 0.0, 0.003))).unwrap();
        let d = surface_distance(&plate, &shifted, 1000, 2).unwrap();
        assert!((d.chamfer - 0.003).abs() < 1e-12 && (d.hausdorff - 0.003).abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn a_shifted_sphere_has_hausdorff_the_shift_and_chamfer_half_of_it() {
        // a point r·u of the moved sphere lies |‖r·u + s‖ − r| ≈ s |u·ŝ| from the sphere: mean s/2, max s
        let r = 0.05;
        let s = sphere_mesh(r, 5).unwrap();
        let shift = 0.002;
        let moved = s.transformed(&Isometry3::from(Translation3::from(Vector3::new(shift, 0.0, 0.0)))).unwrap();
        let d = surface_distance(&s, &moved, 20000, 3).unwrap();
        assert!((d.hausdorff - shift).abs() < 0.03 * shift, "hausdorff {}", d.hausdorff);
        assert!((d.chamfer - shift / 2.0).abs() < 0.03 * shift, "chamfer {}", d.chamfer);
    }
}
