//! Perception for TRI-STAR: point clouds, triangle meshes, nearest-neighbour search, registration and scene
//! processing (paper 2.1.3, 2.2.1.2, 2.3.1).
//!
//! Frames follow the workspace convention: `t_a_b` is the pose of frame b in frame a, and a registration returns
//! `t_target_source` (`p_target = t_target_source * p_source`). Units are SI (metres, radians). Every random
//! choice takes a seed, and parallel sums use a fixed chunking, so results are the same with any thread count.
//!
//! ```
//! use nalgebra::{Isometry3, Translation3, UnitQuaternion};
//! use tristar_percept::normals::estimate_normals_covariances;
//! use tristar_percept::registration::{IcpParams, gicp, pose_error};
//! use tristar_percept::{sampling, shapes};
//!
//! // A hammer-like mesh, two independent samplings of it, the second moved by a known pose.
//! let mesh = shapes::hammer_mesh()?;
//! let t_target_source =
//!     Isometry3::from_parts(Translation3::new(0.02, -0.01, 0.01), UnitQuaternion::from_euler_angles(0.1, -0.05, 0.2));
//! let source = sampling::sample_uniform(&mesh, 3000, 1)?;
//! let target = sampling::sample_uniform(&mesh, 3000, 2)?.transformed(&t_target_source);
//!
//! // Plane-regularised covariances (k = 20, ε = 1e-3), then generalized ICP from the identity.
//! let source = estimate_normals_covariances(&source, 20, 1e-3)?;
//! let target = estimate_normals_covariances(&target, 20, 1e-3)?;
//! let result = gicp(&source, &target, None, &Isometry3::identity(), &IcpParams::default())?;
//!
//! let (rot_err, trans_err) = pose_error(&result.t_target_source, &t_target_source);
//! assert!(rot_err.to_degrees() < 0.2 && trans_err < 1e-3);
//! assert!(result.fitness > 0.99 && result.converged);
//! # Ok::<(), tristar_percept::PerceptError>(())
//! ```
//!
//! Modules: [`cloud`] and [`mesh`] (types; `mesh` is the only module that touches parry), [`io`] (OBJ, PLY, STL),
//! [`sampling`], [`normals`], [`filter`] (voxel grid, outliers, clustering, crop), [`kdtree`] (kiddo),
//! [`bbox`] (AABB, minimum-volume OBB, 24 axis orderings), [`registration`] (ICP, GICP, FPFH, RANSAC), [`scene`]
//! (table and background removal, pose estimation, the two-sensor rule), [`scanning`] (views of a held tool, merging,
//! axis refinement, two-scan registration), [`optimize`] (a small SQP), [`reconstruction`] (ball pivoting, Taubin,
//! hole filling), [`distance`] (Chamfer, Hausdorff) and [`shapes`] (procedural test meshes).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod bbox;
pub mod cloud;
pub mod distance;
pub mod error;
pub mod filter;
pub mod io;
pub mod kdtree;
pub mod mesh;
pub mod normals;
pub mod optimize;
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
