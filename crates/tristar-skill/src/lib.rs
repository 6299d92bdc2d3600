//! TRI-STAR Star 1 (paper 2.1, 2.2): the goal-based task taxonomy, learning a tool-use skill — a trajectory
//! template in screw-motion form and a class of contact poses — from demonstrations, and applying it to new start
//! and goal poses of the manipulandum. (Star 2, substitution, comes with issue 7.)
//!
//! # Modules, after the paper
//! - [`taxonomy`] (2.1.1, 2.2.1): Non-Pose-Based, Finite-Goal, Infinite-Goal.
//! - [`trajectory`] (2.1.2, 2.2.1.1): segments, components, the template.
//! - [`contact`] (2.1.2, 2.2.1.2): the class of contact poses, the goal-based frame of Infinite-Goal tasks.
//! - [`proximity`] (2.2.1.2, 2.2.2.2): contact areas and the touch adjustment on sampled points.
//! - [`learn`] (2.2.1): [`Skill::learn`]; [`apply`] (2.2.2): [`Skill::apply`].
//! - [`stats`]: the Kolmogorov–Smirnov test and DBSCAN.
//!
//! Frames are named `t_a_b` (the pose of b in a); SI units; no joint angles anywhere: a skill is tool poses.
//!
//! # Conventions of the crate
//! Screw motions of trajectories are in the body frame of the pose where they begin. Contact poses are
//! `t_tool_man`, the manipulandum's pose in the tool frame at the start of the functional component.

#![warn(missing_docs)]

pub mod apply;
pub mod contact;
pub mod demonstration;
mod error;
mod format;
pub mod learn;
pub mod proximity;
pub mod stats;
pub mod taxonomy;
pub mod tool_trajectory;
pub mod trajectory;

pub use apply::{ApplyParams, Candidate};
pub use contact::{ContactAngles, ContactParams, ContactPoseClass};
pub use demonstration::{Demonstration, ObjectGeometry, TaskConfig};
pub use error::{ApplyError, FormatError, IdField, LearnError, PoseField};
pub use format::FORMAT_VERSION;
pub use learn::{LearnParams, LearnReport, Skill};
pub use proximity::{ContactAreas, ProximityParams};
pub use taxonomy::{Categorization, TaskCategory, TaxonomyParams};
pub use tool_trajectory::{Component, ToolTrajectory, ToolTrajectoryError, ToolWaypoint};
pub use trajectory::{Exclusion, SegmentParams, TrajectoryTemplate};
