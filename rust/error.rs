//! Errors of the numerical core. `thiserror` is deliberately not a dependency:
//! there are few variants and `Display` is short to write by hand.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub enum SolveError {
    /// A clearly negative eigenvalue of K q = lambda M q: the stiffness matrix is
    /// indefinite, i.e. the configuration is statically unstable.
    NotStable { index: usize, eigenvalue: f64 },
    /// A NaN or infinity in an input (`what` names it) or in the result.
    NonFinite { what: String },
    /// The eigen-solver itself failed (e.g. no convergence).
    Eigen(String),
    /// Wrong sizes, non-positive masses, asymmetric stiffness, ...
    InvalidInput(String),
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolveError::NotStable { index, eigenvalue } => write!(
                f,
                "the configuration is not stable: eigenvalue {index} is negative \
                 ({eigenvalue:.6e} rad^2/s^2)"
            ),
            SolveError::NonFinite { what } => write!(f, "non-finite value (NaN or inf) in {what}"),
            SolveError::Eigen(msg) => write!(f, "eigen-decomposition failed: {msg}"),
            SolveError::InvalidInput(msg) => write!(f, "invalid input: {msg}"),
        }
    }
}

impl std::error::Error for SolveError {}
