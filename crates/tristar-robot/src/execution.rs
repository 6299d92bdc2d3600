//! The paper's execution rules (2.2.2, 2.4): from candidate tool trajectories to one joint trajectory.
//!
//! Given candidate [`ToolTrajectory`]s (one per contact pose) and the grasp `t_ee_tool` (the tool's pose in the
//! end-effector frame, i.e. the chain's tip):
//!
//! 1. every tool pose becomes an end-effector pose, `t_world_ee = t_world_tool * t_ee_tool⁻¹`, in the arm's base
//!    frame `t_base_ee = t_world_base⁻¹ * t_world_ee`; consecutive poses further apart than the sampling step
//!    (1 mm / 1 degree by default) are filled in by interpolation;
//! 2. a candidate is **viable** only if its functional component can be executed in full: from one of the IK
//!    solutions of its first functional pose, every functional pose is reached on the same branch, within the
//!    joint limits and the joint-step bound, without collision;
//! 3. among viable candidates the one needing the **least joint motion** is chosen. The measure is the sum of
//!    absolute joint changes, `Σ_k Σ_i |q_k,i − q_k−1,i|`, along the executed joint path, starting from the
//!    current configuration (so the move to the first executed waypoint counts). Two things come before it:
//!    a plan (candidate and start) that **cuts fewer** poses of the preparation, contact and finishing beats one
//!    that cuts more (by the triangle inequality a plan that skips its preparation always moves less, so least
//!    motion alone prefers cutting; a redundant arm whose functional start lies at a joint limit then ran only
//!    its functional component); then, for an arm with fewer than 6 joints, a plan whose functional component
//!    runs as planned (orientation residual within [`ExecutionOptions::adjustment_tolerance`]) beats one the arm
//!    can only run adjusted (position and the kept tool line, the turn about it left to the arm: the paper's
//!    "slightly adjust a trajectory", 1.4);
//! 4. if none is viable the plan is refused with each candidate's reason ([`ExecutionError::NoViableCandidate`]);
//! 5. otherwise as much of the other components as possible is executed: the preparation and contact poses are
//!    tracked backwards from the functional start and the finishing poses forwards from its end, and each stops
//!    at its first failing pose; what is cut is reported ([`Cut`]). The robot moves from the current configuration
//!    straight (in joint space) to the first executed pose; that transition is not collision-checked here (it is
//!    a free move for a motion planner).
//!
//! Arms with fewer than 6 joints may execute waypoints with position and tool axis only (see
//! [`PathOptions::accept_position_and_axis`]); each [`ExecutedWaypoint`] carries its orientation residual. What
//! they keep is a line of the tool ([`ExecutionOptions::kept_tool_axis`] through
//! [`ExecutionOptions::kept_tool_point`], or a direction fixed in the world, [`ExecutionOptions::kept_world_axis`]):
//! the task's invariant line, about which the arm's geometry chooses the turn.

use serde::{Deserialize, Serialize};
use tristar_geom::Pose;
use tristar_geom::{Component, ToolTrajectory};

use crate::collision::CollisionModel;
use crate::ik::{IkSolver, distance};
use crate::path::{FailureReason, PathOptions, interpolate, plan_path_within};

/// An arm standing in the world: its IK solver (which holds the chain), optional collision model and base pose.
#[derive(Debug, Clone)]
pub struct Robot {
    /// Short name, for reports.
    pub name: String,
    /// IK over the base-to-end-effector chain.
    pub solver: IkSolver,
    /// Collision shapes and table (in the chain's base frame), if checked.
    pub collision: Option<CollisionModel>,
    /// The pose of the chain's base link in the world, `t_world_base`.
    pub t_world_base: Pose,
}

