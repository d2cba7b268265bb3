//! Small value types: poses, joint limits, joint states.

use serde::{Deserialize, Serialize};

/// A rigid transform (rotation + translation), world or parent axes as documented at
/// each use. nalgebra's `Isometry3<f64>`.
pub type Pose = nalgebra::Isometry3<f64>;

/// Limits of one joint: position range, velocity, acceleration and effort bounds.
///
/// ```
/// use tamp_core::JointLimits;
/// let l = JointLimits::new(-1.0, 1.0);
/// assert!(l.contains(0.5));
/// assert_eq!(l.clamp(3.0), 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Maximum absolute velocity (rad/s or m/s); infinite when unknown.
    pub velocity: f64,
    /// Maximum absolute acceleration; infinite when unknown.
    pub acceleration: f64,
    /// Maximum absolute effort (N m or N); infinite when unknown.
    pub effort: f64,
}

impl JointLimits {
    /// Position limits only; velocity, acceleration and effort unbounded.
    pub fn new(lower: f64, upper: f64) -> Self {
        Self {
            lower,
            upper,
            velocity: f64::INFINITY,
            acceleration: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }

    /// Whether `x` lies within `[lower, upper]`.
    pub fn contains(&self, x: f64) -> bool {
        x >= self.lower && x <= self.upper
    }

    /// `x` clamped into `[lower, upper]`.
    #[must_use]
    pub fn clamp(&self, x: f64) -> f64 {
        x.clamp(self.lower, self.upper)
    }

    /// Width of the position range.
    pub fn span(&self) -> f64 {
        self.upper - self.lower
    }
}

/// Joint positions and velocities of one arm.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub qd: Vec<f64>,
}

impl JointState {
    /// A state at rest at `q`.
    pub fn at_rest(q: &[f64]) -> Self {
        Self {
            q: q.to_vec(),
            qd: vec![0.0; q.len()],
        }
    }
}
