//! Rigid registration: local (ICP variants, GICP) and global (FPFH + RANSAC).
//!
//! Every result is `t_target_source`, the pose of the source frame in the target frame, so
//! `p_target = t_target_source * p_source`. Every result carries its fitness (share of source points with a
//! target point within a distance) and inlier RMSE, measured at the returned pose.
//!
//! Local registration is Gauss–Newton on a left perturbation `T ← (exp(ω), v) · T`. Correspondences are found with
//! a *bounded* nearest-neighbour search (the bound prunes the k-d tree search, so a far source point costs little).
//! Sums over points are made in fixed chunks of [`CHUNK`] points, combined in order, so the result is the same,
//! bit for bit, with any number of rayon threads.

use nalgebra::{Isometry3, Matrix3, Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6};
use rayon::prelude::*;

use crate::cloud::PointCloud;
use crate::error::{PerceptError, Result};
use crate::kdtree::KdTree;

pub mod fpfh;
pub mod gicp;
pub mod global;
pub mod icp;

pub use fpfh::{FPFH_BINS, Fpfh, FpfhParams, compute_fpfh};
pub use gicp::gicp;
pub use global::{
    GlobalParams, RansacParams, match_features, ransac_correspondences, register_global, register_ransac,
};
pub use icp::{icp_point_to_plane, icp_point_to_plane_elementwise, icp_point_to_point};

/// Points per chunk of every parallel sum (fixed, so sums do not depend on the thread count).
pub const CHUNK: usize = 1024;

/// A robust kernel: the IRLS weight given to a residual of size `r` (metres).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum RobustKernel {
    /// Plain least squares (weight 1).
    None,
    /// Huber: weight 1 up to `k`, then `k / |r|`.
    Huber {
        /// Threshold, m.
        k: f64,
    },
    /// Tukey biweight: `(1 - (r/c)²)²` up to `c`, then 0.
    Tukey {
        /// Cut-off, m.
        c: f64,
    },
}

impl RobustKernel {
    /// The weight for a residual of magnitude `r` (≥ 0).
    #[inline]
    pub fn weight(&self, r: f64) -> f64 {
        match *self {
            RobustKernel::None => 1.0,
            RobustKernel::Huber { k } => {
                if r <= k {
                    1.0
                } else {
                    k / r
                }
            }
            RobustKernel::Tukey { c } => {
                if r >= c {
                    0.0
                } else {
                    let u = r / c;
                    let t = 1.0 - u * u;
                    t * t
                }
            }
        }
    }
}

/// When local registration stops early (small_gicp's rule): the rotation update is below `rotation_eps` radians
/// *and* the translation update below `translation_eps` metres.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Convergence {
    /// Rotation update bound, rad (default 0.1°).
    pub rotation_eps: f64,
    /// Translation update bound, m (default 1 mm).
    pub translation_eps: f64,
}

impl Default for Convergence {
    fn default() -> Self {
        Self { rotation_eps: 0.1f64.to_radians(), translation_eps: 1e-3 }
    }
}

/// Parameters of local registration.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IcpParams {
    /// Correspondences farther than this are not searched for (bound inside the k-d search), m. Default 5 cm.
    pub max_correspondence_distance: f64,
    /// Iteration cap. Default 30.
    pub max_iterations: usize,
    /// Early stop.
    pub convergence: Convergence,
    /// Robust kernel on the residuals. Default none.
    pub kernel: RobustKernel,
    /// Distance at which fitness and inlier RMSE are measured; `None` means `max_correspondence_distance`.
    pub fitness_distance: Option<f64>,
}

impl Default for IcpParams {
    fn default() -> Self {
        Self {
            max_correspondence_distance: 0.05,
            max_iterations: 30,
            convergence: Convergence::default(),
            kernel: RobustKernel::None,
            fitness_distance: None,
        }
    }
}

impl IcpParams {
    fn validate(&self) -> Result<()> {
        crate::error::check_positive("max_correspondence_distance", self.max_correspondence_distance)?;
        if let Some(d) = self.fitness_distance {
            crate::error::check_positive("fitness_distance", d)?;
        }
        if self.max_iterations == 0 {
            return Err(PerceptError::InvalidParameter { name: "max_iterations", message: "must be >= 1".into() });
        }
        Ok(())
    }
}

