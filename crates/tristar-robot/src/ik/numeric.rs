//! A general numerical IK solver: Levenberg–Marquardt (adaptive damped least squares) on the world-aligned
//! Jacobian, joint limits by projection, random restarts from a seeded stream, and redundancy resolved toward the
//! seed (null-space pull) on chains with more joints than task dimensions.

use nalgebra::{Matrix6, Matrix6xX, Rotation3, UnitQuaternion, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{IkGoal, IkOptions, IkSolution};
use crate::chain::Chain;
use crate::fk::Xf;
use crate::jacobian::JacobianFrame;

/// Residual of a pose `cur` against `target`: (position error of the tip-frame `point`, orientation error angle,
/// axis error angle).
pub(crate) fn residuals(cur: &Xf, target: &Xf, axis: &Vector3<f64>, point: &Vector3<f64>) -> (f64, f64, f64) {
    let pe = (target.p + target.r * point - cur.p - cur.r * point).norm();
    let r_err = target.r * cur.r.transpose();
    let oe = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r_err)).angle();
    let za = cur.r * axis;
    let zb = target.r * axis;
    let ae = za.cross(&zb).norm().atan2(za.dot(&zb));
    (pe, oe, ae)
}

/// The error twist (ω; v) in base-frame axes, for the goal (v: the position error of the goal's point).
fn error(cur: &Xf, target: &Xf, goal: &IkGoal) -> Vector6<f64> {
    let point = goal.point_or_origin();
    let dp = target.p + target.r * point - cur.p - cur.r * point;
    let w = match goal {
        IkGoal::Pose => {
            let r_err = target.r * cur.r.transpose();
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r_err)).scaled_axis()
        }
        IkGoal::PositionAndAxis { axis, .. } => {
            let za: Vector3<f64> = cur.r * axis;
            let zb: Vector3<f64> = target.r * axis;
            let cr = za.cross(&zb);
            let s = cr.norm();
            if s < 1e-300 {
                if za.dot(&zb) > 0.0 {
                    Vector3::zeros()
                } else {
                    // opposite: any perpendicular direction, angle π
                    let any = if za.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
                    za.cross(&any).normalize() * std::f64::consts::PI
                }
            } else {
                cr * (s.atan2(za.dot(&zb)) / s)
            }
        }
    };
    Vector6::new(w.x, w.y, w.z, dp.x, dp.y, dp.z)
}

/// Scratch space of one solve (allocated once per solve, never per iteration).
struct Work {
    j: Matrix6xX<f64>,
    q_try: Vec<f64>,
    dq: Vec<f64>,
    d: Vec<f64>,
    locked: Vec<bool>,
}

impl Work {
    /// Buffers for a chain of `n` joints.
    fn new(n: usize) -> Self {
        Self { j: Matrix6xX::zeros(n), q_try: vec![0.0; n], dq: vec![0.0; n], d: vec![0.0; n], locked: vec![false; n] }
    }
}

/// Numerical IK over any chain. Borrow it from [`IkSolver`](crate::IkSolver) or build it directly.
#[derive(Debug, Clone)]
pub struct NumericIk<'c> {
    chain: &'c Chain,
    options: IkOptions,
}

impl<'c> NumericIk<'c> {
    /// A solver over `chain` with `options`.
    pub fn new(chain: &'c Chain, options: IkOptions) -> Self {
        NumericIk { chain, options }
    }

    /// The options in use.
    pub fn options(&self) -> &IkOptions {
        &self.options
    }

    fn clamp(&self, q: &mut [f64]) {
        for (v, j) in q.iter_mut().zip(self.chain.joints()) {
            *v = v.clamp(j.lower, j.upper);
        }
    }

    /// Fills `out` with a configuration drawn uniformly within the limits ([-π, π] for unlimited joints).
    pub(crate) fn random_q(&self, rng: &mut ChaCha8Rng, out: &mut [f64]) {
        for (v, j) in out.iter_mut().zip(self.chain.joints()) {
            let lo = if j.lower.is_finite() { j.lower } else { -std::f64::consts::PI };
            let hi = if j.upper.is_finite() { j.upper } else { std::f64::consts::PI };
            *v = rng.random_range(lo..=hi);
        }
    }

