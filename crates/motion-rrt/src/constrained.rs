//! Planning on an implicit manifold `F(q) = 0`.
//!
//! - [`ProjectedRrtConnect`]: RRT-Connect whose samples and extension steps are
//!   projected onto the manifold by Newton's method (Kingston, Moll and Kavraki 2019,
//!   OMPL's `ProjectedStateSpace`), for any [`Constraint`].
//! - [`ToolLinePlanner`]: the wipe along a straight strip for a [`ToolLineConstraint`].
//!   It first follows the line by Cartesian interpolation with damped-least-squares
//!   continuation from the start configuration (small steps, halved where a step would
//!   jump in joint space or leave the constraint between two states), and falls back to
//!   the projection RRT when that fails.
//!
//! Every state either planner returns satisfies the constraint within its tolerance,
//! and every segment between two states passed the validator's `check_motion`.

use crate::constraint::{KinScratch, ProjectScratch, ToolLineConstraint, project, track_pose};
use crate::rrt_connect::check_problem;
use crate::tree::{ROOT, Tree, dist2, joined_path};
use crate::{Error, Result};
use nalgebra::Vector3;
use rand::Rng;
use std::sync::Arc;
use std::time::Instant;
use tamp_core::planning::{BoxSampler, uniform01};
use tamp_core::{
    Constraint, JointLimits, Kinematics, MotionCheck, MotionPlanner, MotionValidator, PlanError,
    PlanStats, Pose, Problem, Solution, StateSampler, StateValidator, Termination,
};

/// Parameters of [`ProjectedRrtConnect`].
#[derive(Debug, Clone, PartialEq)]
pub struct ProjectedRrtConfig {
    /// Longest distance one extension walks (joint space, rad).
    pub range: f64,
    /// Length of one projected step (rad): consecutive states are at most ~`delta` apart.
    pub delta: f64,
    /// Newton iterations per projection.
    pub projection_iters: usize,
}

impl Default for ProjectedRrtConfig {
    fn default() -> Self {
        Self {
            range: 0.5,
            delta: 0.05,
            projection_iters: 20,
        }
    }
}

impl ProjectedRrtConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !pos(self.range) || !pos(self.delta) || self.delta > self.range {
            return Err(Error::BadConfig(format!(
                "need 0 < delta <= range, got delta {} range {}",
                self.delta, self.range
            )));
        }
        Ok(())
    }
}

enum Walk {
    Reached(u32),
    Advanced(u32),
    Trapped,
}

/// Projection-based constrained RRT-Connect (see the module docs).
///
/// Samples are drawn uniformly within the joint limits and projected onto the
/// manifold; each extension walks from the nearest node toward the target in steps of
/// [`ProjectedRrtConfig::delta`], projecting every step and keeping it only when it
/// made progress, did not jump (at most twice `delta`), stays within the joint limits
/// and its segment is valid. Start and goals must satisfy the constraint
/// ([`PlanError::InvalidStart`] / [`PlanError::InvalidGoal`] otherwise).
pub struct ProjectedRrtConnect<C: ?Sized + Constraint> {
    constraint: Arc<C>,
    sampler: BoxSampler,
    limits: Vec<(f64, f64)>,
    config: ProjectedRrtConfig,
    trees: [Tree; 2],
    scratch: ProjectScratch,
    sample: Vec<f64>,
    next: Vec<f64>,
    cur: Vec<f64>,
}

