#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod batch;
pub mod checker;
pub mod clearance;
pub mod collider;
pub mod error;
pub mod robot;
pub mod rules;
pub mod world;

pub use batch::{BatchChecker, SimdPath};
pub use checker::{
    ArmChecker, CheckerOptions, CollisionPair, DEFAULT_RESOLUTION, EnvSource, PartSource,
};
pub use clearance::{Clearance, ClearanceChecker};
pub use collider::{COLLISION_TOLERANCE, Collider, FAST_PATH_EPSILON};
pub use error::{Error, Result};
pub use robot::{RobotCollider, RobotPart};
pub use rules::{SweptBox, TaskRules, ToolModel};
pub use world::{
    Attachment, ClosestPoints, CollisionWorld, Contact, ObjectFilter, ObjectId, ObjectKind, RobotId,
};
