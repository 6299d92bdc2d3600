//! SE(3) and screw math for TRI-STAR, in the vocabulary of Lie groups (Sophus, manif) and screw theory
//! (Modern Robotics).
//!
//! ```
//! use nalgebra::{Point3, Vector3};
//! use tristar_geom::{InterpolationStep, Pose, ScrewAxis, ScrewMotion, interpolate, se3};
//!
//! // A tool frame in the world, and a quarter turn about a vertical axis 10 cm in front of it (body frame).
//! let t_world_tool = Pose::translation(0.5, 0.0, 0.2);
//! let axis = ScrewAxis::rotation(&Point3::new(0.1, 0.0, 0.0), &Vector3::z(), 0.0)?;
//! let turn = ScrewMotion::new(axis, std::f64::consts::FRAC_PI_2);
//! let t_world_end = turn.apply_body(&t_world_tool);
//!
//! // The screw motion between the two poses is the one we applied ...
//! let found = ScrewMotion::between_body(&t_world_tool, &t_world_end).expect("the poses differ");
//! assert!((found.theta - turn.theta).abs() < 1e-12);
//! assert!((found.axis.to_vector() - axis.to_vector()).norm() < 1e-12);
//!
//! // ... the same twist through the Lie-group verbs ...
//! let xi = se3::log(&(t_world_tool.inverse() * t_world_end));
//! assert!((xi - turn.twist()).norm() < 1e-12);
//!
//! // ... and sampled so that no step turns more than 1° or moves the tool's origin more than 1 mm: the origin
//! // travels a 157 mm arc, so 158 steps, with both ends exact.
//! let path = interpolate(&t_world_tool, &t_world_end, &InterpolationStep::default())?;
//! assert_eq!(path.len(), 159);
//! assert_eq!(path[0], t_world_tool);
//! assert_eq!(path[158], t_world_end);
//! # Ok::<(), tristar_geom::GeomError>(())
//! ```
//!
//! # Conventions
//! - A pose `t_a_b` ([`Pose`], nalgebra's `Isometry3<f64>`) is frame b expressed in frame a; `t_a_b * t_b_c == t_a_c`.
//! - A twist is a `Vector6` ordered (ω, v), angular part first. Each function that uses one says its frame:
//!   `t_w_a * exp(ξ)` is a body-frame twist, `exp(ξ) * t_w_a` a space-frame one.
//! - A [`ScrewAxis`] is normalised: ‖ω‖ = 1, or ω = 0 and ‖v‖ = 1; a [`ScrewMotion`]'s θ is radians about a
//!   rotational axis or metres along a translational one.
//! - SI units; angles in radians everywhere.
//!
//! # Modules
//! - [`so3`], [`se3`]: hat, vee, exp, log, adjoints, Jacobians of the exponential.
//! - [`screw`]: screw axes and motions, their comparison, frame changes and rescaling.
//! - [`interpolation`]: sampling a screw motion at a bounded step.
//! - [`average`]: Markley rotation averages, pose, screw-axis and screw-motion averages.
//! - [`angle`]: circular statistics (mean, spread, smallest enclosing arc).
//! - [`pose`]: validation of poses and rotation matrices that come from outside.
//!
//! This crate knows nothing of meshes, robots or tasks, and depends on nalgebra and serde only.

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
