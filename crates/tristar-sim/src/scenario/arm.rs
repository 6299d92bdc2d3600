//! The simulated arm: a robot of tristar-robot at its base pose in the table frame, with a home configuration;
//! and how an arm takes up a tool for a task ([`hold_tool`]): where it stands, how it grasps the tool and what its
//! execution rules keep. The scenarios and the CLI's `apply` and `transfer` share this one path.

use std::path::PathBuf;

use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_robot::{
    CollisionModel, ExecutionError, ExecutionOptions, ExecutionPlan, IkSolver, Placements, Robot, plan_execution,
    shipped_models_dir,
};
use tristar_skill::ToolTrajectory;

use super::setup::arm_grasp_over;
use super::{GraspScore, RobotSpec, ScenarioError};
use crate::world::SceneObject;

/// An arm at its base pose around the table, with its IK solver and a home configuration above the workspace.
#[derive(Debug, Clone)]
pub struct Arm {
    /// The robot of tristar-robot.
    pub robot: Robot,
    /// Where every trial starts: the flange 0.3 m above the workspace centre, pointing down.
    pub q_home: Vec<f64>,
    /// The URDF file the chain came from.
    pub urdf: PathBuf,
    /// How far out along the tip's z axis the gripper closes on a tool handle (m; see
    /// [`tristar_robot::RobotPlacement::grasp_depth`]).
    pub grasp_depth: f64,
    /// Other base poses in the world the arm may stand at (a mobile base's stations, from
    /// [`tristar_robot::RobotPlacement::stations`]); empty for a fixed arm. [`hold_tool`] chooses among them.
    pub stations: Vec<Pose>,
}

impl Arm {
    /// Loads a shipped arm by its name in `models/robots/placements.ron`.
    pub fn shipped(name: &str) -> Result<Self, ScenarioError> {
        let dir = shipped_models_dir();
        let placements =
            Placements::from_file(dir.join("placements.ron")).map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let (chain, t_world_base) =
            placements.load_chain(name, &dir).map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let placement = placements.robot(name).map_err(|e| ScenarioError::Robot(e.to_string()))?;
        let mut arm = Self::new(name, chain, t_world_base, dir.join(&placement.urdf))?;
        arm.grasp_depth = placement.grasp_depth;
        arm.stations = placement.bases().into_iter().skip(1).collect();
        Ok(arm)
    }

    /// The arm a scenario names: shipped, or any URDF chain at a given base pose.
    pub fn from_spec(spec: &RobotSpec) -> Result<Self, ScenarioError> {
        match spec {
            RobotSpec::Shipped(name) => Self::shipped(name),
            RobotSpec::Urdf { path, base_link, tip_link, t_world_base } => {
                let chain = tristar_robot::Chain::from_urdf_file(path, base_link, tip_link)
                    .map_err(|e| ScenarioError::Robot(format!("{}: {e}", path.display())))?;
                Self::new(&spec.label(), chain, t_world_base.to_pose(), path.clone())
            }
        }
    }

    fn new(name: &str, chain: tristar_robot::Chain, t_world_base: Pose, urdf: PathBuf) -> Result<Self, ScenarioError> {
        // The world frame is the table frame: the table top is its z = 0 plane.
        let collision = CollisionModel::at_table(&chain, &t_world_base);
        let solver = IkSolver::new(chain);
        let q_home = home_configuration(&solver, Some(&collision), &t_world_base)
            .map_err(|e| ScenarioError::Robot(format!("{name} cannot reach its home pose: {e}")))?;
        Ok(Self {
            robot: Robot { name: name.to_string(), solver, collision: Some(collision), t_world_base },
            q_home,
            urdf,
            grasp_depth: tristar_robot::default_grasp_depth(),
            stations: Vec::new(),
        })
    }

    /// An arm from its parts (the CLI builds its arms from the command line): the robot at its base, where it
    /// starts, the URDF it came from, its grasp depth and the stations it may move its base to.
    pub fn from_parts(robot: Robot, q_home: Vec<f64>, urdf: PathBuf, grasp_depth: f64, stations: Vec<Pose>) -> Self {
        Self { robot, q_home, urdf, grasp_depth, stations }
    }

    /// The same arm standing at `t_world_base` (one of its stations), with no further stations. Its home
    /// configuration is the IK solution of the home pose from there or, when a low or distant station cannot
    /// reach that pose, the closest configuration the solver found (the move from home to the first waypoint is
    /// a free move for a motion planner, not part of the executed trajectory).
    pub fn at_base(&self, t_world_base: Pose) -> Self {
        // the table stays where it is: the collision model moves into the new base frame
        let collision =
            self.robot.collision.as_ref().map(|_| CollisionModel::at_table(self.robot.solver.chain(), &t_world_base));
        let q_home = match home_configuration(&self.robot.solver, collision.as_ref(), &t_world_base) {
            Ok(q) => q,
            Err(tristar_robot::IkError::Unreachable { best }) => best.q,
            Err(_) => self.q_home.clone(),
        };
        Self {
            robot: Robot { t_world_base, collision, ..self.robot.clone() },
            q_home,
            urdf: self.urdf.clone(),
            grasp_depth: self.grasp_depth,
            stations: Vec::new(),
        }
    }