    /// One Levenberg–Marquardt descent from `q` (updated in place). Returns (converged, iterations).
    ///
    /// Each iteration solves `(J Jᵀ + λ I) y = e`, steps `Δq = Jᵀ y` (plus the null-space pull toward the seed on
    /// redundant chains), projects onto the joint limits, and keeps the step only if the error drops; λ shrinks
    /// after a kept step and grows after a refused one. A descent that has not cut its error by a fifth in 10 iterations
    /// gives up early so that a restart can try elsewhere.
    fn descend(&self, target: &Xf, q: &mut [f64], pull: Option<&[f64]>, goal: &IkGoal, w: &mut Work) -> (bool, usize) {
        let (ok, its) = self.descend_weighted(target, q, pull, goal, w, 1.0);
        if ok || !matches!(goal, IkGoal::PositionAndAxis { .. }) || self.options.axis_weight == 1.0 {
            return (ok, its);
        }
        // position + axis out of exact reach: the position-first compromise, from where the first descent ended
        let (ok2, its2) = self.descend_weighted(target, q, pull, goal, w, self.options.axis_weight);
        (ok2, its + its2)
    }

    /// [`Self::descend`] with the axis rows of a position + axis goal weighted by `axis_weight`.
    fn descend_weighted(
        &self,
        target: &Xf,
        q: &mut [f64],
        pull: Option<&[f64]>,
        goal: &IkGoal,
        w: &mut Work,
        axis_weight: f64,
    ) -> (bool, usize) {
        let opt = &self.options;
        let n = q.len();
        let mut lambda = opt.initial_damping;
        let mut cur = self.chain.jacobian_xf_into(q, JacobianFrame::WorldAligned, &mut w.j);
        // The position + axis goal of a deficient arm weighs the axis rows by `axis_weight` (1 rad counts as
        // `axis_weight` m): where position and axis cannot both be met, the least-squares compromise then puts
        // the error in the axis, not in the position.
        let wa = match goal {
            IkGoal::Pose => 1.0,
            IkGoal::PositionAndAxis { .. } => axis_weight,
        };
        let weigh = |mut e: Vector6<f64>| {
            for k in 0..3 {
                e[k] *= wa;
            }
            e
        };
        let mut e = weigh(error(&cur, target, goal));
        let mut cost = e.norm_squared();
        let mut checkpoint = cost;
        let axis = goal.axis_or_z();
        let point = goal.point_or_origin();
        let done = |e: &Vector6<f64>| {
            e.fixed_rows::<3>(3).norm() <= opt.position_tolerance
                && e.fixed_rows::<3>(0).norm() <= opt.orientation_tolerance * wa
        };
        let redundant = pull.is_some() && n > 6 && opt.redundancy_gain > 0.0;
        for it in 0..opt.max_iterations {
            if done(&e) {
                return (true, it);
            }
            // (a descent already within 10 µm of the goal is in the right basin and converging slowly, near a
            // singularity or a limit: it goes on to the iteration cap)
            if it > 0 && it % 10 == 0 && cost > 1e-10 {
                if cost > 0.8 * checkpoint {
                    return (false, it);
                }
                checkpoint = cost;
            }
            if let IkGoal::PositionAndAxis { .. } = goal {
                // the goal's point moves at v + ω × r (r: the point from the tip's origin, in base axes), and
                // rotations about the tool axis do not change the axis: project them out of the angular rows
                let r = cur.r * point;
                let z = cur.r * axis;
                let p = (nalgebra::Matrix3::identity() - z * z.transpose()) * wa;
                for mut col in w.j.column_iter_mut() {
                    let om = Vector3::new(col[0], col[1], col[2]);
                    let v = Vector3::new(col[3], col[4], col[5]) + om.cross(&r);
                    let wv = p * om;
                    col[0] = wv.x;
                    col[1] = wv.y;
                    col[2] = wv.z;
                    col[3] = v.x;
                    col[4] = v.y;
                    col[5] = v.z;
                }
            }
            // joints at a limit whose descent direction (Jᵀe) points outward are held this iteration (active set),
            // so the step is computed for the joints that can move instead of being clamped afterwards
            for ((lock, col), (v, jt)) in
                w.locked.iter_mut().zip(w.j.column_iter()).zip(q.iter().zip(self.chain.joints()))
            {
                let g = col.dot(&e);
                *lock = (*v <= jt.lower && g < 0.0) || (*v >= jt.upper && g > 0.0);
            }
            // J Jᵀ over the free joints, as a sum of rank-one updates (no temporaries)
            let mut jjt = Matrix6::<f64>::zeros();
            for (col, &lock) in w.j.column_iter().zip(&w.locked) {
                if !lock {
                    let c: Vector6<f64> = col.fixed_rows::<6>(0).into_owned();
                    jjt += c * c.transpose();
                }
            }
            let null_chol = if redundant {
                let mut a = jjt;
                for k in 0..6 {
                    a[(k, k)] += 1e-6;
                }
                a.cholesky()
            } else {
                None
            };
            let mut use_pull = true;
            let mut accepted = false;
            for _ in 0..12 {
                let mut a = jjt;
                for k in 0..6 {
                    a[(k, k)] += lambda;
                }
                let Some(chol) = a.cholesky() else {
                    lambda *= 10.0;
                    continue;
                };
                let y = chol.solve(&e);
                for ((d, col), &lock) in w.dq.iter_mut().zip(w.j.column_iter()).zip(&w.locked) {
                    *d = if lock { 0.0 } else { col.dot(&y) };
                }
                if let (Some(seed), Some(nc), true) = (pull, &null_chol, use_pull) {
                    // null-space pull toward the seed: d - J⁺ J d
                    let mut jd = Vector6::<f64>::zeros();
                    for ((dk, (s, v)), col) in w.d.iter_mut().zip(seed.iter().zip(q.iter())).zip(w.j.column_iter()) {
                        *dk = s - v;
                        jd += col * *dk;
                    }
                    let z = nc.solve(&jd);
                    for ((dq, dk), col) in w.dq.iter_mut().zip(&w.d).zip(w.j.column_iter()) {
                        *dq += (dk - col.dot(&z)) * opt.redundancy_gain;
                    }
                }
                for ((t, v), d) in w.q_try.iter_mut().zip(q.iter()).zip(w.dq.iter()) {
                    *t = v + d;
                }
                self.clamp(&mut w.q_try);
                let t = self.chain.fk_xf(&w.q_try);
                let e_new = weigh(error(&t, target, goal));
                let c_new = e_new.norm_squared();
                if c_new < cost {
                    q.copy_from_slice(&w.q_try);
                    lambda = (lambda * 0.2).max(opt.min_damping);
                    accepted = true;
                    break;
                }
                if use_pull && null_chol.is_some() {
                    use_pull = false;
                } else {
                    lambda *= 10.0;
                }
            }
            if !accepted {
                return (done(&e), it + 1);
            }
            cur = self.chain.jacobian_xf_into(q, JacobianFrame::WorldAligned, &mut w.j);
            e = weigh(error(&cur, target, goal));
            cost = e.norm_squared();
        }
        (done(&e), opt.max_iterations)
    }

