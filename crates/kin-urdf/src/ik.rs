//! Numerical inverse kinematics: Levenberg-Marquardt on the 6-D pose error with joint
//! limits, seeded random restarts.
//!
//! The error is `e = [p* - p; log(R* R^T)]` (world axes, matching the frame Jacobian's
//! rows); each iteration solves `(J W J^T + lambda I) y = W e`, `dq = J^T y` with
//! `lambda = mu * E + lambda_min`, `E = e^T W e / 2` (Sugihara's damping, which vanishes
//! at a solution and so converges quadratically there), clamps `q + dq` into the limits
//! and accepts the step only if `E` decreased (otherwise `mu` grows). An attempt ends
//! when the tolerances are met, the iteration budget is spent or progress stalls (still
//! more than 5 cm away after 10 iterations: restarting is cheaper than crawling out of a
//! local minimum or along a limit); the next attempt starts from a random configuration
//! drawn from `rng`. The defaults were tuned on the Panda with `examples/ik_tune.rs`.

#![allow(clippy::needless_range_loop)] // index loops over q, limits and steps together

use crate::RobotModel;
use nalgebra::{Matrix6, Matrix6xX, Vector3, Vector6};
use rand::RngExt;
use std::any::Any;
use tamp_core::{IkError, IkSolution, InverseKinematics, Kinematics, Pose};

/// Parameters of [`IkSolver`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct IkConfig {
    /// Success: position error at most this (m).
    pub position_tolerance: f64,
    /// Success: orientation error at most this (rad).
    pub orientation_tolerance: f64,
    /// Iterations per attempt.
    pub max_iterations: u32,
    /// Attempts (the seed, or a first random start, then random restarts).
    pub max_attempts: u32,
    /// Weight of the orientation rows relative to the position rows (m per rad).
    pub orientation_weight: f64,
    /// Lower bound of the damping `lambda`.
    pub min_damping: f64,
    /// Initial factor `mu` of the error-proportional damping `lambda = mu E`.
    pub initial_damping: f64,
    /// Largest change of one joint in one iteration (rad or m); longer steps are scaled.
    pub max_step: f64,
    /// An attempt is abandoned when, after this many iterations, the position error is
    /// still above `stall_distance` (a local minimum or a limit trap: restart early).
    pub stall_iterations: u32,
    /// See `stall_iterations` (m).
    pub stall_distance: f64,
}

impl Default for IkConfig {
    fn default() -> Self {
        Self {
            position_tolerance: 1e-5,
            orientation_tolerance: 1e-4,
            max_iterations: 60,
            max_attempts: 50,
            orientation_weight: 0.5,
            min_damping: 1e-9,
            initial_damping: 1.0,
            max_step: 1.0,
            stall_iterations: 10,
            stall_distance: 0.05,
        }
    }
}

impl IkConfig {
    /// Sets the tolerances.
    #[must_use]
    pub fn with_tolerances(mut self, position: f64, orientation: f64) -> Self {
        self.position_tolerance = position;
        self.orientation_tolerance = orientation;
        self
    }
    /// Sets the attempt budget.
    #[must_use]
    pub fn with_attempts(mut self, attempts: u32) -> Self {
        self.max_attempts = attempts;
        self
    }
    /// Sets the per-attempt iteration budget.
    #[must_use]
    pub fn with_iterations(mut self, iterations: u32) -> Self {
        self.max_iterations = iterations;
        self
    }
}

