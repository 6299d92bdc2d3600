//! Nearest-neighbour search: a thin, typed layer over kiddo 6's immutable k-d tree.
//!
//! Distances are reported squared *and* the radius arguments are plain metres: the squaring is done here, once.
//! Batched queries run in parallel with rayon; each query is independent, so the results do not depend on the
//! thread count.
//!
//! Two layout choices make the search fast on surface clouds of 5k–200k points:
//! - the tree's points are stored in Morton order ("slots"), so the points and any per-point data that a query's
//!   answer leads to (normals, covariances: see the `slot_*` accessors used by registration) lie near the data of
//!   the previous query's answer in memory;
//! - kiddo searches an `f32` copy of the points, centred on their bounding box (so f32 precision applies to the
//!   cloud's extent, not to its distance from the origin), while every distance returned and every bound test is
//!   made in f64 on the original points. Results differ from an all-f64 search only when two candidates are within
//!   f32 rounding (~1e-7 of the extent) of each other.

use std::num::NonZeroUsize;

use kiddo::SquaredEuclidean;
use nalgebra::Point3;
use rayon::prelude::*;

use crate::error::{PerceptError, Result};

/// The kiddo layout: immutable tree, Eytzinger stems, flat leaves of [`LEAF`] points.
type Tree = kiddo::KdTree<
    f32,
    u32,
    kiddo::stem_strategies::Eytzinger,
    kiddo::leaf_strategies::FlatVec<f32, u32, 3, LEAF>,
    3,
    LEAF,
>;

/// Points per leaf. With AVX-512 (kiddo's `simd` and `leaf_view_chunked` features, which this crate turns on, and a
/// build for a CPU that has it: `RUSTFLAGS="-C target-cpu=native"` on such a CPU) kiddo scans a leaf 16 points per
/// instruction, and big leaves and a shallow tree win: measured 16 / 32 / 64 / 128 / 256 on the peers' clouds,
/// 128 is fastest at 5k and 50k (element-wise ICP at 5k: 11.2 / 11.2 / 9.4 / 7.0 / 7.9 ms). Without AVX-512 the
/// leaf scan is scalar and small leaves win (16; 128 is 15 % slower there).
#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
const LEAF: usize = 128;
/// Points per leaf (see the AVX-512 case): scalar leaf scans, measured 8 / 12 / 16 / 32, 12–16 best.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
const LEAF: usize = 16;

/// A spatially coherent visiting order of `points` (Morton / Z-order on a 1024-cell grid per axis over the
/// bounding box; ties by index). Queries issued in this order hit the same tree nodes one after another, which
/// keeps them in cache. Deterministic.
pub fn morton_order(points: &[Point3<f64>]) -> Vec<u32> {
    morton_order_rows(points.iter().map(arr), points.len())
}

/// Bits of the Morton grid per axis: 3 × 10 bits of key above the 32-bit index in one `u64`. A 1024-cell grid is
/// finer than the point spacing of the clouds this crate handles (0.3 mm cells on a 30 cm object), and locality,
/// not a total spatial order, is all the order is for.
const MORTON_BITS: u32 = 10;

