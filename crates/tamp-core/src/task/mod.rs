//! The clear-and-wipe task: its description, task states and transitions, grasp
//! regions, the interfaces the planner needs from the world, and the planner itself
//! (the paper's Algorithm 1).
//!
//! The task planner knows no implementation: collision queries come through
//! [`TaskGeometry`], constrained strip motions through [`StripPlanner`], free motions
//! through [`crate::MotionPlanner`], IK and reachability through the arms'
//! [`crate::InverseKinematics`] and [`crate::FeasibilityPredictor`].

mod from_scene;
pub mod grasp;
mod interfaces;
mod planner;
mod spec;
mod state;

pub use from_scene::{SceneTaskError, random_obstacles};
pub use interfaces::{PathTimer, StripPlanner, TaskGeometry, TrapezoidTimer, trapezoid_time};
pub use planner::{
    ArmModels, FailureCause, KindStats, PlanStep, RuleStats, RuleSwitches, Segment, SegmentKind,
    TaskError, TaskPlan, TaskPlanner, TaskPlannerConfig, TaskStats,
};
pub use spec::{ArmId, ArmSpec, ObstacleSpec, StripSpec, SurfaceSpec, TaskSpec};
pub use state::{ObstacleState, TaskState, Transition};