    /// Solves for `goal` from `seed`, then from up to `max_restarts` random configurations (seeded by
    /// `options.rng_seed`). Returns the first converged solution, or `Err` with the best attempt.
    pub(crate) fn solve_goal(
        &self,
        target: &Xf,
        seed: &[f64],
        goal: IkGoal,
        restarts: usize,
    ) -> Result<IkSolution, IkSolution> {
        self.solve_goal_then(target, seed, goal, restarts, false)
    }

    /// As `solve_goal`; with `finish_pose`, every converged partial (position + axis) attempt is carried on to the
    /// full pose, and restarts go on until the full pose is reached; the first partial solution is returned when
    /// none reaches it.
    pub(crate) fn solve_goal_then(
        &self,
        target: &Xf,
        seed: &[f64],
        goal: IkGoal,
        restarts: usize,
        finish_pose: bool,
    ) -> Result<IkSolution, IkSolution> {
        let mut first_partial: Option<IkSolution> = None;
        // a position + axis attempt only near the axis (see `near_axis`): kept if no attempt does better
        let mut first_near: Option<IkSolution> = None;
        let n = self.chain.dof();
        let mut w = Work::new(n);
        let mut rng = ChaCha8Rng::seed_from_u64(self.options.rng_seed);
        let mut q = seed.to_vec();
        self.clamp(&mut q);
        let mut best: Option<(f64, IkSolution)> = None;
        let mut total_iterations = 0;
        let axis = goal.axis_or_z();
        // One more descent from a partial solution toward the full pose; the full-pose solution when it gets there.
        let polished = |sol: &IkSolution| {
            let (full, qf) = self.polish(target, &sol.q, IkGoal::Pose);
            full.then(|| {
                let (pe, oe, ae) = residuals(&self.chain.fk_xf(&qf), target, &axis, &Vector3::zeros());
                IkSolution {
                    q: qf,
                    goal: IkGoal::Pose,
                    position_error: pe,
                    orientation_error: oe,
                    axis_error: ae,
                    iterations: sol.iterations + 1,
                    attempts: sol.attempts,
                }
            })
        };
        for attempt in 0..=restarts {
            if attempt > 0 {
                self.random_q(&mut rng, &mut q);
            }
            let (ok, its) = self.descend(target, &mut q, Some(seed), &goal, &mut w);
            total_iterations += its;
            let cur = self.chain.fk_xf(&q);
            let (pe, oe, ae) = residuals(&cur, target, &axis, &goal.point_or_origin());
            let near = !ok && self.near_axis(&goal, pe, ae);
            let sol = IkSolution {
                q: q.clone(),
                goal,
                position_error: pe,
                orientation_error: oe,
                axis_error: ae,
                iterations: total_iterations,
                attempts: attempt + 1,
            };
            if ok && !finish_pose {
                return Ok(sol);
            }
            if ok {
                if let Some(full) = polished(&sol) {
                    return Ok(full);
                }
                if first_partial.is_none() {
                    first_partial = Some(sol);
                }
                continue;
            }
            if near {
                if finish_pose && let Some(full) = polished(&sol) {
                    return Ok(full);
                }
                if first_near.is_none() {
                    first_near = Some(sol);
                }
                continue;
            }
            let score = pe
                + match goal {
                    IkGoal::Pose => oe,
                    IkGoal::PositionAndAxis { .. } => ae,
                } * 0.1;
            if best.as_ref().is_none_or(|(b, _)| score < *b) {
                best = Some((score, sol));
            }
        }
        if let Some(p) = first_partial.or(first_near) {
            return Ok(p);
        }
        Err(best.expect("at least one attempt was made").1)
    }

