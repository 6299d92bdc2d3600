//! TRI-STAR Star 3: serial arms from URDF, forward and inverse kinematics, and the execution rules that turn
//! candidate tool trajectories into joint motion.
pub mod chain;
pub mod error;
pub mod fk;
pub mod jacobian;

pub use chain::{Capsule, Chain, Joint, JointKind, Link};
pub use error::{KinematicsError, ModelError};
pub use jacobian::JacobianFrame;
pub mod ik;
pub use ik::{IkError, IkGoal, IkOptions, IkSolution, IkSolver, NumericIk, UrKinematics};
pub mod collision;
pub mod path;
pub use collision::{CollisionModel, CollisionOptions, Contact};
pub use path::{FailureReason, JointPath, PathFailure, PathOptions, interpolate, plan_path};
pub mod placement;
pub use placement::{Placements, PoseRecord, RobotPlacement, shipped_models_dir};
pub mod execution;
pub use execution::{CandidateReport, Cut, ExecutedWaypoint, ExecutionError, ExecutionOptions, ExecutionPlan, Robot, plan_execution};
