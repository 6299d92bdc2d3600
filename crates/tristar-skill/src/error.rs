//! Typed errors of learning, applying and reading skills. Each names the demonstration, the field and what was
//! expected, so that a user can find the bad number in the file.

use std::fmt;

use tristar_geom::GeomError;

use crate::TaskCategory;

/// Which pose of a demonstration or a task configuration an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PoseField {
    /// `t_world_man_start`, the manipulandum's start pose.
    ManipulandumStart,
    /// `t_world_man_goal`, the manipulandum's goal pose.
    ManipulandumGoal,
    /// `keyframes[k]`, a tool pose `t_world_tool`.
    Keyframe(usize),
}

impl fmt::Display for PoseField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PoseField::ManipulandumStart => write!(f, "t_world_man_start"),
            PoseField::ManipulandumGoal => write!(f, "t_world_man_goal"),
            PoseField::Keyframe(k) => write!(f, "keyframes[{k}] (t_world_tool)"),
        }
    }
}

/// Which identifier of a demonstration differs from demonstration 0's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IdField {
    /// The task name.
    Task,
    /// The tool id.
    Tool,
    /// The manipulandum id.
    Manipulandum,
}

impl fmt::Display for IdField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            IdField::Task => "task",
            IdField::Tool => "tool",
            IdField::Manipulandum => "manipulandum",
        })
    }
}

/// Why a skill could not be learned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LearnError {
    /// A skill needs at least two demonstrations (the paper uses about 20).
    #[error("learning needs at least 2 demonstrations, got {found}")]
    TooFewDemonstrations {
        /// How many were given.
        found: usize,
    },
    /// A demonstration has an empty keyframe list.
    #[error("demonstration {index}: the keyframe list is empty")]
    NoKeyframes {
        /// The demonstration's index in the input.
        index: usize,
    },
    /// The demonstrations are of different tasks, tools or manipulanda.
    #[error(
        "demonstration {index}: {field} is `{found}` but demonstration 0 has `{expected}`; one skill is learned from one task with one tool and one manipulandum"
    )]
    Mismatch {
        /// The demonstration's index in the input.
        index: usize,
        /// Which identifier differs.
        field: IdField,
        /// Its value in this demonstration.
        found: String,
        /// Its value in demonstration 0.
        expected: String,
    },
    /// A pose holds a NaN, an infinite number or a rotation that is not orthonormal.
    #[error("demonstration {index}, {field}: {source}; expected a finite pose with a unit quaternion")]
    InvalidPose {
        /// The demonstration's index in the input.
        index: usize,
        /// Which pose.
        field: PoseField,
        /// What tristar-geom found wrong with it.
        source: GeomError,
    },
    /// A keyframe or the manipulandum's goal is implausibly far from the manipulandum's start (a wrong unit or a
    /// wrong frame; see [`MAX_DEMONSTRATION_EXTENT`](crate::demonstration::MAX_DEMONSTRATION_EXTENT)).
    #[error(
        "demonstration {index}, {field}: {distance:.3} m from the manipulandum's start, more than the {limit} m a hand-held tool's demonstration can span; are the positions in metres and all in one world frame?"
    )]
    TooFarFromManipulandum {
        /// The demonstration's index in the input.
        index: usize,
        /// Which pose.
        field: PoseField,
        /// Its distance from the manipulandum's start (m).
        distance: f64,
        /// The limit (m).
        limit: f64,
    },
    /// The demonstrations' functional component has no motion left after segmentation (for a Pose-Based task: the
    /// functional start the goal implies lies at the end of the last segment before the finishing, for example
    /// because a finishing move along the functional motion's own line was merged into it).
    #[error(
        "the functional component of a {category:?} task came out without motion in the majority of the demonstrations: the skill would jump from its contact pose to its finishing; check that the finishing moves differently from the functional motion (a different direction or axis), so that the segmentation can tell them apart"
    )]
    NoFunctionalMotion {
        /// The category inferred for the task.
        category: TaskCategory,
    },
    /// The tool never moves: every keyframe is the same pose.
    #[error("demonstration {index}: the tool does not move (all {keyframes} keyframes are the same pose)")]
    NoMotion {
        /// The demonstration's index in the input.
        index: usize,
        /// Its number of keyframes.
        keyframes: usize,
    },
    /// After merging, a demonstration has too few segments for its category's components.
    #[error("demonstration {index}: {found} segment(s) after merging its keyframes, but a {category:?} task needs at least {needed} (preparation, {}finishing)", if *needed > 2 { "contact and functional, " } else { "" })]
    TooFewSegments {
        /// The demonstration's index in the input.
        index: usize,
        /// The segments found.
        found: usize,
        /// The segments needed.
        needed: usize,
        /// The category inferred for the task.
        category: TaskCategory,
    },
    /// An Infinite-Goal demonstration's manipulandum turns in place, so it has no moving direction for the change
    /// of basis (paper 2.2.1.2).
    #[error(
        "demonstration {index}: the manipulandum does not translate from start to goal, so an Infinite-Goal contact pose has no moving direction"
    )]
    NoMovingDirection {
        /// The demonstration's index in the input.
        index: usize,
    },
    /// A learning parameter is outside its valid range.
    #[error("learning parameter `{name}`: expected {expected}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What was expected of it.
        expected: &'static str,
    },
    /// The object geometry (sampled surface points) is unusable.
    #[error("object geometry, {object} points: {problem}")]
    InvalidGeometry {
        /// `"tool"` or `"manipulandum"`.
        object: &'static str,
        /// What is wrong.
        problem: &'static str,
    },
    /// Every demonstration was excluded at some stage, so nothing is left to learn from.
    #[error("every demonstration was excluded at the {stage} stage (see the exclusion report)")]
    AllExcluded {
        /// The stage that excluded the last one.
        stage: &'static str,
    },
    /// An average over demonstrations is undefined (the inputs cancel out).
    #[error("cannot average the {what} over the demonstrations: {source}")]
    Average {
        /// What was averaged.
        what: &'static str,
        /// The underlying failure.
        source: GeomError,
    },
}

