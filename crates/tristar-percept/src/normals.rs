//! Normal and covariance estimation: k nearest neighbours, PCA, and consistent orientation.
//!
//! The normal of a point is the eigenvector of the smallest eigenvalue of its neighbourhood covariance, found in
//! closed form (trigonometric eigenvalues, eigenvector from row cross products; nalgebra's iterative solver only as
//! a fallback for near-degenerate neighbourhoods). Each point is independent, so the result is the same for any
//! number of rayon threads.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};
use rayon::prelude::*;

use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::kdtree::{KdTree, map_ordered};

/// How estimated normals are signed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalOrientation {
    /// Whatever sign PCA gives (fine for point-to-plane ICP and GICP, which ignore the sign).
    Unoriented,
    /// Every normal points towards this viewpoint (a sensor origin, say).
    TowardsViewpoint(Point3<f64>),
    /// Every normal points away from the cloud's centroid (good for convex-ish closed objects).
    AwayFromCentroid,
    /// Signs made consistent along a minimum spanning tree of the k-NN graph (Hoppe et al. 1992), the tree rooted
    /// at the highest point whose normal is turned to +z. Works on closed surfaces of any shape.
    Consistent,
}

/// The unit eigenvector of the smallest eigenvalue of a symmetric 3x3 matrix, and the eigenvalues sorted
/// ascending. Closed form with a robust fallback.
pub fn smallest_eigenvector(c: &Matrix3<f64>) -> (Vector3<f64>, [f64; 3]) {
    let m = c.amax();
    if m.is_nan() || m <= 0.0 || !m.is_finite() {
        return (Vector3::z(), [0.0; 3]);
    }
    let a = c / m;
    let q = a.trace() / 3.0;
    let b = a - Matrix3::identity() * q;
    let p2 = (b[(0, 0)] * b[(0, 0)]
        + b[(1, 1)] * b[(1, 1)]
        + b[(2, 2)] * b[(2, 2)]
        + 2.0 * (b[(0, 1)] * b[(0, 1)] + b[(0, 2)] * b[(0, 2)] + b[(1, 2)] * b[(1, 2)]))
        / 6.0;
    let p = p2.sqrt();
    if p < 1e-12 {
        return (Vector3::z(), [q * m; 3]);
    }
    let r = ((b / p).determinant() / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e1 = q + 2.0 * p * phi.cos();
    let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    let e2 = 3.0 * q - e1 - e3;
    let s = a - Matrix3::identity() * e3;
    let r0 = Vector3::new(s[(0, 0)], s[(0, 1)], s[(0, 2)]);
    let r1 = Vector3::new(s[(1, 0)], s[(1, 1)], s[(1, 2)]);
    let r2 = Vector3::new(s[(2, 0)], s[(2, 1)], s[(2, 2)]);
    let c01 = r0.cross(&r1);
    let c02 = r0.cross(&r2);
    let c12 = r1.cross(&r2);
    let (n01, n02, n12) = (c01.norm_squared(), c02.norm_squared(), c12.norm_squared());
    let (best, nb) = if n01 >= n02 && n01 >= n12 {
        (c01, n01)
    } else if n02 >= n12 {
        (c02, n02)
    } else {
        (c12, n12)
    };
    let evals = [e3 * m, e2 * m, e1 * m];
    // The cross product is reliable when the two larger eigenvalues are well separated from the smallest.
    if nb > 1e-10 * (e2 - e3).max(0.0).powi(2).max(1e-30) && (e2 - e3) > 1e-9 {
        return (best / nb.sqrt(), evals);
    }
    let eig = SymmetricEigen::new(a);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let v = eig.eigenvectors.column(idx[0]).into_owned();
    (v.try_normalize(0.0).unwrap_or_else(Vector3::z), evals)
}

/// Per-chunk scratch of the k-NN step: the neighbour indices, the radius query's candidates, and the radius
/// carried from one point to the next (points are visited in Morton order, so neighbourhoods change slowly).
#[derive(Default)]
struct KnnScratch {
    out: Vec<u32>,
    cand: Vec<(f64, u32)>,
    hint: f64,
}

impl KnnScratch {
    /// The slots of the `k` nearest neighbours of `q` into `self.out` (exact; see
    /// [`KdTree::knn_slots_by_radius`]).
    #[inline]
    fn knn(&mut self, tree: &KdTree, q: &Point3<f64>, k: usize) {
        tree.knn_slots_by_radius(q, k, &mut self.hint, &mut self.cand, &mut self.out);
    }
}

/// Covariance (divided by n, about the mean) of the tree points in `slots`.
#[inline]
fn neighbourhood_covariance(tree: &KdTree, slots: &[u32]) -> Matrix3<f64> {
    let n = slots.len() as f64;
    let mut s = Vector3::zeros();
    for &i in slots {
        s += tree.slot_point(i).coords;
    }
    let mean = s / n;
    let (mut xx, mut xy, mut xz, mut yy, mut yz, mut zz) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &i in slots {
        let d = tree.slot_point(i).coords - mean;
        xx += d.x * d.x;
        xy += d.x * d.y;
        xz += d.x * d.z;
        yy += d.y * d.y;
        yz += d.y * d.z;
        zz += d.z * d.z;
    }
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) / n
}

