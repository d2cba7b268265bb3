#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod dynamics;
mod error;
mod ik;
mod loader;
mod math;
mod model;
pub mod sidecar;

pub use error::{Error, Result};
pub use ik::{IkConfig, IkSolver};
pub use loader::{JointKind, MimicJoint};
pub use model::RobotModel;
pub use sidecar::{AllowedPair, Extras, LoadedRobot, Reason};

/// A non-fatal finding of the loader.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Warning {
    /// A `<collision>` mesh was skipped (only primitives are used for collision).
    MeshCollisionSkipped {
        /// The link.
        link: String,
        /// The mesh path as written.
        filename: String,
        /// Whether the path points at an existing file.
        resolves: bool,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::MeshCollisionSkipped {
                link,
                filename,
                resolves,
            } => write!(
                f,
                "link `{link}`: collision mesh `{filename}` skipped ({})",
                if *resolves {
                    "file exists"
                } else {
                    "path does not resolve"
                }
            ),
        }
    }
}
