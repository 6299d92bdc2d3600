//! The deterministic kinematic world of TRI-STAR: objects, simulated depth sensors, the demonstration teacher, the
//! seven task evaluators, the paper's baselines and the scenario runner.
//!
//! This crate is being built (issue 6). Today it holds the object modeller and catalogue ([`objects`]), the world's
//! objects ([`world`]), the object physics ([`physics`]: contacts, quasi-static pushing, carried objects) and the
//! seven task evaluators ([`evaluate`]).
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod evaluate;
pub mod letter;
pub mod objects;
pub mod perception;
pub mod physics;
pub mod plot;
pub mod report;
pub mod scanning;
pub mod scenario;
pub mod sensor;
pub mod teacher;
pub mod world;

pub use tristar_skill::object::Task;
