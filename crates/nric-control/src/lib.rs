#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod config;
mod controller;
mod error;
pub mod hierarchy;
pub mod linalg;

pub use config::{ForceGains, IccGains, JointGains, NricConfig};
pub use controller::{Mode, NricController, StepInfo};
pub use error::{Error, Result};
