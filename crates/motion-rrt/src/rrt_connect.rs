//! RRT-Connect (Kuffner and LaValle 2000) in joint space: two trees, one rooted at the
//! start and one at every valid goal, grown toward random samples and toward each other.

use crate::simplify::{SimplifyConfig, simplify};
use crate::tree::{ROOT, Tree, dist2, joined_path};
use crate::{Error, Result};
use rand::Rng;
use std::time::Instant;
use tamp_core::planning::BoxSampler;
use tamp_core::{
    JointLimits, MotionCheck, MotionPlanner, MotionValidator, PlanError, PlanStats, Problem,
    Solution, StateSampler, Termination,
};

/// Parameters of [`RrtConnect`].
#[derive(Debug, Clone, PartialEq)]
pub struct RrtConnectConfig {
    /// Longest edge added in one extension (Euclidean joint-space distance, rad).
    pub range: f64,
    /// Try the straight segment from the start to each goal before growing trees.
    pub direct_first: bool,
    /// Post-process the path before returning it (`None`: return the raw tree path).
    pub simplify: Option<SimplifyConfig>,
    /// Nodes reserved per tree up front, so that typical runs never reallocate.
    pub reserve: usize,
    /// Grow the smaller tree: the trees take turns unless one has grown to twice the
    /// other's size, which then waits.
    pub balance: bool,
    /// Dynamic-domain sampling (Yershova et al. 2005): a sample farther from its
    /// nearest node than that node's domain radius is skipped without a check.
    pub dynamic_domain: Option<DynamicDomain>,
}

/// Parameters of dynamic-domain sampling ([`RrtConnectConfig::dynamic_domain`]).
///
/// A node's domain is unbounded until an extension from it is blocked; it is then
/// `radius`, shrinks by the factor `1 - alpha` (not below `min_radius`) at each further
/// blocked extension and grows by `1 + alpha` at each successful one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicDomain {
    /// Radius given to a node at its first blocked extension (rad).
    pub radius: f64,
    /// Relative growth and shrinkage per extension.
    pub alpha: f64,
    /// The smallest radius (rad).
    pub min_radius: f64,
}

impl Default for DynamicDomain {
    fn default() -> Self {
        Self {
            radius: 4.0,
            alpha: 1e-4,
            min_radius: 1.0,
        }
    }
}

impl Default for RrtConnectConfig {
    fn default() -> Self {
        Self {
            range: 1.0,
            direct_first: true,
            simplify: None,
            reserve: 4096,
            balance: false,
            dynamic_domain: None,
        }
    }
}

impl RrtConnectConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        if !(self.range.is_finite() && self.range > 0.0) {
            return Err(Error::BadConfig(format!(
                "range must be finite and positive, got {}",
                self.range
            )));
        }
        if let Some(s) = &self.simplify {
            s.validate()?;
        }
        if let Some(d) = &self.dynamic_domain {
            let ok = d.radius.is_finite()
                && d.min_radius > 0.0
                && d.min_radius <= d.radius
                && (0.0..1.0).contains(&d.alpha);
            if !ok {
                return Err(Error::BadConfig(format!(
                    "dynamic domain needs 0 < min_radius <= radius (finite) and 0 <= alpha < 1, got {d:?}"
                )));
            }
        }
        Ok(())
    }
}

/// RRT-Connect over any [`StateSampler`] and [`MotionValidator`].
///
/// Per iteration: one sample, one linear nearest-neighbour scan over a flat `Vec<f64>`
/// (see the crate docs), one extension of the active tree by at most
/// [`RrtConnectConfig::range`], and, when it advanced, a greedy connection of the other
/// tree toward the new node in `range` steps. No allocation happens per iteration once
/// the trees' reserved memory suffices. Every edge of the returned path was accepted by
/// the validator's [`MotionValidator::check_motion`].
///
/// `PlanStats::checks` counts validator calls: each `is_valid` and each `check_motion`
/// counts one (the states inside a motion check are the validator's business).
#[derive(Debug, Clone)]
pub struct RrtConnect<S: StateSampler = BoxSampler> {
    sampler: S,
    config: RrtConnectConfig,
    trees: [Tree; 2],
    sample: Vec<f64>,
    step: Vec<f64>,
}

