//! Where the shipped robots stand: base poses relative to a shared table frame (`models/robots/placements.ron`),
//! so that the UR5e, the Baxter left arm and the youBot arm reach the same workspace (paper Figure 5).

use std::path::{Path, PathBuf};

use nalgebra::{Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use crate::chain::Chain;
use crate::error::ModelError;

/// The file format version this crate reads.
pub const PLACEMENTS_VERSION: u32 = 1;

/// A pose written as translation (m) and URDF-style fixed-axis roll, pitch, yaw (rad): R = Rz(yaw) Ry(pitch) Rx(roll).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseRecord {
    /// Translation (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
}

impl PoseRecord {
    /// The pose.
    pub fn to_pose(&self) -> Pose {
        Pose::from_parts(
            Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]),
            UnitQuaternion::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]),
        )
    }
}

/// One robot standing at the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotPlacement {
    /// Short name (`ur5e`, `baxter_left_arm`, `youbot_arm`).
    pub name: String,
    /// URDF file, relative to the placements file.
    pub urdf: String,
    /// Base link of the chain.
    pub base_link: String,
    /// End-effector (tip) link of the chain: the frame a grasp `t_ee_tool` is given in.
    pub tip_link: String,
    /// The pose of the base link in the table frame, `t_table_base`.
    pub t_table_base: PoseRecord,
    /// How far out along the tip link's z axis a gripper closes on a tool's handle (m): the length of the
    /// gripper beyond the tip frame. 0.15 (the default) for a bare flange such as the UR5e's `tool0` with a
    /// parallel gripper mounted; 0 for a tip link that already is the gripper's grasp point (Baxter's
    /// `left_gripper` endpoint, the youBot's `tcp`).
    #[serde(default = "default_grasp_depth")]
    pub grasp_depth: f64,
    /// Other base poses the robot may stand at (`t_table_base`, in the table frame), for a robot that can move
    /// its base (the youBot's arm on its mobile platform): the places a mobile base drives to, or the height of a
    /// riser. Empty (the default) for a fixed robot. A caller that knows the task chooses among
    /// [`RobotPlacement::bases`] the one from which the arm reaches the task's tool poses (tristar-sim's
    /// `scenario::hold_tool`); the robot model itself does not depend on it.
    #[serde(default)]
    pub stations: Vec<PoseRecord>,
    /// Free-text notes (why here).
    pub notes: String,
}

impl RobotPlacement {
    /// Every base pose the robot may stand at, `t_table_base` first, then the [`RobotPlacement::stations`] in
    /// file order.
    pub fn bases(&self) -> Vec<Pose> {
        std::iter::once(&self.t_table_base).chain(&self.stations).map(PoseRecord::to_pose).collect()
    }
}

/// The default [`RobotPlacement::grasp_depth`]: a parallel gripper on a bare flange (m).
pub fn default_grasp_depth() -> f64 {
    0.15
}

/// All robots of a setup and the shared table frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Placements {
    /// File format version ([`PLACEMENTS_VERSION`]).
    pub version: u32,
    /// What the table frame is.
    pub table_frame: String,
    /// The robots.
    pub robots: Vec<RobotPlacement>,
}

/// Why a placements file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum PlacementError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not valid RON for [`Placements`].
    #[error("{source_name}: not a placements file: {message}")]
    Parse {
        /// File name.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// A version this crate does not read.
    #[error("{source_name}: placements version {found}; this build reads version {PLACEMENTS_VERSION}")]
    Version {
        /// File name.
        source_name: String,
        /// Version in the file.
        found: u32,
    },
    /// Two robots share a name, so a lookup by name would silently take the first.
    #[error("{source_name}: the robot name `{robot}` appears twice; names must be unique")]
    DuplicateRobot {
        /// File name.
        source_name: String,
        /// The repeated name.
        robot: String,
    },
    /// No robot of that name.
    #[error("no robot named `{0}` in the placements")]
    UnknownRobot(String),
    /// A number is not finite.
    #[error("{source_name}: robot `{robot}`: t_table_base or a station holds a non-finite number")]
    NonFinite {
        /// File name.
        source_name: String,
        /// Robot name.
        robot: String,
    },
    /// Its URDF could not be loaded.
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl Placements {
    /// Parses RON text.
    pub fn from_ron_str(text: &str, source_name: &str) -> Result<Placements, PlacementError> {
        let p: Placements = ron::from_str(text)
            .map_err(|e| PlacementError::Parse { source_name: source_name.to_string(), message: e.to_string() })?;
        if p.version != PLACEMENTS_VERSION {
            return Err(PlacementError::Version { source_name: source_name.to_string(), found: p.version });
        }
        for (i, r) in p.robots.iter().enumerate() {
            if p.robots[..i].iter().any(|o| o.name == r.name) {
                return Err(PlacementError::DuplicateRobot {
                    source_name: source_name.to_string(),
                    robot: r.name.clone(),
                });
            }
            let finite = |p: &PoseRecord| p.xyz.iter().chain(&p.rpy).all(|v| v.is_finite());
            if !finite(&r.t_table_base) || !r.stations.iter().all(finite) {
                return Err(PlacementError::NonFinite { source_name: source_name.to_string(), robot: r.name.clone() });
            }
        }
        Ok(p)
    }

    /// Reads a RON file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Placements, PlacementError> {
        let path = path.as_ref();
        let text =
            std::fs::read_to_string(path).map_err(|source| PlacementError::Io { path: path.to_path_buf(), source })?;
        Self::from_ron_str(&text, &path.display().to_string())
    }

    /// The robot called `name`.
    pub fn robot(&self, name: &str) -> Result<&RobotPlacement, PlacementError> {
        self.robots.iter().find(|r| r.name == name).ok_or_else(|| PlacementError::UnknownRobot(name.to_string()))
    }

    /// Loads the chain of robot `name`, resolving its URDF relative to `dir` (the placements file's folder), and
    /// returns it with `t_table_base`.
    pub fn load_chain(&self, name: &str, dir: impl AsRef<Path>) -> Result<(Chain, Pose), PlacementError> {
        let r = self.robot(name)?;
        let chain = Chain::from_urdf_file(dir.as_ref().join(&r.urdf), &r.base_link, &r.tip_link)?;
        Ok((chain, r.t_table_base.to_pose()))
    }
}