/// The outcome of a registration.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RegistrationResult {
    /// Pose of the source frame in the target frame: `p_target = t_target_source * p_source`.
    pub t_target_source: Isometry3<f64>,
    /// Iterations run (local registration) or hypotheses tried (RANSAC).
    pub iterations: usize,
    /// True when the convergence test stopped the iterations (always true for RANSAC with a valid result).
    pub converged: bool,
    /// Share of source points with a target point within `fitness_distance` at the returned pose.
    pub fitness: f64,
    /// RMS distance of those inliers, m (0 when there is none).
    pub inlier_rmse: f64,
    /// Number of those inliers.
    pub inliers: usize,
    /// The distance fitness was measured at, m.
    pub fitness_distance: f64,
}

impl RegistrationResult {
    /// The result at pose `t` with its `(fitness, inlier_rmse, inliers)` at `fitness_distance`.
    fn scored(
        t: Isometry3<f64>,
        iterations: usize,
        converged: bool,
        fitness_distance: f64,
        (fitness, inlier_rmse, inliers): (f64, f64, usize),
    ) -> Self {
        Self { t_target_source: t, iterations, converged, fitness, inlier_rmse, inliers, fitness_distance }
    }
}

/// Fitness, inlier RMSE and inlier count of `t_target_source` at distance `dist`: each source point is moved into
/// the target frame and matched to its nearest target point within `dist`.
pub fn evaluate_registration(
    source: &PointCloud,
    target_tree: &KdTree,
    t_target_source: &Isometry3<f64>,
    dist: f64,
) -> (f64, f64, usize) {
    let r2 = dist * dist;
    let sums: Vec<(usize, f64)> = source
        .points()
        .par_chunks(CHUNK)
        .map(|ch| {
            let mut n = 0usize;
            let mut s = 0.0;
            for p in ch {
                let q = t_target_source * p;
                if let Some(nb) = target_tree.nearest_within_sq(&[q.x, q.y, q.z], r2) {
                    n += 1;
                    s += nb.distance_squared;
                }
            }
            (n, s)
        })
        .collect();
    let (n, s) = sums.iter().fold((0usize, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let fitness = if source.is_empty() { 0.0 } else { n as f64 / source.len() as f64 };
    (fitness, if n > 0 { (s / n as f64).sqrt() } else { 0.0 }, n)
}

/// The full result for a pose: evaluates fitness and RMSE.
pub(crate) fn finish(
    source: &PointCloud,
    tree: &KdTree,
    t: Isometry3<f64>,
    iterations: usize,
    converged: bool,
    dist: f64,
) -> RegistrationResult {
    RegistrationResult::scored(t, iterations, converged, dist, evaluate_registration(source, tree, &t, dist))
}

/// Left update `T ← (exp(ω), v) · T` with δ = (ω, v).
#[inline]
pub(crate) fn apply_update(t: &Isometry3<f64>, delta: &Vector6<f64>) -> Isometry3<f64> {
    let w = Vector3::new(delta[0], delta[1], delta[2]);
    let v = Vector3::new(delta[3], delta[4], delta[5]);
    let inc = Isometry3::from_parts(Translation3::from(v), UnitQuaternion::from_scaled_axis(w));
    let mut out = inc * t;
    out.rotation.renormalize();
    out
}

/// Gauss–Newton normal equations summed over a chunk of points.
#[derive(Clone, Copy)]
pub(crate) struct Normal6 {
    pub h: Matrix6<f64>,
    pub b: Vector6<f64>,
    pub n: usize,
    pub err: f64,
}

impl Normal6 {
    pub fn zero() -> Self {
        Self { h: Matrix6::zeros(), b: Vector6::zeros(), n: 0, err: 0.0 }
    }

    /// The gradient half of a point-to-point factor with information `M` (residual `e = T p − q`, Jacobian
    /// `J = [−[p]×, I]`): adds `Jᵀ M e = [p × (M e), M e]` given `me = M e`, counts the factor and its error
    /// `eᵀ M e`. The Hessian half is the caller's, shaped by what `M` is.
    #[inline(always)]
    pub fn add_gradient(&mut self, p: &Vector3<f64>, e: &Vector3<f64>, me: &Vector3<f64>) {
        let pme = p.cross(me);
        self.b[0] += pme.x;
        self.b[1] += pme.y;
        self.b[2] += pme.z;
        self.b[3] += me.x;
        self.b[4] += me.y;
        self.b[5] += me.z;
        self.n += 1;
        self.err += e.dot(me);
    }
    pub fn add(mut self, o: &Normal6) -> Self {
        self.h += o.h;
        self.b += o.b;
        self.n += o.n;
        self.err += o.err;
        self
    }
}

/// Solves `H δ = -b` (Cholesky; LU if H is not positive definite). `None` if singular.
pub(crate) fn solve6(h: &Matrix6<f64>, b: &Vector6<f64>) -> Option<Vector6<f64>> {
    // Symmetrise (only the upper triangle may have been accumulated).
    let mut hs = *h;
    for i in 0..6 {
        for j in 0..i {
            hs[(i, j)] = hs[(j, i)];
        }
    }
    if let Some(ch) = hs.cholesky() {
        return Some(-ch.solve(b));
    }
    hs.lu().solve(&(-b))
}

const NONE: u32 = u32::MAX;

/// Correspondence search shared by the local methods.
///
/// The source is visited in Morton order, from a copy of its points in that order (the caller rearranges any
/// per-point data the same way with [`Matcher::to_visit_order`]), and partners are tree slots (the tree keeps its
/// points in Morton order too, see [`crate::kdtree`]), so consecutive queries touch neighbouring memory on both
/// sides. A point without a partner within the bound at the previous iteration gets a radius-bounded search (far
/// points are pruned early); a point whose previous partner is still within the bound at the new pose is known to
/// have its nearest neighbour within the bound, so the (faster) nearest-one search answers it. Exact either way.
pub(crate) struct Matcher<'a> {
    tree: &'a KdTree,
    /// `order[k]`: the source index visited k-th.
    order: Vec<u32>,
    /// The source points in visiting order.
    pts: Vec<Point3<f64>>,
    /// The previous partner's slot of the k-th visited point, or [`NONE`].
    prev: Vec<u32>,
}

impl<'a> Matcher<'a> {
    pub fn new(source: &[Point3<f64>], tree: &'a KdTree) -> Self {
        let order = crate::kdtree::morton_order(source);
        let pts = order.iter().map(|&i| source[i as usize]).collect();
        Self { tree, prev: vec![NONE; order.len()], order, pts }
    }

    /// Per-source-point data in visiting order (index the result by the `k` that [`Self::pass`] hands out).
    pub fn to_visit_order<T: Clone>(&self, data: &[T]) -> Vec<T> {
        self.order.iter().map(|&i| data[i as usize].clone()).collect()
    }

    /// One pass over the source at pose `t`: `f(acc, k, moved point, target slot, squared distance)` for every
    /// visited point `k` with a target within `sqrt(r2)`. One accumulator per chunk of [`CHUNK`] points, in order.
    pub fn pass<A, I, F>(&mut self, t: &Isometry3<f64>, r2: f64, init: I, f: F) -> Vec<A>
    where
        A: Send,
        I: Fn() -> A + Sync,
        F: Fn(&mut A, usize, &Point3<f64>, u32, f64) + Sync,
    {
        let rot = t.rotation.to_rotation_matrix().into_inner();
        let tr = t.translation.vector;
        let tree = self.tree;
        self.pts
            .par_chunks(CHUNK)
            .zip(self.prev.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (ps, pv))| {
                let mut acc = init();
                // Whether the previously visited (spatially adjacent) point found a partner well inside the bound.
                let mut near = false;
                for (j, (p, prev)) in ps.iter().zip(pv.iter_mut()).enumerate() {
                    let pm = Point3::from(rot * p.coords + tr);
                    let q = [pm.x, pm.y, pm.z];
                    let prev_d =
                        if *prev != NONE { (tree.slot_point(*prev) - pm).norm_squared() } else { f64::INFINITY };
                    // The bound is part of every search that may end beyond it: a point whose previous partner is
                    // still within the bound has its true nearest neighbour within that distance too, so the fast
                    // nearest-one search returns the bounded answer; so does it for a point whose spatial
                    // neighbour (the previous point visited) found a partner within half the bound, which is then
                    // very likely within the bound too (the answer is the same either way: the distance test below
                    // applies to both). Otherwise a radius-bounded search runs, which prunes far points early.
                    let found = if prev_d <= r2 || near {
                        Some(tree.nearest_slot(&q))
                    } else {
                        tree.nearest_within_slot(&q, r2)
                    };
                    match found {
                        Some((slot, d2)) if d2 <= r2 => {
                            *prev = slot;
                            near = d2 <= 0.25 * r2;
                            f(&mut acc, c * CHUNK + j, &pm, slot, d2);
                        }
                        _ => {
                            *prev = NONE;
                            near = false;
                        }
                    }
                }
                acc
            })
            .collect()
    }

    /// Fitness, inlier RMSE and inlier count at pose `t` and distance `dist`.
    pub fn evaluate(&mut self, t: &Isometry3<f64>, dist: f64) -> (f64, f64, usize) {
        let parts = self.pass(
            t,
            dist * dist,
            || (0usize, 0.0f64),
            |a, _, _, _, d2| {
                a.0 += 1;
                a.1 += d2;
            },
        );
        let (n, s) = parts.iter().fold((0usize, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        let fitness = if self.pts.is_empty() { 0.0 } else { n as f64 / self.pts.len() as f64 };
        (fitness, if n > 0 { (s / n as f64).sqrt() } else { 0.0 }, n)
    }

    /// The full result at pose `t`.
    pub fn finish(&mut self, t: Isometry3<f64>, iterations: usize, converged: bool, dist: f64) -> RegistrationResult {
        let score = self.evaluate(&t, dist);
        RegistrationResult::scored(t, iterations, converged, dist, score)
    }
}

/// One Gauss–Newton local registration loop, generic over the per-point factor.
///
/// `factor(k, p_moved, rotation, target_slot, acc)` adds the contribution of the k-th visited source point
/// (already moved to `p_moved`; per-point source data comes from [`Matcher::to_visit_order`]) matched to the
/// target point in `target_slot` (per-point target data from [`KdTree::to_slot_order`]).
pub(crate) fn gauss_newton<F>(
    mut matcher: Matcher<'_>,
    init: &Isometry3<f64>,
    params: &IcpParams,
    factor: F,
) -> Result<RegistrationResult>
where
    F: Fn(usize, &Point3<f64>, &Matrix3<f64>, u32, &mut Normal6) + Sync,
{
    params.validate()?;
    if matcher.pts.is_empty() {
        return Err(PerceptError::Empty { what: "source cloud" });
    }
    let r2 = params.max_correspondence_distance * params.max_correspondence_distance;
    let mut t = *init;
    let mut converged = false;
    let mut iterations = 0;
    for _ in 0..params.max_iterations {
        iterations += 1;
        let rot = t.rotation.to_rotation_matrix().into_inner();
        let parts = matcher.pass(&t, r2, Normal6::zero, |acc, k, pm, slot, _| factor(k, pm, &rot, slot, acc));
        let total = parts.iter().fold(Normal6::zero(), |a, b| a.add(b));
        if total.n < 6 {
            return Err(PerceptError::NoSolution(format!(
                "only {} correspondences within {} m at iteration {iterations}",
                total.n, params.max_correspondence_distance
            )));
        }
        let Some(delta) = solve6(&total.h, &total.b) else {
            return Err(PerceptError::NoSolution("degenerate normal equations (H singular)".into()));
        };
        t = apply_update(&t, &delta);
        let dw = Vector3::new(delta[0], delta[1], delta[2]).norm();
        let dv = Vector3::new(delta[3], delta[4], delta[5]).norm();
        if dw < params.convergence.rotation_eps && dv < params.convergence.translation_eps {
            converged = true;
            break;
        }
    }
    let dist = params.fitness_distance.unwrap_or(params.max_correspondence_distance);
    Ok(matcher.finish(t, iterations, converged, dist))
}

/// Accumulates `w Jᵀ J` (upper triangle) and `w Jᵀ r` for a scalar residual `r` with Jacobian row `j`.
#[inline(always)]
pub(crate) fn add_scalar(acc: &mut Normal6, j: &[f64; 6], r: f64, w: f64) {
    for (a, &ja) in j.iter().enumerate() {
        let wa = w * ja;
        for (c, &jc) in j.iter().enumerate().skip(a) {
            acc.h[(a, c)] += wa * jc;
        }
        acc.b[a] += wa * r;
    }
    acc.n += 1;
    acc.err += w * r * r;
}

/// Angle between two rotations, rad, and distance between translations, m (for tests and benches).
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let d = a.inverse() * b;
    (d.rotation.angle(), (a.translation.vector - b.translation.vector).norm())
}

/// The input checks shared by the local methods: non-empty clouds, and the tree (built here if not given).
pub(crate) fn target_tree<'a>(
    target: &PointCloud,
    tree: Option<&'a KdTree>,
    owned: &'a mut Option<KdTree>,
) -> Result<&'a KdTree> {
    if target.is_empty() {
        return Err(PerceptError::Empty { what: "target cloud" });
    }
    match tree {
        Some(t) => {
            if t.len() != target.len() {
                return Err(PerceptError::InvalidParameter {
                    name: "target_tree",
                    message: format!("tree holds {} points, target has {}", t.len(), target.len()),
                });
            }
            Ok(t)
        }
        None => {
            *owned = Some(KdTree::new(target.points())?);
            Ok(owned.as_ref().expect("just set"))
        }
    }
}

#[cfg(test)]
pub(crate) mod testutil;
