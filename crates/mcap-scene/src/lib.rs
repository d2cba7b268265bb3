//! Foxglove-readable MCAP recordings of a robot scene.
#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod base64;
mod error;
mod hull;
mod json;
mod recorder;
pub mod schema;
mod types;

pub use error::{Error, Result};
pub use hull::MAX_POINTS as MAX_HULL_POINTS;
pub use recorder::{Compression, Recorder, TF_TOPIC};
pub use types::{Entity, GridMsg, Primitive, Transform, robot_entities};

/// Re-exported: the pose type of every input.
pub use tamp_core::{Pose, Shape};
