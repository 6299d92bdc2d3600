//! The objects of the simulated world: a constructive-solid modeller, a polygoniser, and the catalogue of the
//! tools and manipulanda of the seven tasks.

pub mod catalogue;
pub mod polygonize;
pub mod simplify;
pub mod solid;

pub use catalogue::{BuiltObject, ObjectModel, catalogue, object};
pub use polygonize::{RawMesh, polygonize};
pub use simplify::{SimplifyLimits, simplify};
pub use solid::Solid;
