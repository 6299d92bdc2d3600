#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bbox;
pub mod camera;
pub mod cloud;
pub mod depth;
pub mod distance;
pub mod error;
pub mod filter;
pub mod io;
pub mod kdtree;
pub mod mesh;
pub mod normals;
pub mod optimize;
pub mod pcd;
pub mod reconstruction;
pub mod registration;
pub mod sampling;
pub mod scanning;
pub mod scene;
pub mod segmentation;
pub mod shapes;

pub use cloud::PointCloud;
pub use error::{PerceptError, Result};
pub use kdtree::{KdTree, Neighbor};
pub use mesh::TriangleMesh;
