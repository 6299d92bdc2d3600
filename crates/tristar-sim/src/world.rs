//! The simulated world: the table frame and the objects in it.
//!
//! The world frame is the table frame of `models/robots/placements.ron`: origin on the table top at the centre of
//! the task workspace, z up, x pointing away from the robots. The table top is the plane z = 0.

use std::path::{Path, PathBuf};

pub use tristar_skill::object::{ObjectError, SceneObject};

/// Loads a shipped object from `models/objects/`.
pub fn shipped_object(name: &str) -> Result<SceneObject, ObjectError> {
    SceneObject::load(shipped_objects_dir(), name)
}

/// The `models/objects/` directory of this source tree.
pub fn shipped_objects_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/objects")
}
