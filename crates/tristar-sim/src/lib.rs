//! The deterministic kinematic world of TRI-STAR: objects, simulated depth sensors, the demonstration teacher, the
//! seven task evaluators, the paper's baselines and the scenario runner.
//!
//! This crate is being built (issue 6). Today it holds the object modeller ([`objects`]).
#![warn(missing_docs)]

pub mod objects;
pub mod task;

pub use task::Task;