/// Outcome of one extension step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Extend {
    /// The tree reached the target; the node index.
    Reached(u32),
    /// The tree moved `range` toward the target; the node index.
    Advanced(u32),
    /// The first step was blocked.
    Trapped,
    /// The target lies outside the nearest node's dynamic domain: nothing checked.
    Rejected,
}

impl RrtConnect<BoxSampler> {
    /// A planner sampling uniformly within `limits`, with default parameters.
    pub fn with_limits(limits: Vec<JointLimits>) -> Self {
        Self::new(BoxSampler::new(limits), RrtConnectConfig::default())
            .unwrap_or_else(|_| unreachable!("the default configuration is valid"))
    }
}

impl<S: StateSampler> RrtConnect<S> {
    /// A planner drawing samples from `sampler`.
    pub fn new(sampler: S, config: RrtConnectConfig) -> Result<Self> {
        config.validate()?;
        let dof = sampler.dof();
        let mut trees = [Tree::default(), Tree::default()];
        for t in &mut trees {
            t.reset(dof);
        }
        Ok(Self {
            sampler,
            config,
            trees,
            sample: vec![0.0; dof],
            step: vec![0.0; dof],
        })
    }

    /// The parameters.
    pub fn config(&self) -> &RrtConnectConfig {
        &self.config
    }

    /// Replaces the parameters.
    pub fn set_config(&mut self, config: RrtConnectConfig) -> Result<()> {
        config.validate()?;
        self.config = config;
        Ok(())
    }

    /// Number of nodes in the start and goal trees after the last `solve`.
    pub fn tree_sizes(&self) -> (usize, usize) {
        (self.trees[0].len(), self.trees[1].len())
    }

    /// Extends tree `t` from its node nearest to `target` (or from node `from`) by at
    /// most `range`; `domain`: the dynamic domain of the nearest node applies.
    #[allow(clippy::too_many_arguments)]
    fn extend(
        tree: &mut Tree,
        step: &mut [f64],
        target: &[f64],
        from: Option<u32>,
        range: f64,
        domain: Option<&DynamicDomain>,
        validator: &dyn MotionValidator,
        stats: &mut PlanStats,
    ) -> Extend {
        let (near, d2) = match from {
            Some(i) => (i, dist2(tree.point(i), target)),
            None => tree.nearest(target),
        };
        let d = d2.sqrt();
        let radius = tree.radius(near);
        if domain.is_some() && d > radius {
            return Extend::Rejected;
        }
        let reached = d <= range;
        let near_q = tree.point(near);
        if reached {
            step.copy_from_slice(target);
        } else {
            let f = range / d;
            for ((s, a), b) in step.iter_mut().zip(near_q).zip(target) {
                *s = a + f * (b - a);
            }
        }
        stats.checks += 1;
        if validator.check_motion(near_q, step) != MotionCheck::Valid {
            if let Some(dd) = domain {
                let r = if radius.is_finite() {
                    (radius * (1.0 - dd.alpha)).max(dd.min_radius)
                } else {
                    dd.radius
                };
                tree.set_radius(near, r);
            }
            return Extend::Trapped;
        }
        if let Some(dd) = domain
            && radius.is_finite()
        {
            tree.set_radius(near, radius * (1.0 + dd.alpha));
        }
        let i = tree.push(step, near);
        if reached {
            Extend::Reached(i)
        } else {
            Extend::Advanced(i)
        }
    }
}

/// Checks dimensions and validity of a problem; returns the indices of valid goals.
pub(crate) fn check_problem(
    problem: &Problem,
    dof: usize,
    validator: &dyn MotionValidator,
    stats: &mut PlanStats,
) -> Result<Vec<usize>, PlanError> {
    if validator.dof() != dof {
        return Err(PlanError::BadProblem(format!(
            "validator has {} joints, sampler {dof}",
            validator.dof()
        )));
    }
    let bad = |q: &[f64]| q.len() != dof || q.iter().any(|x| !x.is_finite());
    if bad(&problem.start) {
        return Err(PlanError::BadProblem(format!(
            "start must have {dof} finite entries"
        )));
    }
    if let Some(i) = problem.goals.iter().position(|g| bad(g)) {
        return Err(PlanError::BadProblem(format!(
            "goal {i} must have {dof} finite entries"
        )));
    }
    stats.checks += 1;
    if !validator.is_valid(&problem.start) {
        return Err(PlanError::InvalidStart);
    }
    let valid: Vec<usize> = (0..problem.goals.len())
        .filter(|&i| {
            stats.checks += 1;
            validator.is_valid(&problem.goals[i])
        })
        .collect();
    if valid.is_empty() {
        return Err(PlanError::InvalidGoal);
    }
    Ok(valid)
}

