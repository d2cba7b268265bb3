#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod dynamics;
mod error;
mod ik;
mod loader;
mod math;
pub mod mesh;
mod model;
pub mod package;
mod report;
pub mod sidecar;
pub mod srdf;

pub use error::{Error, Result};
pub use ik::{IkConfig, IkSolver};
pub use loader::{JointKind, MimicJoint};
pub use mesh::{Decomposition, MeshFormat};
pub use model::RobotModel;
pub use package::{PackagePath, Resolved};
pub use report::{LoadOptions, LoadReport, LoadWarning, MeshMode, WarningKind};
pub use sidecar::{AllowedPair, Extras, LoadedRobot, Reason};
pub use srdf::Srdf;

/// The loader's finding type under its former name.
pub type Warning = LoadWarning;
