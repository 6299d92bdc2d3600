//! Where a mobile base stands for a task, and how the arm takes up the tool there ([`hold_tool`]): of the base
//! poses it may stand at, the one from which its best grasp reaches the most of the task's tool poses; then, per
//! execution, the first station whose plan runs in full ([`HeldTool::plan`]). A fixed arm has one base pose and
//! so only chooses its grasp.

use tristar_geom::{Pose, ToolTrajectory};

use crate::arm::Arm;
use crate::execution::{ExecutionError, ExecutionPlan, plan_execution};
use crate::grasp::{GraspScore, ToolModel, best_grasp};

/// How an arm takes up a tool for a task ([`hold_tool`]).
#[derive(Debug, Clone)]
pub struct HeldTool {
    /// The arm at the base pose it stands at for the task (one of [`Arm::bases`]).
    pub arm: Arm,
    /// The grasp `t_ee_tool` it holds the tool with ([`best_grasp`]).
    pub t_ee_tool: Pose,
    /// How well that base and grasp reach the task's tool poses.
    pub score: GraspScore,
    /// The other stations the arm may drive to, best first (by [`GraspScore::better_than`] over the sampled
    /// poses), each with the grasp chosen for it; only stations that reach some of the poses. Empty for a fixed
    /// arm.
    pub alternatives: Vec<(Arm, Pose)>,
}

/// What [`HeldTool::plan`] executes: where the arm stood, the grasp and the plan.
#[derive(Debug, Clone)]
pub struct HeldPlan {
    /// The arm at the base pose the plan runs from.
    pub arm: Arm,
    /// The grasp held there.
    pub t_ee_tool: Pose,
    /// The execution rules' plan.
    pub plan: ExecutionPlan,
}

impl HeldTool {
    /// Plans `candidates` with the execution rules ([`plan_execution`]) from the chosen base, holding the tool
    /// with `t_ee_tool` (the chosen grasp [`HeldTool::t_ee_tool`], or a trial's variation of it), from `q_start`
    /// (the arm's home when `None`).
    ///
    /// The station is chosen per trial, from the trial's own tool trajectories: when the plan at the chosen base
    /// does not run in full (it aborts, or it cuts part of the preparation, contact or finishing) and the arm may
    /// move its base, the mobile base tries its other stations in their order ([`HeldTool::alternatives`]), each
    /// with its own grasp varied the same way (`grasp · t_ee_tool_chosen⁻¹ · t_ee_tool`), and stops at the first
    /// that runs everything. Otherwise the plan that cuts the fewest waypoints wins (the execution rules'
    /// first preference, [`plan_execution`], applied across stations), ties to the earlier station; a plan
    /// always beats an abort. A trial that runs in full where the task placed the arm so never moves, and an arm
    /// that aborts everywhere reports the reasons at its chosen base.
    pub fn plan(
        &self,
        tool: &ToolModel,
        candidates: &[ToolTrajectory],
        t_ee_tool: &Pose,
        q_start: Option<&[f64]>,
    ) -> Result<HeldPlan, ExecutionError> {
        let options = self.arm.execution_options(tool);
        let attempt = |arm: &Arm, t_ee_tool: Pose, q: &[f64]| {
            plan_execution(&arm.robot, candidates, &t_ee_tool, q, &options).map(|plan| HeldPlan {
                arm: arm.clone(),
                t_ee_tool,
                plan,
            })
        };
        let first = attempt(&self.arm, *t_ee_tool, q_start.unwrap_or(&self.arm.q_home));
        match &first {
            Ok(p) if p.waypoints_cut() == 0 => return first,
            Err(ExecutionError::NoViableCandidate { .. }) | Ok(_) => {}
            Err(_) => return first,
        }
        let t_tool_held = self.t_ee_tool.inverse() * t_ee_tool;
        let mut best = first.as_ref().ok().cloned();
        for (arm, grasp) in &self.alternatives {
            let Ok(p) = attempt(arm, grasp * t_tool_held, q_start.unwrap_or(&arm.q_home)) else { continue };
            let cut = p.waypoints_cut();
            if best.as_ref().is_none_or(|b| cut < b.waypoints_cut()) {
                best = Some(p);
            }
            if cut == 0 {
                break;
            }
        }
        best.map_or(first, Ok)
    }
}

impl HeldPlan {
    /// How many waypoints of the preparation, contact and finishing the plan cuts (0: it runs in full;
    /// [`ExecutionPlan::waypoints_cut`]).
    pub fn waypoints_cut(&self) -> usize {
        self.plan.waypoints_cut()
    }
}

/// Every how many tool poses the choice of a station looks at (the grasp is then chosen over all of them).
pub const STATION_POSE_STRIDE: usize = 3;

/// How `arm` takes up `tool` for a task whose tool poses (world frame) are `poses` (the demonstrated keyframes in
/// the scenarios, the candidates' waypoints in the CLI): of the base poses it may stand at ([`Arm::bases`]: its
/// own, then a mobile base's stations), the one from which the best grasp ([`best_grasp`]) reaches the most
/// of the poses, by [`GraspScore::better_than`] (a station must do strictly better than the ones before it, so an
/// arm whose own base reaches everything stays there), and that grasp; the other stations, ranked the same way,
/// are kept for [`HeldTool::plan`]. The stations are compared over every [`STATION_POSE_STRIDE`]-th pose, for
/// speed; the grasp at the chosen one over all of them.
///
/// This is the paper's set-up step in code ("the task configurations of all experiments were within the feasible
/// workspace of the new robots", 3.3): the robot model says where the arm may stand; the task's poses say which
/// of those places serves; no rule knows a robot by name.
pub fn hold_tool(arm: &Arm, tool: &ToolModel, poses: &[Pose]) -> HeldTool {
    let mut ranked: Vec<(GraspScore, Arm, Pose)> = Vec::new();
    if !arm.stations.is_empty() {
        let sample: Vec<Pose> = poses.iter().step_by(STATION_POSE_STRIDE).copied().collect();
        for t_world_base in arm.bases() {
            let at = arm.at_base(t_world_base);
            let (score, grasp) = best_grasp(&at, tool, &sample);
            // insertion keeps earlier bases ahead of later ones that do no better
            let k = ranked.iter().position(|(b, _, _)| score.better_than(b)).unwrap_or(ranked.len());
            ranked.insert(k, (score, at, grasp));
        }
    }
    let mut rest = ranked.into_iter();
    let mut chosen = rest.next().map_or_else(|| arm.clone(), |(_, at, _)| at);
    chosen.stations.clear();
    let alternatives = rest.filter(|(s, _, _)| s.reached > 0).map(|(_, at, grasp)| (at, grasp)).collect();
    let (score, t_ee_tool) = best_grasp(&chosen, tool, poses);
    HeldTool { arm: chosen, t_ee_tool, score, alternatives }
}
