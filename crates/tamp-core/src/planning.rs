//! Motion-planning vocabulary, after OMPL: validators, samplers, constraints,
//! termination conditions, problems, solutions and the planner trait.

use crate::JointLimits;
use nalgebra::DMatrix;
use rand::Rng;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Whether a single configuration is valid (collision-free, within limits).
///
/// Must be thread-safe: `&self`, no interior state visible to callers.
pub trait StateValidator: Send + Sync {
    /// Number of joints of the configurations it checks.
    fn dof(&self) -> usize;
    /// Whether `q` is valid.
    fn is_valid(&self, q: &[f64]) -> bool;
    /// Distance to the nearest invalid configuration in the workspace (m), if the
    /// implementation can compute it.
    fn clearance(&self, _q: &[f64]) -> Option<f64> {
        None
    }
}

/// Outcome of checking a straight joint-space segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotionCheck {
    /// Every checked state on the segment is valid.
    Valid,
    /// A state on the segment is invalid; `last_valid` is the largest fraction
    /// `t in [0, 1)` of the segment known valid (0 when the start itself is invalid).
    Invalid {
        /// Interpolation parameter of the last valid checked state.
        last_valid: f64,
    },
}

impl MotionCheck {
    /// Whether the segment is valid.
    pub fn is_valid(&self) -> bool {
        matches!(self, MotionCheck::Valid)
    }
}

/// Checks straight joint-space segments `a -> b` (linear interpolation).
///
/// Implementations document the resolution at which they sample the segment and what
/// it bounds (e.g. how far any point of the robot moves between two checks).
pub trait MotionValidator: StateValidator {
    /// Checks the segment from `a` to `b`. The end points are checked too.
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck;
}

/// Samples configurations uniformly within bounds.
pub trait StateSampler: Send + Sync {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Writes a random configuration into `out`.
    fn sample(&self, rng: &mut dyn Rng, out: &mut [f64]);
}

/// Uniform sampling within joint limits.
///
/// ```
/// use tamp_core::{JointLimits, StateSampler, planning::BoxSampler};
/// use rand::SeedableRng;
/// let s = BoxSampler::new(vec![JointLimits::new(-1.0, 1.0); 3]);
/// let mut rng = rand::rngs::StdRng::seed_from_u64(1);
/// let mut q = [0.0; 3];
/// s.sample(&mut rng, &mut q);
/// assert!(q.iter().all(|x| (-1.0..=1.0).contains(x)));
/// ```
#[derive(Debug, Clone)]
pub struct BoxSampler {
    limits: Vec<JointLimits>,
}

impl BoxSampler {
    /// A sampler over the position ranges of `limits`.
    pub fn new(limits: Vec<JointLimits>) -> Self {
        Self { limits }
    }
    /// The limits it samples within.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }
}