/// [`morton_order`] of `n` rows: a stable LSD radix sort (8-bit digits) of `key << 32 | index`, so equal cells
/// keep their index order. Several times faster than a comparison sort of (key, index) pairs at 5k–200k points,
/// which mattered for building a tree per registration call.
fn morton_order_rows(rows: impl Iterator<Item = [f64; 3]> + Clone, n: usize) -> Vec<u32> {
    if n == 0 {
        return Vec::new();
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in rows.clone() {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let cells = ((1u64 << MORTON_BITS) - 1) as f64;
    let scale: [f64; 3] = std::array::from_fn(|a| if hi[a] > lo[a] { cells / (hi[a] - lo[a]) } else { 0.0 });
    // Spreads 10 bits to every third bit.
    let spread = |mut x: u64| {
        x &= 0x3ff;
        x = (x | x << 16) & 0x30000ff;
        x = (x | x << 8) & 0x300f00f;
        x = (x | x << 4) & 0x30c30c3;
        x = (x | x << 2) & 0x9249249;
        x
    };
    let max = (1u64 << MORTON_BITS) - 1;
    let mut keys: Vec<u64> = rows
        .enumerate()
        .map(|(i, p)| {
            let c = |a: usize| (((p[a] - lo[a]) * scale[a]) as u64).min(max);
            (spread(c(0)) | spread(c(1)) << 1 | spread(c(2)) << 2) << 32 | i as u64
        })
        .collect();
    let mut tmp = vec![0u64; n];
    for pass in 0..(3 * MORTON_BITS).div_ceil(8) {
        let shift = 32 + 8 * pass;
        let mut count = [0usize; 257];
        for &k in &keys {
            count[((k >> shift) & 0xff) as usize + 1] += 1;
        }
        if count[1..].contains(&n) {
            continue; // every key has the same digit: the pass would not move anything
        }
        for d in 0..256 {
            count[d + 1] += count[d];
        }
        for &k in &keys {
            let d = ((k >> shift) & 0xff) as usize;
            tmp[count[d]] = k;
            count[d] += 1;
        }
        std::mem::swap(&mut keys, &mut tmp);
    }
    keys.into_iter().map(|k| k as u32).collect()
}

/// `f(state, i)` for every index in `order` (a permutation), in parallel chunks of that order (one `init()` state
/// per chunk), results returned by index. The order is fixed, so the results do not depend on the thread count.
pub(crate) fn map_ordered<T, S, I, F>(order: &[u32], init: I, f: F) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize) -> T + Sync,
{
    let parts: Vec<Vec<T>> = order
        .par_chunks(512)
        .map(|ids| {
            let mut st = init();
            ids.iter().map(|&i| f(&mut st, i as usize)).collect()
        })
        .collect();
    let mut out: Vec<Option<T>> = (0..order.len()).map(|_| None).collect();
    for (ids, part) in order.chunks(512).zip(parts) {
        for (&i, v) in ids.iter().zip(part) {
            out[i as usize] = Some(v);
        }
    }
    out.into_iter().map(|v| v.expect("the order is a permutation")).collect()
}

/// `f(state, i)` for every point index, evaluated in Morton order of `points` (see [`map_ordered`]).
pub(crate) fn map_morton<T, S, I, F>(points: &[Point3<f64>], init: I, f: F) -> Vec<T>
where
    T: Send,
    I: Fn() -> S + Sync,
    F: Fn(&mut S, usize) -> T + Sync,
{
    map_ordered(&morton_order(points), init, f)
}

/// One neighbour found by a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbor {
    /// Index of the point in the cloud the tree was built on.
    pub index: usize,
    /// Squared Euclidean distance to the query, m² (computed in f64 from the stored f64 point).
    pub distance_squared: f64,
}

/// A static 3-D k-d tree over a point set (see the module docs for its layout).
pub struct KdTree {
    tree: Tree,
    /// The points in slot (Morton) order, f64.
    points: Vec<[f64; 3]>,
    /// `index_of[slot]`: the point's index in the input.
    index_of: Vec<u32>,
    /// `slot_of[index]`: the inverse permutation.
    slot_of: Vec<u32>,
    /// The centre the f32 copy is relative to.
    origin: [f64; 3],
    /// The largest coordinate of a point relative to `origin`, in absolute value (m): what bounds the f32 copy's
    /// rounding ([`Self::nearest_exact`]).
    reach: f64,
}

impl std::fmt::Debug for KdTree {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KdTree").field("len", &self.points.len()).finish()
    }
}

#[inline]
fn arr(p: &Point3<f64>) -> [f64; 3] {
    [p.x, p.y, p.z]
}

/// The largest coordinate extent the f32 search accepts, m (beyond it f32 would overflow or lose all precision).
const MAX_EXTENT: f64 = 1e30;

/// A squared radius widened for the f32 search, so that every point within the exact f64 radius is found;
/// the exact test follows.
#[inline]
fn widen_sq(r2: f64) -> f32 {
    ((r2 * (1.0 + 1e-5)) as f32).max(f32::MIN_POSITIVE)
}

/// A neighbour by slot: (slot, exact squared distance).
pub(crate) type SlotHit = (u32, f64);

impl KdTree {
    /// Builds the tree. Fails on an empty or non-finite point set.
    pub fn new(points: &[Point3<f64>]) -> Result<Self> {
        crate::cloud::check_finite_points("point", points)?;
        Self::build(points.iter().map(arr), points.len())
    }

