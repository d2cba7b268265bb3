//! Feasibility prediction: can an arm reach a tool pose without self-collision?

use crate::Pose;

/// A prediction with its signed margin (decision value; > 0 means feasible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Predicted feasible.
    pub feasible: bool,
    /// Signed decision value; its magnitude says how sure the predictor is.
    pub margin: f64,
}

/// Predicts whether a tool pose, given in the arm's base frame, is reachable.
pub trait FeasibilityPredictor: Send + Sync {
    /// Prediction for `tool_pose` (base frame of the arm).
    fn predict(&self, tool_pose: &Pose) -> Prediction;
}
