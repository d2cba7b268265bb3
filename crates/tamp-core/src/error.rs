//! Error conventions shared by every implementation of the tamp-core traits.
//!
//! Each crate of the workspace has its own `#[non_exhaustive]` error enum; this one
//! covers what the vocabulary's traits can fail with: wrong dimensions, non-finite
//! numbers, unknown names and values out of range. Timeouts and infeasible problems are
//! *results*, not errors (see [`crate::planning::PlanError`]).

/// Errors of the tamp-core traits (kinematics, dynamics, validators).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A vector or matrix had the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length that was passed.
        got: usize,
    },
    /// A number was NaN or infinite.
    #[error("{what}: non-finite value at index {index}")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Index of the first offending entry.
        index: usize,
    },
    /// A link, joint or frame name that the model does not have.
    #[error("unknown {kind} `{name}`")]
    UnknownName {
        /// "link", "joint", "frame", ...
        kind: &'static str,
        /// The name that was asked for.
        name: String,
    },
    /// An index out of range (link index, joint index).
    #[error("{what}: index {index} out of range (len {len})")]
    IndexOutOfRange {
        /// Which index.
        what: &'static str,
        /// The index passed.
        index: usize,
        /// The number of valid entries.
        len: usize,
    },
    /// A value outside its allowed range (a joint beyond its limit, a negative size).
    #[error("{what} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// What the value is.
        what: String,
        /// The offending value.
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A numerical failure (singular matrix, diverging iteration).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// `Result` with the tamp-core [`Error`] as default error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that `v` has length `expected` and only finite entries.
///
/// ```
/// use tamp_core::error::check_vector;
/// assert!(check_vector("q", &[0.0, 1.0], 2).is_ok());
/// assert!(check_vector("q", &[0.0, f64::NAN], 2).is_err());
/// assert!(check_vector("q", &[0.0], 2).is_err());
/// ```
pub fn check_vector(what: &'static str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(Error::DimensionMismatch {
            what,
            expected,
            got: v.len(),
        });
    }
    if let Some(index) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite { what, index });
    }
    Ok(())
}