    /// Builds the tree from `[x, y, z]` rows (checked for finiteness).
    pub fn from_rows(rows: &[[f64; 3]]) -> Result<Self> {
        Self::build(rows.iter().copied(), rows.len())
    }

    fn build(rows: impl Iterator<Item = [f64; 3]> + Clone, n: usize) -> Result<Self> {
        if n == 0 {
            return Err(PerceptError::Empty { what: "k-d tree input" });
        }
        if let Some(index) = rows.clone().position(|r| r.iter().any(|v| !v.is_finite())) {
            return Err(PerceptError::NonFinite { what: "point", index });
        }
        if n > u32::MAX as usize {
            return Err(PerceptError::InvalidParameter {
                name: "points",
                message: format!("{n} points exceed the k-d tree's u32 index"),
            });
        }
        let index_of = morton_order_rows(rows.clone(), n);
        let rows: Vec<[f64; 3]> = rows.collect();
        let points: Vec<[f64; 3]> = index_of.iter().map(|&i| rows[i as usize]).collect();
        let mut slot_of = vec![0u32; n];
        for (s, &i) in index_of.iter().enumerate() {
            slot_of[i as usize] = s as u32;
        }
        let (mut lo, mut hi) = (points[0], points[0]);
        for r in &points {
            for a in 0..3 {
                lo[a] = lo[a].min(r[a]);
                hi[a] = hi[a].max(r[a]);
            }
        }
        if (0..3).any(|a| hi[a] - lo[a] > MAX_EXTENT) {
            return Err(PerceptError::InvalidParameter {
                name: "points",
                message: format!("coordinate extent above {MAX_EXTENT:e} m"),
            });
        }
        let origin = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];
        let narrow: Vec<[f32; 3]> = points
            .iter()
            .map(|r| [(r[0] - origin[0]) as f32, (r[1] - origin[1]) as f32, (r[2] - origin[2]) as f32])
            .collect();
        let tree = Tree::new_from_slice(&narrow)
            .map_err(|e| PerceptError::InvalidParameter { name: "points", message: format!("k-d tree: {e:?}") })?;
        let reach = points.iter().flat_map(|r| (0..3).map(move |a| (r[a] - origin[a]).abs())).fold(0.0, f64::max);
        Ok(Self { tree, points, index_of, slot_of, origin, reach })
    }

    /// Number of points in the tree.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: an empty tree cannot be built.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The query in the tree's centred f32 frame (saturating far outside it, which only makes far queries far).
    #[inline]
    fn narrow(&self, q: &[f64; 3]) -> [f32; 3] {
        let o = &self.origin;
        [(q[0] - o[0]) as f32, (q[1] - o[1]) as f32, (q[2] - o[2]) as f32]
    }

    /// Exact squared distance from `q` to the point in `slot`.
    #[inline]
    fn dist_sq(&self, q: &[f64; 3], slot: u32) -> f64 {
        let p = &self.points[slot as usize];
        let (dx, dy, dz) = (p[0] - q[0], p[1] - q[1], p[2] - q[2]);
        dx * dx + dy * dy + dz * dz
    }

    #[inline]
    fn neighbor(&self, hit: SlotHit) -> Neighbor {
        Neighbor { index: self.index_of[hit.0 as usize] as usize, distance_squared: hit.1 }
    }

    /// Sorts by exact distance, ties by index (deterministic).
    fn sorted(mut v: Vec<Neighbor>) -> Vec<Neighbor> {
        v.sort_unstable_by(|a, b| a.distance_squared.total_cmp(&b.distance_squared).then(a.index.cmp(&b.index)));
        v
    }

    /// Slot order: `slot_order()[slot]` is the input index of the point in that slot. It is a Morton order.
    pub(crate) fn slot_order(&self) -> &[u32] {
        &self.index_of
    }

    /// The point in `slot`.
    #[inline]
    pub(crate) fn slot_point(&self, slot: u32) -> Point3<f64> {
        let p = self.points[slot as usize];
        Point3::new(p[0], p[1], p[2])
    }

    /// Per-point data (one entry per input point) rearranged into slot order, for cache-friendly lookups by the
    /// slots that [`Self::nearest_slot`] returns.
    pub(crate) fn to_slot_order<T: Clone>(&self, data: &[T]) -> Vec<T> {
        self.index_of.iter().map(|&i| data[i as usize].clone()).collect()
    }

    /// The nearest point's slot and exact squared distance (unbounded).
    #[inline]
    pub(crate) fn nearest_slot(&self, q: &[f64; 3]) -> SlotHit {
        let r = self.tree.query(&self.narrow(q)).nearest_one::<SquaredEuclidean<f32>>().execute();
        (r.item, self.dist_sq(q, r.item))
    }

    /// The nearest point within `sqrt(radius_sq)` by slot, or `None`; the bound prunes the search itself.
    #[inline]
    pub(crate) fn nearest_within_slot(&self, q: &[f64; 3], radius_sq: f64) -> Option<SlotHit> {
        let r = self
            .tree
            .query(&self.narrow(q))
            .nearest_n::<SquaredEuclidean<f32>>(NonZeroUsize::MIN)
            .within(widen_sq(radius_sq))
            .unsorted()
            .execute();
        r.first().map(|x| (x.item, self.dist_sq(q, x.item))).filter(|h| h.1 <= radius_sq)
    }

    /// The nearest point (unbounded).
    #[inline]
    pub fn nearest(&self, q: &Point3<f64>) -> Neighbor {
        self.neighbor(self.nearest_slot(&arr(q)))
    }

    /// The nearest point by exact f64 distance, ties to the lower index: what a search of the f64 points returns,
    /// for callers that compare distances with thresholds and must not depend on the f32 copy. [`Self::nearest`]'s
    /// answer is checked against every point that the f32 rounding could have put behind it: the points within its
    /// distance plus a bound on that rounding, searched again (a few, at a surface's point spacing).
    pub fn nearest_exact(&self, q: &Point3<f64>) -> Neighbor {
        let qa = arr(q);
        let first = self.neighbor(self.nearest_slot(&qa));
        // Each f32 coordinate, the point's and the query's, is off by at most 2⁻²⁴ of its size (one more 2⁻²⁴ for
        // the f64 subtraction before it): a distance by at most √3 · 2⁻²³ · (reach + the query's reach); doubled.
        let q_reach = (0..3).map(|a| (qa[a] - self.origin[a]).abs()).fold(0.0, f64::max);
        let slack = 2.0 * 3f64.sqrt() * f64::from(f32::EPSILON) * (self.reach + q_reach);
        let r = first.distance_squared.sqrt() + slack;
        let mut best = first;
        self.tree.query(&self.narrow(&qa)).within::<SquaredEuclidean<f32>>(widen_sq(r * r)).unsorted().visit(|x| {
            let n = self.neighbor((x.item, self.dist_sq(&qa, x.item)));
            if n.distance_squared < best.distance_squared
                || (n.distance_squared == best.distance_squared && n.index < best.index)
            {
                best = n;
            }
        });
        best
    }

    /// The nearest point within `radius` metres, or `None`. The bound prunes the search itself, so far queries
    /// cost little (this is what ICP's correspondence bound uses).
    #[inline]
    pub fn nearest_within(&self, q: &Point3<f64>, radius: f64) -> Option<Neighbor> {
        self.nearest_within_sq(&arr(q), radius * radius)
    }

    #[inline]
    pub(crate) fn nearest_within_sq(&self, q: &[f64; 3], radius_sq: f64) -> Option<Neighbor> {
        self.nearest_within_slot(q, radius_sq).map(|h| self.neighbor(h))
    }

    /// The `k` nearest points, nearest first (fewer when the tree holds fewer than `k`).
    pub fn knn(&self, q: &Point3<f64>, k: usize) -> Vec<Neighbor> {
        let Some(k) = NonZeroUsize::new(k) else { return Vec::new() };
        let q = arr(q);
        let r = self.tree.query(&self.narrow(&q)).nearest_n::<SquaredEuclidean<f32>>(k).unsorted().execute();
        Self::sorted(r.iter().map(|x| self.neighbor((x.item, self.dist_sq(&q, x.item)))).collect())
    }

    /// The `k` nearest points in no particular order, appended to `out` (cleared first). Faster than [`Self::knn`]
    /// when order does not matter.
    pub fn knn_unsorted_into(&self, q: &Point3<f64>, k: usize, out: &mut Vec<usize>) {
        out.clear();
        let Some(k) = NonZeroUsize::new(k) else { return };
        let r = self.tree.query(&self.narrow(&arr(q))).nearest_n::<SquaredEuclidean<f32>>(k).unsorted().execute();
        out.extend(r.iter().map(|x| self.index_of[x.item as usize] as usize));
    }

    /// The `k` nearest points of `q` as slots, unsorted, into `out`, by a radius query: every point within a
    /// radius that holds at least `k` points is gathered and the `k` nearest selected (ties by slot), which is
    /// exact. `hint` carries the radius from one query to the next (queries in spatial order have similar
    /// neighbourhoods; start it at 0). For k ≈ 20 this is faster than kiddo's k-NN, which keeps a heap.
    pub(crate) fn knn_slots_by_radius(
        &self,
        q: &Point3<f64>,
        k: usize,
        hint: &mut f64,
        cand: &mut Vec<(f64, u32)>,
        out: &mut Vec<u32>,
    ) {
        out.clear();
        if k == 0 {
            return;
        }
        if k >= self.len() {
            out.extend(0..self.len() as u32);
            return;
        }
        let qa = arr(q);
        if *hint <= 0.0 {
            let Some(kk) = NonZeroUsize::new(k) else { return };
            let r = self.tree.query(&self.narrow(&qa)).nearest_n::<SquaredEuclidean<f32>>(kk).unsorted().execute();
            out.extend(r.iter().map(|x| x.item));
            let far = out.iter().map(|&s| self.dist_sq(&qa, s)).fold(0.0, f64::max);
            *hint = far.sqrt() * 1.1;
            return;
        }
        let mut r = *hint;
        loop {
            cand.clear();
            let r2 = r * r;
            self.tree.query(&self.narrow(&qa)).within::<SquaredEuclidean<f32>>(widen_sq(r2)).unsorted().visit(|x| {
                let d = self.dist_sq(&qa, x.item);
                if d <= r2 {
                    cand.push((d, x.item));
                }
            });
            if cand.len() >= k {
                break;
            }
            r *= 1.5;
        }
        cand.select_nth_unstable_by(k - 1, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let kth = cand[k - 1].0.sqrt();
        // Next query: just above this one's k-th distance, shrinking when this radius held far too many.
        *hint = if cand.len() > 2 * k { kth * 1.1 } else { r.max(kth * 1.1) };
        out.extend(cand[..k].iter().map(|c| c.1));
    }

    /// The `k` nearest points within `radius`, nearest first.
    pub fn knn_within(&self, q: &Point3<f64>, k: usize, radius: f64) -> Vec<Neighbor> {
        let Some(k) = NonZeroUsize::new(k) else { return Vec::new() };
        let (q, r2) = (arr(q), radius * radius);
        let r = self
            .tree
            .query(&self.narrow(&q))
            .nearest_n::<SquaredEuclidean<f32>>(k)
            .within(widen_sq(r2))
            .unsorted()
            .execute();
        Self::sorted(
            r.iter()
                .map(|x| (x.item, self.dist_sq(&q, x.item)))
                .filter(|h| h.1 <= r2)
                .map(|h| self.neighbor(h))
                .collect(),
        )
    }

    /// Every point within `radius` metres (inclusive), nearest first.
    pub fn within(&self, q: &Point3<f64>, radius: f64) -> Vec<Neighbor> {
        let (q, r2) = (arr(q), radius * radius);
        let mut out = Vec::new();
        self.tree.query(&self.narrow(&q)).within::<SquaredEuclidean<f32>>(widen_sq(r2)).unsorted().visit(|x| {
            let d = self.dist_sq(&q, x.item);
            if d <= r2 {
                out.push(self.neighbor((x.item, d)));
            }
        });
        Self::sorted(out)
    }

    /// Every point within `radius` metres (inclusive), in traversal order, appended to `out` (cleared first).
    pub fn within_unsorted_into(&self, q: &Point3<f64>, radius: f64, out: &mut Vec<usize>) {
        out.clear();
        let (q, r2) = (arr(q), radius * radius);
        self.tree.query(&self.narrow(&q)).within::<SquaredEuclidean<f32>>(widen_sq(r2)).unsorted().visit(|x| {
            if self.dist_sq(&q, x.item) <= r2 {
                out.push(self.index_of[x.item as usize] as usize);
            }
        });
    }

    /// [`Self::nearest`] for every query, in parallel; queries are visited in Morton order (cache-friendly),
    /// results come back in the order of `queries`.
    pub fn nearest_batch(&self, queries: &[Point3<f64>]) -> Vec<Neighbor> {
        map_morton(queries, || (), |_, i| self.nearest(&queries[i]))
    }

    /// The point with (input) index `i`.
    #[inline]
    pub fn point(&self, i: usize) -> Point3<f64> {
        self.slot_point(self.slot_of[i])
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
    fn exact_nearest_is_the_f64_nearest() {
        // A grid (many equal distances) far from the origin, queried at grid points, between them and at random:
        // the distance is the brute-force f64 minimum, bit for bit, the index the lowest at that distance.
        let off = nalgebra::Vector3::new(0.3, -0.2, 0.7);
        let pts: Vec<Point3<f64>> = (0..1000)
            .map(|i| Point3::new((i % 10) as f64 * 3e-3, (i / 10 % 10) as f64 * 3e-3, (i / 100) as f64 * 3e-3) + off)
            .collect();
        let tree = KdTree::new(&pts).unwrap();
        let mut queries: Vec<Point3<f64>> = pts.iter().step_by(7).copied().collect();
        queries.extend(pts.iter().step_by(13).map(|p| p + nalgebra::Vector3::repeat(1.5e-3)));
        queries.extend(random_points(300, 10).into_iter().map(|p| Point3::from(p.coords * 0.03) + off));
        for q in queries {
            let best = pts.iter().map(|p| {
                let (dx, dy, dz) = (p.x - q.x, p.y - q.y, p.z - q.z);
                dx * dx + dy * dy + dz * dz
            });
            let d = best.clone().fold(f64::INFINITY, f64::min);
            let i = best.clone().position(|x| x == d).unwrap();
            let n = tree.nearest_exact(&q);
            assert_eq!(n.distance_squared.to_bits(), d.to_bits(), "{q:?}");
            assert_eq!(n.index, i, "{q:?}");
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
    fn knn_by_radius_is_the_exact_knn() {
        let pts = random_points(3000, 7);
        let tree = KdTree::new(&pts).unwrap();
        let (mut hint, mut cand, mut out) = (0.0, Vec::new(), Vec::new());
        // visit in slot (Morton) order as the normals do, so the radius hint is carried between neighbours
        for &i in tree.slot_order().iter().take(400) {
            let q = pts[i as usize];
            tree.knn_slots_by_radius(&q, 20, &mut hint, &mut cand, &mut out);
            let mut got: Vec<usize> = out.iter().map(|&s| tree.slot_order()[s as usize] as usize).collect();
            got.sort_unstable();
            let mut all: Vec<(f64, usize)> = pts.iter().enumerate().map(|(j, p)| ((p - q).norm_squared(), j)).collect();
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut want: Vec<usize> = all[..20].iter().map(|a| a.1).collect();
            want.sort_unstable();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn far_from_the_origin_keeps_f64_distances() {
        // f32 search on coordinates centred on the cloud: a cloud 10 km away still finds the exact neighbours,
        // and the distances are f64.
        let off = nalgebra::Vector3::new(1e4, -2e4, 5e3);
        let pts: Vec<Point3<f64>> = random_points(1000, 8).into_iter().map(|p| p + off).collect();
        let tree = KdTree::new(&pts).unwrap();
        for q in random_points(100, 9).into_iter().map(|p| p + off) {
            let (i, d) = brute(&pts, &q);
            let n = tree.nearest(&q);
            assert_eq!(n.index, i);
            assert_eq!(n.distance_squared, (pts[i] - q).norm_squared());
            assert!((n.distance_squared - d).abs() < 1e-18);
            assert_eq!(tree.point(i), pts[i]);
        }
        assert!(matches!(
            KdTree::new(&[Point3::new(0.0, 0.0, 0.0), Point3::new(1e300, 0.0, 0.0)]),
            Err(PerceptError::InvalidParameter { .. })
        ));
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
