#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod constrained;
pub mod constraint;
mod error;
pub mod rrt_connect;
pub mod simplify;
pub mod timing;
mod tree;

pub use constrained::{
    ProjectedRrtConfig, ProjectedRrtConnect, StripConfig, StripPlan, StripStrategy, ToolLinePlanner,
};
pub use constraint::{ProjectScratch, ToolLineConstraint, project};
pub use error::{Error, Result};
pub use rrt_connect::{DynamicDomain, RrtConnect, RrtConnectConfig};
pub use simplify::{SimplifyConfig, SimplifyStats, path_length, simplify, validate_path};
pub use timing::{
    Curve, TimingConfig, Trajectory, TrajectoryPoint, free_trajectory, parameterize,
    wipe_trajectory,
};
