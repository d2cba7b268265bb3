//! The crate's error type.

/// Errors of the recorder: bad input is rejected before anything is written, so a
/// failed call leaves the recording as it was.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The MCAP writer failed (I/O underneath, or a record limit such as 65535 channels).
    #[error("mcap: {0}")]
    Mcap(#[from] mcap::McapError),
    /// Creating, writing or flushing the output failed.
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    /// A message could not be encoded as JSON.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// A topic name was empty.
    #[error("empty topic name")]
    EmptyTopic,
    /// A time stamp was negative, NaN, infinite or beyond the 32-bit seconds of MCAP's
    /// Foxglove time.
    #[error("invalid time stamp {t} s: must be finite, >= 0 and < 2^32 s")]
    InvalidTime {
        /// The time passed (s).
        t: f64,
    },
    /// A pose, size, colour or value was NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which quantity (names the frame, entity or field).
        what: String,
    },
    /// A name (frame id, entity id, scalar field name) was empty or otherwise unusable.
    #[error("invalid name: {what}")]
    InvalidName {
        /// What is wrong.
        what: String,
    },
    /// A shape could not be drawn (non-positive size, degenerate or too large hull).
    #[error("entity '{entity}': invalid shape: {reason}")]
    InvalidShape {
        /// The entity holding the shape.
        entity: String,
        /// What is wrong.
        reason: String,
    },
    /// A colour component was outside 0..=1.
    #[error("entity '{entity}': colour component {value} outside 0..=1")]
    InvalidColor {
        /// The entity holding the primitive.
        entity: String,
        /// The offending component.
        value: f64,
    },
    /// A grid's value count did not match `columns * rows`, or a dimension was zero or
    /// too large for the message's 32-bit strides.
    #[error("grid on '{topic}': {what}")]
    InvalidGrid {
        /// The topic.
        topic: String,
        /// What is wrong.
        what: String,
    },
    /// A topic was used with a second message kind (a topic carries one schema).
    #[error("topic '{topic}' already carries {existing}, cannot also carry {requested}")]
    TopicKindConflict {
        /// The topic.
        topic: String,
        /// The schema it has.
        existing: &'static str,
        /// The schema asked for.
        requested: &'static str,
    },
    /// A scalar topic was given a different set of field names than on its first message
    /// (its schema lists the names of the first message).
    #[error("scalars topic '{topic}': field names changed (first message had {expected:?})")]
    ScalarNamesChanged {
        /// The topic.
        topic: String,
        /// The names of the first message, in order.
        expected: Vec<String>,
    },
}

/// The crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
