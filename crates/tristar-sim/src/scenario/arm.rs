//! The arm a scenario names (a shipped one or any URDF chain), and what its planner knows of the tool it holds.
//! How an arm stands, grasps and plans is tristar-robot's (`arm`, `grasp`, `station`); the scenarios and the
//! CLI's `apply` and `transfer` share that one path.

use tristar_geom::Pose;
use tristar_geom::tool_trajectory::ToolLine;
use tristar_robot::{Arm, ToolModel};
use tristar_skill::Demonstration;

use super::{RobotSpec, ScenarioError};
use crate::Shipped;
use crate::world::SceneObject;

/// A shipped arm by its name in `robots/placements.ron`.
pub fn shipped_arm(shipped: &Shipped, name: &str) -> Result<Arm, ScenarioError> {
    Arm::from_placements(shipped.placements_file(), name).map_err(|e| ScenarioError::Robot(e.to_string()))
}

/// The arm a scenario names: shipped, or any URDF chain at a given base pose.
pub fn arm_from_spec(shipped: &Shipped, spec: &RobotSpec) -> Result<Arm, ScenarioError> {
    match spec {
        RobotSpec::Shipped(name) => shipped_arm(shipped, name),
        RobotSpec::Urdf { path, base_link, tip_link, t_world_base } => {
            Arm::from_urdf(&spec.label(), path, base_link, tip_link, t_world_base.to_pose())
                .map_err(|e| ScenarioError::Robot(e.to_string()))
        }
    }
}

/// What the grasp choice and the execution rules know of `tool`: its mesh's vertices, its sidecar's handle and the
/// line a 5-joint arm keeps, `kept` (the skill's: [`tristar_skill::Skill::kept_tool_line`], in `tool`'s frame).
pub fn tool_model(tool: &SceneObject, kept: ToolLine) -> ToolModel {
    ToolModel { points: tool.mesh.vertices().to_vec(), handle: tool.spec.handle_line(), kept }
}

/// The demonstrated tool poses of a tool held as the demonstrated one (`keyframe · t_srctool_tool`), in the world.
/// `t_srctool_tool` is where the tool sits in the demonstrated (source) tool's frame: the identity for the source
/// tool itself, the three-step alignment's mapping for a substitute.
pub fn demonstrated_poses(demonstrations: &[Demonstration], t_srctool_tool: &Pose) -> Vec<Pose> {
    demonstrations.iter().flat_map(|d| d.keyframes.iter()).map(|k| k * t_srctool_tool).collect()
}