fn check_k(k: usize, n: usize) -> Result<()> {
    if k < 3 {
        return Err(PerceptError::InvalidParameter { name: "k", message: format!("need k >= 3, got {k}") });
    }
    if n < 3 {
        return Err(PerceptError::TooFewPoints { what: "normal estimation", needed: 3, got: n });
    }
    Ok(())
}

/// Unit normals of every point from its `k` nearest neighbours (itself included), signed by `orientation`.
pub fn estimate_normals(cloud: &PointCloud, k: usize, orientation: NormalOrientation) -> Result<Vec<Vector3<f64>>> {
    check_k(k, cloud.len())?;
    let tree = KdTree::new(cloud.points())?;
    let pts = cloud.points();
    // Visit the points in the tree's (Morton) slot order: no second sort, and neighbourhoods change slowly.
    let mut normals: Vec<Vector3<f64>> = map_ordered(tree.slot_order(), KnnScratch::default, |st, i| {
        st.knn(&tree, &pts[i], k);
        smallest_eigenvector(&neighbourhood_covariance(&tree, &st.out)).0
    });
    orient_normals(pts, &mut normals, orientation, Some(&tree), k)?;
    Ok(normals)
}

/// The cloud with normals estimated by [`estimate_normals`].
pub fn with_estimated_normals(cloud: &PointCloud, k: usize, orientation: NormalOrientation) -> Result<PointCloud> {
    let n = estimate_normals(cloud, k, orientation)?;
    let mut c = cloud.clone();
    c.set_normals(n)?;
    Ok(c)
}

/// GICP's plane-regularised covariance for a surface point with unit normal `n`: eigenvalues (ε, 1, 1), the ε
/// along the normal, i.e. `I - (1 - ε) n nᵀ` (the regularisation of Segal et al., Open3D and small_gicp).
#[inline]
pub fn plane_covariance(n: &Vector3<f64>, epsilon: f64) -> Matrix3<f64> {
    Matrix3::identity() - n * n.transpose() * (1.0 - epsilon)
}

/// The cloud with unoriented normals and plane-regularised covariances (ε = `epsilon`, 1e-3 is the usual value)
/// from `k` nearest neighbours, in one pass: what small_gicp's `estimate_normals_covariances` computes.
pub fn estimate_normals_covariances(cloud: &PointCloud, k: usize, epsilon: f64) -> Result<PointCloud> {
    check_k(k, cloud.len())?;
    let tree = KdTree::new(cloud.points())?;
    let pts = cloud.points();
    let nc: Vec<(Vector3<f64>, Matrix3<f64>)> = map_ordered(tree.slot_order(), KnnScratch::default, |st, i| {
        st.knn(&tree, &pts[i], k);
        let n = smallest_eigenvector(&neighbourhood_covariance(&tree, &st.out)).0;
        (n, plane_covariance(&n, epsilon))
    });
    let (normals, covs): (Vec<_>, Vec<_>) = nc.into_iter().unzip();
    Ok(PointCloud::from_parts_unchecked(pts.to_vec(), Some(normals), Some(covs)))
}

