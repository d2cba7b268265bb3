//! The crate's error type.

/// Errors of feature maps, models and model files.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The model file is not valid JSON or does not have the expected fields.
    #[error("model file: {0}")]
    Json(#[from] serde_json::Error),
    /// The model file is of a format, version or kernel this build does not read.
    #[error("unsupported {what}: found {found}, this build reads {supported}")]
    Unsupported {
        /// What is unsupported ("format", "format_version", "feature_version", "kernel").
        what: &'static str,
        /// What the file says.
        found: String,
        /// What this build supports.
        supported: String,
    },
    /// A vector or matrix had the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which field.
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// The length found.
        got: usize,
    },
    /// A number that must be finite (and, where stated, positive) was not.
    #[error("{what}: invalid value {value}")]
    InvalidValue {
        /// Which field.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The geometry given to a feature map is degenerate (zero-length axis).
    #[error("degenerate feature map: {0}")]
    DegenerateMap(&'static str),
}

/// `Result` with this crate's [`Error`] as default error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that `v` is finite (and strictly positive when `positive`).
pub(crate) fn check_finite(what: &'static str, v: f64, positive: bool) -> Result<()> {
    if !v.is_finite() || (positive && v <= 0.0) {
        return Err(Error::InvalidValue { what, value: v });
    }
    Ok(())
}
