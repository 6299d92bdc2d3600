//! The simulated arm: a robot of tristar-robot at its base pose in the table frame, with a home configuration.

use std::path::PathBuf;

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_robot::{ExecutionOptions, IkSolver, Placements, Robot, shipped_models_dir};

use super::{RobotSpec, ScenarioError};
use crate::world::SceneObject;

/// An arm at its base pose around the table, with its IK solver and a home configuration above the workspace.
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
        let solver = IkSolver::new(chain);
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let t_world_home = Pose::from_parts(Translation3::new(0.0, 0.0, 0.3), down);
        let seed = vec![0.0; solver.chain().dof()];
        let q_home = solver
            .solve(&(t_world_base.inverse() * t_world_home), &seed)
            .map_err(|e| ScenarioError::Robot(format!("{name} cannot reach its home pose: {e}")))?
            .q;
        Ok(Self {
            robot: Robot { name: name.to_string(), solver, collision: None, t_world_base },
            q_home,
            urdf,
            grasp_depth: tristar_robot::default_grasp_depth(),
        })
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
    /// tool axis to keep when the full pose is out of reach ([`kept_tool_axis`]).
    pub fn execution_options(&self, tool: &SceneObject) -> ExecutionOptions {
        ExecutionOptions { kept_tool_axis: Some(kept_tool_axis(tool)), ..ExecutionOptions::default() }
    }
}

/// The tool axis an arm with fewer than 6 joints keeps when it cannot reach a tool pose in full: the direction of
/// the tool's `handle` feature (its long axis; the tool frame's z axis when the tool names no handle direction).
///
/// This is a task-level choice, the same for every arm and every task: every shipped tool works along its long
/// axis (a stirrer's or a spatula's shaft, a pen's or brush's axis, a plunger's stick, a gavel's handle, a knife's
/// blade line, a scoop's handle), and a turn about that axis changes least what the tool does to the
/// manipulandum, because the task's contact geometry lies along it. What is given up is the roll about it, which
/// the arm's own geometry then decides; the executed waypoints report that residual.
pub fn kept_tool_axis(tool: &SceneObject) -> Vector3<f64> {
    tool.spec
        .feature("handle")
        .and_then(|f| f.direction)
        .and_then(|d| d.try_normalize(1e-12))
        .unwrap_or_else(Vector3::z)
}
