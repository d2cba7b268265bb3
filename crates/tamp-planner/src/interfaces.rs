//! What the task planner asks of the world: collision queries for the rules and
//! validators for motions, constrained strip motions, and timing. Implemented outside
//! tamp-core (geom-gjk, motion-rrt) and wired in the application.

use crate::spec::ArmId;
use crate::state::TaskState;
use rand::Rng;
use tamp_core::planning::{MotionValidator, PlanError, Termination};
use tamp_core::{JointLimits, Pose};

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

/// Times a joint path: the time from the start at which each waypoint is reached.
pub trait PathTimer: Send + Sync {
    /// Waypoint times (first 0, non-decreasing) for `path` under `limits`.
    fn time_path(&self, path: &[Vec<f64>], limits: &[JointLimits]) -> Vec<f64>;
}

/// Rest-to-rest timing of each straight segment: every joint follows a trapezoidal
/// (or triangular) velocity profile within its velocity and acceleration limits, all
/// joints finishing together. Conservative (the arm stops at every waypoint) but
/// always within the limits.
///
/// ```
/// use tamp_core::JointLimits;
/// use tamp_planner::{PathTimer, TrapezoidTimer};
/// let mut l = JointLimits::new(-3.0, 3.0);
/// l.velocity = 1.0;
/// l.acceleration = 2.0;
/// let t = TrapezoidTimer.time_path(&[vec![0.0], vec![2.0]], &[l]);
/// // accelerate 0.5 s, cruise 1.5 s, brake 0.5 s
/// assert!((t[1] - 2.5).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, Default)]
pub struct TrapezoidTimer;

/// Time of a rest-to-rest move of `d` under velocity `v` and acceleration `a` limits.
pub fn trapezoid_time(d: f64, v: f64, a: f64) -> f64 {
    let d = d.abs();
    if d == 0.0 {
        return 0.0;
    }
    let v = if v.is_finite() && v > 0.0 { v } else { 1.0 };
    let a = if a.is_finite() && a > 0.0 { a } else { 10.0 };
    if d <= v * v / a {
        2.0 * (d / a).sqrt()
    } else {
        d / v + v / a
    }
}

impl PathTimer for TrapezoidTimer {
    fn time_path(&self, path: &[Vec<f64>], limits: &[JointLimits]) -> Vec<f64> {
        let mut t = 0.0;
        let mut out = Vec::with_capacity(path.len());
        if path.is_empty() {
            return out;
        }
        out.push(0.0);
        for w in path.windows(2) {
            let dt = w[0]
                .iter()
                .zip(&w[1])
                .zip(limits)
                .map(|((a, b), l)| trapezoid_time(b - a, l.velocity, l.acceleration))
                .fold(0.0, f64::max);
            t += dt;
            out.push(t);
        }
        out
    }
}
