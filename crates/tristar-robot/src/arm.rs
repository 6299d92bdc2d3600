//! An arm at the table: a [`Robot`] at its base pose in the world (table) frame, with the configuration every task
//! starts from ([`home_configuration`]), how far out its gripper closes on a handle, and the other base poses a
//! mobile base may drive to. The world frame is the table frame: the table top is its z = 0 plane.

use std::path::{Path, PathBuf};

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;

use crate::chain::Chain;
use crate::collision::CollisionModel;
use crate::error::ModelError;
use crate::execution::{ExecutionOptions, Robot};
use crate::grasp::ToolModel;
use crate::ik::{IkError, IkSolver};
use crate::placement::{PlacementError, Placements, default_grasp_depth};

/// Why an [`Arm`] could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum ArmError {
    /// The placements file could not be used, or names no such robot.
    #[error(transparent)]
    Placement(#[from] PlacementError),
    /// The URDF could not be loaded.
    #[error("{}: {source}", path.display())]
    Model {
        /// The URDF file.
        path: PathBuf,
        /// Why (boxed: the variant would make every `Result<_, ArmError>` large).
        source: Box<ModelError>,
    },
    /// The arm cannot reach its home pose from where it stands.
    #[error("{name} cannot reach its home pose: {source}")]
    Home {
        /// The arm.
        name: String,
        /// The IK's reason.
        source: IkError,
    },
}

/// An arm at its base pose around the table, with its IK solver and a home configuration above the workspace.
#[derive(Debug, Clone)]
pub struct Arm {
    /// The robot: chain, IK solver, collision model (the table and the links), base pose.
    pub robot: Robot,
    /// Where every task starts ([`home_configuration`]).
    pub q_home: Vec<f64>,
    /// The URDF file the chain came from.
    pub urdf: PathBuf,
    /// How far out along the tip's z axis the gripper closes on a tool handle (m; see
    /// [`crate::RobotPlacement::grasp_depth`]).
    pub grasp_depth: f64,
    /// Other base poses in the world the arm may stand at (a mobile base's stations, from
    /// [`crate::RobotPlacement::stations`]); empty for a fixed arm. [`crate::hold_tool`] chooses among them.
    pub stations: Vec<Pose>,
}

impl Arm {
    /// The arm called `name` in the placements file `file` (its URDF relative to the file's folder), at its base
    /// pose there, with its grasp depth and stations.
    pub fn from_placements(file: impl AsRef<Path>, name: &str) -> Result<Self, ArmError> {
        let file = file.as_ref();
        let placements = Placements::from_file(file)?;
        let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
        let (chain, t_world_base) = placements.load_chain(name, &dir)?;
        let placement = placements.robot(name)?;
        let mut arm = Self::new(name, chain, t_world_base, dir.join(&placement.urdf))?;
        arm.grasp_depth = placement.grasp_depth;
        arm.stations = placement.bases().into_iter().skip(1).collect();
        Ok(arm)
    }

    /// Any serial chain of a URDF, from `base_link` to `tip_link`, standing at `t_world_base`, named `name`.
    pub fn from_urdf(
        name: &str,
        path: impl AsRef<Path>,
        base_link: &str,
        tip_link: &str,
        t_world_base: Pose,
    ) -> Result<Self, ArmError> {
        let path = path.as_ref();
        let chain = Chain::from_urdf_file(path, base_link, tip_link)
            .map_err(|source| ArmError::Model { path: path.to_path_buf(), source: Box::new(source) })?;
        Self::new(name, chain, t_world_base, path.to_path_buf())
    }

    /// `chain` standing at `t_world_base`, checked against the table, starting from its home configuration; the
    /// default grasp depth and no stations.
    pub fn new(name: &str, chain: Chain, t_world_base: Pose, urdf: PathBuf) -> Result<Self, ArmError> {
        let collision = CollisionModel::at_table(&chain, &t_world_base);
        let solver = IkSolver::new(chain);
        let q_home = home_configuration(&solver, Some(&collision), &t_world_base)
            .map_err(|source| ArmError::Home { name: name.to_string(), source })?;
        Ok(Self {
            robot: Robot { name: name.to_string(), solver, collision: Some(collision), t_world_base },
            q_home,
            urdf,
            grasp_depth: default_grasp_depth(),
            stations: Vec::new(),
        })
    }

    /// The chain, base to tip.
    pub fn chain(&self) -> &Chain {
        self.robot.solver.chain()
    }

    /// The joint names, base to tip (from the URDF).
    pub fn joint_names(&self) -> Vec<String> {
        self.chain().joints().iter().map(|j| j.name.clone()).collect()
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
            Err(IkError::Unreachable { best }) => best.q,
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

    /// The tool pose `t_world_tool` at joint values `q` holding the tool with `t_ee_tool` (`None` when `q` does not
    /// fit the chain).
    pub fn tool_pose(&self, q: &[f64], t_ee_tool: &Pose) -> Option<Pose> {
        self.chain().fk(q).ok().map(|t_base_ee| self.robot.t_world_base * t_base_ee * t_ee_tool)
    }

    /// The tool poses `t_world_tool` of an executed joint trajectory held with `t_ee_tool`.
    pub fn tool_poses(&self, joints: &[Vec<f64>], t_ee_tool: &Pose) -> Vec<Pose> {
        joints.iter().filter_map(|q| self.tool_pose(q, t_ee_tool)).collect()
    }

    /// The execution rules' settings for holding `tool`: the defaults, the tool's points checked against the
    /// table, and for an arm with fewer than 6 joints the tool line to keep when the full pose is out of reach.
    pub fn execution_options(&self, tool: &ToolModel) -> ExecutionOptions {
        let line = tool.kept;
        let (tool_axis, world_axis) =
            if line.in_world { (None, Some(line.direction)) } else { (Some(line.direction), None) };
        ExecutionOptions {
            kept_tool_axis: tool_axis,
            kept_tool_point: Some(line.point),
            kept_world_axis: world_axis,
            held_tool_points: tool.points.clone(),
            ..ExecutionOptions::default()
        }
    }
}

/// Where every task starts: the flange 0.3 m above the workspace centre (the world origin), pointing down. Of the
/// IK solutions from the zero configuration clamped into the joint limits (nearest first), the first that
/// `collision` finds clear of the table and of the arm itself (an elbow-down branch of a table-mounted arm puts
/// its upper arm through the table top), else the nearest.
pub fn home_configuration(
    solver: &IkSolver,
    collision: Option<&CollisionModel>,
    t_world_base: &Pose,
) -> Result<Vec<f64>, IkError> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let t_world_home = Pose::from_parts(Translation3::new(0.0, 0.0, 0.3), down);
    let chain = solver.chain();
    let seed = home_seed(chain);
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

/// The seed of [`home_configuration`]: every joint at zero, clamped into its limits.
pub fn home_seed(chain: &Chain) -> Vec<f64> {
    chain.joints().iter().map(|j| 0.0f64.clamp(j.lower, j.upper)).collect()
}