/// A uniform f64 in [0, 1) from 53 random bits: the same number for the same RNG
/// stream on every platform.
pub fn uniform01(rng: &mut dyn Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

impl StateSampler for BoxSampler {
    fn dof(&self) -> usize {
        self.limits.len()
    }
    fn sample(&self, rng: &mut dyn Rng, out: &mut [f64]) {
        for (o, l) in out.iter_mut().zip(&self.limits) {
            *o = l.lower + uniform01(rng) * (l.upper - l.lower);
        }
    }
}

/// An implicit constraint `F(q) = 0` (co-dimension k) for manifold planning.
pub trait Constraint: Send + Sync {
    /// Dimension of the ambient space (number of joints).
    fn ambient_dim(&self) -> usize;
    /// Number of constraint equations k.
    fn co_dim(&self) -> usize;
    /// Writes `F(q)` (length k) into `out`.
    fn residual(&self, q: &[f64], out: &mut [f64]);
    /// Writes the k x n Jacobian of `F` at `q` into `out` (resized if needed).
    fn jacobian(&self, q: &[f64], out: &mut DMatrix<f64>);
    /// A state satisfies the constraint when `|F(q)|_inf <= tolerance()`.
    fn tolerance(&self) -> f64;
    /// Whether `q` satisfies the constraint within tolerance.
    fn is_satisfied(&self, q: &[f64]) -> bool {
        let mut f = vec![0.0; self.co_dim()];
        self.residual(q, &mut f);
        f.iter().all(|x| x.abs() <= self.tolerance())
    }
}

/// When a planner must stop: any of a deadline, an iteration cap or a cancel flag
/// (they compose: the first that fires ends the search).
///
/// ```
/// use tamp_core::Termination;
/// use std::time::Duration;
/// let t = Termination::timeout(Duration::from_millis(10)).with_max_iterations(100);
/// assert!(!t.should_stop(99));
/// assert!(t.should_stop(100));
/// let c = t.cancel_token();
/// c.store(true, std::sync::atomic::Ordering::Relaxed);
/// assert!(t.should_stop(0));
/// ```
#[derive(Debug, Clone)]
pub struct Termination {
    deadline: Option<Instant>,
    max_iterations: Option<u64>,
    cancel: Arc<AtomicBool>,
}

impl Default for Termination {
    fn default() -> Self {
        Self::never()
    }
}

impl Termination {
    /// Never stops by itself (only through the cancel token).
    pub fn never() -> Self {
        Self {
            deadline: None,
            max_iterations: None,
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }
    /// Stops `d` from now.
    pub fn timeout(d: Duration) -> Self {
        Self::never().with_timeout(d)
    }
    /// Stops after `n` iterations.
    pub fn iterations(n: u64) -> Self {
        Self::never().with_max_iterations(n)
    }
    /// Adds (or tightens) a deadline `d` from now.
    #[must_use]
    pub fn with_timeout(mut self, d: Duration) -> Self {
        let dl = Instant::now() + d;
        self.deadline = Some(self.deadline.map_or(dl, |old| old.min(dl)));
        self
    }
    /// Adds (or tightens) an iteration cap.
    #[must_use]
    pub fn with_max_iterations(mut self, n: u64) -> Self {
        self.max_iterations = Some(self.max_iterations.map_or(n, |old| old.min(n)));
        self
    }
    /// Shares `token` as the cancel flag: storing `true` from any thread stops the search.
    #[must_use]
    pub fn with_cancel_token(mut self, token: Arc<AtomicBool>) -> Self {
        self.cancel = token;
        self
    }
    /// The cancel flag.
    pub fn cancel_token(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.cancel)
    }
    /// The deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }
    /// Whether the search must stop after `iterations` iterations.
    pub fn should_stop(&self, iterations: u64) -> bool {
        self.max_iterations.is_some_and(|m| iterations >= m)
            || self.cancel.load(Ordering::Relaxed)
            || self.deadline.is_some_and(|d| Instant::now() >= d)
    }
}

/// A joint-space planning problem: one start, any of several goals.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Start configuration.
    pub start: Vec<f64>,
    /// Goal configurations; reaching any one solves the problem.
    pub goals: Vec<Vec<f64>>,
}

impl Problem {
    /// A problem with a single goal.
    pub fn new(start: Vec<f64>, goal: Vec<f64>) -> Self {
        Self {
            start,
            goals: vec![goal],
        }
    }
}

/// Statistics of one planner run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanStats {
    /// Iterations of the main loop.
    pub iterations: u64,
    /// State validity checks (motion checks count their states).
    pub checks: u64,
    /// Wall time spent.
    pub time: Duration,
}

/// A solved problem: the path through joint space and statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Waypoints from the start to one of the goals; consecutive waypoints are joined
    /// by straight segments that the planner's motion validator accepted.
    pub path: Vec<Vec<f64>>,
    /// Index of the goal reached in [`Problem::goals`].
    pub goal_index: usize,
    /// Statistics.
    pub stats: PlanStats,
}

/// Why a planner returned no path. A timeout or an invalid query is an ordinary
/// outcome, not a bug.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The start configuration is invalid.
    #[error("invalid start configuration")]
    InvalidStart,
    /// Every goal configuration is invalid (or there is none).
    #[error("no valid goal configuration")]
    InvalidGoal,
    /// The termination condition fired before a path was found.
    #[error("no path found before termination ({} iterations)", stats.iterations)]
    Timeout {
        /// Statistics of the failed run.
        stats: PlanStats,
    },
    /// A malformed query (wrong dimension, non-finite numbers).
    #[error("bad problem: {0}")]
    BadProblem(String),
}

/// A joint-space motion planner.
pub trait MotionPlanner {
    /// Plans from `problem.start` to any goal, through states `validator` accepts,
    /// until `termination` fires. Random choices come from `rng` only.
    fn solve(
        &mut self,
        problem: &Problem,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<Solution, PlanError>;
    /// Forgets everything learned by earlier calls (trees, caches).
    fn clear(&mut self);
}
