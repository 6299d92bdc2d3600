//! The objects of the simulated world: a constructive-solid modeller, a polygoniser, and the catalogue of the
//! tools and manipulanda of the seven tasks.

pub mod catalogue;
pub(crate) mod polygonize;
pub(crate) mod simplify;
pub mod solid;

pub use catalogue::{BuiltObject, ObjectModel, catalogue, object};
pub use polygonize::RawMesh;
pub use solid::Solid;
