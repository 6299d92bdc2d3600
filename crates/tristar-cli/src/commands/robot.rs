//! What `apply` and `transfer` share: choosing the arm (a shipped one by name, or any URDF chain), its base pose,
//! its start configuration and the grasp, and running the execution rules of `tristar_robot::plan_execution` on a
//! skill's candidates.
//!
//! The world frame is the frame of the task configurations and the demonstrations; for the shipped arms it is the
//! table frame of `models/robots/placements.ron` (origin on the table top at the workspace centre, z up).

use std::path::PathBuf;

use tristar_geom::Pose;
use tristar_robot::{
    Arm, CandidateReport, Chain, CollisionModel, ExecutionError, ExecutionOptions, ExecutionPlan, HeldTool, IkSolver,
    Placements, Robot, ToolModel, hold_tool, home_configuration, home_seed, plan_execution,
};
use tristar_skill::object::SceneObject;
use tristar_skill::{Candidate, Skill, ToolTrajectory};

use super::{Failure, bad, models_dir, parse_list, parse_pose};

/// The options that name any serial arm by its URDF alone (Star 3's "fourth arm"), shared by `apply`, `transfer`
/// (in [`RobotArgs`]) and `simulate`: `--robot URDF --base LINK --tip LINK [--base-pose POSE]`.
#[derive(Debug, Clone, clap::Args)]
pub struct UrdfArmArgs {
    /// The arm's URDF file (any serial chain; give --base and --tip).
    #[arg(long, value_name = "URDF", requires_all = ["base", "tip"])]
    pub robot: Option<PathBuf>,
    /// The base link of --robot.
    #[arg(long, value_name = "LINK", requires = "robot")]
    pub base: Option<String>,
    /// The tip (end-effector, flange) link of --robot; the grasp is the tool's pose in this link's frame.
    #[arg(long, value_name = "LINK", requires = "robot")]
    pub tip: Option<String>,
    /// The pose of --robot's base link in the world (table) frame, x,y,z,qx,qy,qz,qw (m; quaternion x y z w).
    /// Default: the identity (the base at the workspace centre, where few arms can work: give where it stands).
    #[arg(long, value_name = "POSE", allow_hyphen_values = true, requires = "robot")]
    pub base_pose: Option<String>,
}

/// The options that choose an arm and how it holds the tool.
#[derive(Debug, Clone, clap::Args)]
pub struct RobotArgs {
    /// Any arm by its URDF: --robot, --base, --tip, --base-pose.
    #[command(flatten)]
    pub urdf: UrdfArmArgs,
    /// A shipped arm by its name in the placements file (ur5e, baxter_left_arm, youbot_arm), at its base pose there.
    #[arg(long, value_name = "NAME", conflicts_with = "robot")]
    pub robot_name: Option<String>,
    /// The placements file for --robot-name. Default: robots/placements.ron in the models folder (--models).
    #[arg(long, value_name = "FILE", requires = "robot_name")]
    pub placements: Option<PathBuf>,
    /// The grasp t_ee_tool: the tool's pose in the tip link's frame, x,y,z,qx,qy,qz,qw. Default: the scenarios'
    /// training grasp, from the tool's sidecar in --objects (the gripper closes on its `handle` feature 0.15 m out
    /// along the flange's z axis, turned so the flange points down the most along the trajectory).
    #[arg(long, value_name = "POSE", allow_hyphen_values = true)]
    pub grasp: Option<String>,
    /// The arm's configuration before it moves, q1,q2,... (rad). Default: the flange 0.3 m above the world origin
    /// pointing down (as the scenarios start), or zero clamped into the limits if that is out of reach.
    #[arg(long, value_name = "JOINTS", allow_hyphen_values = true)]
    pub start_joints: Option<String>,
    /// The folder of object meshes and sidecars (<tool>.obj, <tool>.ron) for the default grasp. Default: objects/
    /// in the models folder (--models).
    #[arg(long, value_name = "DIR")]
    pub objects: Option<PathBuf>,
    /// The models folder (robots/ and objects/). Default: $TRISTAR_MODELS, else the models/ folder of the source
    /// tree this binary was built from.
    #[arg(long, value_name = "DIR")]
    pub models: Option<PathBuf>,
}

impl RobotArgs {
    /// Whether an arm was asked for.
    pub fn given(&self) -> bool {
        self.urdf.robot.is_some() || self.robot_name.is_some()
    }
}

