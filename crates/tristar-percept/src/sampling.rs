//! Surface sampling of meshes: uniform (area-weighted) and Poisson-disk (sample elimination), seeded.

use std::collections::BinaryHeap;

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::kdtree::KdTree;
use crate::mesh::TriangleMesh;

/// At most `n` of `points` at an even stride (the `i`-th of `n` is point `i · len / n`); all of them when there are
/// no more than `n`.
pub fn stride_subset(points: &[Point3<f64>], n: usize) -> Vec<Point3<f64>> {
    if points.len() <= n {
        return points.to_vec();
    }
    (0..n).map(|i| points[i * points.len() / n]).collect()
}

/// The second of two disjoint even subsets of `n` points (the first is [`stride_subset`]'s, for `n` at most half
/// the points): the points half a stride further on. At most half the points, at least one; `points` must not be
/// empty.
pub fn offset_subset(points: &[Point3<f64>], n: usize) -> Vec<Point3<f64>> {
    let n = n.min(points.len() / 2).max(1);
    (0..n).map(|i| points[((2 * i + 1) * points.len() / (2 * n)).min(points.len() - 1)]).collect()
}

/// `n` points uniformly distributed over the surface (each face chosen with probability proportional to its area,
/// then a uniform point in it), with the face normals. Same `seed`, same points.
pub fn sample_uniform(mesh: &TriangleMesh, n: usize, seed: u64) -> Result<PointCloud> {
    if n == 0 {
        return Err(PerceptError::InvalidParameter { name: "n", message: "need at least one sample".into() });
    }
    let mut cum = Vec::with_capacity(mesh.faces().len());
    let mut total = 0.0;
    for i in 0..mesh.faces().len() {
        total += mesh.face_area(i);
        cum.push(total);
    }
    if total.is_nan() || total <= 0.0 {
        return Err(PerceptError::ZeroArea { faces: mesh.faces().len() });
    }
    let normals_f: Vec<Vector3<f64>> = (0..mesh.faces().len()).map(|i| mesh.face_normal(i)).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pts = Vec::with_capacity(n);
    let mut nrm = Vec::with_capacity(n);
    for _ in 0..n {
        let u: f64 = rng.random::<f64>() * total;
        let f = cum.partition_point(|&c| c <= u).min(cum.len() - 1);
        let [a, b, c] = mesh.triangle(f);
        let (r1, r2): (f64, f64) = (rng.random(), rng.random());
        let s = r1.sqrt();
        let p = a.coords * (1.0 - s) + b.coords * (s * (1.0 - r2)) + c.coords * (s * r2);
        pts.push(Point3::from(p));
        nrm.push(normals_f[f]);
    }
    Ok(PointCloud::from_parts_unchecked(pts, Some(nrm), None))
}

