//! TRI-STAR Stars 1 and 2: the goal-based task taxonomy, learning a skill (trajectory template and contact-pose class)
//! from demonstrations, applying it to new configurations, and mapping it onto substitute tools and manipulanda.
//!
//! This crate is being built (issues 5 and 7). Today it holds the plain data type that the robot side executes:
//! [`ToolTrajectory`].

pub mod tool_trajectory;

pub use tool_trajectory::{Component, ToolTrajectory, ToolTrajectoryError, ToolWaypoint};
