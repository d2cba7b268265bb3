//! The crate's error type: degenerate shapes, non-finite poses, unknown names and ids,
//! wrong dimensions. A collision (or its absence) is an answer, never an error.

/// Errors of geom-gjk.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A shape with a zero, negative or non-finite size, or a degenerate hull.
    #[error("invalid shape for {what}: {reason}")]
    InvalidShape {
        /// Which shape (object name or link name).
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A pose with a NaN or infinite entry.
    #[error("non-finite pose for {what}")]
    NonFinitePose {
        /// Whose pose.
        what: String,
    },
    /// A link name the robot does not have.
    #[error("unknown link `{name}`")]
    UnknownLink {
        /// The name asked for.
        name: String,
    },
    /// An object id or name the world does not hold.
    #[error("unknown object {what}")]
    UnknownObject {
        /// The id or name asked for.
        what: String,
    },
    /// A robot id or name the world does not hold.
    #[error("unknown robot {what}")]
    UnknownRobot {
        /// The id or name asked for.
        what: String,
    },
    /// A name used twice.
    #[error("duplicate name `{name}`")]
    DuplicateName {
        /// The name.
        name: String,
    },
    /// An operation that needs a movable, unattached object (or an attached one) got
    /// another kind.
    #[error("object `{name}`: {reason}")]
    WrongObjectState {
        /// The object's name.
        name: String,
        /// Why the operation does not apply.
        reason: &'static str,
    },
    /// The robot's geometry does not match its kinematic model.
    #[error("robot geometry does not match the model: {0}")]
    GeometryMismatch(String),
    /// A parameter out of its range (negative margin, zero resolution).
    #[error("parameter {what} = {value} is out of range ({expected})")]
    BadParameter {
        /// Which parameter.
        what: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// An error from the kinematic model (wrong dimension, non-finite configuration).
    #[error(transparent)]
    Model(#[from] tamp_core::Error),
    /// parry has no algorithm for this pair of shapes.
    #[error("unsupported shape pair in parry: {0}")]
    Unsupported(String),
    /// The kinematics cannot be compiled for the batched check (no kinematic tree, or
    /// one that does not match the model).
    #[error("batched check: {0}")]
    NoKinematicTree(&'static str),
}

/// `Result` with the geom-gjk [`Error`] as default error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