/// Inverse kinematics of one tool link of any [`Kinematics`] model (a [`RobotModel`]
/// gets a fused pose-and-Jacobian pass over the tool's chain only).
#[derive(Debug, Clone)]
pub struct IkSolver<K = RobotModel> {
    model: K,
    tool: usize,
    config: IkConfig,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl<K: Kinematics + Clone + 'static> IkSolver<K> {
    /// A solver for link `tool` of `model`.
    pub fn new(model: K, tool: &str, config: IkConfig) -> crate::Result<Self> {
        let tool_index = model
            .link_index(tool)
            .ok_or_else(|| crate::Error::UnknownName {
                kind: "link",
                name: tool.to_owned(),
            })?;
        let valid = |x: f64| x.is_finite() && x > 0.0;
        let ok = valid(config.position_tolerance)
            && valid(config.orientation_tolerance)
            && valid(config.orientation_weight)
            && config.min_damping.is_finite()
            && config.min_damping >= 0.0
            && config.max_attempts > 0
            && config.max_iterations > 0;
        if !ok {
            return Err(crate::Error::OutOfRange {
                what: "IkConfig (tolerances and weight must be positive, budgets nonzero)".into(),
                value: config.position_tolerance,
                min: 0.0,
                max: f64::INFINITY,
            });
        }
        let (lower, upper): (Vec<f64>, Vec<f64>) = model
            .joint_limits()
            .iter()
            .map(|l| {
                let lo = if !l.lower.is_infinite() {
                    l.lower
                } else {
                    -std::f64::consts::PI
                };
                let hi = if !l.upper.is_infinite() {
                    l.upper
                } else {
                    std::f64::consts::PI
                };
                (lo, hi)
            })
            .unzip();
        for (i, (lo, hi)) in lower.iter().zip(&upper).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(crate::Error::InvalidLimits {
                    joint: model.joint_names().get(i).cloned().unwrap_or_default(),
                    reason: format!("IK needs lower <= upper, got [{lo}, {hi}]"),
                });
            }
        }
        Ok(Self {
            model,
            tool: tool_index,
            config,
            lower,
            upper,
        })
    }

    /// The model.
    pub fn model(&self) -> &K {
        &self.model
    }

    /// Index of the tool link.
    pub fn tool(&self) -> usize {
        self.tool
    }

    /// The configuration.
    pub fn config(&self) -> &IkConfig {
        &self.config
    }

    fn pose_jac(
        &self,
        fast: Option<&RobotModel>,
        q: &[f64],
        jac: &mut Matrix6xX<f64>,
        poses: &mut [Pose],
    ) -> tamp_core::Result<Pose> {
        match fast {
            Some(m) => Ok(m.pose_jacobian_unchecked(q, self.tool, jac)),
            None => {
                self.model.jacobian(q, self.tool, jac)?;
                self.model.link_poses(q, poses)?;
                Ok(poses[self.tool])
            }
        }
    }
}

