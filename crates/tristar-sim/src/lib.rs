#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod contact;
pub mod evaluate;
pub mod letter;
pub mod objects;
pub mod perception;
pub mod plot;
pub mod report;
pub mod rigid;
pub mod scanning;
pub mod scenario;
pub mod sensor;
pub mod shipped;
pub mod teacher;
pub mod world;

pub use shipped::Shipped;
pub use tristar_skill::object::Task;
