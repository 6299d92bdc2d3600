//! Inverse kinematics: closed form for UR-family arms ([`analytic`]), a general numerical solver
//! ([`numeric`]), and [`IkSolver`], which picks the right one for a chain.
//!
//! * UR-family 6-DoF chains (recognised from their geometry): every closed-form branch within the joint limits,
//!   each joint moved by multiples of 2π toward the seed, polished to full precision by a Newton step.
//! * Any other chain with 6 or more joints: Levenberg–Marquardt from the seed, then from seeded random restarts;
//!   7-DoF arms resolve redundancy toward the seed.
//! * Chains with fewer than 6 joints (youBot): the full pose when reachable; otherwise the tip position and the
//!   tool axis ([`IkOptions::tool_axis`], the tip's z axis by default), reported as
//!   [`IkGoal::PositionAndAxis`] with the remaining orientation residual, so the caller can decide.

pub mod analytic;
pub mod numeric;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

pub use analytic::UrKinematics;
pub use numeric::NumericIk;

use crate::chain::Chain;
use crate::error::KinematicsError;
use crate::fk::Xf;

/// Settings of the IK solvers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkOptions {
    /// Iteration cap of one Levenberg–Marquardt descent.
    pub max_iterations: usize,
    /// Random restarts after the descent from the seed.
    pub max_restarts: usize,
    /// Convergence: position error (m).
    pub position_tolerance: f64,
    /// Convergence: orientation (or axis) error (rad).
    pub orientation_tolerance: f64,
    /// Seed of the random restarts (ChaCha8), so the same query gives the same answer.
    pub rng_seed: u64,
    /// Gain of the null-space pull toward the seed for chains with more than 6 joints (0 disables it).
    pub redundancy_gain: f64,
    /// Starting damping of Levenberg–Marquardt.
    pub initial_damping: f64,
    /// Smallest damping.
    pub min_damping: f64,
    /// Use the closed form when the chain is UR-family.
    pub use_analytic: bool,
    /// For chains with fewer than 6 joints: fall back to position + tool axis when the pose is unreachable.
    pub axis_fallback: bool,
    /// The tool axis in the tip frame used by the position + axis goal.
    pub tool_axis: Vector3<f64>,
    /// The point (tip frame) whose position the position + axis goal keeps: with [`IkOptions::tool_axis`] it names
    /// the line about which a chain with fewer than 6 joints may turn the tip (the tip's origin by default, i.e.
    /// the line through the tip along the axis). A task whose outcome does not change under a turn about some
    /// line of the tool (a strike face's normal through the face, a blade's edge) names that line here.
    #[serde(default = "Vector3::zeros")]
    pub tool_point: Vector3<f64>,
    /// Path tracking ([`IkSolver::track`]) accepts a descent that stopped short of the convergence tolerances
    /// when its residual is within this (m and rad): a descent near a joint limit or a singularity can stall a few
    /// nanometres short of `position_tolerance`, which no path needs.
    #[serde(default = "default_track_tolerance")]
    pub track_tolerance: f64,
    /// Redundant chains (more than 6 joints) tracking a path keep every joint at least this far inside its limits
    /// when the self-motion allows (rad or m; 0 disables it): the null-space pull goes toward the previous
    /// configuration with the joints near a limit moved inward, so that a long rotation (a stirring turn) is spread
    /// over the other joints instead of running one joint into its stop.
    #[serde(default = "default_limit_margin")]
    pub limit_margin: f64,
    /// The position + axis goal of a chain with fewer than 6 joints: how much 1 rad of axis error weighs
    /// against 1 m of position error in the descent (position first: a 5-DoF arm that cannot point the axis
    /// exactly at that position leaves the error in the axis).
    #[serde(default = "default_axis_weight")]
    pub axis_weight: f64,
    /// The position + axis goal: the axis error a solution may keep when the exact axis is out of reach at that
    /// position (rad); its position must still be within [`IkOptions::track_tolerance`].
    #[serde(default = "default_axis_tolerance")]
    pub axis_tolerance: f64,
}

fn default_axis_weight() -> f64 {
    0.02
}

fn default_axis_tolerance() -> f64 {
    5f64.to_radians()
}

fn default_track_tolerance() -> f64 {
    1e-6
}

fn default_limit_margin() -> f64 {
    0.35
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 100,
            max_restarts: 40,
            position_tolerance: 1e-9,
            orientation_tolerance: 1e-9,
            rng_seed: 0x7215_7a12_0000_0004,
            redundancy_gain: 0.2,
            initial_damping: 1e-3,
            min_damping: 1e-12,
            use_analytic: true,
            axis_fallback: true,
            tool_axis: Vector3::z(),
            tool_point: Vector3::zeros(),
            track_tolerance: default_track_tolerance(),
            limit_margin: default_limit_margin(),
            axis_weight: default_axis_weight(),
            axis_tolerance: default_axis_tolerance(),
        }
    }
}

