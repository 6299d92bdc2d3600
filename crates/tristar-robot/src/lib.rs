#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// Unsafe code is denied except where a local allow cites its benchmark: see "Unsafe code" in the README.
#![deny(unsafe_code)]

pub mod arm;
pub mod chain;
pub mod collision;
pub mod error;
pub mod execution;
pub mod fk;
pub mod grasp;
pub mod ik;
pub mod jacobian;
pub mod path;
pub mod placement;
pub mod station;
pub mod timing;

pub use arm::{Arm, ArmError, home_configuration, home_seed};
pub use chain::{Capsule, Chain, Joint, JointKind, Link};
pub use collision::{AT_TABLE_LINK_ALLOWANCE, CollisionModel, CollisionOptions, Contact};
pub use error::{KinematicsError, ModelError};
pub use execution::{
    CandidateReport, Cut, ExecutedWaypoint, ExecutionError, ExecutionOptions, ExecutionPlan, Robot,
    default_held_tool_allowance, plan_execution,
};
pub use grasp::{GraspScore, TRAINING_GRASP_DEPTH, ToolModel, best_grasp, grasp_score, training_grasp, varied_grasp};
pub use ik::{IkError, IkGoal, IkOptions, IkSolution, IkSolver, NumericIk, UrKinematics, distance};
pub use jacobian::JacobianFrame;
pub use path::{FailureReason, JointPath, PathFailure, PathOptions, interpolate, plan_path};
pub use placement::{Placements, PoseRecord, RobotPlacement, default_grasp_depth};
pub use station::{HeldPlan, HeldTool, STATION_POSE_STRIDE, hold_tool};
pub use timing::{JointLimits, TimedTrajectory, TimingError, time_parameterise};
