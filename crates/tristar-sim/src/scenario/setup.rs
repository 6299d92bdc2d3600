//! A task's learned skill and the objects and grasp one scenario runs it with.

use std::path::{Path, PathBuf};

use tristar_geom::Pose;
use tristar_robot::training_grasp;
use tristar_skill::{Demonstration, LearnParams, ObjectGeometry, Skill};

use super::ScenarioError;
use super::arm::{demonstrated_poses, tool_model};
use crate::teacher::source_objects;
use crate::world::SceneObject;
use crate::{Shipped, Task};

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
    /// The committed demonstrations (`models/demos/<task>/`).
    pub demonstrations: Vec<Demonstration>,
    /// The skill learned from them.
    pub skill: Skill,
    /// The grasp the demonstrations were shown with.
    pub training_grasp: Pose,
    /// The models folder it was learned from; the scenarios' named objects and arms come from it too.
    pub shipped: Shipped,
}

/// Reads every `*.ron` demonstration of `dir`, in file-name order.
pub(crate) fn read_demonstrations(task: Task, dir: &Path) -> Result<Vec<Demonstration>, ScenarioError> {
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
    /// Loads the source objects and the committed demonstrations (`demos/<task>/`) of `shipped` and learns the
    /// skill.
    pub fn learn(shipped: &Shipped, task: Task) -> Result<Self, ScenarioError> {
        let demonstrations = read_demonstrations(task, &shipped.demos_dir().join(task.name()))?;
        Self::learn_from(shipped, task, demonstrations)
    }

    /// Learns the skill from the given demonstrations of `task` with its source objects.
    pub(crate) fn learn_from(
        shipped: &Shipped,
        task: Task,
        demonstrations: Vec<Demonstration>,
    ) -> Result<Self, ScenarioError> {
        let (tool_name, man_name) = source_objects(task);
        let tool = shipped.object(tool_name)?;
        let manipulandum = shipped.object(man_name)?;
        let geometry =
            ObjectGeometry { tool_points: sample(&tool, 11)?, manipulandum_points: sample(&manipulandum, 12)? };
        let skill = Skill::learn(&demonstrations, Some(&geometry), &LearnParams::default())
            .map_err(|source| ScenarioError::Learn { task, source })?;
        let kept = skill.kept_tool_line(&tool.spec.handle_line());
        let training_grasp =
            training_grasp(&tool_model(&tool, kept), &demonstrated_poses(&demonstrations, &Pose::identity()));
        Ok(Self { task, tool, manipulandum, demonstrations, skill, training_grasp, shipped: shipped.clone() })
    }
}

/// An object's surface, sampled uniformly ([`GEOMETRY_SAMPLES`] points, seeded), in its own frame.
pub(crate) fn sample(object: &SceneObject, seed: u64) -> Result<Vec<nalgebra::Point3<f64>>, ScenarioError> {
    Ok(tristar_percept::sampling::sample_uniform(&object.mesh, GEOMETRY_SAMPLES, seed)?.points().to_vec())
}
