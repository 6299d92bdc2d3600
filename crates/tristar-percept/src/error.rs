//! The crate's typed error.

use std::path::PathBuf;

/// Everything that can go wrong in `tristar-percept`.
///
/// Errors about files name the file and, where the format allows, the line or element at fault.
#[derive(Debug, thiserror::Error)]
pub enum PerceptError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        #[source]
        source: std::io::Error,
    },
    /// The file's content is malformed.
    #[error("{path}: {location}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where in the file: "line 12", "vertex 40", "header", ...
        location: String,
        /// What is wrong and what was expected.
        message: String,
    },
    /// The file extension names no supported format.
    #[error("{path}: unsupported format (expected .obj, .ply or .stl; .pcd for a point cloud)")]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// A coordinate (or normal component) is NaN or infinite.
    #[error("{what} {index} has a non-finite coordinate")]
    NonFinite {
        /// "point", "normal", "vertex", ...
        what: &'static str,
        /// Index of the offending item.
        index: usize,
    },
    /// A face indexes a vertex that does not exist.
    #[error("face {face} indexes vertex {index}, but the mesh has only {vertex_count} vertices")]
    FaceIndex {
        /// Index of the face.
        face: usize,
        /// The bad vertex index.
        index: usize,
        /// Number of vertices.
        vertex_count: usize,
    },
    /// The mesh has no face with positive area.
    #[error("the mesh has zero total area ({faces} faces)")]
    ZeroArea {
        /// Number of faces.
        faces: usize,
    },
    /// A cloud or mesh is empty where data is needed.
    #[error("{what} is empty")]
    Empty {
        /// What is empty.
        what: &'static str,
    },
    /// Per-point attribute arrays do not match the number of points.
    #[error("{what} has {got} entries, expected {expected} (one per point)")]
    LengthMismatch {
        /// "normals" or "covariances".
        what: &'static str,
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// An operation needs per-point normals or covariances that the cloud does not have.
    #[error("the {cloud} cloud has no {what}; estimate them first")]
    MissingAttribute {
        /// "source" or "target".
        cloud: &'static str,
        /// "normals" or "covariances".
        what: &'static str,
    },
    /// Too few points for the operation.
    #[error("{what}: need at least {needed} points, got {got}")]
    TooFewPoints {
        /// The operation.
        what: &'static str,
        /// Points needed.
        needed: usize,
        /// Points given.
        got: usize,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter {name}: {message}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// What was expected.
        message: String,
    },
    /// An algorithm found no solution (e.g. no correspondences within the distance bound).
    #[error("{0}")]
    NoSolution(String),
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, PerceptError>;

pub(crate) fn check_positive(name: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PerceptError::InvalidParameter { name, message: format!("must be finite and > 0, got {v}") })
    }
}