/// What an IK solution reaches.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum IkGoal {
    /// The full tip pose.
    Pose,
    /// The position of `point` and the direction of `axis` (both in the tip frame): the line through `point`
    /// along `axis` is kept, and rotation about it is free.
    PositionAndAxis {
        /// The tool axis in the tip frame.
        axis: Vector3<f64>,
        /// The point of the line whose position is kept, in the tip frame (the tip's origin when zero).
        #[serde(default = "Vector3::zeros")]
        point: Vector3<f64>,
    },
}

impl IkGoal {
    pub(crate) fn axis_or_z(&self) -> Vector3<f64> {
        match self {
            IkGoal::Pose => Vector3::z(),
            IkGoal::PositionAndAxis { axis, .. } => *axis,
        }
    }

    /// The tip-frame point whose position the goal measures (the tip's origin for the full pose).
    pub(crate) fn point_or_origin(&self) -> Vector3<f64> {
        match self {
            IkGoal::Pose => Vector3::zeros(),
            IkGoal::PositionAndAxis { point, .. } => *point,
        }
    }
}

/// One IK solution with its residuals against the requested pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkSolution {
    /// Joint values, base to tip.
    pub q: Vec<f64>,
    /// What was reached: the full pose, or position and tool axis only.
    pub goal: IkGoal,
    /// Distance between the reached and the requested tip position (m); for a position + axis goal, the position
    /// of its point.
    pub position_error: f64,
    /// Rotation angle between the reached and the requested tip orientation (rad).
    pub orientation_error: f64,
    /// Angle between the reached and the requested tool axis (rad).
    pub axis_error: f64,
    /// Solver iterations spent (0 for a closed-form solution that needed no polish).
    pub iterations: usize,
    /// Descents started (seed + restarts); 0 for closed form.
    pub attempts: usize,
}

impl IkSolution {
    /// Whether the full pose was reached.
    pub fn reaches_pose(&self) -> bool {
        self.goal == IkGoal::Pose
    }
}

/// Why IK gave no solution.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The seed had the wrong length or the target was malformed.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    /// No configuration within the limits reaches the goal; `best` is the closest one found.
    #[error(
        "pose unreachable: best position error {:.3e} m, orientation error {:.3e} rad, tool-axis error {:.3e} rad \
         after {} descents",
        .best.position_error, .best.orientation_error, .best.axis_error, .best.attempts
    )]
    Unreachable {
        /// The closest configuration found and its residuals.
        best: Box<IkSolution>,
    },
}

/// IK for one chain: closed form when the chain is UR-family, numerical otherwise.
#[derive(Debug, Clone)]
pub struct IkSolver {
    chain: Chain,
    ur: Option<UrKinematics>,
    options: IkOptions,
}

impl IkSolver {
    /// A solver with default options.
    pub fn new(chain: Chain) -> Self {
        Self::with_options(chain, IkOptions::default())
    }

    /// A solver with `options`.
    pub fn with_options(chain: Chain, options: IkOptions) -> Self {
        let ur = if options.use_analytic { UrKinematics::from_chain(&chain) } else { None };
        IkSolver { chain, ur, options }
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The options.
    pub fn options(&self) -> &IkOptions {
        &self.options
    }

    /// The closed-form data when the chain is UR-family.
    pub fn analytic(&self) -> Option<&UrKinematics> {
        self.ur.as_ref()
    }

    /// The numerical solver over the same chain and options.
    pub fn numeric(&self) -> NumericIk<'_> {
        NumericIk::new(&self.chain, self.options.clone())
    }

    fn check(&self, t: &Pose, seed: &[f64]) -> Result<(), IkError> {
        self.chain.check_len(seed)?;
        if !seed.iter().all(|v| v.is_finite()) {
            return Err(KinematicsError::NonFinite { what: "the seed" }.into());
        }
        if !tristar_geom::pose::is_finite(t) {
            return Err(KinematicsError::NonFinite { what: "the target pose" }.into());
        }
        Ok(())
    }

    fn solution(&self, q: Vec<f64>, target: &Xf, goal: IkGoal, iterations: usize, attempts: usize) -> IkSolution {
        let cur = self.chain.fk_xf(&q);
        let (pe, oe, ae) = numeric::residuals(&cur, target, &goal.axis_or_z(), &goal.point_or_origin());
        IkSolution { q, goal, position_error: pe, orientation_error: oe, axis_error: ae, iterations, attempts }
    }