/// The cloud with plane-regularised covariances built from its existing normals (no neighbour search).
pub fn covariances_from_normals(cloud: &PointCloud, epsilon: f64) -> Result<PointCloud> {
    let normals = cloud.normals().ok_or(PerceptError::MissingAttribute { cloud: "input", what: "normals" })?;
    let covs = normals.iter().map(|n| plane_covariance(n, epsilon)).collect();
    let mut c = cloud.clone();
    c.set_covariances(covs)?;
    Ok(c)
}

/// Re-signs `normals` (one per point) in place.
pub fn orient_normals(
    points: &[Point3<f64>],
    normals: &mut [Vector3<f64>],
    orientation: NormalOrientation,
    tree: Option<&KdTree>,
    k: usize,
) -> Result<()> {
    match orientation {
        NormalOrientation::Unoriented => {}
        NormalOrientation::TowardsViewpoint(v) => {
            for (p, n) in points.iter().zip(normals.iter_mut()) {
                if n.dot(&(v - p)) < 0.0 {
                    *n = -*n;
                }
            }
        }
        NormalOrientation::AwayFromCentroid => {
            let c = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len().max(1) as f64;
            for (p, n) in points.iter().zip(normals.iter_mut()) {
                if n.dot(&(p.coords - c)) < 0.0 {
                    *n = -*n;
                }
            }
        }
        NormalOrientation::Consistent => {
            let owned;
            let tree = match tree {
                Some(t) => t,
                None => {
                    owned = KdTree::new(points)?;
                    &owned
                }
            };
            orient_mst(points, normals, tree, k.max(3));
        }
    }
    Ok(())
}

