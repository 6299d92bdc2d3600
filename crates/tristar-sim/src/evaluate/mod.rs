//! The seven task evaluators (DESIGN.md, "The seven tasks and how the simulation scores them").
//!
//! An evaluator sees only what a physical setup would: the executed tool trajectory (from the robot's joint
//! trajectory through forward kinematics), the meshes and features of the tool and the manipulandum, the
//! manipulandum's initial pose, and the target it measures against. It never reads the skill, the teacher's intent or
//! the goal the planner aimed at. No object is attached to the tool by decree: a pushed or scooped object is a body of
//! the rigid-body world ([`crate::rigid`], through [`bodies`]) and goes where the contact solver takes it; the other
//! evaluators measure geometry on sampled meshes ([`crate::contact`]). No held tool goes through the table: it rides
//! on the top, or the arm stops ([`bodies`]).
//!
//! [`evaluate`] dispatches on [`Trial::task`]; each task has its own module that documents exactly what it measures,
//! its tolerances and why. Every figure is named with its unit (`"contact_error_mm"`, `"yaw_error_deg"`); figures
//! that do not exist for a trial (the strike direction of a knock that never touched) are left out rather than
//! written as NaN, so that outcomes serialise to RON and JSON.

use std::collections::BTreeMap;

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use tristar_geom::Pose;
use tristar_geom::pose::is_finite;

use crate::Task;
use crate::world::SceneObject;
use tristar_skill::object::Feature;

pub mod bodies;
pub mod cutting;
pub mod knocking;
pub mod pushing;
pub mod scooping;
pub mod screw_driving;
pub mod stirring;
pub mod writing;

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

impl Outcome {
    /// The figure of that name, if the evaluator produced it.
    pub fn metric(&self, name: &str) -> Option<f64> {
        self.metrics.get(name).copied()
    }
}

/// Why a trial could not be evaluated: malformed input, never a bad outcome (a bad outcome is an [`Outcome`] with
/// `success == false`).
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// No executed pose at all.
    #[error("{task}: the executed trajectory is empty")]
    EmptyTrajectory {
        /// The task.
        task: Task,
    },
    /// A pose with a NaN or infinite entry.
    #[error("{task}: executed pose {index} is not finite")]
    NonFinitePose {
        /// The task.
        task: Task,
        /// Index in the executed trajectory.
        index: usize,
    },
    /// The object lacks a feature the evaluator measures against.
    #[error("object `{object}` has no feature `{feature}` (the {task} evaluator needs it)")]
    MissingFeature {
        /// The task.
        task: Task,
        /// The object's name.
        object: String,
        /// The feature's name.
        feature: &'static str,
    },
    /// A feature lacks its direction, secondary direction or size, or has a zero or non-finite one.
    #[error("object `{object}`, feature `{feature}`: {field} is missing or invalid (the {task} evaluator needs it)")]
    FeatureField {
        /// The task.
        task: Task,
        /// The object's name.
        object: String,
        /// The feature's name.
        feature: &'static str,
        /// `"direction"`, `"secondary"` or `"size"`.
        field: &'static str,
    },
    /// The target is not the task's kind of target.
    #[error("{task}: the target is {found}, expected a {expected} target")]
    WrongTarget {
        /// The task.
        task: Task,
        /// The variant expected.
        expected: &'static str,
        /// What was given.
        found: String,
    },
    /// The target is of the right kind but unusable (a cut line that misses the putty, a negative scale).
    #[error("{task}: invalid target: {message}")]
    InvalidTarget {
        /// The task.
        task: Task,
        /// What is wrong.
        message: String,
    },
    /// A mesh could not be made a rigid body.
    #[error("object `{object}`: {source}")]
    Rigid {
        /// The object's name.
        object: String,
        /// Why.
        #[source]
        source: crate::rigid::RigidError,
    },
    /// A mesh could not be moved or sampled.
    #[error("object `{object}`: {source}")]
    Mesh {
        /// The object's name.
        object: String,
        /// Why.
        #[source]
        source: tristar_percept::PerceptError,
    },
}

/// Scores a trial with its task's evaluator, on the executed path as the table lets it be (the tool riding on the
/// table top, or the arm stopped by it: [`bodies`]; every outcome gains `table_stop` and `table_penetration_mm`).
///
/// Errors: [`EvalError`] for malformed input (an empty trajectory, a missing feature, a target of another task).
pub fn evaluate(trial: &Trial) -> Result<Outcome, EvalError> {
    let executed = checked_trajectory(trial)?;
    let (on_table, stopped, below_table) = bodies::on_table(&trial.tool.mesh, executed);
    let mut outcome = by_task(&Trial { executed: &on_table, ..*trial })?;
    outcome.metrics.insert("table_stop".into(), if stopped { 1.0 } else { 0.0 });
    outcome.metrics.insert("table_penetration_mm".into(), below_table * MM);
    Ok(outcome)
}