    /// Closed-form branches within limits, polished, sorted by distance to the seed.
    fn analytic_all(&self, ur: &UrKinematics, target: &Xf, seed: &[f64]) -> Vec<IkSolution> {
        let mut raw = [[0.0; 6]; 8];
        let n = ur.solve_raw_xf(target, seed[5], &mut raw);
        let seed6: [f64; 6] = std::array::from_fn(|i| seed[i]);
        let numeric = self.numeric();
        let mut out: Vec<IkSolution> = Vec::with_capacity(n);
        for q in &raw[..n] {
            let Some(q) = ur.nearest_within_limits(q, &seed6) else { continue };
            let mut sol = self.solution(q.to_vec(), target, IkGoal::Pose, 0, 0);
            if sol.position_error > self.options.position_tolerance
                || sol.orientation_error > self.options.orientation_tolerance
            {
                if sol.position_error > 1e-4 || sol.orientation_error > 1e-4 {
                    continue;
                }
                let (ok, qp) = numeric.polish(target, &sol.q, IkGoal::Pose);
                if !ok {
                    continue;
                }
                sol = self.solution(qp, target, IkGoal::Pose, 1, 1);
            }
            if !out.iter().any(|o| o.q.iter().zip(&sol.q).all(|(a, b)| (a - b).abs() < 1e-9)) {
                out.push(sol);
            }
        }
        out.sort_by(|a, b| distance(&a.q, seed).total_cmp(&distance(&b.q, seed)));
        out
    }

    /// One solution for the tip pose `t_base_tip`, as close to `seed` (e.g. the current configuration) as the
    /// method allows: the nearest closed-form branch for UR-family chains, otherwise the first numerical solution
    /// from the seed or a restart. For chains with fewer than 6 joints the answer may reach only position and
    /// tool axis; check [`IkSolution::goal`].
    pub fn solve(&self, t_base_tip: &Pose, seed: &[f64]) -> Result<IkSolution, IkError> {
        self.solve_with_axis(t_base_tip, seed, &self.options.tool_axis)
    }

    /// [`IkSolver::solve`] with the position + axis goal of a chain with fewer than 6 joints keeping `axis` (tip
    /// frame) in place of [`IkOptions::tool_axis`]: a line whose direction is fixed in the world, not in the tool,
    /// has a tip-frame axis of its own at every pose.
    pub fn solve_with_axis(&self, t_base_tip: &Pose, seed: &[f64], axis: &Vector3<f64>) -> Result<IkSolution, IkError> {
        self.check(t_base_tip, seed)?;
        let target = Xf::from_pose(t_base_tip);
        if let Some(ur) = &self.ur
            && let Some(best) = self.analytic_all(ur, &target, seed).into_iter().next()
        {
            return Ok(best);
        }
        self.solve_numeric(&target, seed, axis)
    }

    pub(crate) fn solve_numeric(&self, target: &Xf, seed: &[f64], axis: &Vector3<f64>) -> Result<IkSolution, IkError> {
        let numeric = self.numeric();
        let restarts = self.options.max_restarts;
        if self.chain.dof() >= 6 || !self.options.axis_fallback {
            return numeric
                .solve_goal(target, seed, IkGoal::Pose, restarts)
                .map_err(|b| IkError::Unreachable { best: Box::new(b) });
        }
        let axis = if axis.norm() > 0.0 { axis.normalize() } else { Vector3::z() };
        // the full pose straight from the seed (cheap, and the usual case on a path)
        if let Ok(full) = numeric.solve_goal(target, seed, IkGoal::Pose, 0) {
            return Ok(full);
        }
        // position + tool axis (as many equations as joints), each hit carried on to the full pose
        let partial = numeric
            .solve_goal_then(
                target,
                seed,
                IkGoal::PositionAndAxis { axis, point: self.options.tool_point },
                restarts,
                true,
            )
            .map_err(|b| IkError::Unreachable { best: Box::new(b) })?;
        if partial.reaches_pose() {
            return Ok(partial);
        }
        // the full pose may still be reachable on a branch the axis descents did not visit
        match numeric.solve_goal(target, seed, IkGoal::Pose, restarts) {
            Ok(full) => Ok(full),
            Err(_) => Ok(partial),
        }
    }

    /// Several distinct solutions: every closed-form branch for UR-family chains (up to 8, nearest the seed
    /// first), otherwise the distinct numerical solutions found from the seed and the restarts.
    pub fn solve_all(&self, t_base_tip: &Pose, seed: &[f64]) -> Result<Vec<IkSolution>, IkError> {
        self.solve_all_with_axis(t_base_tip, seed, &self.options.tool_axis)
    }

