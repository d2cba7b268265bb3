//! The crate's error type.

/// Errors of motion-rrt outside the planners' ordinary outcomes (which are
/// [`tamp_core::PlanError`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration parameter is out of its allowed range.
    #[error("bad configuration: {0}")]
    BadConfig(String),
    /// An input (path, limits, strip) is malformed.
    #[error("bad input: {0}")]
    BadInput(String),
    /// The kinematic model failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] tamp_core::Error),
    /// A planner returned no path.
    #[error("planning: {0}")]
    Plan(#[from] tamp_core::PlanError),
    /// The constrained strip could not be followed by any strategy.
    #[error("strip not solved: {0}")]
    StripFailed(String),
}

/// `Result` with this crate's [`Error`] as default error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