/// An arm ready to execute, as the options gave it: its home ([`Arm::q_home`]) is where it starts, the given
/// --start-joints or the shipped home ([`tristar_robot::home_configuration`], or zero clamped into the limits
/// when that is out of reach).
#[derive(Debug, Clone)]
pub struct LoadedArm {
    /// The arm; `q_home` is its start configuration.
    pub arm: Arm,
    /// Whether the start came from --start-joints (kept when the arm moves to a station).
    pub start_given: bool,
}

/// Loads the arm the options name; `None` when none was asked for.
pub fn load_arm(args: &RobotArgs) -> Result<Option<LoadedArm>, Failure> {
    let (chain, t_world_base, name, urdf, grasp_depth, stations) = if let Some(urdf) = &args.urdf.robot {
        let (Some(base), Some(tip)) = (&args.urdf.base, &args.urdf.tip) else {
            return Err(bad("--robot needs --base LINK and --tip LINK"));
        };
        let chain = Chain::from_urdf_file(urdf, base, tip).map_err(|e| bad(format!("--robot: {e}")))?;
        let t_world_base = match &args.urdf.base_pose {
            Some(t) => parse_pose(t, "--base-pose")?,
            None => Pose::identity(),
        };
        let name = chain.robot_name().to_string();
        (chain, t_world_base, name, urdf.clone(), tristar_robot::default_grasp_depth(), Vec::new())
    } else if let Some(name) = &args.robot_name {
        let file = match &args.placements {
            Some(f) => f.clone(),
            None => models_dir(args.models.as_deref())?.join("robots/placements.ron"),
        };
        let placements = Placements::from_file(&file).map_err(|e| bad(format!("--placements: {e}")))?;
        let known: Vec<&str> = placements.robots.iter().map(|r| r.name.as_str()).collect();
        let Ok(placement) = placements.robot(name) else {
            return Err(bad(format!(
                "--robot-name: no robot `{name}` in {}; known: {}",
                file.display(),
                known.join(", ")
            )));
        };
        let dir = file.parent().map(PathBuf::from).unwrap_or_default();
        let (chain, t_world_base) =
            placements.load_chain(name, &dir).map_err(|e| bad(format!("--robot-name {name}: {e}")))?;
        let stations = placement.bases().into_iter().skip(1).collect();
        (chain, t_world_base, name.clone(), dir.join(&placement.urdf), placement.grasp_depth, stations)
    } else {
        return Ok(None);
    };
    // The world frame is the table frame (the task configurations' frame): the table top is its z = 0 plane, for
    // a shipped arm and for --robot alike.
    let collision = CollisionModel::at_table(&chain, &t_world_base);
    let solver = IkSolver::new(chain);
    let q_start = match &args.start_joints {
        Some(t) => {
            let q = parse_list(t, "--start-joints").map_err(Failure::Bad)?;
            let dof = solver.chain().dof();
            if q.len() != dof {
                return Err(bad(format!("--start-joints: expected {dof} joint values, got {}", q.len())));
            }
            q
        }
        None => {
            home_configuration(&solver, Some(&collision), &t_world_base).unwrap_or_else(|_| home_seed(solver.chain()))
        }
    };
    let robot = Robot { name, solver, collision: Some(collision), t_world_base };
    Ok(Some(LoadedArm {
        arm: Arm { robot, q_home: q_start, urdf, grasp_depth, stations },
        start_given: args.start_joints.is_some(),
    }))
}

/// At most this many of the candidates' tool poses go into the choice of base and grasp (evenly spaced).
const HOLD_POSES: usize = 120;

/// How an arm holds the skill's tool ([`hold`]), ready for [`execute`].
pub struct Holding {
    /// The arm as loaded.
    pub arm: LoadedArm,
    /// The grasp `t_ee_tool` (at the chosen base).
    pub t_ee_tool: Pose,
    /// The execution options (used when no tool model chose the base: `--grasp` without a sidecar).
    pub options: ExecutionOptions,
    /// The choice of base and grasp ([`hold_tool`]), with the tool model it was made for.
    pub held: Option<(HeldTool, ToolModel)>,
}

/// What the grasp choice and the execution rules know of the tool `object`: its mesh's vertices, its sidecar's
/// handle and the line a 5-joint arm keeps, the skill's ([`Skill::kept_tool_line`]).
fn tool_model(object: &SceneObject, skill: &Skill) -> ToolModel {
    let handle = object.spec.handle_line();
    ToolModel { points: object.mesh.vertices().to_vec(), kept: skill.kept_tool_line(&handle), handle }
}

