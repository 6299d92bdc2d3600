//! The one error type of tristar-geom.

use std::fmt;

/// Why a geometric construction failed.
///
/// tristar-geom depends on nalgebra and serde only, so this implements [`std::error::Error`] by hand.
#[derive(Debug, Clone, PartialEq)]
pub enum GeomError {
    /// A screw axis was asked for from a twist whose ω and v are both (numerically) zero.
    ZeroScrew,
    /// A number that must be finite was NaN or infinite.
    NonFinite {
        /// What held it, for the message (`"rotation"`, `"translation"`, `"screw axis"`, ...).
        what: &'static str,
    },
    /// A quaternion or rotation matrix that must be a rotation is not one.
    NotARotation {
        /// The deviation that was found (|‖q‖ − 1| for quaternions, ‖RᵀR − I‖ for matrices).
        deviation: f64,
    },
    /// An average, or another statistic, of an empty set was asked for.
    Empty {
        /// What was to be computed.
        what: &'static str,
    },
    /// Inputs to an average cancel out (opposite screw axes, antipodal rotations with equal weight, ...).
    Degenerate {
        /// What was to be computed.
        what: &'static str,
    },
    /// A parameter is outside its valid range (a step that is not positive, a negative weight, ...).
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// What was expected of it.
        expected: &'static str,
    },
}

impl fmt::Display for GeomError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeomError::ZeroScrew => write!(f, "a screw axis needs a non-zero ω or v; both are zero"),
            GeomError::NonFinite { what } => write!(f, "the {what} holds a NaN or infinite number"),
            GeomError::NotARotation { deviation } => {
                write!(f, "not a rotation: deviation {deviation:.3e} from orthonormal / unit norm")
            }
            GeomError::Empty { what } => write!(f, "cannot compute the {what} of an empty set"),
            GeomError::Degenerate { what } => write!(f, "the {what} is undefined: the inputs cancel out"),
            GeomError::InvalidParameter { name, expected } => write!(f, "parameter `{name}`: expected {expected}"),
        }
    }
}

impl std::error::Error for GeomError {}