impl<C: ?Sized + Constraint> std::fmt::Debug for ProjectedRrtConnect<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ProjectedRrtConnect")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl<C: ?Sized + Constraint> ProjectedRrtConnect<C> {
    /// A planner on `constraint` within `limits`.
    pub fn new(
        constraint: Arc<C>,
        limits: Vec<JointLimits>,
        config: ProjectedRrtConfig,
    ) -> Result<Self> {
        config.validate()?;
        let n = constraint.ambient_dim();
        if limits.len() != n {
            return Err(Error::BadInput(format!(
                "{} limits for a constraint in dimension {n}",
                limits.len()
            )));
        }
        let mut trees = [Tree::default(), Tree::default()];
        for t in &mut trees {
            t.reset(n);
        }
        Ok(Self {
            scratch: ProjectScratch::new(constraint.co_dim(), n),
            limits: limits.iter().map(|l| (l.lower, l.upper)).collect(),
            sampler: BoxSampler::new(limits),
            constraint,
            config,
            trees,
            sample: vec![0.0; n],
            next: vec![0.0; n],
            cur: vec![0.0; n],
        })
    }

    /// The constraint.
    pub fn constraint(&self) -> &Arc<C> {
        &self.constraint
    }

    /// Walks tree `t` from node `from` toward `target` (on the manifold).
    #[allow(clippy::too_many_arguments)]
    fn walk(
        tree: &mut Tree,
        from: u32,
        target: &[f64],
        cfg: &ProjectedRrtConfig,
        c: &C,
        limits: &[(f64, f64)],
        scratch: &mut ProjectScratch,
        cur: &mut [f64],
        next: &mut [f64],
        validator: &dyn MotionValidator,
        termination: &Termination,
        stats: &mut PlanStats,
    ) -> Walk {
        let mut node = from;
        let mut moved = false;
        let mut travelled = 0.0;
        cur.copy_from_slice(tree.point(node));
        loop {
            if termination.should_stop(stats.iterations) {
                break;
            }
            let d = dist2(cur, target).sqrt();
            if d <= cfg.delta {
                stats.checks += 1;
                if validator.check_motion(cur, target).is_valid() {
                    return Walk::Reached(tree.push(target, node));
                }
                break;
            }
            if travelled >= cfg.range {
                break;
            }
            let f = cfg.delta / d;
            for ((n, a), b) in next.iter_mut().zip(cur.iter()).zip(target) {
                *n = a + f * (b - a);
            }
            if !project(c, next, limits, cfg.projection_iters, scratch) || !c.is_satisfied(next) {
                break;
            }
            let step = dist2(cur, next).sqrt();
            if step > 2.0 * cfg.delta || step < 1e-12 || dist2(next, target).sqrt() >= d {
                break;
            }
            stats.checks += 1;
            if validator.check_motion(cur, next) != MotionCheck::Valid {
                break;
            }
            node = tree.push(next, node);
            cur.copy_from_slice(next);
            travelled += step;
            moved = true;
        }
        if moved {
            Walk::Advanced(node)
        } else {
            Walk::Trapped
        }
    }
}

impl<C: ?Sized + Constraint> MotionPlanner for ProjectedRrtConnect<C> {
    fn solve(
        &mut self,
        problem: &Problem,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<Solution, PlanError> {
        let t0 = Instant::now();
        let n = self.constraint.ambient_dim();
        let mut stats = PlanStats::default();
        let goals = check_constrained_problem(problem, &*self.constraint, validator, &mut stats)?;
        let Self {
            constraint,
            sampler,
            limits,
            config,
            trees,
            scratch,
            sample,
            next,
            cur,
        } = self;
        let c: &C = constraint;
        let [t_start, t_goal] = trees;
        t_start.reset(n);
        t_goal.reset(n);
        t_start.push(&problem.start, ROOT);
        for &g in &goals {
            t_goal.push(&problem.goals[g], ROOT);
        }
        let (mut ta, mut tb) = (t_start, t_goal);
        let mut a_is_start = true;
        loop {
            if termination.should_stop(stats.iterations) {
                stats.time = t0.elapsed();
                return Err(PlanError::Timeout { stats });
            }
            stats.iterations += 1;
            // Goal-directed attempt on the first iteration, random samples after.
            if stats.iterations == 1 {
                sample.copy_from_slice(tb.point(0));
            } else {
                sampler.sample(rng, sample);
                if !project(c, sample, limits, config.projection_iters, scratch)
                    || !c.is_satisfied(sample)
                {
                    continue;
                }
            }
            let (near, _) = ta.nearest(sample);
            let grown = Self::walk(
                ta,
                near,
                sample,
                config,
                c,
                limits,
                scratch,
                cur,
                next,
                validator,
                termination,
                &mut stats,
            );
            let new = match grown {
                Walk::Trapped => None,
                Walk::Advanced(i) | Walk::Reached(i) => Some(i),
            };
            if let Some(new) = new {
                sample.copy_from_slice(ta.point(new));
                let from = tb.nearest(sample).0;
                // The connection walks with no range limit: it ends reached or blocked.
                let cfg = ProjectedRrtConfig {
                    range: f64::INFINITY,
                    ..config.clone()
                };
                if let Walk::Reached(j) = Self::walk(
                    tb,
                    from,
                    sample,
                    &cfg,
                    c,
                    limits,
                    scratch,
                    cur,
                    next,
                    validator,
                    termination,
                    &mut stats,
                ) {
                    let (path, root) = joined_path(ta, new, tb, j, a_is_start);
                    stats.time = t0.elapsed();
                    return Ok(Solution {
                        path,
                        goal_index: goals[root as usize],
                        stats,
                    });
                }
            }
            std::mem::swap(&mut ta, &mut tb);
            a_is_start = !a_is_start;
        }
    }

    fn clear(&mut self) {
        let n = self.constraint.ambient_dim();
        for t in &mut self.trees {
            t.reset(n);
        }
    }
}

/// Which strategy produced a strip path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StripStrategy {
    /// Cartesian interpolation with IK continuation.
    Cartesian,
    /// The projection-based constrained RRT-Connect.
    ProjectedRrt,
}