/// How `arm` takes up the skill's tool, as the scenarios do ([`hold_tool`]): the base pose among the arm's own
/// and its placement's stations, and the grasp, from which the arm reaches the most of the candidates' tool poses,
/// and the execution options for the tool (for an arm with fewer than 6 joints, the tool line it keeps). `--grasp`
/// fixes the grasp and the base; the tool's sidecar in --objects then only gives the kept line, and without one
/// the options are the defaults.
pub fn hold(args: &RobotArgs, arm: &LoadedArm, skill: &Skill, candidates: &[Candidate]) -> Result<Holding, Failure> {
    let dir = match &args.objects {
        Some(d) => d.clone(),
        None => models_dir(args.models.as_deref())?.join("objects"),
    };
    let tool = SceneObject::load(&dir, &skill.tool).map(|o| tool_model(&o, skill));
    if let Some(t) = &args.grasp {
        let t_ee_tool = parse_pose(t, "--grasp").map_err(Failure::Bad)?;
        let options = match &tool {
            Ok(tool) => arm.arm.execution_options(tool),
            Err(_) => ExecutionOptions::default(),
        };
        return Ok(Holding { arm: arm.clone(), t_ee_tool, options, held: None });
    }
    let tool = tool.map_err(|e| {
        bad(format!("no --grasp given and the default grasp needs the tool `{}` in {}: {e}", skill.tool, dir.display()))
    })?;
    // The candidates' tool poses stand in for the demonstrations' keyframes the scenarios use.
    let all: Vec<Pose> =
        candidates.iter().flat_map(|c| c.trajectory.waypoints().iter().map(|w| w.t_world_tool)).collect();
    let poses: Vec<Pose> = all.iter().step_by(all.len().div_ceil(HOLD_POSES).max(1)).copied().collect();
    let held = hold_tool(&arm.arm, &tool, &poses);
    let options = held.arm.execution_options(&tool);
    Ok(Holding { arm: arm.clone(), t_ee_tool: held.t_ee_tool, options, held: Some((held, tool)) })
}

/// Plans the execution of `candidates` as [`hold`] holds the tool (the paper's rules; a mobile base whose plan does
/// not run in full where it stands tries its other stations, as in the scenarios); an abort is
/// [`Failure::NotExecutable`] with every candidate's reason. Returns the arm as it stood (base pose, start
/// configuration), the grasp and the plan.
pub fn execute(h: &Holding, candidates: &[ToolTrajectory]) -> Result<(Arm, Pose, ExecutionPlan), Failure> {
    let arm = &h.arm.arm;
    let start = h.arm.start_given.then_some(arm.q_home.as_slice());
    let planned = match &h.held {
        // --start-joints hold wherever the arm stands; otherwise each base's own home
        Some((held, tool)) => held.plan(tool, candidates, &h.t_ee_tool, start).map(|p| {
            let q_home = start.map_or_else(|| p.arm.q_home.clone(), <[f64]>::to_vec);
            (Arm { robot: p.arm.robot, q_home, stations: Vec::new(), ..arm.clone() }, p.t_ee_tool, p.plan)
        }),
        None => plan_execution(&arm.robot, candidates, &h.t_ee_tool, &arm.q_home, &h.options)
            .map(|plan| (arm.clone(), h.t_ee_tool, plan)),
    };
    planned.map_err(|e| match e {
        ExecutionError::BadInput(m) => bad(m),
        ExecutionError::NoCandidates => {
            Failure::NotExecutable("the skill gave no candidate trajectory for this configuration".into())
        }
        ExecutionError::NoViableCandidate { reports } => {
            Failure::NotExecutable(abort_message(&arm.robot.name, &reports))
        }
    })
}

/// The reasons of an abort, short: the first few candidates' reasons and how many more there were.
pub fn abort_message(robot: &str, reports: &[CandidateReport]) -> String {
    const SHOWN: usize = 3;
    let reasons: Vec<String> = reports
        .iter()
        .take(SHOWN)
        .map(|r| match &r.failure {
            Some((w, why)) => format!("candidate {}: tool waypoint {w}: {why}", r.candidate),
            None => format!("candidate {}: not viable", r.candidate),
        })
        .collect();
    let more = reports.len().saturating_sub(SHOWN);
    format!(
        "{robot} aborts: no candidate's functional component can be executed in full ({}{})",
        reasons.join("; "),
        if more > 0 { format!("; and {more} more candidates") } else { String::new() }
    )
}
