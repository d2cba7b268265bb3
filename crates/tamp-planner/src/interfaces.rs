//! What the task planner asks of the world: collision queries for the rules and
//! validators for motions, and constrained strip motions. Implemented outside this
//! crate (the test bed does it over geom-gjk and motion-rrt).

use crate::spec::ArmId;
use crate::state::TaskState;
use rand::Rng;
use tamp_core::Pose;
use tamp_core::planning::{MotionValidator, PlanError, Termination};

/// Collision queries of the task planner, for a given task state (obstacles where the
/// state puts them, the other arm at its configuration, a held obstacle attached to
/// the gripper).
pub trait TaskGeometry: Send + Sync {
    /// A validator for motions of `arm` with everything else as in `state` (the held
    /// obstacle moves with the gripper).
    fn motion_validator<'a>(
        &'a self,
        state: &TaskState,
        arm: ArmId,
    ) -> Box<dyn MotionValidator + 'a>;
    /// A validator for the short straight motions that bring the tool into contact with
    /// obstacle `obstacle` or take it away (the approach to a grasp, the retreat after a
    /// place): that obstacle may touch the tool within the tool's collision margin;
    /// everything else is checked as by [`TaskGeometry::motion_validator`].
    fn contact_validator<'a>(
        &'a self,
        state: &TaskState,
        arm: ArmId,
        obstacle: usize,
    ) -> Box<dyn MotionValidator + 'a>;
    /// Object rule for a place: obstacle `obstacle` at world pose `pose` is clear of the
    /// other obstacles and lies wholly on the surface.
    fn place_clear(&self, state: &TaskState, obstacle: usize, pose: &Pose) -> bool;
    /// Tool rule for a grasp: the gripper's hand with its tool at world pose `tool` is
    /// clear of the other obstacles and the surface (the grasped one excepted).
    fn grasp_clear(&self, state: &TaskState, obstacle: usize, tool: &Pose) -> bool;
    /// Tool rule for a wipe: the wiper at world pose `tool` (on the surface) is clear of
    /// every obstacle.
    fn wiper_clear(&self, state: &TaskState, tool: &Pose) -> bool;
    /// Swept-box rule for a wipe: the box over strip `strip`, `height` tall, is clear
    /// of every resting obstacle, and the gripper arm (with what it holds) keeps out of
    /// the space the wiper needs above the strip.
    fn strip_clear(&self, state: &TaskState, strip: usize, height: f64) -> bool;
    /// Swept-box rule for a place: obstacle `obstacle` at world pose `pose` stays out of
    /// the box over strip `strip`, `height` tall.
    fn obstacle_clear_of_strip(
        &self,
        obstacle: usize,
        pose: &Pose,
        strip: usize,
        height: f64,
    ) -> bool;
}

/// Plans the tool's constrained motion along a straight line on the surface.
pub trait StripPlanner: Send + Sync {
    /// A joint path from `q_start` (tool at `start`, world) to a configuration with the
    /// tool at `end`, the tool on the line and along its axis all the way, every state
    /// accepted by `validator`.
    fn plan_strip(
        &self,
        q_start: &[f64],
        start: &Pose,
        end: &Pose,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<Vec<Vec<f64>>, PlanError>;
}
