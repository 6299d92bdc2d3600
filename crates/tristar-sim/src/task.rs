//! The seven tool-use tasks of the paper's experiments (section 3).

use serde::{Deserialize, Serialize};

/// A task of the paper's experiments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Task {
    /// Strike a target with a gavel (Non-Pose-Based).
    Knocking,
    /// Stir inside a bowl for a number of circles (Non-Pose-Based).
    Stirring,
    /// Push an object to a goal on the table (Infinite-Goal).
    Pushing,
    /// Scoop a small object into the tool's cavity (Finite-Goal).
    Scooping,
    /// Cut through a block of putty with a blade (Non-Pose-Based).
    Cutting,
    /// Write the letter "R" on a board (Non-Pose-Based).
    Writing,
    /// Drive a slotted screw with a flat screwdriver (Finite-Goal).
    ScrewDriving,
}

impl Task {
    /// All seven, in the paper's order.
    pub const ALL: [Task; 7] = [
        Task::Knocking,
        Task::Stirring,
        Task::Pushing,
        Task::Scooping,
        Task::Cutting,
        Task::Writing,
        Task::ScrewDriving,
    ];

    /// The task's name as written in files and reports (`"screw_driving"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Task::Knocking => "knocking",
            Task::Stirring => "stirring",
            Task::Pushing => "pushing",
            Task::Scooping => "scooping",
            Task::Cutting => "cutting",
            Task::Writing => "writing",
            Task::ScrewDriving => "screw_driving",
        }
    }
}

impl std::fmt::Display for Task {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}
