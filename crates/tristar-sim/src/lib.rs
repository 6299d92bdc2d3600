//! The deterministic kinematic world of TRI-STAR: objects, simulated depth sensors, the demonstration teacher, the
//! seven task evaluators, the paper's baselines and the scenario runner.
//!
//! This crate is being built (issue 6). Today it holds the object modeller and catalogue ([`objects`]), the world's
//! objects ([`world`]) and the evaluators' interface ([`evaluate`]).
#![warn(missing_docs)]

pub mod evaluate;
pub mod letter;
pub mod objects;
pub mod perception;
pub mod sensor;
pub mod task;
pub mod world;

pub use task::Task;