    /// Every base pose the arm may stand at: its own first, then its stations.
    pub fn bases(&self) -> Vec<Pose> {
        std::iter::once(self.robot.t_world_base).chain(self.stations.iter().copied()).collect()
    }

    /// The tool poses `t_world_tool` of an executed joint trajectory held with `t_ee_tool`.
    pub fn tool_poses(&self, joints: &[Vec<f64>], t_ee_tool: &Pose) -> Vec<Pose> {
        let chain = self.robot.solver.chain();
        joints
            .iter()
            .filter_map(|q| chain.fk(q).ok())
            .map(|t_base_ee| self.robot.t_world_base * t_base_ee * t_ee_tool)
            .collect()
    }

    /// The execution rules' settings for holding `tool`: the defaults, and for an arm with fewer than 6 joints the
    /// tool line to keep when the full pose is out of reach ([`kept_tool_line`]).
    pub fn execution_options(&self, tool: &SceneObject) -> ExecutionOptions {
        let line = kept_tool_line(tool);
        let (tool_axis, world_axis) =
            if line.in_world { (None, Some(line.direction)) } else { (Some(line.direction), None) };
        ExecutionOptions {
            kept_tool_axis: tool_axis,
            kept_tool_point: Some(line.point),
            kept_world_axis: world_axis,
            held_tool_points: tool.mesh.vertices().to_vec(),
            ..ExecutionOptions::default()
        }
    }
}

/// Where every trial starts: the flange 0.3 m above the workspace centre, pointing down; of the IK solutions
/// (nearest q = 0 first) the first that `collision` finds clear of the table and of itself (an elbow-down branch
/// of a table-mounted arm puts its upper arm through the table top), else the nearest.
fn home_configuration(
    solver: &IkSolver,
    collision: Option<&CollisionModel>,
    t_world_base: &Pose,
) -> Result<Vec<f64>, tristar_robot::IkError> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let t_world_home = Pose::from_parts(Translation3::new(0.0, 0.0, 0.3), down);
    let chain = solver.chain();
    let seed = vec![0.0; chain.dof()];
    let target = t_world_base.inverse() * t_world_home;
    let first = solver.solve(&target, &seed)?;
    let Some(model) = collision else { return Ok(first.q) };
    if matches!(model.check(chain, &first.q), Ok(None)) {
        return Ok(first.q);
    }
    let clear = solver
        .solve_all(&target, &seed)
        .ok()
        .and_then(|all| all.into_iter().find(|s| s.reaches_pose() && matches!(model.check(chain, &s.q), Ok(None))));
    Ok(clear.map_or(first.q, |s| s.q))
}

/// How an arm takes up a tool for a task ([`hold_tool`]).
#[derive(Debug, Clone)]
pub struct HeldTool {
    /// The arm at the base pose it stands at for the task (one of [`Arm::bases`]).
    pub arm: Arm,
    /// The grasp `t_ee_tool` it holds the tool with ([`arm_grasp_over`]).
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
    /// The execution rules' settings for the tool held ([`Arm::execution_options`]).
    pub fn execution_options(&self, tool: &SceneObject) -> ExecutionOptions {
        self.arm.execution_options(tool)
    }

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
        tool: &SceneObject,
        candidates: &[ToolTrajectory],
        t_ee_tool: &Pose,
        q_start: Option<&[f64]>,
    ) -> Result<HeldPlan, ExecutionError> {
        let options = self.execution_options(tool);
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
    /// [`tristar_robot::ExecutionPlan::waypoints_cut`]).
    pub fn waypoints_cut(&self) -> usize {
        self.plan.waypoints_cut()
    }
}

/// Every how many tool poses the choice of a station looks at (the grasp is then chosen over all of them).
const STATION_POSE_STRIDE: usize = 3;

