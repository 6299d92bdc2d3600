//! screw_driving (being written).

use super::{EvalError, Outcome, Trial};

/// Scores a trial.
pub fn evaluate(_trial: &Trial) -> Result<Outcome, EvalError> {
    todo!()
}