    /// Whether a position + axis attempt that stopped short of convergence is near enough to keep: position
    /// within [`IkOptions::track_tolerance`], axis within [`IkOptions::axis_tolerance`] (a deficient arm whose
    /// axis is a little out of its reach; the residual is reported with the solution).
    fn near_axis(&self, goal: &IkGoal, position_error: f64, axis_error: f64) -> bool {
        matches!(goal, IkGoal::PositionAndAxis { .. })
            && position_error <= self.options.track_tolerance.max(self.options.position_tolerance)
            && axis_error <= self.options.axis_tolerance
    }

    /// One descent from `seed` without restarts whose null-space pull (redundant chains) goes toward `pull`
    /// instead of the seed: path tracking with joint-limit avoidance.
    pub(crate) fn solve_goal_pulled(
        &self,
        target: &Xf,
        seed: &[f64],
        pull: &[f64],
        goal: IkGoal,
    ) -> Result<IkSolution, IkSolution> {
        let n = self.chain.dof();
        let mut w = Work::new(n);
        let mut q = seed.to_vec();
        self.clamp(&mut q);
        let (ok, its) = self.descend(target, &mut q, Some(pull), &goal, &mut w);
        let cur = self.chain.fk_xf(&q);
        let (pe, oe, ae) = residuals(&cur, target, &goal.axis_or_z(), &goal.point_or_origin());
        let sol = IkSolution {
            q,
            goal,
            position_error: pe,
            orientation_error: oe,
            axis_error: ae,
            iterations: its,
            attempts: 1,
        };
        if ok { Ok(sol) } else { Err(sol) }
    }

    /// One descent from `q0` without restarts (used to polish closed-form solutions and to track paths).
    pub(crate) fn polish(&self, target: &Xf, q0: &[f64], goal: IkGoal) -> (bool, Vec<f64>) {
        let n = self.chain.dof();
        let mut w = Work::new(n);
        let mut q = q0.to_vec();
        self.clamp(&mut q);
        let (ok, _) = self.descend(target, &mut q, Some(q0), &goal, &mut w);
        (ok, q)
    }
}
