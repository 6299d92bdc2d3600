//! A task's learned skill and the objects and grasp one scenario runs it with.

use std::path::{Path, PathBuf};

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use tristar_geom::Pose;
use tristar_skill::{Demonstration, LearnParams, ObjectGeometry, Skill};

use super::ScenarioError;
use crate::Task;
use crate::teacher::source_objects;
use crate::world::SceneObject;

/// Surface samples of an object for contact areas and alignment (per object, seeded).
pub(crate) const GEOMETRY_SAMPLES: usize = 3000;

/// The learned skill of a task: the source objects, the demonstrations and the skill.
pub struct TaskSetup {
    /// The task.
    pub task: Task,
    /// The source tool.
    pub tool: SceneObject,
    /// The source manipulandum.
    pub manipulandum: SceneObject,
    /// The committed demonstrations (`fixtures/demos/<task>/`).
    pub demonstrations: Vec<Demonstration>,
    /// The skill learned from them.
    pub skill: Skill,
    /// The grasp the demonstrations were shown with.
    pub training_grasp: Pose,
}

/// The `fixtures/demos/` directory of this source tree.
pub fn shipped_demos_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/demos")
}

/// Reads every `*.ron` demonstration of `dir`, in file-name order.
pub fn read_demonstrations(task: Task, dir: &Path) -> Result<Vec<Demonstration>, ScenarioError> {
    let fail = |message: String| ScenarioError::Demonstrations { task, message };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| fail(format!("{}: {e}", dir.display())))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ron"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).map_err(|e| fail(format!("{}: {e}", p.display())))?;
            Demonstration::from_ron(&text).map_err(|e| fail(format!("{}: {e}", p.display())))
        })
        .collect()
}

impl TaskSetup {
    /// Loads the source objects and the committed demonstrations and learns the skill.
    pub fn learn(task: Task) -> Result<Self, ScenarioError> {
        let demonstrations = read_demonstrations(task, &shipped_demos_dir().join(task.name()))?;
        Self::learn_from(task, demonstrations)
    }

    /// Learns the skill from the given demonstrations of `task` with its source objects.
    pub fn learn_from(task: Task, demonstrations: Vec<Demonstration>) -> Result<Self, ScenarioError> {
        let (tool_name, man_name) = source_objects(task);
        let tool = SceneObject::shipped(tool_name)?;
        let manipulandum = SceneObject::shipped(man_name)?;
        let geometry =
            ObjectGeometry { tool_points: sample(&tool, 11)?, manipulandum_points: sample(&manipulandum, 12)? };
        let skill = Skill::learn(&demonstrations, Some(&geometry), &LearnParams::default())
            .map_err(|source| ScenarioError::Learn { task, source })?;
        let training_grasp = training_grasp(&tool, &demonstrations, &Pose::identity());
        Ok(Self { task, tool, manipulandum, demonstrations, skill, training_grasp })
    }
}

/// An object's surface, sampled uniformly ([`GEOMETRY_SAMPLES`] points, seeded), in its own frame.
pub(crate) fn sample(object: &SceneObject, seed: u64) -> Result<Vec<nalgebra::Point3<f64>>, ScenarioError> {
    Ok(tristar_percept::sampling::sample_uniform(&object.mesh, GEOMETRY_SAMPLES, seed)?.points().to_vec())
}

/// The grasp of a tool, chosen from the demonstrated tool poses the way a person mounting the tool would: the
/// gripper closes on the tool's `handle` feature 0.15 m out along the flange's z axis, with the handle along one
/// of the flange's axes and turned in quarter turns about it (24 orientations), and of these the one that keeps the
/// flange's z axis pointing down the most over all demonstrated keyframes (a UR-type wrist is far from its
/// singularities and joint limits that way). Ties go to the first in a fixed order.
///
/// `t_srctool_tool` is where `tool` sits in the demonstrated (source) tool's frame: the identity for the source
/// tool itself, the three-step alignment's mapping for a substitute, whose demonstrated poses are then
/// `keyframe · t_srctool_tool`.
pub fn training_grasp(tool: &SceneObject, demonstrations: &[Demonstration], t_srctool_tool: &Pose) -> Pose {
    let handle = tool.spec.feature("handle").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
    let mut best: Option<(f64, Pose)> = None;
    for r in tristar_percept::bbox::proper_axis_orderings() {
        let q = UnitQuaternion::from_rotation_matrix(&r);
        let t_ee_tool = Pose::from_parts(Translation3::from(Vector3::new(0.0, 0.0, 0.15) - q * handle.coords), q);
        let t_tool_ee = t_ee_tool.inverse();
        let (mut sum, mut n) = (0.0, 0usize);
        for d in demonstrations {
            for k in &d.keyframes {
                sum += -(k * t_srctool_tool * t_tool_ee).rotation.transform_vector(&Vector3::z()).z;
                n += 1;
            }
        }
        let score = if n == 0 { 0.0 } else { sum / n as f64 };
        if best.as_ref().is_none_or(|(s, _)| score > *s + 1e-9) {
            best = Some((score, t_ee_tool));
        }
    }
    best.map(|(_, p)| p).unwrap_or_else(Pose::identity)
}

/// A test grasp: the training grasp rolled about the handle by `roll` and slid along it by `slide` (paper Figure 6).
pub fn varied_grasp(training: &Pose, tool: &SceneObject, roll: f64, slide: f64) -> Pose {
    let handle = tool.spec.feature("handle").map(|f| f.point).unwrap_or_else(nalgebra::Point3::origin);
    let axis = tool.spec.feature("handle").and_then(|f| f.direction).unwrap_or_else(Vector3::z);
    let q = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), roll);
    let t_tool_moved = Pose::from_parts(Translation3::from(handle.coords - q * handle.coords + axis * slide), q);
    training * t_tool_moved
}
