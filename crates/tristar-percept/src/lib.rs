//! Perception for TRI-STAR: point clouds, triangle meshes, nearest-neighbour search, registration and scene
//! processing (paper 2.1.3, 2.2.1.2, 2.3.1).
#![warn(missing_docs)]

pub mod bbox;
pub mod cloud;
pub mod error;
pub mod filter;
pub mod io;
pub mod kdtree;
pub mod mesh;
pub mod normals;
pub mod registration;
pub mod sampling;
pub mod scene;
pub mod shapes;

pub use cloud::PointCloud;
pub use error::{PerceptError, Result};
pub use kdtree::{KdTree, Neighbor};
pub use mesh::TriangleMesh;
