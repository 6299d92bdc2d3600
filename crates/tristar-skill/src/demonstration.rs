//! What a user gives: demonstrations to learn from (paper 2.2.1), task configurations to apply a skill to (2.2.2),
//! and the sampled surfaces of the tool and the manipulandum for contact areas (2.2.1.2).

use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use tristar_geom::{Pose, pose};

use crate::FormatError;
use crate::error::{ApplyError, LearnError, PoseField};
use crate::format::{self, FORMAT_VERSION};

/// One demonstration of a task: the manipulandum's start and goal poses and the tool's keyframes, all in the world
/// frame (paper 2.2.1: "the start and goal poses of the manipulanda in the world frame and the tool trajectories as
/// the keyframes in the world frame").
///
/// Reading refuses unknown fields: a misspelt field name is an error, not a field silently left out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Demonstration {
    /// Format version; [`FORMAT_VERSION`] when written by this build.
    pub version: u32,
    /// The task's name (`"knocking"`, `"stirring"`, ...). All demonstrations of a skill share it.
    pub task: String,
    /// The tool's id (its mesh is `models/objects/<id>`).
    pub tool: String,
    /// The manipulandum's id.
    pub manipulandum: String,
    /// The manipulandum's pose before the demonstration.
    pub t_world_man_start: Pose,
    /// The manipulandum's pose after it (equal to the start, within perception noise, for Non-Pose-Based tasks).
    pub t_world_man_goal: Pose,
    /// The tool's keyframe poses `t_world_tool`, in the order they were shown.
    pub keyframes: Vec<Pose>,
}

impl Demonstration {
    /// A demonstration in the current format version.
    pub fn new(
        task: impl Into<String>,
        tool: impl Into<String>,
        manipulandum: impl Into<String>,
        t_world_man_start: Pose,
        t_world_man_goal: Pose,
        keyframes: Vec<Pose>,
    ) -> Self {
        Self {
            version: FORMAT_VERSION,
            task: task.into(),
            tool: tool.into(),
            manipulandum: manipulandum.into(),
            t_world_man_start,
            t_world_man_goal,
            keyframes,
        }
    }

    /// Reads a demonstration from RON, refusing an unknown format version.
    pub fn from_ron(text: &str) -> Result<Self, FormatError> {
        format::from_ron(text, "demonstration")
    }

    /// Writes the demonstration as pretty RON.
    pub fn to_ron(&self) -> Result<String, FormatError> {
        format::to_ron(self, "demonstration")
    }

    /// The demonstration with every pose checked (finite, unit quaternion) and renormalised; `index` names it in
    /// errors.
    pub(crate) fn validated(&self, index: usize) -> Result<Self, LearnError> {
        let check =
            |t: &Pose, field| pose::validated(t).map_err(|source| LearnError::InvalidPose { index, field, source });
        if self.keyframes.is_empty() {
            return Err(LearnError::NoKeyframes { index });
        }
        let keyframes = self
            .keyframes
            .iter()
            .enumerate()
            .map(|(k, t)| check(t, PoseField::Keyframe(k)))
            .collect::<Result<Vec<_>, _>>()?;
        let t_world_man_start = check(&self.t_world_man_start, PoseField::ManipulandumStart)?;
        let t_world_man_goal = check(&self.t_world_man_goal, PoseField::ManipulandumGoal)?;
        let centre = t_world_man_start.translation.vector;
        let far = std::iter::once((PoseField::ManipulandumGoal, &t_world_man_goal))
            .chain(keyframes.iter().enumerate().map(|(k, t)| (PoseField::Keyframe(k), t)))
            .map(|(field, t)| (field, (t.translation.vector - centre).norm()))
            .find(|(_, distance)| *distance > MAX_DEMONSTRATION_EXTENT);
        if let Some((field, distance)) = far {
            return Err(LearnError::TooFarFromManipulandum { index, field, distance, limit: MAX_DEMONSTRATION_EXTENT });
        }
        Ok(Self { t_world_man_start, t_world_man_goal, keyframes, ..self.clone() })
    }
}

/// How far (m) a demonstration's tool keyframes and the manipulandum's goal may be from the manipulandum's start.
///
/// A hand-held tool acts on an object within arm's reach of it: 5 m is more than any tabletop demonstration
/// spans (a push of a metre, an arm's length of approach) and far less than what a wrong unit or a wrong frame
/// gives (millimetres read as metres put a 30 cm approach 300 m away; a pose in another frame is as far as that
/// frame's origin). Learning refuses such a demonstration rather than learning a trajectory from it; the limit is
/// measured from the start pose, so it does not depend on where the world frame is.
pub const MAX_DEMONSTRATION_EXTENT: f64 = 5.0;

