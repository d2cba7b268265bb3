#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod control;
pub mod error;
pub mod feasibility;
pub mod geometry;
pub mod linalg;
pub mod model;
pub mod planning;
#[cfg(feature = "testing")]
pub mod testing;
pub mod types;

pub use control::{Controller, ForceTask, Measurement, Plant, Reference};
pub use error::{Error, Result};
pub use feasibility::{FeasibilityPredictor, Prediction};
pub use geometry::{AllowedCollisions, LinkShape, RobotGeometry, Shape};
pub use model::{
    Dynamics, IkError, IkSolution, InverseKinematics, KinematicTree, Kinematics, TreeJoint,
    TreeLink,
};
pub use planning::{
    Constraint, MotionCheck, MotionPlanner, MotionValidator, PlanError, PlanStats, Problem,
    Solution, StateSampler, StateValidator, Termination,
};
pub use types::{JointLimits, JointState, Pose};

/// Re-exported so that implementers use the same nalgebra as the traits.
pub use nalgebra;
/// Re-exported so that implementers use the same rand as the traits.
pub use rand;
