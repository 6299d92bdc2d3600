//! Nearest-neighbour search: a thin, typed layer over kiddo 6's `ImmutableKdTree`.
//!
//! Distances are reported squared (as kiddo computes them) *and* the radius arguments are plain metres: the
//! squaring is done here, once. Batched queries run in parallel with rayon; each query is independent, so the
//! results do not depend on the thread count.

use std::num::NonZeroUsize;

use kiddo::SquaredEuclidean;

/// The kiddo layout: immutable tree, Eytzinger stems, flat leaves of 32 points (a little faster than kiddo's default
/// `ImmutableKdTree` arena leaves for 1-NN on surface clouds of 5k–200k points; 8 and 16 measured the same).
type Tree =
    kiddo::KdTree<f64, u32, kiddo::stem_strategies::Eytzinger, kiddo::leaf_strategies::FlatVec<f64, u32, 3, 32>, 3, 32>;
use nalgebra::Point3;
use rayon::prelude::*;

use crate::error::{PerceptError, Result};

/// A spatially coherent visiting order of `points` (Morton / Z-order on a 21-bit grid per axis over the bounding
/// box; ties by index). Queries issued in this order hit the same tree nodes one after another, which keeps them in
/// cache. Deterministic.
pub fn morton_order(points: &[Point3<f64>]) -> Vec<u32> {
    if points.is_empty() {
        return Vec::new();
    }
    let mut lo = points[0];
    let mut hi = points[0];
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let scale: Vec<f64> = (0..3).map(|a| if hi[a] > lo[a] { 2097151.0 / (hi[a] - lo[a]) } else { 0.0 }).collect();
    let spread = |mut x: u64| {
        x &= 0x1f_ffff;
        x = (x | x << 32) & 0x1f00000000ffff;
        x = (x | x << 16) & 0x1f0000ff0000ff;
        x = (x | x << 8) & 0x100f00f00f00f00f;
        x = (x | x << 4) & 0x10c30c30c30c30c3;
        x = (x | x << 2) & 0x1249249249249249;
        x
    };
    let mut keyed: Vec<(u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let c = |a: usize| (((p[a] - lo[a]) * scale[a]) as u64).min(0x1f_ffff);
            (spread(c(0)) | spread(c(1)) << 1 | spread(c(2)) << 2, i as u32)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|k| k.1).collect()
}

/// `f(state, i)` for every point index, evaluated in Morton order of `points` in parallel chunks (one `init()`
/// state per chunk), results returned in the original order. The order is fixed, so the results do not depend on
/// the thread count.
pub(crate) fn map_morton<T, S, I, F>(points: &[Point3<f64>], init: I, f: F) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize) -> T + Sync,
{
    let order = morton_order(points);
    let parts: Vec<Vec<T>> = order
        .par_chunks(512)
        .map(|ids| {
            let mut st = init();
            ids.iter().map(|&i| f(&mut st, i as usize)).collect()
        })
        .collect();
    let mut out: Vec<Option<T>> = (0..points.len()).map(|_| None).collect();
    for (ids, part) in order.chunks(512).zip(parts) {
        for (&i, v) in ids.iter().zip(part) {
            out[i as usize] = Some(v);
        }
    }
    out.into_iter().map(|v| v.expect("the Morton order is a permutation")).collect()
}

/// One neighbour found by a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbor {
    /// Index of the point in the cloud the tree was built on.
    pub index: usize,
    /// Squared Euclidean distance to the query, m².
    pub distance_squared: f64,
}

/// A static 3-D k-d tree over a point set.
pub struct KdTree {
    tree: Tree,
    len: usize,
    points: Vec<[f64; 3]>,
}

impl std::fmt::Debug for KdTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KdTree").field("len", &self.len).finish()
    }
}