impl<S: StateSampler> MotionPlanner for RrtConnect<S> {
    fn solve(
        &mut self,
        problem: &Problem,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<Solution, PlanError> {
        let t0 = Instant::now();
        let dof = self.sampler.dof();
        let mut stats = PlanStats::default();
        let goals = check_problem(problem, dof, validator, &mut stats)?;
        let finish = |mut sol: Solution, stats: PlanStats| {
            sol.stats = stats;
            sol.stats.time = t0.elapsed();
            sol
        };
        let mut solution = None;
        if self.config.direct_first {
            for &g in &goals {
                stats.checks += 1;
                if validator
                    .check_motion(&problem.start, &problem.goals[g])
                    .is_valid()
                {
                    solution = Some(Solution {
                        path: vec![problem.start.clone(), problem.goals[g].clone()],
                        goal_index: g,
                        stats,
                    });
                    break;
                }
            }
        }
        if solution.is_none() {
            solution = self.grow(problem, &goals, validator, termination, rng, &mut stats);
        }
        let Some(mut sol) = solution else {
            stats.time = t0.elapsed();
            return Err(PlanError::Timeout { stats });
        };
        if let Some(cfg) = &self.config.simplify {
            // The raw path is valid; simplification only replaces it by a re-validated one.
            if let Ok((path, s)) = simplify(&sol.path, validator, cfg, rng) {
                stats.checks += s.checks;
                sol.path = path;
            }
        }
        Ok(finish(sol, stats))
    }

    fn clear(&mut self) {
        let dof = self.sampler.dof();
        for t in &mut self.trees {
            t.reset(dof);
        }
    }
}

impl<S: StateSampler> RrtConnect<S> {
    fn grow(
        &mut self,
        problem: &Problem,
        goals: &[usize],
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
        stats: &mut PlanStats,
    ) -> Option<Solution> {
        let dof = self.sampler.dof();
        let range = self.config.range;
        let [ta, tb] = &mut self.trees;
        ta.reset(dof);
        tb.reset(dof);
        ta.reserve(self.config.reserve);
        tb.reserve(self.config.reserve);
        ta.push(&problem.start, ROOT);
        for &g in goals {
            tb.push(&problem.goals[g], ROOT);
        }
        // `a_is_start`: whether `ta` currently is the start tree.
        let mut a_is_start = true;
        let (mut ta, mut tb) = (ta, tb);
        loop {
            if termination.should_stop(stats.iterations) {
                return None;
            }
            stats.iterations += 1;
            self.sampler.sample(rng, &mut self.sample);
            let grown = Self::extend(
                ta,
                &mut self.step,
                &self.sample,
                None,
                range,
                self.config.dynamic_domain.as_ref(),
                validator,
                stats,
            );
            let new = match grown {
                Extend::Trapped | Extend::Rejected => None,
                Extend::Advanced(i) | Extend::Reached(i) => Some(i),
            };
            if let Some(new) = new {
                // Greedy connection of the other tree toward the new node.
                self.sample.copy_from_slice(ta.point(new));
                let mut from = None;
                loop {
                    // A long connection must not overrun the deadline.
                    if termination.should_stop(stats.iterations) {
                        return None;
                    }
                    match Self::extend(
                        tb,
                        &mut self.step,
                        &self.sample,
                        from,
                        range,
                        None,
                        validator,
                        stats,
                    ) {
                        Extend::Trapped | Extend::Rejected => break,
                        Extend::Advanced(i) => from = Some(i),
                        Extend::Reached(j) => {
                            let (path, root) = joined_path(ta, new, tb, j, a_is_start);
                            return Some(Solution {
                                path,
                                goal_index: goals[root as usize],
                                stats: *stats,
                            });
                        }
                    }
                }
            }
            // with balancing, a tree twice the other's size waits
            if !self.config.balance || tb.len() < 2 * ta.len() {
                std::mem::swap(&mut ta, &mut tb);
                a_is_start = !a_is_start;
            }
        }
    }
}