#[derive(PartialEq)]
struct Cand {
    w: f64,
    i: usize,
    stamp: u32,
}
impl Eq for Cand {}
impl Ord for Cand {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.w.total_cmp(&o.w).then_with(|| o.i.cmp(&self.i))
    }
}
impl PartialOrd for Cand {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

/// `n` points over the surface with blue-noise (Poisson-disk-like) spacing, by weighted sample elimination
/// (Yuksel 2015) from `5n` uniform candidates: the candidate most crowded by its neighbours within `2 r_max` is
/// removed until `n` remain. `r_max = sqrt(A / (2 √3 n))` for surface area `A`. Same `seed`, same points.
pub fn sample_poisson_disk(mesh: &TriangleMesh, n: usize, seed: u64) -> Result<PointCloud> {
    let cand = sample_uniform(mesh, n.saturating_mul(5), seed)?;
    let r_max = (mesh.area() / (2.0 * 3f64.sqrt() * n as f64)).sqrt();
    let keep = eliminate(cand.points(), n, r_max)?;
    cand.select(&keep)
}

/// `n` of the cloud's points with blue-noise spacing, by the same weighted sample elimination as
/// [`sample_poisson_disk`] (MeshLab's Poisson-disk sampling of a point cloud, which the paper's post-processing
/// starts with). The surface area that sets `r_max` is estimated from the cloud's density: a point's 6 nearest
/// neighbours lie within `r6`, so the local density is about `6 / (π r6²)` and the area `Σ π r6² / 6`.
/// Attributes (normals, covariances) are kept. A cloud of `n` points or fewer comes back whole. Deterministic.
pub fn sample_poisson_disk_cloud(cloud: &PointCloud, n: usize) -> Result<PointCloud> {
    if n == 0 {
        return Err(PerceptError::InvalidParameter { name: "n", message: "need at least one sample".into() });
    }
    if cloud.len() <= n {
        return Ok(cloud.clone());
    }
    let tree = KdTree::new(cloud.points())?;
    let area: f64 = cloud
        .points()
        .iter()
        .map(|p| {
            let r6 = tree.knn(p, 7).last().map_or(0.0, |x| x.distance_squared);
            std::f64::consts::PI * r6 / 6.0
        })
        .sum();
    let r_max = (area / (2.0 * 3f64.sqrt() * n as f64)).sqrt();
    if r_max.is_nan() || r_max <= 0.0 {
        return Err(PerceptError::InvalidParameter { name: "cloud", message: "all points coincide".into() });
    }
    let keep = eliminate(cloud.points(), n, r_max)?;
    cloud.select(&keep)
}

/// Yuksel's weighted sample elimination: the indices (ascending) of the `n` points left after removing, one by
/// one, the point most crowded by its neighbours within `2 r_max` (weights `(1 - d / 2r_max)^8`).
fn eliminate(pts: &[Point3<f64>], n: usize, r_max: f64) -> Result<Vec<usize>> {
    let rr = 2.0 * r_max;
    let tree = KdTree::new(pts)?;
    let m = pts.len();
    let mut nbrs: Vec<Vec<(usize, f64)>> = Vec::with_capacity(m);
    let mut w = vec![0.0; m];
    for (i, p) in pts.iter().enumerate() {
        let list: Vec<(usize, f64)> = tree
            .within(p, rr)
            .into_iter()
            .filter(|x| x.index != i)
            .map(|x| (x.index, (1.0 - x.distance_squared.sqrt() / rr).powi(8)))
            .collect();
        w[i] = list.iter().map(|x| x.1).sum();
        nbrs.push(list);
    }
    let mut alive = vec![true; m];
    let mut stamp = vec![0u32; m];
    let mut heap: BinaryHeap<Cand> = (0..m).map(|i| Cand { w: w[i], i, stamp: 0 }).collect();
    let mut left = m;
    while left > n {
        let Some(c) = heap.pop() else { break };
        if !alive[c.i] || c.stamp != stamp[c.i] {
            continue;
        }
        alive[c.i] = false;
        left -= 1;
        for &(j, wij) in &nbrs[c.i] {
            if alive[j] {
                w[j] -= wij;
                stamp[j] += 1;
                heap.push(Cand { w: w[j], i: j, stamp: stamp[j] });
            }
        }
    }
    Ok((0..m).filter(|&i| alive[i]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::box_mesh;

    #[test]
    fn uniform_samples_lie_on_surface_and_are_seeded() {
        let m = box_mesh(&Vector3::new(0.1, 0.2, 0.3)).unwrap();
        let a = sample_uniform(&m, 500, 3).unwrap();
        let b = sample_uniform(&m, 500, 3).unwrap();
        let c = sample_uniform(&m, 500, 4).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        for p in a.points() {
            assert!(m.closest_point(p).distance < 1e-12);
        }
        // area weighting: the two largest faces (0.2 x 0.3, area 0.06 of 0.22) get ~27% of the samples
        let on_x = a.points().iter().filter(|p| (p.x.abs() - 0.05).abs() < 1e-12).count() as f64 / 500.0;
        assert!((on_x - 0.06 * 2.0 / 0.22).abs() < 0.06, "{on_x}");
    }

    #[test]
    fn poisson_disk_is_more_evenly_spaced_than_uniform() {
        let m = box_mesh(&Vector3::new(0.1, 0.1, 0.1)).unwrap();
        let n = 600;
        let pd = sample_poisson_disk(&m, n, 9).unwrap();
        let un = sample_uniform(&m, n, 9).unwrap();
        assert_eq!(pd.len(), n);
        let min_nn = |c: &PointCloud| {
            let t = KdTree::new(c.points()).unwrap();
            c.points().iter().map(|p| t.knn(p, 2)[1].distance_squared.sqrt()).fold(f64::INFINITY, f64::min)
        };
        assert!(min_nn(&pd) > 3.0 * min_nn(&un), "{} vs {}", min_nn(&pd), min_nn(&un));
    }

    #[test]
    fn poisson_disk_of_a_cloud_thins_evenly() {
        let m = box_mesh(&Vector3::new(0.1, 0.1, 0.1)).unwrap();
        let dense = sample_uniform(&m, 6000, 2).unwrap();
        let pd = sample_poisson_disk_cloud(&dense, 600).unwrap();
        assert_eq!(pd.len(), 600);
        assert!(pd.normals().is_some());
        let un = sample_uniform(&m, 600, 9).unwrap();
        let min_nn = |c: &PointCloud| {
            let t = KdTree::new(c.points()).unwrap();
            c.points().iter().map(|p| t.knn(p, 2)[1].distance_squared.sqrt()).fold(f64::INFINITY, f64::min)
        };
        assert!(min_nn(&pd) > 3.0 * min_nn(&un), "{} vs {}", min_nn(&pd), min_nn(&un));
        assert_eq!(sample_poisson_disk_cloud(&pd, 1000).unwrap(), pd);
    }
}