fn by_task(trial: &Trial) -> Result<Outcome, EvalError> {
    match trial.task {
        Task::Knocking => knocking::evaluate(trial),
        Task::Stirring => stirring::evaluate(trial),
        Task::Pushing => pushing::evaluate(trial),
        Task::Scooping => scooping::evaluate(trial),
        Task::Cutting => cutting::evaluate(trial),
        Task::Writing => writing::evaluate(trial),
        Task::ScrewDriving => screw_driving::evaluate(trial),
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Shared helpers of the evaluators.

/// The executed trajectory, checked: not empty, every pose finite.
pub(crate) fn checked_trajectory<'a>(trial: &Trial<'a>) -> Result<&'a [Pose], EvalError> {
    let task = trial.task;
    if trial.executed.is_empty() {
        return Err(EvalError::EmptyTrajectory { task });
    }
    if let Some(index) = trial.executed.iter().position(|t| !is_finite(t)) {
        return Err(EvalError::NonFinitePose { task, index });
    }
    if !is_finite(&trial.t_world_man_start) {
        return Err(EvalError::InvalidTarget { task, message: "the manipulandum's start pose is not finite".into() });
    }
    Ok(trial.executed)
}

/// Executed poses further apart than this (m, at the tool's extremities) are subdivided by [`for_each_substep`].
pub const MAX_STEP: f64 = 0.0015;

/// Calls `f` for every executed pose, with poses interpolated in between where consecutive ones move any point of
/// the tool's bounding sphere (`centre`, `radius`, tool frame) more than [`MAX_STEP`].
pub(crate) fn for_each_substep(centre: &Point3<f64>, radius: f64, executed: &[Pose], mut f: impl FnMut(&Pose)) {
    f(&executed[0]);
    for w in executed.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let moved = (b * centre - a * centre).norm() + a.rotation.angle_to(&b.rotation) * radius;
        let n = ((moved / MAX_STEP).ceil() as usize).clamp(1, 10_000);
        for k in 1..n {
            f(&a.lerp_slerp(b, k as f64 / n as f64));
        }
        f(b);
    }
}

/// A target of the wrong kind.
pub(crate) fn wrong_target(task: Task, expected: &'static str, found: &Target) -> EvalError {
    let name = match found {
        Target::Knock => "Knock",
        Target::Stir { .. } => "Stir",
        Target::Push { .. } => "Push",
        Target::Scoop => "Scoop",
        Target::Cut { .. } => "Cut",
        Target::Write { .. } => "Write",
        Target::Screw { .. } => "Screw",
    };
    EvalError::WrongTarget { task, expected, found: name.to_string() }
}

/// A feature of an object, looked up for an evaluator.
pub(crate) struct FeatureRef<'a> {
    task: Task,
    object: &'a SceneObject,
    name: &'static str,
    feature: &'a Feature,
}

impl<'a> FeatureRef<'a> {
    /// The feature `name` of `object`, or [`EvalError::MissingFeature`].
    pub(crate) fn get(task: Task, object: &'a SceneObject, name: &'static str) -> Result<Self, EvalError> {
        let feature = object.spec.feature(name).ok_or_else(|| EvalError::MissingFeature {
            task,
            object: object.spec.name.clone(),
            feature: name,
        })?;
        let f = Self { task, object, name, feature };
        if !feature.point.iter().all(|x| x.is_finite()) {
            return Err(f.field_error("point"));
        }
        Ok(f)
    }

    fn field_error(&self, field: &'static str) -> EvalError {
        EvalError::FeatureField { task: self.task, object: self.object.spec.name.clone(), feature: self.name, field }
    }

    /// Its point, in the object's frame.
    pub(crate) fn point(&self) -> Point3<f64> {
        self.feature.point
    }

    /// Its direction, unit.
    pub(crate) fn direction(&self) -> Result<Vector3<f64>, EvalError> {
        unit(self.feature.direction).ok_or_else(|| self.field_error("direction"))
    }

    /// Its secondary direction, unit.
    pub(crate) fn secondary(&self) -> Result<Vector3<f64>, EvalError> {
        unit(self.feature.secondary).ok_or_else(|| self.field_error("secondary"))
    }

    /// Its size, positive.
    pub(crate) fn size(&self) -> Result<f64, EvalError> {
        self.feature.size.filter(|s| s.is_finite() && *s > 0.0).ok_or_else(|| self.field_error("size"))
    }
}

fn unit(v: Option<Vector3<f64>>) -> Option<Vector3<f64>> {
    v.filter(|v| v.iter().all(|x| x.is_finite())).and_then(|v| v.try_normalize(1e-9))
}

/// Builds an outcome's figures.
pub(crate) fn metrics<const N: usize>(entries: [(&str, f64); N]) -> BTreeMap<String, f64> {
    entries.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// The angle between two vectors, rad, in \[0, π\] (0 when either is zero).
pub(crate) fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let n = a.norm() * b.norm();
    if n <= 0.0 { 0.0 } else { (a.dot(b) / n).clamp(-1.0, 1.0).acos() }
}

/// Metres to millimetres.
pub(crate) const MM: f64 = 1e3;
