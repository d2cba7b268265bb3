#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod error;
pub mod rrt_connect;
pub mod simplify;
mod tree;

pub use error::{Error, Result};
pub use rrt_connect::{RrtConnect, RrtConnectConfig};
pub use simplify::{SimplifyConfig, SimplifyStats, path_length, simplify, validate_path};
