//! The crate's error type.

/// Errors of the NRIC controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The robot model failed (wrong dimension, non-finite input, ...).
    #[error("model: {0}")]
    Model(#[from] tamp_core::Error),
    /// A configuration value is invalid (wrong length, non-positive gain, unstable loop).
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    /// An input slice had the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// The controller's number of joints.
        expected: usize,
        /// The length passed.
        got: usize,
    },
    /// An input (measurement, reference, period) was NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
    },
    /// The nominal mass matrix lost positive definiteness.
    #[error("nominal mass matrix is not positive definite")]
    MassMatrixNotPositiveDefinite,
    /// The contact-normal Jacobian row vanished (the tool cannot move along the normal).
    #[error("contact Jacobian is singular (J1 M^-1 J1^T = {value:.3e})")]
    SingularContactJacobian {
        /// The task-space inverse inertia found.
        value: f64,
    },
    /// The force task's normal is zero or not finite.
    #[error("force-task normal must be a finite non-zero vector")]
    BadNormal,
    /// The controller's own state diverged (a gain set or period out of its stable range).
    #[error("controller diverged at t = {t:.4} s: {what} is not finite or exceeds its bound")]
    Diverged {
        /// Which quantity.
        what: &'static str,
        /// Measurement time.
        t: f64,
    },
}

/// `Result` with this crate's [`Error`] as default.
pub type Result<T, E = Error> = std::result::Result<T, E>;
