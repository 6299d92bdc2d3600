//! TRI-STAR Star 3: serial arms from URDF, forward and inverse kinematics, and the execution rules that turn candidate
//! tool trajectories into joint motion.
//!
//! This crate is being built (issue 4). See its README for what it will hold.
