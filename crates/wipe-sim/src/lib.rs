#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod error;
mod mismatch;
pub mod obstacles;
pub mod plant;
pub mod powder;
pub mod rig;
pub mod sensor;
pub mod testing;

pub use error::{Error, Result};
pub use mismatch::MassScaled;
pub use obstacles::{Obstacle, ObstacleState, Obstacles};
pub use plant::{ArmPlant, ContactState, JointFriction, PadContact, PlantConfig, Surface};
pub use powder::{Footprint, PowderMap, Preston};
pub use rig::{ArmRig, TickRecord};
pub use sensor::FtSensor;
