#![doc = include_str!("../README.md")]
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
pub use trajectory::{Exclusion, ScrewSegmentParams, TrajectoryTemplate};
pub use tristar_geom::tool_trajectory::{Component, ToolTrajectory, ToolTrajectoryError, ToolWaypoint};