/// How `arm` takes up `tool` for a task whose tool poses (world frame) are `poses` (the demonstrated keyframes in
/// the scenarios, the candidates' waypoints in the CLI): of the base poses it may stand at ([`Arm::bases`]: its
/// own, then a mobile base's stations), the one from which the best grasp ([`arm_grasp_over`]) reaches the most
/// of the poses, by [`GraspScore::better_than`] (a station must do strictly better than the ones before it, so an
/// arm whose own base reaches everything stays there), and that grasp; the other stations, ranked the same way,
/// are kept for [`HeldTool::plan`]. The stations are compared over every [`STATION_POSE_STRIDE`]-th pose, for
/// speed; the grasp at the chosen one over all of them.
///
/// This is the paper's set-up step in code ("the task configurations of all experiments were within the feasible
/// workspace of the new robots", 3.3): the robot model says where the arm may stand; the task's poses say which
/// of those places serves; no rule knows a robot by name.
pub fn hold_tool(arm: &Arm, tool: &SceneObject, poses: &[Pose]) -> HeldTool {
    let mut ranked: Vec<(GraspScore, Arm, Pose)> = Vec::new();
    if !arm.stations.is_empty() {
        let sample: Vec<Pose> = poses.iter().step_by(STATION_POSE_STRIDE).copied().collect();
        for t_world_base in arm.bases() {
            let at = arm.at_base(t_world_base);
            let (score, grasp) = arm_grasp_over(&at, tool, &sample);
            // insertion keeps earlier bases ahead of later ones that do no better
            let k = ranked.iter().position(|(b, _, _)| score.better_than(b)).unwrap_or(ranked.len());
            ranked.insert(k, (score, at, grasp));
        }
    }
    let mut rest = ranked.into_iter();
    let mut chosen = rest.next().map_or_else(|| arm.clone(), |(_, at, _)| at);
    chosen.stations.clear();
    let alternatives = rest.filter(|(s, _, _)| s.reached > 0).map(|(_, at, grasp)| (at, grasp)).collect();
    let (score, t_ee_tool) = arm_grasp_over(&chosen, tool, poses);
    HeldTool { arm: chosen, t_ee_tool, score, alternatives }
}

/// A line of a tool, in the tool's frame: the line about which a turn of the tool leaves its task's outcome
/// unchanged ([`kept_tool_line`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolLine {
    /// A point of the line (tool frame).
    pub point: Point3<f64>,
    /// Its direction (unit length): in the tool frame, or in the world when `in_world`.
    pub direction: Vector3<f64>,
    /// Whether the direction is fixed in the world (the line then moves with the point, not with the tool's
    /// orientation).
    pub in_world: bool,
}

/// The line an arm with fewer than 6 joints keeps when it cannot reach a tool pose in full: the tool may turn
/// about it, and the arm's own geometry chooses that turn (the executed waypoints report the residual). It is the
/// line about which a turn leaves what the tool does to the manipulandum unchanged, as the evaluators see it, read
/// off the tool's features, the same for every arm:
///
/// - a striking tool (a `strike_face` feature: knocking): the face's normal through the face. The face's point
///   stays where it was at every waypoint, so the knock lands on the same spot from the same direction; the
///   head of a hammer or gavel is round about that line, so no other part of it comes nearer the target.
/// - a blade (`edge_start` and `edge_end`: cutting): the edge's line. The edge sweeps the same cut at the same
///   depth; only the blade's flat tilts about it.
/// - a stirrer (a tool whose sidecar names stirring as its task, with a `tip`): the vertical through its tip, a
///   line fixed in the world. The tip stirs the same circle at the same depth whichever way the shaft leans
///   about the vertical; the arm leans it toward itself rather than keeping the demonstrated lean, which turns
///   once about the bowl with the stir.
/// - any other tool (stirring, pushing, scooping, writing): the `handle` feature's line (its point along its
///   direction; the tool frame's z axis when the tool names no handle). Those tools work along their long axis
///   (a stirrer's or a spatula's shaft, a plunger's stick, a pen's or brush's axis, a scoop's handle), most of
///   them round about it, and their contact lies on or near it.
///
/// Before, every tool kept its handle's axis: a gavel rolled its head about the handle and the strike face landed
/// 20 mm from the target, a knife swung its edge about the spine.
pub fn kept_tool_line(tool: &SceneObject) -> ToolLine {
    let spec = &tool.spec;
    let unit =
        |d: Option<Vector3<f64>>| d.and_then(|d| d.try_normalize(1e-12)).filter(|d| d.iter().all(|v| v.is_finite()));
    if let Some(face) = spec.feature("strike_face")
        && let Some(direction) = unit(face.direction)
    {
        return ToolLine { point: face.point, direction, in_world: false };
    }
    if let (Some(a), Some(b)) = (spec.feature("edge_start"), spec.feature("edge_end"))
        && let Some(direction) = unit(Some(b.point - a.point))
    {
        return ToolLine { point: a.point, direction, in_world: false };
    }
    if spec.task == crate::Task::Stirring
        && let Some(tip) = spec.feature("tip")
    {
        return ToolLine { point: tip.point, direction: Vector3::z(), in_world: true };
    }
    let handle = spec.feature("handle");
    ToolLine {
        point: handle.map(|f| f.point).unwrap_or_else(Point3::origin),
        direction: unit(handle.and_then(|f| f.direction)).unwrap_or_else(Vector3::z),
        in_world: false,
    }
}