/// Parameters of [`ToolLinePlanner`].
#[derive(Debug, Clone, PartialEq)]
pub struct StripConfig {
    /// Tool travel between two consecutive states of the Cartesian strategy (m).
    pub step: f64,
    /// A step may halve this many times where it jumps or leaves the constraint.
    pub max_halvings: u32,
    /// Largest change of any joint between consecutive states (rad).
    pub max_joint_step: f64,
    /// Damped-least-squares iterations per step.
    pub ik_iters: usize,
    /// Position and orientation error accepted per step (m, rad); keep them well below
    /// the constraint's tolerances.
    pub ik_tolerance: (f64, f64),
    /// How far (m) beyond the strip's ends the fallback may move the tool along the line.
    pub end_margin: f64,
    /// The fallback planner (`None`: Cartesian strategy only).
    pub fallback: Option<ProjectedRrtConfig>,
}

impl Default for StripConfig {
    fn default() -> Self {
        Self {
            step: 0.01,
            max_halvings: 5,
            max_joint_step: 0.1,
            ik_iters: 30,
            ik_tolerance: (1e-7, 1e-6),
            end_margin: 0.02,
            fallback: Some(ProjectedRrtConfig::default()),
        }
    }
}

impl StripConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        if !pos(self.step)
            || !pos(self.max_joint_step)
            || !pos(self.ik_tolerance.0)
            || !pos(self.ik_tolerance.1)
            || self.end_margin.is_nan()
            || self.end_margin < 0.0
        {
            return Err(Error::BadConfig(
                "step, max_joint_step and ik_tolerance must be positive, end_margin >= 0".into(),
            ));
        }
        if let Some(f) = &self.fallback {
            f.validate()?;
        }
        Ok(())
    }
}

/// A planned strip.
#[derive(Debug, Clone, PartialEq)]
pub struct StripPlan {
    /// Joint path from the start configuration to the strip's end.
    pub path: Vec<Vec<f64>>,
    /// Which strategy found it.
    pub strategy: StripStrategy,
    /// Statistics (iterations: Cartesian steps or RRT iterations, both together).
    pub stats: PlanStats,
}

/// A validator that also keeps the tool within `[lo, hi]` along the constraint's line.
struct AlongBounds<'a, K: ?Sized + Kinematics> {
    inner: &'a dyn MotionValidator,
    c: &'a ToolLineConstraint<K>,
    lo: f64,
    hi: f64,
}

impl<K: ?Sized + Kinematics> AlongBounds<'_, K> {
    fn inside(&self, q: &[f64]) -> bool {
        self.c.along(q).is_ok_and(|s| s >= self.lo && s <= self.hi)
    }
}

impl<K: ?Sized + Kinematics> StateValidator for AlongBounds<'_, K> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.inside(q) && self.inner.is_valid(q)
    }
}

impl<K: ?Sized + Kinematics> MotionValidator for AlongBounds<'_, K> {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        if !self.inside(a) {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        if !self.inside(b) {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        self.inner.check_motion(a, b)
    }
}

/// The wipe along a straight strip (see the module docs).
pub struct ToolLinePlanner<K: ?Sized + Kinematics> {
    constraint: Arc<ToolLineConstraint<K>>,
    limits: Vec<JointLimits>,
    bounds: Vec<(f64, f64)>,
    config: StripConfig,
    fallback: Option<ProjectedRrtConnect<ToolLineConstraint<K>>>,
    scratch: KinScratch,
}