/// A new configuration of a task to apply a skill to (paper 2.2.2), with the task's own parameters.
///
/// Reading refuses unknown fields: `circle: Some(3.0)` for `circles` must not stir the default number of circles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskConfig {
    /// Format version; [`FORMAT_VERSION`] when written by this build.
    pub version: u32,
    /// The manipulandum's perceived start pose.
    pub t_world_man_start: Pose,
    /// Its goal pose. For Non-Pose-Based tasks it is not used and may equal the start.
    pub t_world_man_goal: Pose,
    /// Stirring: how many circles to stir. Default (`None`): as many as the demonstrations showed on average.
    /// Applies only to a skill whose functional component is a single rotation.
    #[serde(default)]
    pub circles: Option<f64>,
    /// Writing: the scale of the letter relative to the demonstrated one. Default (`None`): 1.
    #[serde(default)]
    pub scale: Option<f64>,
    /// Writing: the rotation of the letter about the board normal (rad, counter-clockwise seen from the side the
    /// tool comes from). Default (`None`): 0.
    #[serde(default)]
    pub rotation: Option<f64>,
    /// Finite-Goal tasks: the manipulandum is unchanged by a turn of 2π/n about the learned axis (a slotted screw
    /// head: 2), so its perceived pose, and with it the goal's turn, is known only modulo 2π/n; the turn is then
    /// the one of those that the depth along the axis implies ([`crate::apply::finite_goal_theta_modulo`]).
    /// Default (`None`): 1, no symmetry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<u32>,
}

impl TaskConfig {
    /// A configuration with the default task parameters.
    pub fn new(t_world_man_start: Pose, t_world_man_goal: Pose) -> Self {
        Self {
            version: FORMAT_VERSION,
            t_world_man_start,
            t_world_man_goal,
            circles: None,
            scale: None,
            rotation: None,
            symmetry: None,
        }
    }

    /// A Non-Pose-Based configuration: the goal is the start.
    pub fn at(t_world_man_start: Pose) -> Self {
        Self::new(t_world_man_start, t_world_man_start)
    }

    /// Reads a configuration from RON, refusing an unknown format version.
    pub fn from_ron(text: &str) -> Result<Self, FormatError> {
        format::from_ron(text, "task configuration")
    }

    /// Writes the configuration as pretty RON.
    pub fn to_ron(&self) -> Result<String, FormatError> {
        format::to_ron(self, "task configuration")
    }

    /// The configuration with its poses checked and its parameters in range.
    pub(crate) fn validated(&self) -> Result<Self, ApplyError> {
        let check = |t: &Pose, field| pose::validated(t).map_err(|source| ApplyError::InvalidPose { field, source });
        let positive = |x: Option<f64>, name, expected| match x {
            Some(v) if !(v.is_finite() && v > 0.0) => Err(ApplyError::InvalidParameter { name, expected }),
            _ => Ok(()),
        };
        positive(self.circles, "circles", "a finite number of circles > 0")?;
        positive(self.scale, "scale", "a finite scale > 0")?;
        if let Some(r) = self.rotation
            && !r.is_finite()
        {
            return Err(ApplyError::InvalidParameter { name: "rotation", expected: "a finite angle (rad)" });
        }
        if self.symmetry == Some(0) {
            return Err(ApplyError::InvalidParameter { name: "symmetry", expected: "an order of at least 1" });
        }
        Ok(Self {
            t_world_man_start: check(&self.t_world_man_start, PoseField::ManipulandumStart)?,
            t_world_man_goal: check(&self.t_world_man_goal, PoseField::ManipulandumGoal)?,
            ..self.clone()
        })
    }
}

/// Sampled surface points of the tool and of the manipulandum, each in its object's own frame. The skill keeps the
/// samples it learned from, so that its contact-area indices stay valid for its lifetime (the authors' code
/// re-sampled the meshes and reused the indices: a bug).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectGeometry {
    /// Points on the tool's surface, in the tool frame (m).
    pub tool_points: Vec<Point3<f64>>,
    /// Points on the manipulandum's surface, in the manipulandum frame (m).
    pub manipulandum_points: Vec<Point3<f64>>,
}

impl ObjectGeometry {
    /// Checks that both point sets are non-empty and finite.
    pub(crate) fn check(&self) -> Result<(), LearnError> {
        for (object, pts) in [("tool", &self.tool_points), ("manipulandum", &self.manipulandum_points)] {
            if pts.is_empty() {
                return Err(LearnError::InvalidGeometry { object, problem: "the point set is empty" });
            }
            if !pts.iter().all(|p| p.coords.iter().all(|x| x.is_finite())) {
                return Err(LearnError::InvalidGeometry { object, problem: "a point holds a NaN or infinite number" });
            }
        }
        Ok(())
    }
}