/// Settings of [`plan_execution`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutionOptions {
    /// Path tracking settings (joint-step bound, position + axis acceptance).
    pub path: PathOptions,
    /// Largest distance between consecutive end-effector poses before interpolation fills in (m).
    pub max_translation_step: f64,
    /// Largest rotation between consecutive end-effector poses before interpolation fills in (rad).
    pub max_rotation_step: f64,
    /// How many IK solutions of the first functional pose are tried as starts of the functional path.
    pub max_start_solutions: usize,
    /// For arms with fewer than 6 joints: the tool axis (a direction in the **tool** frame) that is kept when
    /// the full pose is out of reach, i.e. the axis the task needs (a stirrer's shaft, a pen's axis); it is
    /// turned into the end-effector frame with the grasp. `None`: the solver's own [`IkOptions::tool_axis`]
    /// (the tip's z axis by default). Ignored for arms with 6 or more joints.
    ///
    /// [`IkOptions::tool_axis`]: crate::IkOptions::tool_axis
    #[serde(default)]
    pub kept_tool_axis: Option<nalgebra::Vector3<f64>>,
    /// With [`ExecutionOptions::kept_tool_axis`]: a point (in the **tool** frame) of the line about which the
    /// tool may turn, i.e. the point whose position is kept with the axis; the rotation an arm with fewer than 6
    /// joints is free to choose is then about the line through it along the axis. It is the task's invariant
    /// line: a turn about a strike face's normal through the face leaves a knock where it was, a turn about a
    /// blade's edge leaves the cut. `None`: the end effector's origin (the line through the tip along the axis).
    #[serde(default)]
    pub kept_tool_point: Option<nalgebra::Point3<f64>>,
    /// For arms with fewer than 6 joints: a direction fixed in the **world** (e.g. the vertical) in place of
    /// [`ExecutionOptions::kept_tool_axis`]: the tool may turn about the line through
    /// [`ExecutionOptions::kept_tool_point`] along it, pose by pose (a stirrer's tip may lean its shaft any way
    /// about the vertical through it). Ignored for arms with 6 or more joints.
    #[serde(default)]
    pub kept_world_axis: Option<nalgebra::Vector3<f64>>,
    /// The orientation residual (rad) up to which a functional component counts as executed as planned rather
    /// than adjusted: an arm with fewer than 6 joints that reaches only position and tool axis leaves the roll
    /// about the axis to its own geometry. Viable candidates executed as planned are preferred to adjusted ones
    /// (least joint motion within each group). The default, 0.05 rad, is the orientation goal tolerance the
    /// authors' code gave MoveIt for the youBot.
    #[serde(default = "default_adjustment_tolerance")]
    pub adjustment_tolerance: f64,
    /// The held tool's shape for the collision check against the table: points in the **tool** frame (its mesh's
    /// vertices), carried with the grasp. Empty (the default): the tool is not checked. Checked only when the
    /// robot has a collision model with a table ([`CollisionModel::with_held_tool`]).
    #[serde(default)]
    pub held_tool_points: Vec<nalgebra::Point3<f64>>,
    /// How far below the table top the held tool may reach before it counts as a collision (m): tools that work on
    /// the table top (a plunger pushing a block, a knife cutting down to it) touch it, and in the kinematic
    /// simulation a strike runs on through its target (the bad-input catalogue's control knocking, learned from
    /// hand-made demonstrations, reached 10.4 mm under it before they were raised). Default 0.01.
    #[serde(default = "default_held_tool_allowance")]
    pub held_tool_allowance: f64,
}

fn default_adjustment_tolerance() -> f64 {
    0.05
}

/// The default [`ExecutionOptions::held_tool_allowance`] (m).
pub fn default_held_tool_allowance() -> f64 {
    0.01
}

impl Default for ExecutionOptions {
    fn default() -> Self {
        ExecutionOptions {
            path: PathOptions::default(),
            max_translation_step: 1e-3,
            max_rotation_step: 1f64.to_radians(),
            max_start_solutions: 8,
            kept_tool_axis: None,
            kept_tool_point: None,
            kept_world_axis: None,
            adjustment_tolerance: default_adjustment_tolerance(),
            held_tool_points: Vec::new(),
            held_tool_allowance: default_held_tool_allowance(),
        }
    }
}

/// One executed waypoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutedWaypoint {
    /// The component it belongs to.
    pub component: Component,
    /// Index of the tool-trajectory waypoint it reaches; `None` for a pose interpolated before that waypoint.
    pub waypoint: Option<usize>,
    /// The end-effector pose in the arm's base frame.
    pub t_base_ee: Pose,
    /// Joint values.
    pub q: Vec<f64>,
    /// Angle between the reached and the wanted end-effector orientation (rad): zero up to the IK tolerance,
    /// except where an arm with fewer than 6 joints reached only position and tool axis.
    pub orientation_error: f64,
}

