//! TRI-STAR Star 3: serial arms from URDF, forward and inverse kinematics, Cartesian paths, and the paper's
//! execution rules that turn candidate tool trajectories into joint motion.
//!
//! Skills are stored as tool poses, so any arm can run them once it can turn a tool trajectory into joint
//! motion. This crate does that for any serial chain in a URDF (the UR5e, Baxter left arm and youBot arm ship in
//! `models/robots/`).
//!
//! ```
//! use tristar_robot::{Chain, IkSolver, shipped_models_dir};
//!
//! // The UR5e from its controller base frame to the tool flange.
//! let chain = Chain::from_urdf_file(shipped_models_dir().join("ur5e.urdf"), "base", "tool0")?;
//! let t_base_tool0 = chain.fk(&[0.0; 6])?;
//! assert!((t_base_tool0.translation.vector - nalgebra::Vector3::new(-0.8172, -0.2329, 0.0628)).norm() < 1e-9);
//!
//! // Inverse kinematics: the UR geometry is recognised, so every closed-form branch comes back.
//! let solver = IkSolver::new(chain.clone());
//! assert!(solver.analytic().is_some());
//! let q = [0.3, -1.2, 1.4, -1.6, -1.5, 0.2];
//! let target = chain.fk(&q)?;
//! let all = solver.solve_all(&target, &q)?;
//! assert!(all.len() <= 8);
//! assert!(all[0].q.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9)); // nearest the seed first
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Modules, one concept each:
//! * [`chain`]: URDF to a chain of revolute, continuous and prismatic joints between a base and a tip link, with
//!   fixed joints folded in; typed [`ModelError`]s name the file, link or joint.
//! * [`fk`], [`jacobian`]: tip and link poses; space, body and world-aligned Jacobians; allocation free.
//! * [`ik`]: closed form for UR-family arms ([`UrKinematics`]), Levenberg–Marquardt with restarts for any chain
//!   ([`NumericIk`]), position + tool axis for arms with fewer than 6 joints; [`IkSolver`] picks.
//! * [`collision`], [`path`]: capsule checks against a table and between links; Cartesian paths to joint paths on
//!   one branch, with the first failing waypoint and its reason.
//! * [`execution`]: the paper's rules over candidate [`ToolTrajectory`](tristar_geom::ToolTrajectory)s.
//! * [`arm`], [`grasp`], [`station`]: an arm at the table with its home configuration; the grasp it holds a tool
//!   with, chosen from its own reach; the station a mobile base stands at for a task.
//! * [`placement`]: the shipped robots' base poses around a shared table.
//!
//! Conventions: `t_a_b` is the pose of frame b in frame a; SI units; Jacobian rows are (angular; linear).
//!
//! # Unsafe code
//! Denied crate-wide, allowed in two places only: the runtime dispatch to the FMA/AVX2 forward kinematics and space
//! Jacobian (`fk.rs` `fk_xf`, `jacobian.rs` `jacobian_space_xf`, after `is_x86_feature_detected!`), and the
//! unaligned 4-wide loads and stores of their sweep (`fk.rs` `sweep_avx`). The benchmark that keeps them:
//! `cargo bench -p tristar-robot --bench kinematics -- 'ur5e/(fk_tool0_pose|jacobian_space)'` compares them with
//! the portable path (`*_portable`): on the UR5e the vectorised FK took 0.47–0.59 and the Jacobian 0.41 of the
//! portable time (docs/reliability.md, "Unsafe code"). `fk::tests::simd_paths_agree_on_chains_in_memory` checks
//! both paths against each other and passes under Miri with the AVX2 path taken (`RUSTFLAGS="-C
//! target-feature=+avx2,+fma" cargo +nightly miri test -p tristar-robot --lib simd_paths`; docs/reliability.md).

#![warn(missing_docs)]
// Unsafe code is denied except where a local allow cites its benchmark: see "Unsafe code" above.
#![deny(unsafe_code)]

pub mod arm;
pub mod chain;
pub mod collision;
pub mod error;
pub mod execution;
pub mod fk;
pub mod grasp;
pub mod ik;
pub mod jacobian;
pub mod path;
pub mod placement;
pub mod station;

pub use arm::{Arm, ArmError, home_configuration, home_seed};
pub use chain::{Capsule, Chain, Joint, JointKind, Link};
pub use collision::{AT_TABLE_LINK_ALLOWANCE, CollisionModel, CollisionOptions, Contact};
pub use error::{KinematicsError, ModelError};
pub use execution::{
    CandidateReport, Cut, ExecutedWaypoint, ExecutionError, ExecutionOptions, ExecutionPlan, Robot,
    default_held_tool_allowance, plan_execution,
};
pub use grasp::{GraspScore, TRAINING_GRASP_DEPTH, ToolModel, best_grasp, grasp_score, training_grasp, varied_grasp};
pub use ik::{IkError, IkGoal, IkOptions, IkSolution, IkSolver, NumericIk, UrKinematics, distance};
pub use jacobian::JacobianFrame;
pub use path::{FailureReason, JointPath, PathFailure, PathOptions, interpolate, plan_path};
pub use placement::{Placements, PoseRecord, RobotPlacement, default_grasp_depth, shipped_models_dir};
pub use station::{HeldPlan, HeldTool, hold_tool};
