//! The seven task evaluators (DESIGN.md, "The seven tasks and how the simulation scores them").
//!
//! An evaluator sees only what a physical setup would: the executed tool trajectory (from the robot's joint
//! trajectory through forward kinematics), the meshes and features of the tool and the manipulandum, the
//! manipulandum's initial pose, and the target it measures against. It never reads the skill, the teacher's intent or
//! the goal the planner aimed at. No object is attached to the tool by decree: [`physics`] moves a pushed or scooped
//! object only as far as the tool's mesh drives or carries it.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use tristar_geom::Pose;

use crate::Task;
use crate::world::SceneObject;

/// What a trial asked for: the target the outcome is measured against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Target {
    /// Knocking: strike the manipulandum's `target` feature along its normal.
    Knock,
    /// Stirring: stir this many circles inside the container.
    Stir {
        /// Circles asked for.
        circles: f64,
    },
    /// Pushing: bring the manipulandum to this pose on the table.
    Push {
        /// The goal pose of the manipulandum.
        t_world_man_goal: Pose,
    },
    /// Scooping: end with the manipulandum resting in the tool's cavity, opening up.
    Scoop,
    /// Cutting: sweep the blade's edge through the putty along this line on the table (world frame).
    Cut {
        /// Where the intended cut starts (on the table plane, m).
        start: nalgebra::Point3<f64>,
        /// Where it ends.
        end: nalgebra::Point3<f64>,
    },
    /// Writing: trace the letter "R" on the board, this letter frame, scale and rotation.
    Write {
        /// The letter's frame on the board at scale 1 and rotation 0 (its x to the right, y up the letter, z out
        /// of the board).
        t_world_letter: Pose,
        /// Scale relative to the demonstrated letter.
        scale: f64,
        /// Rotation about the board normal (rad).
        rotation: f64,
    },
    /// Screw-driving: seat the tip in the slot and drive the screw this deep (m).
    Screw {
        /// Depth asked for, m.
        depth: f64,
    },
}

/// What an evaluator is given.
#[derive(Debug, Clone, Copy)]
pub struct Trial<'a> {
    /// The task.
    pub task: Task,
    /// The tool (mesh and features in the tool frame).
    pub tool: &'a SceneObject,
    /// The manipulandum (mesh and features in its frame).
    pub manipulandum: &'a SceneObject,
    /// The manipulandum's pose before the trial.
    pub t_world_man_start: Pose,
    /// The executed tool trajectory `t_world_tool`, dense (about 1 mm / 1° apart), from forward kinematics.
    pub executed: &'a [Pose],
    /// What was asked.
    pub target: &'a Target,
}

/// A measured outcome: a success flag and the task's figures, named with their units (`"contact_error_mm"`, ...).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Whether the task was done, by the task's tolerance.
    pub success: bool,
    /// The task's figures.
    pub metrics: BTreeMap<String, f64>,
}

/// Why an evaluation could not be made. (Placeholder until the evaluators land.)
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// Not written yet.
    #[error("no evaluator for {0} yet")]
    Missing(Task),
}

/// Scores a trial. (Placeholder until the evaluators land.)
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    Err(EvalError::Missing(trial.task))
}