/// Pose error `[p* - p; log(R* R^T)]`, world axes.
#[inline]
fn pose_error(target: &Pose, pose: &Pose) -> Vector6<f64> {
    let dp = target.translation.vector - pose.translation.vector;
    let dr = (target.rotation * pose.rotation.inverse()).scaled_axis();
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

fn split_err(e: &Vector6<f64>) -> (f64, f64) {
    (
        Vector3::new(e[0], e[1], e[2]).norm(),
        Vector3::new(e[3], e[4], e[5]).norm(),
    )
}

impl<K: Kinematics + Clone + 'static> InverseKinematics for IkSolver<K> {
    fn dof(&self) -> usize {
        self.model.dof()
    }

    fn solve(
        &self,
        target: &Pose,
        seed: Option<&[f64]>,
        rng: &mut dyn rand::Rng,
    ) -> Result<IkSolution, IkError> {
        let n = self.model.dof();
        let tgt = target.translation.vector;
        let quat = target.rotation.quaternion();
        if !tgt.iter().chain(quat.coords.iter()).all(|x| x.is_finite()) {
            return Err(IkError::BadQuery(tamp_core::Error::NonFinite {
                what: "target",
                index: 0,
            }));
        }
        if let Some(s) = seed {
            tamp_core::error::check_vector("seed", s, n)?;
        }
        let fast = (&self.model as &dyn Any).downcast_ref::<RobotModel>();
        let cfg = &self.config;
        let wr = cfg.orientation_weight;
        let wr2 = wr * wr;
        let mut jac = Matrix6xX::zeros(n);
        let mut jac_new = Matrix6xX::zeros(n);
        let mut poses = if fast.is_some() {
            Vec::new()
        } else {
            vec![Pose::identity(); self.model.num_links()]
        };
        let mut q = vec![0.0; n];
        let mut q_new = vec![0.0; n];
        let mut best: Option<IkSolution> = None;
        let mut best_cost = f64::INFINITY;
        let mut iterations = 0u32;
        let cost_of = |e: &Vector6<f64>| {
            0.5 * (e[0] * e[0]
                + e[1] * e[1]
                + e[2] * e[2]
                + wr2 * (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]))
        };
        for attempt in 0..cfg.max_attempts {
            match (attempt, seed) {
                (0, Some(s)) => {
                    for i in 0..n {
                        q[i] = s[i].clamp(self.lower[i], self.upper[i]);
                    }
                }
                _ => {
                    for i in 0..n {
                        q[i] = if self.upper[i] > self.lower[i] {
                            rng.random_range(self.lower[i]..=self.upper[i])
                        } else {
                            self.lower[i]
                        };
                    }
                }
            }
            let pose = self.pose_jac(fast, &q, &mut jac, &mut poses)?;
            let mut e = pose_error(target, &pose);
            let mut cost = cost_of(&e);
            let mut mu = cfg.initial_damping;
            let mut fails = 0;
            for it in 0..cfg.max_iterations {
                if it == cfg.stall_iterations && split_err(&e).0 > cfg.stall_distance {
                    break;
                }
                let (pe, oe) = split_err(&e);
                if pe <= cfg.position_tolerance && oe <= cfg.orientation_tolerance {
                    return Ok(IkSolution {
                        q,
                        position_error: pe,
                        orientation_error: oe,
                        iterations,
                    });
                }
                iterations += 1;
                // With S = diag(1, 1, 1, wr, wr, wr): A = (S J)(S J)^T + lambda I (6 x 6),
                // dq = (S J)^T A^-1 S e.
                let mut a = Matrix6::zeros();
                for c in 0..n {
                    let mut sc: Vector6<f64> = jac.fixed_view::<6, 1>(0, c).into_owned();
                    for r in 3..6 {
                        sc[r] *= wr;
                    }
                    a.syger(1.0, &sc, &sc, 1.0);
                }
                let lambda = mu * cost + cfg.min_damping;
                for d in 0..6 {
                    a[(d, d)] += lambda;
                }
                let mut se = e;
                for r in 3..6 {
                    se[r] *= wr;
                }
                let Some(chol) = a.cholesky() else { break };
                let mut y = chol.solve(&se);
                for r in 3..6 {
                    y[r] *= wr;
                }
                let mut step2 = 0.0;
                let mut step_max = 0.0f64;
                for i in 0..n {
                    let dq = jac.column(i).dot(&y);
                    step2 += dq * dq;
                    step_max = step_max.max(dq.abs());
                    q_new[i] = dq;
                }
                let scale = if step_max > cfg.max_step {
                    cfg.max_step / step_max
                } else {
                    1.0
                };
                for i in 0..n {
                    q_new[i] = (q[i] + scale * q_new[i]).clamp(self.lower[i], self.upper[i]);
                }
                let p_new = self.pose_jac(fast, &q_new, &mut jac_new, &mut poses)?;
                let e_new = pose_error(target, &p_new);
                let c_new = cost_of(&e_new);
                if c_new < cost {
                    std::mem::swap(&mut q, &mut q_new);
                    std::mem::swap(&mut jac, &mut jac_new);
                    e = e_new;
                    let improvement = (cost - c_new) / cost.max(1e-300);
                    cost = c_new;
                    mu = (mu * 0.5).max(1e-3);
                    fails = 0;
                    // Creeping along a limit or in a local minimum: restart.
                    if improvement < 1e-6 && step2 < 1e-16 {
                        break;
                    }
                } else {
                    mu *= 8.0;
                    fails += 1;
                    if fails > 6 || step2 < 1e-20 {
                        break;
                    }
                }
            }
            let (pe, oe) = split_err(&e);
            if pe <= cfg.position_tolerance && oe <= cfg.orientation_tolerance {
                return Ok(IkSolution {
                    q,
                    position_error: pe,
                    orientation_error: oe,
                    iterations,
                });
            }
            if cost < best_cost {
                best_cost = cost;
                best = Some(IkSolution {
                    q: q.clone(),
                    position_error: pe,
                    orientation_error: oe,
                    iterations,
                });
            }
        }
        let mut best = best.unwrap_or(IkSolution {
            q,
            position_error: f64::INFINITY,
            orientation_error: f64::INFINITY,
            iterations,
        });
        best.iterations = iterations;
        Err(IkError::NotConverged { best })
    }
}