#[derive(PartialEq)]
struct Edge {
    w: f64,
    to: usize,
    from: usize,
}
impl Eq for Edge {}
impl Ord for Edge {
    fn cmp(&self, o: &Self) -> Ordering {
        // min-heap on weight, ties broken by indices for determinism
        o.w.total_cmp(&self.w).then_with(|| o.to.cmp(&self.to)).then_with(|| o.from.cmp(&self.from))
    }
}
impl PartialOrd for Edge {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

fn orient_mst(points: &[Point3<f64>], normals: &mut [Vector3<f64>], tree: &KdTree, k: usize) {
    let n = points.len();
    let nbrs: Vec<Vec<usize>> =
        points.par_iter().map(|p| tree.knn(p, k + 1).into_iter().map(|x| x.index).collect()).collect();
    // Symmetric adjacency so that the graph is as connected as possible.
    let mut adj: Vec<Vec<usize>> = nbrs.clone();
    for (i, ns) in nbrs.iter().enumerate() {
        for &j in ns {
            if j != i && !nbrs[j].contains(&i) {
                adj[j].push(i);
            }
        }
    }
    let mut visited = vec![false; n];
    // Handle every connected component, each rooted at its highest point.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| points[b].z.total_cmp(&points[a].z).then(a.cmp(&b)));
    for &root in &order {
        if visited[root] {
            continue;
        }
        if normals[root].z < 0.0 {
            normals[root] = -normals[root];
        }
        visited[root] = true;
        let mut heap = BinaryHeap::new();
        let push = |heap: &mut BinaryHeap<Edge>, i: usize, normals: &[Vector3<f64>], visited: &[bool]| {
            for &j in &adj[i] {
                if !visited[j] {
                    heap.push(Edge { w: 1.0 - normals[i].dot(&normals[j]).abs(), to: j, from: i });
                }
            }
        };
        push(&mut heap, root, normals, &visited);
        while let Some(Edge { to, from, .. }) = heap.pop() {
            if visited[to] {
                continue;
            }
            visited[to] = true;
            if normals[from].dot(&normals[to]) < 0.0 {
                normals[to] = -normals[to];
            }
            push(&mut heap, to, normals, &visited);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::sample_uniform;
    use crate::shapes::box_mesh;
    use approx::assert_relative_eq;

    #[test]
    fn eigenvector_of_diagonal_and_rotated() {
        let (v, e) = smallest_eigenvector(&Matrix3::from_diagonal(&Vector3::new(3.0, 0.1, 2.0)));
        assert_relative_eq!(v.y.abs(), 1.0, epsilon = 1e-12);
        assert_relative_eq!(e[0], 0.1, epsilon = 1e-12);
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1).into_inner();
        let c = r * Matrix3::from_diagonal(&Vector3::new(1.0, 1e-7, 0.5)) * r.transpose();
        let (v, _) = smallest_eigenvector(&c);
        assert_relative_eq!(v.dot(&r.column(1)).abs(), 1.0, epsilon = 1e-9);
        // degenerate: two equal small eigenvalues still returns a unit eigenvector of the smallest
        let c = r * Matrix3::from_diagonal(&Vector3::new(1.0, 1e-3, 1e-3)) * r.transpose();
        let (v, _) = smallest_eigenvector(&c);
        assert_relative_eq!(v.norm(), 1.0, epsilon = 1e-12);
        assert!((c * v).norm() < 2e-3);
    }

    #[test]
    fn box_normals_are_face_normals_and_consistently_outward() {
        let m = box_mesh(&Vector3::new(0.2, 0.3, 0.4)).unwrap();
        let c = sample_uniform(&m, 4000, 7).unwrap();
        let truth = c.normals().unwrap().to_vec();
        let est = estimate_normals(&c, 12, NormalOrientation::Consistent).unwrap();
        let mut agree = 0;
        let mut aligned = 0;
        for (p, (e, t)) in c.points().iter().zip(est.iter().zip(&truth)) {
            // skip points near edges where the neighbourhood spans two faces
            let h = Vector3::new(0.1, 0.15, 0.2);
            let near_edge = (0..3).filter(|&a| (p[a].abs() - h[a]).abs() < 0.02).count() > 1;
            if near_edge {
                continue;
            }
            if e.dot(t).abs() > 0.99 {
                aligned += 1;
            }
            if e.dot(t) > 0.0 {
                agree += 1;
            }
        }
        let total = c.points().len();
        assert!(aligned as f64 > 0.7 * total as f64, "aligned {aligned}/{total}");
        // orientation: (almost) all outward, or all inward — Consistent roots at the top face turned to +z
        assert!(agree as f64 > 0.98 * aligned as f64, "agree {agree}/{aligned}");
    }

    #[test]
    fn viewpoint_orientation() {
        let pts: Vec<Point3<f64>> =
            (0..100).map(|i| Point3::new((i % 10) as f64 * 0.01, (i / 10) as f64 * 0.01, 0.0)).collect();
        let c = PointCloud::new(pts).unwrap();
        let n = estimate_normals(&c, 8, NormalOrientation::TowardsViewpoint(Point3::new(0.0, 0.0, -1.0))).unwrap();
        assert!(n.iter().all(|v| v.z < -0.999));
    }

    #[test]
    fn covariances_are_plane_regularised() {
        let n = Vector3::new(0.0, 0.6, 0.8);
        let c = plane_covariance(&n, 1e-3);
        assert_relative_eq!(c * n, n * 1e-3, epsilon = 1e-12);
        let t = Vector3::new(1.0, 0.0, 0.0);
        assert_relative_eq!(c * t, t, epsilon = 1e-12);
    }

    #[test]
    fn bad_k_and_tiny_clouds() {
        let c = PointCloud::new(vec![Point3::origin(); 2]).unwrap();
        assert!(matches!(
            estimate_normals(&c, 10, NormalOrientation::Unoriented),
            Err(PerceptError::TooFewPoints { .. })
        ));
        let c = PointCloud::new(vec![Point3::origin(); 20]).unwrap();
        assert!(matches!(
            estimate_normals(&c, 2, NormalOrientation::Unoriented),
            Err(PerceptError::InvalidParameter { .. })
        ));
    }
}