impl<K: ?Sized + Kinematics> std::fmt::Debug for ToolLinePlanner<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ToolLinePlanner")
            .field("constraint", &self.constraint)
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl<K: ?Sized + Kinematics> ToolLinePlanner<K> {
    /// A planner for `constraint`, within the model's joint limits.
    pub fn new(constraint: Arc<ToolLineConstraint<K>>, config: StripConfig) -> Result<Self> {
        config.validate()?;
        let model = constraint.model();
        let limits = model.joint_limits().to_vec();
        let fallback = match &config.fallback {
            Some(f) => Some(ProjectedRrtConnect::new(
                Arc::clone(&constraint),
                limits.clone(),
                f.clone(),
            )?),
            None => None,
        };
        Ok(Self {
            scratch: KinScratch::new(model.num_links(), model.dof()),
            bounds: limits.iter().map(|l| (l.lower, l.upper)).collect(),
            limits,
            constraint,
            config,
            fallback,
        })
    }

    /// The constraint.
    pub fn constraint(&self) -> &Arc<ToolLineConstraint<K>> {
        &self.constraint
    }

    /// The parameters.
    pub fn config(&self) -> &StripConfig {
        &self.config
    }

    /// A configuration placing the tool frame at `target` (position and orientation),
    /// by damped least squares from `seed` within the joint limits; an error when it
    /// does not converge within the strategy's IK tolerance (times ten).
    pub fn reach(&mut self, seed: &[f64], target: &Pose) -> Result<Vec<f64>> {
        let n = self.constraint.ambient_dim();
        if seed.len() != n || seed.iter().any(|x| !x.is_finite()) {
            return Err(Error::BadInput(format!(
                "seed must have {n} finite entries"
            )));
        }
        let mut q = seed.to_vec();
        let tol = self.config.ik_tolerance;
        let err = track_pose(
            &self.constraint,
            &mut self.scratch,
            &mut q,
            target,
            &self.bounds,
            500,
            tol,
        )?;
        if err.0 > 10.0 * tol.0 || err.1 > 10.0 * tol.1 {
            return Err(Error::StripFailed(format!(
                "pose not reached ({:.1e} m, {:.1e} rad)",
                err.0, err.1
            )));
        }
        Ok(q)
    }

    fn within_limits(&self, q: &[f64]) -> bool {
        q.iter().zip(&self.limits).all(|(x, l)| l.contains(*x))
    }

    /// The Cartesian strategy: from `start` (on the constraint) move the tool point
    /// straight to `end` (a tool pose whose position is on the line), interpolating the
    /// orientation (slerp), with damped-least-squares continuation. Returns the path
    /// and the number of steps, or why it stopped.
    pub fn cartesian(
        &mut self,
        start: &[f64],
        end: &Pose,
        validator: &dyn MotionValidator,
    ) -> std::result::Result<(Vec<Vec<f64>>, u64, u64), String> {
        let c = Arc::clone(&self.constraint);
        let cfg = self.config.clone();
        if !c.is_satisfied(start) {
            return Err("the start violates the constraint".into());
        }
        let p0 = c
            .tool_pose_with(start, &mut self.scratch)
            .map_err(|e| e.to_string())?;
        let length = (end.translation.vector - p0.translation.vector).norm();
        let n_base = (length / cfg.step).ceil().max(1.0);
        let h_max = 1.0 / n_base;
        let h_min = h_max / f64::from(1u32 << cfg.max_halvings.min(20));
        let target_at = |lambda: f64| -> Pose {
            let t = p0.translation.vector.lerp(&end.translation.vector, lambda);
            let r = p0.rotation.slerp(&end.rotation, lambda);
            Pose::from_parts(t.into(), r)
        };
        let n = start.len();
        let mut path = vec![start.to_vec()];
        let mut q = start.to_vec();
        let mut mid = vec![0.0; n];
        let mut lambda = 0.0;
        let mut h = h_max;
        let (mut steps, mut checks) = (0u64, 0u64);
        while lambda < 1.0 {
            let next_lambda = (lambda + h).min(1.0);
            let prev = path.last().map_or(start, |v| v.as_slice());
            q.copy_from_slice(prev);
            steps += 1;
            let err = track_pose(
                &c,
                &mut self.scratch,
                &mut q,
                &target_at(next_lambda),
                &self.bounds,
                cfg.ik_iters,
                cfg.ik_tolerance,
            )
            .map_err(|e| e.to_string())?;
            let converged = err.0 <= cfg.ik_tolerance.0 && err.1 <= cfg.ik_tolerance.1;
            let jump = q
                .iter()
                .zip(prev)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            for ((m, a), b) in mid.iter_mut().zip(&q).zip(prev) {
                *m = 0.5 * (a + b);
            }
            let smooth = converged
                && jump <= cfg.max_joint_step
                && c.is_satisfied(&q)
                && c.is_satisfied(&mid);
            if !smooth {
                if h <= h_min * 1.000001 {
                    return Err(format!(
                        "stuck at {:.1} % of the strip (IK error {:.1e} m / {:.1e} rad, joint jump {jump:.3} rad)",
                        100.0 * lambda,
                        err.0,
                        err.1
                    ));
                }
                h *= 0.5;
                continue;
            }
            if !self.within_limits(&q) {
                return Err("a joint limit blocks the strip".into());
            }
            checks += 1;
            if !validator.check_motion(prev, &q).is_valid() {
                return Err(format!(
                    "collision at {:.1} % of the strip",
                    100.0 * next_lambda
                ));
            }
            path.push(q.clone());
            lambda = next_lambda;
            h = (2.0 * h).min(h_max);
        }
        Ok((path, steps, checks))
    }

    /// Plans the strip from `start` (tool on the line, axis along the normal) to the
    /// point `end` on the line, keeping the start orientation: the Cartesian strategy
    /// first, then (if configured) the projection RRT to a goal configuration found by
    /// pose tracking from the start, until `termination`.
    pub fn plan(
        &mut self,
        start: &[f64],
        end: &Vector3<f64>,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<StripPlan> {
        let t0 = Instant::now();
        let c = Arc::clone(&self.constraint);
        let n = c.ambient_dim();
        if start.len() != n || start.iter().any(|x| !x.is_finite()) {
            return Err(
                PlanError::BadProblem(format!("start must have {n} finite entries")).into(),
            );
        }
        let off = (end - c.line_point())
            - c.line_direction() * (end - c.line_point()).dot(&c.line_direction());
        if !end.iter().all(|x| x.is_finite()) || off.norm() > c.tolerance() {
            return Err(Error::BadInput(format!(
                "the end point is {:.2e} m off the line",
                off.norm()
            )));
        }
        if !validator.is_valid(start) {
            return Err(PlanError::InvalidStart.into());
        }
        if !c.is_satisfied(start) {
            return Err(PlanError::InvalidStart.into());
        }
        let p0 = c.tool_pose(start)?;
        let end_pose = Pose::from_parts((*end).into(), p0.rotation);
        let cart = self.cartesian(start, &end_pose, validator);
        let (why, mut stats) = match cart {
            Ok((path, iterations, checks)) => {
                return Ok(StripPlan {
                    path,
                    strategy: StripStrategy::Cartesian,
                    stats: PlanStats {
                        iterations,
                        checks,
                        time: t0.elapsed(),
                    },
                });
            }
            Err(why) => (why, PlanStats::default()),
        };
        // Fallback: a goal configuration at the end pose, then the projection RRT.
        let mut goal = start.to_vec();
        let err = track_pose(
            &c,
            &mut self.scratch,
            &mut goal,
            &end_pose,
            &self.bounds,
            200,
            self.config.ik_tolerance,
        )?;
        if err.0 > self.config.ik_tolerance.0 * 10.0
            || !c.is_satisfied(&goal)
            || !validator.is_valid(&goal)
        {
            return Err(Error::StripFailed(format!(
                "Cartesian strategy: {why}; no valid goal configuration for the fallback"
            )));
        }
        let plan = self.fallback_solve(
            &Problem::new(start.to_vec(), goal),
            validator,
            termination,
            rng,
        );
        match plan {
            Ok(sol) => {
                stats.iterations += sol.stats.iterations;
                stats.checks += sol.stats.checks;
                stats.time = t0.elapsed();
                Ok(StripPlan {
                    path: sol.path,
                    strategy: StripStrategy::ProjectedRrt,
                    stats,
                })
            }
            Err(e) => Err(Error::StripFailed(format!(
                "Cartesian strategy: {why}; fallback: {e}"
            ))),
        }
    }

    fn fallback_solve(
        &mut self,
        problem: &Problem,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<Solution, PlanError> {
        let c = Arc::clone(&self.constraint);
        let Some(fb) = self.fallback.as_mut() else {
            return Err(PlanError::Timeout {
                stats: PlanStats::default(),
            });
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for q in std::iter::once(&problem.start).chain(&problem.goals) {
            let s = c
                .along(q)
                .map_err(|e| PlanError::BadProblem(e.to_string()))?;
            lo = lo.min(s);
            hi = hi.max(s);
        }
        let m = self.config.end_margin;
        let bounded = AlongBounds {
            inner: validator,
            c: &c,
            lo: lo - m,
            hi: hi + m,
        };
        fb.solve(problem, &bounded, termination, rng)
    }
}

impl<K: ?Sized + Kinematics> MotionPlanner for ToolLinePlanner<K> {
    /// Plans from the start to any goal configuration on the constraint: the Cartesian
    /// strategy toward each goal's tool pose (accepted when it ends within
    /// `max_joint_step` of that goal), then the projection RRT.
    fn solve(
        &mut self,
        problem: &Problem,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<Solution, PlanError> {
        let t0 = Instant::now();
        let c = Arc::clone(&self.constraint);
        let mut stats = PlanStats::default();
        let goals = check_constrained_problem(problem, &*c, validator, &mut stats)?;
        for &g in &goals {
            if termination.should_stop(stats.iterations) {
                break;
            }
            let goal = &problem.goals[g];
            let Ok(end) = c.tool_pose(goal) else { continue };
            if let Ok((mut path, it, ch)) = self.cartesian(&problem.start, &end, validator) {
                stats.iterations += it;
                stats.checks += ch;
                let last = path.last().map_or(&problem.start, |v| v);
                let gap = last
                    .iter()
                    .zip(goal)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                let mid: Vec<f64> = last.iter().zip(goal).map(|(a, b)| 0.5 * (a + b)).collect();
                if gap <= self.config.max_joint_step && c.is_satisfied(&mid) {
                    stats.checks += 1;
                    if validator.check_motion(last, goal).is_valid() {
                        if gap > 0.0 {
                            path.push(goal.clone());
                        } else if let Some(l) = path.last_mut() {
                            l.clone_from(goal);
                        }
                        stats.time = t0.elapsed();
                        return Ok(Solution {
                            path,
                            goal_index: g,
                            stats,
                        });
                    }
                }
            }
        }
        let sub = Problem {
            start: problem.start.clone(),
            goals: goals.iter().map(|&g| problem.goals[g].clone()).collect(),
        };
        match self.fallback_solve(&sub, validator, termination, rng) {
            Ok(mut sol) => {
                sol.goal_index = goals[sol.goal_index];
                sol.stats.iterations += stats.iterations;
                sol.stats.checks += stats.checks;
                sol.stats.time = t0.elapsed();
                Ok(sol)
            }
            Err(PlanError::Timeout { stats: s }) => Err(PlanError::Timeout {
                stats: PlanStats {
                    iterations: s.iterations + stats.iterations,
                    checks: s.checks + stats.checks,
                    time: t0.elapsed(),
                },
            }),
            Err(e) => Err(e),
        }
    }

    fn clear(&mut self) {
        if let Some(f) = self.fallback.as_mut() {
            f.clear();
        }
    }
}

/// [`check_problem`] plus the constraint: the start and at least one valid goal must
/// satisfy it. Returns the goals that do.
fn check_constrained_problem<C: ?Sized + Constraint>(
    problem: &Problem,
    constraint: &C,
    validator: &dyn MotionValidator,
    stats: &mut PlanStats,
) -> Result<Vec<usize>, PlanError> {
    let goals = check_problem(problem, constraint.ambient_dim(), validator, stats)?;
    if !constraint.is_satisfied(&problem.start) {
        return Err(PlanError::InvalidStart);
    }
    let goals: Vec<usize> = goals
        .into_iter()
        .filter(|&g| constraint.is_satisfied(&problem.goals[g]))
        .collect();
    if goals.is_empty() {
        return Err(PlanError::InvalidGoal);
    }
    Ok(goals)
}

/// A random number in `[lo, hi)` from the stream (for seeded strip tests and benches).
pub fn uniform_in(rng: &mut dyn Rng, lo: f64, hi: f64) -> f64 {
    lo + uniform01(rng) * (hi - lo)
}