    /// [`IkSolver::solve_all`] keeping `axis` (tip frame) in place of [`IkOptions::tool_axis`] (see
    /// [`IkSolver::solve_with_axis`]).
    pub fn solve_all_with_axis(
        &self,
        t_base_tip: &Pose,
        seed: &[f64],
        axis: &Vector3<f64>,
    ) -> Result<Vec<IkSolution>, IkError> {
        self.check(t_base_tip, seed)?;
        let target = Xf::from_pose(t_base_tip);
        if let Some(ur) = &self.ur {
            let all = self.analytic_all(ur, &target, seed);
            if !all.is_empty() {
                return Ok(all);
            }
        }
        let first = self.solve_numeric(&target, seed, axis)?;
        let mut out = vec![first.clone()];
        if self.chain.dof() < 6 && !first.reaches_pose() {
            return Ok(out);
        }
        // more solutions from restarts with other random streams
        let mut opts = self.options.clone();
        for k in 1..8u64 {
            opts.rng_seed = self.options.rng_seed.wrapping_add(k.wrapping_mul(0x9e37_79b9_7f4a_7c15));
            let numeric = NumericIk::new(&self.chain, opts.clone());
            // start from a random configuration of this stream rather than the seed
            let mut start = seed.to_vec();
            numeric.random_q(&mut rand::SeedableRng::seed_from_u64(opts.rng_seed), &mut start);
            if let Ok(s) = numeric.solve_goal(&target, &start, first.goal, 3)
                && !out.iter().any(|o| distance(&o.q, &s.q) < 1e-4)
            {
                out.push(s);
            }
        }
        out.sort_by(|a, b| distance(&a.q, seed).total_cmp(&distance(&b.q, seed)));
        Ok(out)
    }
}

/// Sum of absolute joint differences.
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

impl IkSolver {
    /// Path tracking: the solution for `t_base_tip` that continues from `prev` on the same branch. UR-family
    /// chains take the closed-form branch nearest `prev`; other chains one descent from `prev` (no restarts, which
    /// would jump branches). Chains with fewer than 6 joints may return a position + axis solution.
    pub fn track(&self, t_base_tip: &Pose, prev: &[f64]) -> Result<IkSolution, IkError> {
        self.track_with_axis(t_base_tip, prev, &self.options.tool_axis)
    }

    /// [`IkSolver::track`] keeping `axis` (tip frame) in place of [`IkOptions::tool_axis`] (see
    /// [`IkSolver::solve_with_axis`]).
    pub fn track_with_axis(&self, t_base_tip: &Pose, prev: &[f64], axis: &Vector3<f64>) -> Result<IkSolution, IkError> {
        self.check(t_base_tip, prev)?;
        let target = Xf::from_pose(t_base_tip);
        if let Some(ur) = &self.ur
            && let Some(best) = self.analytic_all(ur, &target, prev).into_iter().next()
        {
            return Ok(best);
        }
        let numeric = self.numeric();
        let near = |s: &IkSolution| {
            s.position_error <= self.options.track_tolerance && s.orientation_error <= self.options.track_tolerance
        };
        let pull = self.limit_avoiding_reference(prev);
        match numeric.solve_goal_pulled(&target, prev, &pull, IkGoal::Pose) {
            Ok(s) => Ok(s),
            Err(best) if near(&best) => Ok(IkSolution { goal: IkGoal::Pose, ..best }),
            Err(best) if self.chain.dof() >= 6 || !self.options.axis_fallback => {
                Err(IkError::Unreachable { best: Box::new(best) })
            }
            Err(_) => {
                let axis = if axis.norm() > 0.0 { axis.normalize() } else { Vector3::z() };
                numeric
                    .solve_goal_then(
                        &target,
                        prev,
                        IkGoal::PositionAndAxis { axis, point: self.options.tool_point },
                        0,
                        true,
                    )
                    .map_err(|b| IkError::Unreachable { best: Box::new(b) })
            }
        }
    }
}

impl IkSolver {
    /// The configuration the null-space pull of a redundant chain goes toward while tracking from `prev`: `prev`
    /// with every joint closer than [`IkOptions::limit_margin`] to a limit moved to that margin (a joint whose
    /// range is narrower than two margins goes to its middle). Non-redundant chains, and a zero margin, pull
    /// toward `prev` itself.
    pub fn limit_avoiding_reference(&self, prev: &[f64]) -> Vec<f64> {
        let m = self.options.limit_margin;
        if self.chain.dof() <= 6 || m <= 0.0 {
            return prev.to_vec();
        }
        prev.iter()
            .zip(self.chain.joints())
            .map(|(&v, j)| {
                if !(j.lower.is_finite() && j.upper.is_finite()) {
                    return v;
                }
                if j.upper - j.lower <= 2.0 * m {
                    return 0.5 * (j.lower + j.upper);
                }
                v.clamp(j.lower + m, j.upper - m)
            })
            .collect()
    }
}
