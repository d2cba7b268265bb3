//! The crate's error type.

/// Errors of the simulator. Divergence is always one of the typed variants naming its
/// cause, never silent NaNs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The robot model failed.
    #[error("model: {0}")]
    Model(#[from] tamp_core::Error),
    /// A configuration value is invalid.
    #[error("invalid configuration: {0}")]
    InvalidConfig(String),
    /// An input had the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which input.
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// The length passed.
        got: usize,
    },
    /// A torque command or the state became NaN or infinite.
    #[error("simulation diverged at t = {t:.4} s: {what} is not finite")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Simulation time.
        t: f64,
    },
    /// The kinetic energy exceeded its bound (an unstable gain set or contact).
    #[error(
        "simulation diverged at t = {t:.4} s: kinetic energy {energy:.3e} J exceeds {limit:.3e} J"
    )]
    EnergyBlowUp {
        /// Kinetic energy reached (J).
        energy: f64,
        /// The bound (J).
        limit: f64,
        /// Simulation time.
        t: f64,
    },
    /// A joint velocity exceeded its bound.
    #[error(
        "simulation diverged at t = {t:.4} s: joint {joint} velocity {velocity:.3e} exceeds {limit:.3e}"
    )]
    ExcessiveVelocity {
        /// Joint index.
        joint: usize,
        /// Velocity reached.
        velocity: f64,
        /// The bound.
        limit: f64,
        /// Simulation time.
        t: f64,
    },
    /// The integration step is too large for the contact stiffness: `h sqrt(K / m_eff)`
    /// exceeds the stability margin of semi-implicit Euler.
    #[error(
        "integration step {step:.2e} s too large: h sqrt(K/m_eff) = {omega_h:.3} > {limit:.3} ({reason})"
    )]
    StepTooLarge {
        /// The substep (s).
        step: f64,
        /// `h sqrt(K / m_eff)` found.
        omega_h: f64,
        /// The allowed bound.
        limit: f64,
        /// Which stiffness / mass pair.
        reason: &'static str,
    },
    /// The plant's mass matrix is not positive definite.
    #[error("mass matrix not positive definite at t = {t:.4} s")]
    MassMatrix {
        /// Simulation time.
        t: f64,
    },
    /// The controller failed during a closed-loop tick.
    #[error("controller: {0}")]
    Controller(String),
    /// No obstacle with that index.
    #[error("no obstacle {0}")]
    UnknownObstacle(usize),
}

/// `Result` with this crate's [`Error`] as default.
pub type Result<T, E = Error> = std::result::Result<T, E>;
