//! The simulated world: the table frame and the objects in it.
//!
//! The world frame is the table frame of `models/robots/placements.ron`: origin on the table top at the centre of
//! the task workspace, z up, x pointing away from the robots. The table top is the plane z = 0.

pub use tristar_skill::object::{ObjectError, SceneObject};

use tristar_geom::Pose;
use tristar_percept::TriangleMesh;

/// The height above the table top of the lowest vertex of `mesh` placed at `t_world_mesh` (m; negative below it).
pub fn lowest_height(mesh: &TriangleMesh, t_world_mesh: &Pose) -> f64 {
    mesh.vertices().iter().map(|v| (t_world_mesh * v).z).fold(f64::INFINITY, f64::min)
}
