//! The scenarios of the paper's experiments (section 3): learn each task from its demonstrations, apply the skill to
//! new trials (new configurations, varied tool grasps, substitute objects, other arms), execute on a simulated arm
//! and score the outcome, against the paper's baselines.
//!
//! A scenario is a file ([`Scenario`], `fixtures/scenarios/*.ron`): tasks, objects, robot, perception conditions,
//! methods, number of trials and seed. [`run_scenarios`] runs any number of them, every (scenario, task,
//! condition) on its own thread of rayon's pool, and gives the results in file order whatever the number of threads.
//!
//! One trial, TRI-STAR ([`run_trial`]):
//! 1. the manipulandum is placed at a new start pose and given a goal; the tool is held with a grasp that differs
//!    from the demonstrations' (a roll about the handle and a slide along it, as the paper's Figure 6)
//!    ([`trials`]);
//! 2. perception gives the start pose the planner sees: the truth, or two simulated depth sensors with depth noise,
//!    table removal, background subtraction and mesh registration ([`crate::perception`]);
//! 3. the skill makes one candidate tool trajectory per contact pose ([`tristar_skill::Skill::apply`]), or, with
//!    substitute objects, through the three-step alignment's mappings ([`tristar_skill::Skill::substitute`]);
//! 4. the robot keeps the candidates whose functional component it can execute in full, picks the one with the
//!    least joint motion and executes as much of the rest as it can, or aborts ([`tristar_robot::plan_execution`]);
//! 5. the executed joint trajectory goes through forward kinematics and the grasp to the tool poses the evaluator
//!    scores ([`crate::evaluate`]); a [`TrialRecord`] keeps everything another simulator needs to replay it.
//!
//! The baselines: for Star 1 and 3, a random demonstration's end-effector path replayed at the new configuration
//! ([`baseline`]); for Star 2, a random contact area and contact pose on the substitutes
//! ([`tristar_skill::substitute::random_substitution`]).

mod arm;
mod baseline;
mod record;
mod run;
mod setup;
pub mod spec;
mod trials;

pub use arm::{arm_from_spec, demonstrated_poses, shipped_arm, tool_model};
pub use baseline::baseline;
pub(crate) use record::tool_step_time;
pub use record::{
    JointWaypoint, LetterTarget, NOMINAL_ANGULAR_SPEED, NOMINAL_SPEED, ObjectRecord, PoseJson, RECORD_VERSION,
    RecordWriteError, RobotRecord, TimedPose, TrialRecord, write_records,
};
pub use run::{
    ConditionResult, FinishedTrial, ScenarioResult, Substitutes, TaskRun, TrialRun, run_scenarios, run_trial,
};
pub use setup::TaskSetup;
pub use spec::{GraspError, Objects, Perception, RobotSpec, SCENARIO_VERSION, Scenario, SpecError, Study, ToolModels};
pub use trials::{TrialSetup, trials};

use serde::{Deserialize, Serialize};

use crate::Task;
use crate::evaluate::Outcome;
use crate::world::ObjectError;

/// The methods the paper compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The learned skill.
    TriStar,
    /// The paper's baseline of the study: a demonstration's end-effector path replayed (Star 1, 3), or a random
    /// contact area and contact pose on the substitutes (Star 2).
    Baseline,
}

/// The settings of one condition of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioParams {
    /// Trials per task and method. Default 10, as in the paper.
    pub trials: usize,
    /// Seed of the trial configurations.
    pub seed: u64,
    /// Depth noise of the two simulated sensors (m, standard deviation along each ray); 0 is perfect perception
    /// unless `sensors` is set.
    pub perception_noise: f64,
    /// Run the sensors even at zero `perception_noise` (a `sensors(noise: 0.0)` condition). Default false.
    #[serde(default)]
    pub sensors: bool,
    /// The error of the planner's belief about the tool's grasp ([`GraspError`]). Default none.
    #[serde(default)]
    pub grasp_error: GraspError,
    /// Stirring: circles asked for. Default 1: a whole number, because the winding of a part circle about the
    /// container's axis depends on where the circle's centre lies, and one because a UR5e's last joint has two
    /// turns of range in all (see the teacher).
    pub circles: f64,
    /// The step at which a range of contact angles is sampled into candidates (rad). The paper and the library
    /// default sample every 1°; the scenarios default to 5°, which keeps a knocking or stirring trial (a full turn
    /// of contact angles) at 72 candidates instead of 360 and changes no outcome we could measure.
    pub range_step: f64,
}

impl Default for ScenarioParams {
    fn default() -> Self {
        Self {
            trials: 10,
            seed: 2021,
            perception_noise: 0.0,
            sensors: false,
            grasp_error: GraspError::NONE,
            circles: 1.0,
            range_step: 5f64.to_radians(),
        }
    }
}

impl ScenarioParams {
    /// The parameters of `scenario` under one of its perception conditions.
    pub fn of(scenario: &Scenario, perception: &Perception) -> Self {
        Self {
            trials: scenario.trials,
            seed: scenario.seed,
            perception_noise: perception.noise(),
            sensors: perception.uses_sensors(),
            grasp_error: perception.grasp_error(),
            circles: scenario.circles,
            range_step: scenario.range_step,
        }
    }
}

/// Why a scenario could not run (a trial that aborts is a result, not an error).
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// Objects or demonstrations could not be loaded or made.
    #[error(transparent)]
    World(#[from] ObjectError),
    /// The scenario file is unusable.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The demonstrations could not be read.
    #[error("demonstrations of {task}: {message}")]
    Demonstrations {
        /// The task.
        task: Task,
        /// What is wrong, with the file.
        message: String,
    },
    /// The robot model could not be loaded.
    #[error("robot: {0}")]
    Robot(String),
    /// Learning failed.
    #[error("learning {task}: {source}")]
    Learn {
        /// The task.
        task: Task,
        /// Why.
        #[source]
        source: tristar_skill::LearnError,
    },
    /// The substitutes could not be aligned with the source objects.
    #[error("substituting for {task}: {source}")]
    Substitute {
        /// The task.
        task: Task,
        /// Why.
        #[source]
        source: tristar_skill::substitute::SubstituteError,
    },
    /// Sampling an object's surface failed.
    #[error(transparent)]
    Percept(#[from] tristar_percept::PerceptError),
    /// A tool the scenario knows by its scan (`tool_models: scanned`) could not be scanned.
    #[error(transparent)]
    Scan(#[from] crate::scanning::ScanError),
}

/// What one trial gave.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// The task.
    pub task: Task,
    /// The method.
    pub method: Method,
    /// The trial's index.
    pub index: usize,
    /// Candidate trajectories offered to the robot.
    pub candidates: usize,
    /// Why the robot aborted or the skill failed, if it did.
    pub aborted: Option<String>,
    /// Components the robot could execute only in part.
    pub cut: Vec<String>,
    /// The measured outcome (an aborted trial scores as a failure with no figures).
    pub outcome: Option<Outcome>,
}

impl TrialResult {
    /// How the trial ended, for the Star 3 execution counts: `"full"`, `"partial"` or `"aborted"`.
    pub fn execution(&self) -> &'static str {
        match (&self.aborted, self.cut.is_empty()) {
            (Some(_), _) => "aborted",
            (None, true) => "full",
            (None, false) => "partial",
        }
    }
}
