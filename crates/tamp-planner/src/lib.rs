#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod from_scene;
pub mod grasp;
mod interfaces;
pub mod known;
mod planner;
pub mod scene;
mod spec;
mod state;
pub mod task_double;

pub use from_scene::{SceneTaskError, job_obstacles, random_obstacles};
pub use interfaces::{StripPlanner, TaskGeometry};
pub use planner::{
    ArmModels, FailureCause, KindStats, PlanStep, RuleStats, RuleSwitches, Segment, SegmentKind,
    TaskError, TaskPlan, TaskPlanner, TaskPlannerConfig, TaskStats,
};
pub use spec::{ArmId, ArmSpec, ObstacleSpec, Strip, SurfaceSpec, TaskSpec};
pub use state::{ObstacleState, TaskState, Transition};
