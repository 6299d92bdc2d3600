//! The simulated world: the table frame and the objects in it.
//!
//! The world frame is the table frame of `models/robots/placements.ron`: origin on the table top at the centre of
//! the task workspace, z up, x pointing away from the robots. The table top is the plane z = 0.

pub use tristar_skill::object::{ObjectError, SceneObject};
