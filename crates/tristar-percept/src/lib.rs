//! Perception for TRI-STAR: point clouds, triangle meshes, nearest-neighbour search, registration and scene
//! processing (paper 2.1.3, 2.2.1.2, 2.3.1).
//!
//! This crate is being built (issue 3). See its README for what it will hold.