#[inline]
fn arr(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

#[inline]
fn nb(item: u32, d: f64) -> Neighbor {
    Neighbor { index: item as usize, distance_squared: d }
}

impl KdTree {
    /// Builds the tree. Fails on an empty or non-finite point set.
    pub fn new(points: &[Point3<f64>]) -> Result<Self> {
        crate::cloud::check_finite_points("point", points)?;
        let rows: Vec<[f64; 3]> = points.iter().map(arr).collect();
        Self::build(rows)
    }

    /// Builds the tree from `[x, y, z]` rows (checked for finiteness).
    pub fn from_rows(rows: &[[f64; 3]]) -> Result<Self> {
        Self::build(rows.to_vec())
    }

    fn build(rows: Vec<[f64; 3]>) -> Result<Self> {
        if rows.is_empty() {
            return Err(PerceptError::Empty { what: "k-d tree input" });
        }
        if let Some(index) = rows.iter().position(|r| r.iter().any(|v| !v.is_finite())) {
            return Err(PerceptError::NonFinite { what: "point", index });
        }
        if rows.len() > u32::MAX as usize {
            return Err(PerceptError::InvalidParameter {
                name: "points",
                message: format!("{} points exceed the k-d tree's u32 index", rows.len()),
            });
        }
        let tree = Tree::new_from_slice(&rows)
            .map_err(|e| PerceptError::InvalidParameter { name: "points", message: format!("k-d tree: {e:?}") })?;
        Ok(Self { tree, len: rows.len(), points: rows })
    }

    /// Number of points in the tree.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: an empty tree cannot be built.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The nearest point (exact, unbounded).
    #[inline]
    pub fn nearest(&self, q: &Point3<f64>) -> Neighbor {
        let r = self.tree.query(&arr(q)).nearest_one::<SquaredEuclidean<f64>>().execute();
        nb(r.item, r.distance)
    }

    /// The nearest point within `radius` metres, or `None`. The bound prunes the search itself, so far queries
    /// cost little (this is what ICP's correspondence bound uses).
    #[inline]
    pub fn nearest_within(&self, q: &Point3<f64>, radius: f64) -> Option<Neighbor> {
        self.nearest_within_sq(&arr(q), radius * radius)
    }

    #[inline]
    pub(crate) fn nearest_within_sq(&self, q: &[f64; 3], radius_sq: f64) -> Option<Neighbor> {
        let r = self
            .tree
            .query(q)
            .nearest_n::<SquaredEuclidean<f64>>(NonZeroUsize::MIN)
            .within(radius_sq)
            .unsorted()
            .execute();
        r.first().map(|x| nb(x.item, x.distance))
    }

    /// The `k` nearest points, nearest first (fewer when the tree holds fewer than `k`).
    pub fn knn(&self, q: &Point3<f64>, k: usize) -> Vec<Neighbor> {
        let Some(k) = NonZeroUsize::new(k) else { return Vec::new() };
        self.tree
            .query(&arr(q))
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .execute()
            .into_iter()
            .map(|x| nb(x.item, x.distance))
            .collect()
    }

    /// The `k` nearest points in no particular order, appended to `out` (cleared first). Faster than [`Self::knn`]
    /// when order does not matter (normals, covariances).
    pub fn knn_unsorted_into(&self, q: &Point3<f64>, k: usize, out: &mut Vec<usize>) {
        out.clear();
        let Some(k) = NonZeroUsize::new(k) else { return };
        let r = self.tree.query(&arr(q)).nearest_n::<SquaredEuclidean<f64>>(k).unsorted().execute();
        out.extend(r.iter().map(|x| x.item as usize));
    }

    /// The `k` nearest points within `radius`, nearest first.
    pub fn knn_within(&self, q: &Point3<f64>, k: usize, radius: f64) -> Vec<Neighbor> {
        let Some(k) = NonZeroUsize::new(k) else { return Vec::new() };
        self.tree
            .query(&arr(q))
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .within(radius * radius)
            .execute()
            .into_iter()
            .map(|x| nb(x.item, x.distance))
            .collect()
    }

    /// Every point within `radius` metres (inclusive), nearest first.
    pub fn within(&self, q: &Point3<f64>, radius: f64) -> Vec<Neighbor> {
        self.tree
            .query(&arr(q))
            .within::<SquaredEuclidean<f64>>(radius * radius)
            .execute()
            .into_iter()
            .map(|x| nb(x.item, x.distance))
            .collect()
    }

    /// Every point within `radius` metres, in traversal order, appended to `out` (cleared first).
    pub fn within_unsorted_into(&self, q: &Point3<f64>, radius: f64, out: &mut Vec<usize>) {
        out.clear();
        self.tree
            .query(&arr(q))
            .within::<SquaredEuclidean<f64>>(radius * radius)
            .unsorted()
            .visit(|x| out.push(x.item as usize));
    }

    /// [`Self::nearest`] for every query, in parallel; queries are visited in Morton order (cache-friendly),
    /// results come back in the order of `queries`.
    pub fn nearest_batch(&self, queries: &[Point3<f64>]) -> Vec<Neighbor> {
        map_morton(queries, || (), |_, i| self.nearest(&queries[i]))
    }

    /// The point with tree index `i`.
    #[inline]
    pub fn point(&self, i: usize) -> Point3<f64> {
        let p = self.points[i];
        Point3::new(p[0], p[1], p[2])
    }

    /// [`Self::nearest_within`] for every query, in parallel.
    pub fn nearest_within_batch(&self, queries: &[Point3<f64>], radius: f64) -> Vec<Option<Neighbor>> {
        let r2 = radius * radius;
        queries.par_iter().with_min_len(256).map(|q| self.nearest_within_sq(&arr(q), r2)).collect()
    }

    /// [`Self::knn`] for every query, in parallel.
    pub fn knn_batch(&self, queries: &[Point3<f64>], k: usize) -> Vec<Vec<Neighbor>> {
        queries.par_iter().with_min_len(64).map(|q| self.knn(q, k)).collect()
    }

    /// [`Self::within`] for every query, in parallel.
    pub fn within_batch(&self, queries: &[Point3<f64>], radius: f64) -> Vec<Vec<Neighbor>> {
        queries.par_iter().with_min_len(64).map(|q| self.within(q, radius)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_points(n: usize, seed: u64) -> Vec<Point3<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n).map(|_| Point3::new(rng.random(), rng.random(), rng.random())).collect()
    }

    fn brute(points: &[Point3<f64>], q: &Point3<f64>) -> (usize, f64) {
        points.iter().enumerate().map(|(i, p)| (i, (p - q).norm_squared())).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap()
    }

    #[test]
    fn nearest_matches_brute_force() {
        let pts = random_points(2000, 1);
        let tree = KdTree::new(&pts).unwrap();
        for q in random_points(200, 2) {
            let (i, d) = brute(&pts, &q);
            let n = tree.nearest(&q);
            assert_eq!(n.index, i);
            assert!((n.distance_squared - d).abs() < 1e-15);
        }
    }

    #[test]
    fn bounded_nearest_respects_radius() {
        let pts = random_points(1000, 3);
        let tree = KdTree::new(&pts).unwrap();
        for q in random_points(100, 4) {
            let (i, d) = brute(&pts, &q);
            let r = 0.05;
            match tree.nearest_within(&q, r) {
                Some(n) => {
                    assert_eq!(n.index, i);
                    assert!(d <= r * r);
                }
                None => assert!(d > r * r),
            }
        }
    }

    #[test]
    fn knn_and_radius_match_brute_force() {
        let pts = random_points(500, 5);
        let tree = KdTree::new(&pts).unwrap();
        let q = Point3::new(0.5, 0.5, 0.5);
        let mut all: Vec<(usize, f64)> = pts.iter().enumerate().map(|(i, p)| (i, (p - q).norm_squared())).collect();
        all.sort_by(|a, b| a.1.total_cmp(&b.1));
        let knn = tree.knn(&q, 10);
        assert_eq!(knn.iter().map(|n| n.index).collect::<Vec<_>>(), all[..10].iter().map(|a| a.0).collect::<Vec<_>>());
        let within = tree.within(&q, 0.2);
        let expected = all.iter().filter(|a| a.1 <= 0.04).count();
        assert_eq!(within.len(), expected);
        let mut un = Vec::new();
        tree.within_unsorted_into(&q, 0.2, &mut un);
        assert_eq!(un.len(), expected);
        let batch = tree.knn_batch(&[q, q], 3);
        assert_eq!(batch[1][0].index, all[0].0);
    }

    #[test]
    fn empty_and_nan_are_errors() {
        assert!(matches!(KdTree::new(&[]), Err(PerceptError::Empty { .. })));
        assert!(matches!(
            KdTree::new(&[Point3::new(0.0, f64::INFINITY, 0.0)]),
            Err(PerceptError::NonFinite { index: 0, .. })
        ));
    }

    #[test]
    fn many_duplicate_points_build() {
        let pts = vec![Point3::new(1.0, 2.0, 3.0); 500];
        let tree = KdTree::new(&pts).unwrap();
        assert_eq!(tree.knn(&Point3::new(1.0, 2.0, 3.0), 40).len(), 40);
    }
}
