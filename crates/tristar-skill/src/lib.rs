//! TRI-STAR Star 1 (paper 2.1, 2.2): the goal-based task taxonomy, learning a tool-use skill — a trajectory
//! template in screw-motion form and a class of contact poses — from demonstrations, and applying it to new start
//! and goal poses of the manipulandum. (Star 2, substitution, comes with issue 7.)
//!
//! ```
//! use nalgebra::Vector3;
//! use tristar_geom::Pose;
//! use tristar_skill::{ApplyParams, Component, Demonstration, LearnParams, Skill, TaskCategory, TaskConfig};
//!
//! // Knocking: the tool comes down over a block, taps it 5 cm deep and lifts away; the block never moves.
//! let demos: Vec<Demonstration> = (0..6)
//!     .map(|i| {
//!         let t_world_man = Pose::translation(0.5, 0.1 * i as f64 - 0.3, 0.0);
//!         // Hovering 10 cm above the block, the tool's z axis pointing down: the functional start.
//!         let t_world_hover =
//!             t_world_man * Pose::translation(0.0, 0.0, 0.10) * Pose::rotation(Vector3::x() * std::f64::consts::PI);
//!         let keyframes = vec![
//!             t_world_hover * Pose::translation(0.1, 0.0, -0.2), // where the preparation starts
//!             t_world_hover,
//!             t_world_hover * Pose::translation(0.0, 0.0, 0.05), // the strike
//!             t_world_hover * Pose::translation(0.0, 0.0, -0.03), // lifted away: the finishing
//!         ];
//!         Demonstration::new("knocking", "gavel", "block", t_world_man, t_world_man, keyframes)
//!     })
//!     .collect();
//! let skill = Skill::learn(&demos, None, &LearnParams::default())?;
//! assert_eq!(skill.category, TaskCategory::NonPoseBased);
//! assert_eq!(skill.template.functional.len(), 1); // one strike
//!
//! // A block where no demonstration put it: one candidate (every demonstration held the same contact pose).
//! let t_world_block = Pose::translation(0.6, 0.2, 0.0);
//! let candidates = skill.apply(&TaskConfig::at(t_world_block), &ApplyParams::default())?;
//! assert_eq!(candidates.len(), 1);
//! let functional = candidates[0].trajectory.component(Component::Functional);
//! assert_eq!(functional.len(), 51); // 5 cm at 1 mm steps
//! let strike_end = functional[50].t_world_tool.translation.vector;
//! assert!((strike_end - Vector3::new(0.6, 0.2, 0.05)).norm() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Modules, after the paper
//! - [`taxonomy`] (2.1.1, 2.2.1): Non-Pose-Based, Finite-Goal, Infinite-Goal.
//! - [`trajectory`] (2.1.2, 2.2.1.1): segments, components, the template.
//! - [`contact`] (2.1.2, 2.2.1.2): the class of contact poses, the goal-based frame of Infinite-Goal tasks.
//! - [`proximity`] (2.2.1.2, 2.2.2.2): contact areas and the touch adjustment on sampled points.
//! - [`learn`] (2.2.1): [`Skill::learn`]; [`apply`] (2.2.2): [`Skill::apply`].
//! - [`demonstration`]: the user's inputs, [`Demonstration`], [`TaskConfig`], [`ObjectGeometry`].
//! - [`stats`]: the Kolmogorov–Smirnov test and DBSCAN.
//!
//! # Conventions of the crate
//! Frames are named `t_a_b` (the pose of b in a); SI units, radians. Screw motions of trajectories are in the
//! body frame of the pose where they begin. Contact poses are `t_tool_man`, the manipulandum's pose in the tool
//! frame at the start of the functional component. No joint angle or gripper pose appears anywhere: a skill is
//! tool poses, which is what lets it run on any arm. Data a user keeps (demonstrations, configurations, skills)
//! is RON with a `version` field ([`FORMAT_VERSION`]).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod alignment;
pub mod apply;
pub mod contact;
pub mod demonstration;
mod error;
mod format;
pub mod learn;
pub mod object;
pub mod proximity;
pub mod stats;
pub mod substitute;
pub mod taxonomy;
pub mod trajectory;

pub use alignment::{AlignmentResult, AlignmentStep, ThreeStepAlignment};
pub use apply::{ApplyParams, Candidate};
pub use contact::{ContactAngles, ContactParams, ContactPoseClass};
pub use demonstration::{Demonstration, ObjectGeometry, TaskConfig};
pub use error::{ApplyError, FormatError, IdField, LearnError, PoseField};
pub use format::FORMAT_VERSION;
pub use learn::{LearnParams, LearnReport, Skill};
pub use proximity::{ContactAreas, ContactMeshes, ProximityParams};
pub use substitute::{SubstituteError, Substitution, SubstitutionPlan};
pub use taxonomy::{Categorization, TaskCategory, TaxonomyParams};
pub use trajectory::{Exclusion, SegmentParams, TrajectoryTemplate};
pub use tristar_geom::tool_trajectory::{Component, ToolTrajectory, ToolTrajectoryError, ToolWaypoint};