/// Part of a component that was not executed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cut {
    /// The component.
    pub component: Component,
    /// Tool-trajectory waypoints of the component that were cut.
    pub waypoints_cut: usize,
    /// Waypoints the component has.
    pub waypoints_total: usize,
    /// Index of the tool-trajectory waypoint where tracking stopped (the first one not executed, counting from
    /// the functional component outward).
    pub first_failing_waypoint: usize,
    /// Why tracking stopped there.
    pub reason: FailureReason,
}

/// What happened to one candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateReport {
    /// Index in the candidate list.
    pub candidate: usize,
    /// Whether the functional component executes in full.
    pub viable: bool,
    /// Joint motion of the best plan found for this candidate (viable ones only; starts that could not beat the
    /// chosen plan were not planned to the end).
    pub joint_motion: Option<f64>,
    /// For a candidate that is not viable: the tool-trajectory waypoint of the functional component that failed
    /// first (from the nearest start) and why.
    pub failure: Option<(usize, FailureReason)>,
    /// The planner stopped before knowing whether this candidate is viable, because every plan it could have
    /// needs more joint motion than the chosen one (branch and bound; never set when nothing is viable).
    pub pruned: bool,
}

/// The chosen execution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExecutionPlan {
    /// The candidate chosen.
    pub candidate: usize,
    /// The executed waypoints in order, from the first executed one.
    pub waypoints: Vec<ExecutedWaypoint>,
    /// Sum of absolute joint changes from the current configuration along `waypoints` (rad + m).
    pub joint_motion: f64,
    /// What was cut from the other components (empty when everything runs).
    pub cuts: Vec<Cut>,
    /// Every candidate's outcome.
    pub reports: Vec<CandidateReport>,
}

impl ExecutionPlan {
    /// The joint trajectory, one configuration per executed waypoint.
    pub fn joint_trajectory(&self) -> Vec<Vec<f64>> {
        self.waypoints.iter().map(|w| w.q.clone()).collect()
    }

    /// How many waypoints of the preparation, contact and finishing the plan cuts, over all [`Self::cuts`] (0: it
    /// runs in full).
    pub fn waypoints_cut(&self) -> usize {
        self.cuts.iter().map(|c| c.waypoints_cut).sum()
    }
}

/// Why nothing can be executed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExecutionError {
    /// The candidate list is empty.
    #[error("no candidate tool trajectories were given")]
    NoCandidates,
    /// The current configuration or the grasp is malformed.
    #[error("bad input: {0}")]
    BadInput(String),
    /// No candidate's functional component can be executed in full: the robot aborts.
    #[error("aborted: no candidate's functional component can be executed in full ({})", summary(.reports))]
    NoViableCandidate {
        /// Each candidate's reason.
        reports: Vec<CandidateReport>,
    },
}

