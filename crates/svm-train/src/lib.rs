#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod cache;
pub mod dataset;
pub mod edit;
pub mod error;
pub mod grid;
pub mod holdout;
pub mod metrics;
pub mod params;
mod smo;
pub mod svc;
pub mod synthetic;

pub use dataset::Dataset;
pub use edit::{Edited, correctly_classified, train_edited};
pub use error::{Error, Result};
pub use grid::{GridPoint, GridResult, GridSearch, SplitMix64, cross_validate, stratified_folds};
pub use holdout::{HoldoutPoint, HoldoutResult, HoldoutSearch, pick_best};
pub use metrics::{Confusion, threshold_for_false_feasible_rate};
pub use params::{SvcParams, SvcValidParams};
pub use svc::{SvcModel, train};
