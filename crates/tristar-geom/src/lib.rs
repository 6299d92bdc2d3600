#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod angle;
pub mod average;
mod error;
pub mod interpolation;
pub mod pose;
pub mod screw;
pub mod se3;
pub mod so3;
pub mod tool_trajectory;

pub use angle::AngleArc;
pub use average::{
    pose_mean, rotation_mean, screw_axis_mean, screw_motion_mean, weighted_rotation_mean, weighted_screw_axis_mean,
};
pub use error::GeomError;
pub use interpolation::{InterpolationStep, interpolate};
pub use pose::Pose;
pub use screw::{AxisTolerance, ScrewAxis, ScrewMotion};
pub use tool_trajectory::{Component, ToolLine, ToolTrajectory, ToolTrajectoryError, ToolWaypoint};