fn summary(reports: &[CandidateReport]) -> String {
    reports
        .iter()
        .map(|r| match &r.failure {
            Some((w, why)) => format!("candidate {}: functional waypoint {w}: {why}", r.candidate),
            None => format!("candidate {}: not viable", r.candidate),
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// A dense end-effector pose with its label.
#[derive(Debug, Clone, Copy)]
struct Dense {
    pose: Pose,
    component: Component,
    waypoint: Option<usize>,
    /// The tool-trajectory waypoint this pose leads to (itself when original).
    target: usize,
}

fn densify(traj: &ToolTrajectory, t_base_world: &Pose, t_tool_ee: &Pose, opts: &ExecutionOptions) -> Vec<Dense> {
    let mut out: Vec<Dense> = Vec::new();
    for (i, w) in traj.waypoints().iter().enumerate() {
        let pose = t_base_world * w.t_world_tool * t_tool_ee;
        if let Some(last) = out.last().copied() {
            let between = interpolate(&last.pose, &pose, opts.max_translation_step, opts.max_rotation_step);
            let n = between.len();
            for p in between.into_iter().take(n.saturating_sub(1)) {
                out.push(Dense { pose: p, component: w.component, waypoint: None, target: i });
            }
        }
        out.push(Dense { pose, component: w.component, waypoint: Some(i), target: i });
    }
    out
}

struct CandidatePlan {
    /// Dense indices executed, in order, with their joint values.
    executed: Vec<(usize, Vec<f64>)>,
    motion: f64,
    /// Whether the functional component needed an adjustment (a residual over the adjustment tolerance).
    adjusted: bool,
    /// Dense poses of the other components not executed (cut).
    cut: usize,
    /// (dense index where the backward tracking stopped, reason), (dense index where the forward one stopped, reason)
    before_cut: Option<(usize, FailureReason)>,
    after_cut: Option<(usize, FailureReason)>,
}

/// A candidate's densified end-effector path and where its functional component lies in it.
struct Prepared {
    dense: Vec<Dense>,
    poses: Vec<Pose>,
    /// The kept axis in the tip frame, pose by pose, when it is fixed in the world.
    axes: Option<Vec<nalgebra::Vector3<f64>>>,
    f0: usize,
    f1: usize,
}

/// `world_axis`: a kept direction fixed in the world, here in the base frame.
fn prepare(dense: Vec<Dense>, world_axis: Option<&nalgebra::Vector3<f64>>) -> Result<Prepared, (usize, FailureReason)> {
    let is_functional = |d: &Dense| d.component == Component::Functional;
    let (Some(f0), Some(f1)) = (dense.iter().position(is_functional), dense.iter().rposition(is_functional)) else {
        return Err((0, FailureReason::BadInput("no functional waypoint".to_string())));
    };
    let poses: Vec<Pose> = dense.iter().map(|d| d.pose).collect();
    let axes = world_axis.map(|u| poses.iter().map(|p| p.rotation.inverse_transform_vector(u)).collect());
    Ok(Prepared { dense, poses, axes, f0, f1 })
}

/// The starts of a candidate's functional path: the IK solutions of its first functional pose that the options
/// accept, in the solver's order.
fn starts_of(
    robot: &Robot,
    p: &Prepared,
    q_current: &[f64],
    opts: &ExecutionOptions,
) -> Result<Vec<Vec<f64>>, (usize, FailureReason)> {
    let solved = match &p.axes {
        Some(axes) => robot.solver.solve_all_with_axis(&p.poses[p.f0], q_current, &axes[p.f0]),
        None => robot.solver.solve_all(&p.poses[p.f0], q_current),
    };
    let starts = match solved {
        Ok(s) => s,
        Err(crate::ik::IkError::Unreachable { best }) => {
            return Err((
                p.f0,
                FailureReason::Unreachable {
                    position_error: best.position_error,
                    orientation_error: best.orientation_error,
                },
            ));
        }
        Err(e) => return Err((p.f0, FailureReason::BadInput(e.to_string()))),
    };
    let out: Vec<Vec<f64>> = starts
        .into_iter()
        .take(opts.max_start_solutions.max(1))
        .filter(|s| opts.path.accept_position_and_axis || s.reaches_pose())
        .map(|s| s.q)
        .collect();
    if out.is_empty() {
        return Err((p.f0, FailureReason::BadInput("no usable start solution".to_string())));
    }
    Ok(out)
}

/// What planning from one start gave.
enum StartOutcome {
    /// The functional component runs in full: the whole plan.
    Viable(CandidatePlan),
    /// The functional component fails at this dense index.
    Failed(usize, FailureReason),
    /// The plan would need more joint motion than `budget`: it cannot be the chosen one.
    Pruned,
}

/// Plans one candidate from one start configuration, giving up once the joint motion provably exceeds `budget`.
fn plan_from_start(
    robot: &Robot,
    p: &Prepared,
    start: &[f64],
    q_current: &[f64],
    opts: &ExecutionOptions,
    budget: f64,
) -> StartOutcome {
    let solver = &robot.solver;
    let collision = robot.collision.as_ref();
    let strict = PathOptions { bound_first_step: true, ..opts.path.clone() };
    let chain = solver.chain();
    let functional_poses = &p.poses[p.f0..=p.f1];
    let functional_axes = p.axes.as_ref().map(|a| &a[p.f0..=p.f1]);
    // The functional component in full, from this start; if it runs into a limit, from the same configuration
    // with the last joint a turn further either way (a joint with more than one turn of range reaches the same
    // pose at q and q ± 2π, and a tool that turns, as in stirring or screw-driving, needs the right one).
    // The joint motion of any plan from a start `q` is at least `distance(q_current, q)` (the L1 triangle
    // inequality over the preparation) plus the functional path's own motion: that is the bound pruned against.
    let try_from = |q: &[f64]| {
        let lower = distance(q_current, q);
        if lower > budget {
            return None;
        }
        plan_path_within(solver, collision, functional_poses, functional_axes, q, &strict, budget - lower)
    };
    let mut tries = vec![start.to_vec()];
    if let Some(last) = chain.dof().checked_sub(1) {
        for shift in [std::f64::consts::TAU, -std::f64::consts::TAU] {
            let mut q = start.to_vec();
            q[last] += shift;
            if chain.joints()[last].within_limits(q[last], 1e-9) {
                tries.push(q);
            }
        }
    }
    let (mut pruned, mut failure, mut functional) = (false, None, None);
    for q in &tries {
        match try_from(q) {
            None => pruned = true,
            Some(path) => match &path.failure {
                None => {
                    functional = Some(path);
                    break;
                }
                Some(f) => {
                    failure.get_or_insert((p.f0 + f.index, f.reason.clone()));
                }
            },
        }
    }
    let functional = match (functional, failure) {
        (Some(f), _) => f,
        _ if pruned => return StartOutcome::Pruned,
        (None, Some((k, reason))) => return StartOutcome::Failed(k, reason),
        (None, None) => return StartOutcome::Pruned,
    };
    // preparation + contact backwards from the functional start
    let before_idx: Vec<usize> = (0..p.f0).rev().collect();
    let before_poses: Vec<Pose> = before_idx.iter().map(|&k| p.poses[k]).collect();
    let before_axes: Option<Vec<_>> = p.axes.as_ref().map(|a| before_idx.iter().map(|&k| a[k]).collect());
    let unbounded = "an infinite motion budget is never exceeded";
    let before = plan_path_within(
        solver,
        collision,
        &before_poses,
        before_axes.as_deref(),
        &functional.q[0],
        &strict,
        f64::INFINITY,
    )
    .expect(unbounded);
    // finishing forwards from the functional end
    let after_poses = &p.poses[p.f1 + 1..];
    let after_axes = p.axes.as_ref().map(|a| &a[p.f1 + 1..]);
    let last = functional.q.last().expect("a complete functional path has a configuration per pose");
    let after =
        plan_path_within(solver, collision, after_poses, after_axes, last, &strict, f64::INFINITY).expect(unbounded);

    let mut executed: Vec<(usize, Vec<f64>)> = Vec::with_capacity(before.q.len() + functional.q.len() + after.q.len());
    for (k, q) in before.q.iter().enumerate().rev() {
        executed.push((before_idx[k], q.clone()));
    }
    for (k, q) in functional.q.iter().enumerate() {
        executed.push((p.f0 + k, q.clone()));
    }
    for (k, q) in after.q.iter().enumerate() {
        executed.push((p.f1 + 1 + k, q.clone()));
    }
    let mut motion = 0.0;
    let mut prev = q_current;
    for (_, q) in &executed {
        motion += distance(prev, q);
        prev = q;
    }
    if motion > budget {
        return StartOutcome::Pruned;
    }
    let cut = (before_poses.len() - before.q.len()) + (after_poses.len() - after.q.len());
    StartOutcome::Viable(CandidatePlan {
        executed,
        motion,
        adjusted: functional.max_orientation_error > opts.adjustment_tolerance,
        cut,
        before_cut: before.failure.map(|f| (before_idx[f.index], f.reason)),
        after_cut: after.failure.map(|f| (p.f1 + 1 + f.index, f.reason)),
    })
}

fn cuts_of(traj: &ToolTrajectory, dense: &[Dense], plan: &CandidatePlan) -> Vec<Cut> {
    let mut cuts = Vec::new();
    let executed: std::collections::HashSet<usize> =
        plan.executed.iter().filter_map(|(k, _)| dense[*k].waypoint).collect();
    let mut push = |component: Component, stop: &Option<(usize, FailureReason)>, backwards: bool| {
        let range = traj.range(component);
        let total = range.len();
        let cut = range.clone().filter(|i| !executed.contains(i)).count();
        if cut > 0
            && let Some((k, reason)) = stop
        {
            // an interpolated pose lies between waypoints target-1 and target; going backwards the first
            // original waypoint not executed is the earlier one
            let d = dense[*k];
            let first_failing_waypoint =
                if backwards && d.waypoint.is_none() { d.target.saturating_sub(1) } else { d.target };
            cuts.push(Cut {
                component,
                waypoints_cut: cut,
                waypoints_total: total,
                first_failing_waypoint,
                reason: reason.clone(),
            });
        }
    };
    push(Component::Preparation, &plan.before_cut, true);
    push(Component::Contact, &plan.before_cut, true);
    push(Component::Finishing, &plan.after_cut, false);
    cuts
}

/// The kept world axis in the base frame, for an arm with fewer than 6 joints that keeps one.
fn kept_world_axis_in_base(
    dof: usize,
    t_base_world: &Pose,
    options: &ExecutionOptions,
) -> Result<Option<nalgebra::Vector3<f64>>, ExecutionError> {
    match options.kept_world_axis {
        Some(u) if dof < 6 => {
            let Some(u) = u.try_normalize(1e-12).filter(|a| a.iter().all(|v| v.is_finite())) else {
                return Err(ExecutionError::BadInput(format!("the kept world axis {u:?} is not a direction")));
            };
            Ok(Some(t_base_world.rotation * u))
        }
        _ => Ok(None),
    }
}

/// `robot` as the plan uses it, when it differs: an arm with fewer than 6 joints keeps the task's tool line (its
/// axis through its point), the same line in the end-effector frame; the held tool joins the collision check
/// against the table.
fn adapted_robot(robot: &Robot, t_ee_tool: &Pose, options: &ExecutionOptions) -> Result<Option<Robot>, ExecutionError> {
    let chain = robot.solver.chain();
    let mut adapted: Option<Robot> = None;
    if let Some(axis) = options.kept_tool_axis.or(options.kept_world_axis.map(|_| nalgebra::Vector3::z()))
        && chain.dof() < 6
    {
        let axis_ee = t_ee_tool.rotation * axis;
        let Some(axis_ee) = axis_ee.try_normalize(1e-12).filter(|a| a.iter().all(|v| v.is_finite())) else {
            return Err(ExecutionError::BadInput(format!("the kept tool axis {axis:?} is not a direction")));
        };
        let point_ee = match options.kept_tool_point {
            Some(p) if p.iter().all(|v| v.is_finite()) => (t_ee_tool * p).coords,
            Some(p) => return Err(ExecutionError::BadInput(format!("the kept tool point {p:?} is not finite"))),
            None => nalgebra::Vector3::zeros(),
        };
        let ik = crate::IkOptions { tool_axis: axis_ee, tool_point: point_ee, ..robot.solver.options().clone() };
        adapted = Some(Robot { solver: IkSolver::with_options(chain.clone(), ik), ..robot.clone() });
    }
    let current = adapted.as_ref().unwrap_or(robot);
    if let Some(model) = &current.collision
        && !options.held_tool_points.is_empty()
    {
        let model = model.with_held_tool(chain, &options.held_tool_points, t_ee_tool, options.held_tool_allowance);
        adapted = Some(Robot { collision: Some(model), ..current.clone() });
    }
    Ok(adapted)
}

/// Applies the execution rules (module docs) to `candidates` for `robot`, holding the tool with `t_ee_tool`,
/// starting from `q_current`.
pub fn plan_execution(
    robot: &Robot,
    candidates: &[ToolTrajectory],
    t_ee_tool: &Pose,
    q_current: &[f64],
    options: &ExecutionOptions,
) -> Result<ExecutionPlan, ExecutionError> {
    if candidates.is_empty() {
        return Err(ExecutionError::NoCandidates);
    }
    let chain = robot.solver.chain();
    if q_current.len() != chain.dof() || !q_current.iter().all(|v| v.is_finite()) {
        return Err(ExecutionError::BadInput(format!(
            "the current configuration must hold {} finite joint values, got {:?}",
            chain.dof(),
            q_current
        )));
    }
    if !tristar_geom::pose::is_finite(t_ee_tool) || !tristar_geom::pose::is_finite(&robot.t_world_base) {
        return Err(ExecutionError::BadInput("the grasp t_ee_tool or the base pose holds a non-finite number".into()));
    }
    let t_tool_ee = t_ee_tool.inverse();
    let t_base_world = robot.t_world_base.inverse();
    let world_axis = kept_world_axis_in_base(chain.dof(), &t_base_world, options)?;
    let adapted = adapted_robot(robot, t_ee_tool, options)?;
    let robot = adapted.as_ref().unwrap_or(robot);
    // Branch and bound over (candidate, start) pairs, nearest starts first: a pair whose lower bound on joint
    // motion exceeds the best plan found cannot be chosen, so it is not planned (or planned only until its
    // motion passes the best). The choice is the same as planning every pair: least motion, ties to the lower
    // (candidate, start) index.
    let mut prepared: Vec<Option<Prepared>> = Vec::with_capacity(candidates.len());
    let mut reports: Vec<CandidateReport> = (0..candidates.len())
        .map(|c| CandidateReport { candidate: c, viable: false, joint_motion: None, failure: None, pruned: false })
        .collect();
    let mut queue: Vec<(f64, usize, usize, Vec<f64>)> = Vec::new();
    for (c, traj) in candidates.iter().enumerate() {
        let dense = densify(traj, &t_base_world, &t_tool_ee, options);
        let p = match prepare(dense, world_axis.as_ref()) {
            Ok(p) => p,
            Err((k, reason)) => {
                reports[c].failure = Some((k, reason));
                prepared.push(None);
                continue;
            }
        };
        match starts_of(robot, &p, q_current, options) {
            Ok(starts) => {
                for (s, q) in starts.into_iter().enumerate() {
                    queue.push((distance(q_current, &q), c, s, q));
                }
            }
            Err((k, reason)) => reports[c].failure = Some((p.dense.get(k).map(|d| d.target).unwrap_or(0), reason)),
        }
        prepared.push(Some(p));
    }
    queue.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut best: Option<(usize, usize, CandidatePlan)> = None;
    for (lower, c, s, q) in &queue {
        let Some(p) = prepared[*c].as_ref() else { continue };
        // A plan that cuts something or is adjusted bounds nothing: a plan that runs more of the trajectory, or
        // runs it as planned, beats it whatever its motion.
        let budget = best.as_ref().filter(|b| !b.2.adjusted && b.2.cut == 0).map_or(f64::INFINITY, |b| b.2.motion);
        if *lower > budget {
            if !reports[*c].viable {
                reports[*c].pruned = true;
            }
            continue;
        }
        match plan_from_start(robot, p, q, q_current, options, budget) {
            StartOutcome::Viable(plan) => {
                let r = &mut reports[*c];
                r.viable = true;
                r.failure = None;
                r.pruned = false;
                r.joint_motion = Some(r.joint_motion.map_or(plan.motion, |m: f64| m.min(plan.motion)));
                let better = best.as_ref().is_none_or(|(bc, bs, b)| {
                    (plan.cut, plan.adjusted)
                        .cmp(&(b.cut, b.adjusted))
                        .then(plan.motion.total_cmp(&b.motion))
                        .then((*c, *s).cmp(&(*bc, *bs)))
                        == std::cmp::Ordering::Less
                });
                if better {
                    best = Some((*c, *s, plan));
                }
            }
            StartOutcome::Failed(k, reason) => {
                let r = &mut reports[*c];
                if !r.viable && r.failure.is_none() {
                    r.failure = Some((p.dense.get(k).map(|d| d.target).unwrap_or(0), reason));
                }
            }
            StartOutcome::Pruned => {
                if !reports[*c].viable {
                    reports[*c].pruned = true;
                }
            }
        }
    }
    // A candidate that was pruned is not known to fail: drop a failure seen from one of its other starts.
    for r in &mut reports {
        if r.pruned {
            r.failure = None;
        }
    }
    let best = best.and_then(|(c, _, plan)| prepared[c].take().map(|p| (c, p.dense, plan)));
    let Some((candidate, dense, plan)) = best else {
        return Err(ExecutionError::NoViableCandidate { reports });
    };
    let cuts = cuts_of(&candidates[candidate], &dense, &plan);
    let waypoints = plan
        .executed
        .iter()
        .map(|(k, q)| ExecutedWaypoint {
            component: dense[*k].component,
            waypoint: dense[*k].waypoint,
            t_base_ee: dense[*k].pose,
            q: q.clone(),
            orientation_error: chain.fk(q).map(|t| t.rotation.angle_to(&dense[*k].pose.rotation)).unwrap_or(f64::NAN),
        })
        .collect();
    Ok(ExecutionPlan { candidate, waypoints, joint_motion: plan.motion, cuts, reports })
}
