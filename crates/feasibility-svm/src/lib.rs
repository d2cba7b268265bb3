#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
#![cfg_attr(test, allow(clippy::unwrap_used))]

pub mod error;
pub mod features;
pub mod model;
pub mod svm;

pub use error::{Error, Result};
pub use features::{
    Encoding, FEATURE_VERSION, FeatureMap, FeatureMapSpec, MAX_ENCODED_DIM, RawFeatures,
};
pub use model::{
    Accuracies, AnswerPath, EncodingScore, Kernel, MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelFile,
    ReachPredictor, TrainingInfo,
};
pub use svm::{
    Backend, BoundedDecision, EXP2_REL_ERROR, FastRbf, LANES, RbfSvm, Scaler, exp2_lanes,
    exp2_neg_lanes,
};