/// Why a skill could not be applied to a task configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApplyError {
    /// A pose of the task configuration is not a valid pose.
    #[error("task configuration, {field}: {source}; expected a finite pose with a unit quaternion")]
    InvalidPose {
        /// Which pose.
        field: PoseField,
        /// What tristar-geom found wrong with it.
        source: GeomError,
    },
    /// A task parameter is outside its range, or does not apply to this skill.
    #[error("task configuration, `{name}`: expected {expected}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// What was expected of it.
        expected: &'static str,
    },
    /// An Infinite-Goal configuration whose manipulandum does not translate has no moving direction.
    #[error(
        "task configuration: the manipulandum does not translate from start to goal, so an Infinite-Goal task has no moving direction"
    )]
    NoMovingDirection,
    /// Sampling a component failed (a step too fine for the motion).
    #[error("interpolating the {component:?} component: {source}")]
    Interpolation {
        /// The component.
        component: crate::Component,
        /// The underlying failure.
        source: GeomError,
    },
    /// The trajectory could not be built (a non-finite pose came out).
    #[error("building the tool trajectory: {0}")]
    Trajectory(#[from] crate::ToolTrajectoryError),
}

/// Why a RON file could not be read or written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FormatError {
    /// The text is not valid RON for this type.
    #[error("{what}: not a valid RON {what}: {message}")]
    Parse {
        /// The type being read (`"demonstration"`, `"skill"`, `"task configuration"`).
        what: &'static str,
        /// The parser's message, with its line and column.
        message: String,
    },
    /// The file has no `version` field.
    #[error("{what}: no `version` field; this build reads version {supported}")]
    MissingVersion {
        /// The type being read.
        what: &'static str,
        /// The version this build reads.
        supported: u32,
    },
    /// The `version` field is there but holds no format version (a string, a fraction, a negative or huge number).
    #[error(
        "{what}: `version` is {found}, which is not a format version; expected a whole number (this build reads version {supported})"
    )]
    InvalidVersion {
        /// The type being read.
        what: &'static str,
        /// The value found, as written in RON.
        found: String,
        /// The version this build reads.
        supported: u32,
    },
    /// The file was written by another format version.
    #[error("{what}: format version {found} is not supported; this build reads version {supported} only")]
    UnsupportedVersion {
        /// The type being read.
        what: &'static str,
        /// The version in the file.
        found: u64,
        /// The version this build reads.
        supported: u32,
    },
    /// The file parses but holds a value that is not valid (a non-unit quaternion, a NaN).
    #[error("{what}: {field}: {problem}")]
    Invalid {
        /// The type being read.
        what: &'static str,
        /// The field.
        field: &'static str,
        /// What is wrong with it.
        problem: String,
    },
    /// The value could not be written.
    #[error("{what}: could not be written as RON: {message}")]
    Write {
        /// The type being written.
        what: &'static str,
        /// The serializer's message.
        message: String,
    },
}
