//! Typed errors of the crate.

use std::path::PathBuf;

/// Why a URDF could not be turned into a [`Chain`](crate::Chain).
///
/// Every variant names the source (file path or the name given to [`Chain::from_urdf_str`](crate::Chain::from_urdf_str)),
/// and the link or joint at fault.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{}: cannot read the URDF file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not a URDF that urdf-rs can parse.
    #[error("{source_name}: not a valid URDF: {message}")]
    Parse {
        /// File or source name.
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// A link named as base or tip (or referenced by a joint) does not exist.
    #[error("{source_name}: no link named `{link}` (the file has: {available})")]
    MissingLink {
        /// File or source name.
        source_name: String,
        /// The missing link.
        link: String,
        /// The links the file does have, comma separated.
        available: String,
    },
    /// Two links or two joints share a name.
    #[error("{source_name}: the {what} name `{name}` is used twice")]
    Duplicate {
        /// File or source name.
        source_name: String,
        /// "link" or "joint".
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// The tip cannot be reached from the base.
    #[error("{source_name}: no kinematic path from base `{base}` to tip `{tip}`: {why}")]
    NoPath {
        /// File or source name.
        source_name: String,
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
        /// What is missing.
        why: String,
    },
    /// The joints do not form a tree (a link has two parents, or a cycle).
    #[error("{source_name}: the joints form a loop at link `{link}`: {why}")]
    Loop {
        /// File or source name.
        source_name: String,
        /// The link where the loop was seen.
        link: String,
        /// What was seen.
        why: String,
    },
    /// A mimic joint lies on the chain; they are refused.
    #[error(
        "{source_name}: joint `{joint}` mimics joint `{mimicked}`; mimic joints on the base-tip chain are not \
         supported (expected independent revolute, continuous, prismatic or fixed joints)"
    )]
    Mimic {
        /// File or source name.
        source_name: String,
        /// The mimic joint.
        joint: String,
        /// The joint it follows.
        mimicked: String,
    },
    /// A joint type other than revolute, continuous, prismatic or fixed lies on the chain.
    #[error(
        "{source_name}: joint `{joint}` is of type {kind}; expected revolute, continuous, prismatic or fixed on \
         the base-tip chain"
    )]
    UnsupportedJoint {
        /// File or source name.
        source_name: String,
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A number is NaN, infinite where it must be finite, or out of its range.
    #[error("{source_name}: {item} `{name}`: {field} = {value}; expected {expected}")]
    BadNumber {
        /// File or source name.
        source_name: String,
        /// "joint" or "link".
        item: &'static str,
        /// Joint or link name.
        name: String,
        /// The field, e.g. `origin xyz`, `axis`, `limit lower/upper`.
        field: &'static str,
        /// The offending value(s), printed.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A movable joint must be crossed against its direction (the base is below it in the tree).
    #[error(
        "{source_name}: the path from base `{base}` to tip `{tip}` climbs through movable joint `{joint}`; \
         choose a base that is an ancestor of the tip or only fixed joints away from one"
    )]
    ReversedJoint {
        /// File or source name.
        source_name: String,
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
        /// The movable joint.
        joint: String,
    },
}

/// Why a kinematic query was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// The joint vector has the wrong length.
    #[error("expected {expected} joint values for this chain, got {got}")]
    WrongLength {
        /// Number of movable joints of the chain.
        expected: usize,
        /// Number given.
        got: usize,
    },
    /// A joint value or pose holds NaN or an infinity.
    #[error("{what} holds a non-finite number")]
    NonFinite {
        /// What held it.
        what: &'static str,
    },
    /// An output buffer has the wrong size.
    #[error("output buffer for {what} has {got} entries, expected {expected}")]
    BufferSize {
        /// Which buffer.
        what: &'static str,
        /// Size needed.
        expected: usize,
        /// Size given.
        got: usize,
    },
}
