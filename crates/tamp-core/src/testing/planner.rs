//! Conformance suite for [`MotionPlanner`] implementations (after OMPL's planner tests):
//! solve, clear, solve again; invalid start and goals reported as such; malformed
//! queries rejected; the iteration cap, the cancel token and the timeout honoured (the
//! timeout within 10 %); the same seed giving the same path bit for bit; every returned
//! path starting at the start, ending at the goal it names, made of segments the
//! validator accepts and, for constrained planners, of states on the constraint.
//!
//! ```
//! use tamp_core::testing::{PlannerCase, PlannerSuite};
//! let case = PlannerCase::disc_wall();
//! let suite = PlannerSuite::default();
//! assert!(suite.timeout.as_millis() > 0);
//! assert_eq!(case.solvable.start.len(), 2);
//! ```

use super::DiscWorld;
use crate::planning::Termination;
use crate::planning::{Constraint, MotionPlanner, MotionValidator, PlanError, Problem, Solution};
use nalgebra::DMatrix;
use rand::SeedableRng;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// A planar constraint `n . q = offset` (co-dimension 1) in any dimension: the simplest
/// manifold for constrained planners.
#[derive(Debug, Clone)]
pub struct PlaneConstraint {
    /// Unit normal.
    pub normal: Vec<f64>,
    /// Offset along the normal.
    pub offset: f64,
    /// Tolerance on `|n . q - offset|`.
    pub tolerance: f64,
}

impl Constraint for PlaneConstraint {
    fn ambient_dim(&self) -> usize {
        self.normal.len()
    }
    fn co_dim(&self) -> usize {
        1
    }
    fn residual(&self, q: &[f64], out: &mut [f64]) {
        out[0] = self.normal.iter().zip(q).map(|(n, x)| n * x).sum::<f64>() - self.offset;
    }
    fn jacobian(&self, _q: &[f64], out: &mut DMatrix<f64>) {
        if out.shape() != (1, self.normal.len()) {
            *out = DMatrix::zeros(1, self.normal.len());
        }
        for (j, n) in self.normal.iter().enumerate() {
            out[(0, j)] = *n;
        }
    }
    fn tolerance(&self) -> f64 {
        self.tolerance
    }
}

/// One world with the queries the suite asks a planner.
#[derive(Clone)]
pub struct PlannerCase {
    /// A name for messages.
    pub name: &'static str,
    /// The world.
    pub validator: Arc<dyn MotionValidator>,
    /// A problem with a solution.
    pub solvable: Problem,
    /// Valid start and goal in separate components of the free space (on the
    /// constraint, for constrained cases): no planner can solve it.
    pub unsolvable: Problem,
    /// A problem whose start is in collision.
    pub invalid_start: Problem,
    /// A problem whose every goal is in collision (and a second, valid-looking one
    /// added by the suite with no goals at all).
    pub invalid_goal: Problem,
    /// Two goals, the first in collision: a planner must reach the second.
    pub mixed_goals: Problem,
    /// For constrained planners: the manifold every returned state must lie on.
    pub constraint: Option<Arc<dyn Constraint>>,
}

/// A closed ring of discs of radius 0.06 around `centre` (radius `r`), 2-D.
fn ring(centre: [f64; 2], r: f64) -> Vec<[f64; 2]> {
    let n = 24;
    (0..n)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / n as f64;
            [centre[0] + r * a.cos(), centre[1] + r * a.sin()]
        })
        .collect()
}

/// The 2-D layout: the wall of [`DiscWorld::wall`] (x = 0, y from -1 to 0.8) plus a
/// ring around (0.55, -0.55).
fn layout(scale: f64) -> Vec<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = (0..=18).map(|i| [0.0, -1.0 + 0.1 * i as f64]).collect();
    pts.extend(ring([0.55, -0.55], 0.2));
    pts.iter().map(|p| [p[0] * scale, p[1] * scale]).collect()
}

impl PlannerCase {
    /// 2-D point robot in `[-1, 1]^2`, a wall with a gap on top and a closed ring.
    pub fn disc_wall() -> Self {
        let obstacles = layout(1.0)
            .into_iter()
            .map(|p| (p.to_vec(), 0.06))
            .collect();
        let world = DiscWorld::new(2, obstacles, 0.005);
        Self {
            name: "disc_wall",
            validator: Arc::new(world),
            solvable: Problem::new(vec![-0.5, -0.5], vec![0.5, 0.2]),
            unsolvable: Problem::new(vec![-0.5, -0.5], vec![0.55, -0.55]),
            invalid_start: Problem::new(vec![0.0, -0.5], vec![0.5, 0.2]),
            invalid_goal: Problem::new(vec![-0.5, -0.5], vec![0.0, 0.0]),
            mixed_goals: Problem {
                start: vec![-0.5, -0.5],
                goals: vec![vec![0.0, 0.3], vec![0.5, 0.2]],
            },
            constraint: None,
        }
    }

    /// The same layout drawn on the tilted plane `z = 0.1 x` in `[-1, 1]^3` (spheres
    /// centred on the plane), with a [`PlaneConstraint`] of tolerance 1e-6: for
    /// constrained planners. Off the plane the ring is open, on it it is closed.
    pub fn disc_wall_on_plane() -> Self {
        let s = 0.8;
        let lift = |p: [f64; 2]| vec![p[0], p[1], 0.1 * p[0]];
        let obstacles = layout(s).into_iter().map(|p| (lift(p), 0.06)).collect();
        let world = DiscWorld::new(3, obstacles, 0.005);
        let n = (1.0f64 + 0.01).sqrt();
        let constraint = PlaneConstraint {
            normal: vec![-0.1 / n, 0.0, 1.0 / n],
            offset: 0.0,
            tolerance: 1e-6,
        };
        let p = |x: f64, y: f64| lift([x * s, y * s]);
        Self {
            name: "disc_wall_on_plane",
            validator: Arc::new(world),
            solvable: Problem::new(p(-0.5, -0.5), p(0.5, 0.2)),
            unsolvable: Problem::new(p(-0.5, -0.5), p(0.55, -0.55)),
            invalid_start: Problem::new(p(0.0, -0.5), p(0.5, 0.2)),
            invalid_goal: Problem::new(p(-0.5, -0.5), p(0.0, 0.0)),
            mixed_goals: Problem {
                start: p(-0.5, -0.5),
                goals: vec![p(0.0, 0.3), p(0.5, 0.2)],
            },
            constraint: Some(Arc::new(constraint)),
        }
    }
}

/// Budgets of the suite.
#[derive(Debug, Clone)]
pub struct PlannerSuite {
    /// Time allowed for each solvable query.
    pub solve_budget: Duration,
    /// Timeout given on the unsolvable query.
    pub timeout: Duration,
    /// Allowed overrun of the timeout, as a fraction (0.1: 10 %).
    pub timeout_slack: f64,
    /// Iteration cap checked on the unsolvable query.
    pub max_iterations: u64,
    /// Seed of the RNGs (`rand::rngs::StdRng`).
    pub seed: u64,
}

impl Default for PlannerSuite {
    fn default() -> Self {
        Self {
            solve_budget: Duration::from_secs(2),
            timeout: Duration::from_millis(100),
            timeout_slack: 0.1,
            max_iterations: 200,
            seed: 7,
        }
    }
}

/// Figures measured by [`PlannerSuite::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlannerReport {
    /// The first solution of the solvable query.
    pub first: Solution,
    /// Time the unsolvable query took with the timeout.
    pub timeout_elapsed: Duration,
}

impl PlannerSuite {
    fn rng(&self, k: u64) -> rand::rngs::StdRng {
        rand::rngs::StdRng::seed_from_u64(self.seed.wrapping_mul(1000).wrapping_add(k))
    }

    /// Checks that `sol` solves `problem` through `case`'s world (and constraint).
    pub fn check_solution(
        case: &PlannerCase,
        problem: &Problem,
        sol: &Solution,
    ) -> Result<(), String> {
        let name = case.name;
        let path = &sol.path;
        let goal = problem
            .goals
            .get(sol.goal_index)
            .ok_or_else(|| format!("{name}: goal_index {} out of range", sol.goal_index))?;
        match (path.first(), path.last()) {
            (Some(a), Some(b)) if *a == problem.start && b == goal => {}
            _ => {
                return Err(format!(
                    "{name}: the path must run from the start to the goal"
                ));
            }
        }
        for (i, w) in path.windows(2).enumerate() {
            if !case.validator.check_motion(&w[0], &w[1]).is_valid() {
                return Err(format!("{name}: segment {i} of the path is invalid"));
            }
        }
        if let Some(c) = &case.constraint {
            let mut f = vec![0.0; c.co_dim()];
            for (i, q) in path.iter().enumerate() {
                c.residual(q, &mut f);
                let r = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                if r > c.tolerance() {
                    return Err(format!(
                        "{name}: state {i} violates the constraint by {r:.3e} (tolerance {:.1e})",
                        c.tolerance()
                    ));
                }
            }
        }
        Ok(())
    }

    /// Runs every check on `planner` in `case`; the first failure is the error.
    pub fn run(
        &self,
        planner: &mut dyn MotionPlanner,
        case: &PlannerCase,
    ) -> Result<PlannerReport, String> {
        let name = case.name;
        let v = case.validator.as_ref();
        let budget = || Termination::timeout(self.solve_budget);

        // Solve, clear, solve again.
        let first = planner
            .solve(&case.solvable, v, &budget(), &mut self.rng(1))
            .map_err(|e| format!("{name}: solvable query failed: {e}"))?;
        Self::check_solution(case, &case.solvable, &first)?;
        if first.path.len() < 3 {
            return Err(format!("{name}: the wall must force a detour"));
        }
        planner.clear();
        let second = planner
            .solve(&case.solvable, v, &budget(), &mut self.rng(2))
            .map_err(|e| format!("{name}: solvable query after clear failed: {e}"))?;
        Self::check_solution(case, &case.solvable, &second)?;
        // Solving again without clear must work as well.
        let third = planner
            .solve(&case.solvable, v, &budget(), &mut self.rng(3))
            .map_err(|e| format!("{name}: second query without clear failed: {e}"))?;
        Self::check_solution(case, &case.solvable, &third)?;

        // Determinism: the same seed gives the same path, bit for bit.
        let bits =
            |s: &Solution| -> Vec<u64> { s.path.iter().flatten().map(|x| x.to_bits()).collect() };
        planner.clear();
        let a = planner
            .solve(&case.solvable, v, &budget(), &mut self.rng(4))
            .map_err(|e| format!("{name}: determinism run 1 failed: {e}"))?;
        planner.clear();
        let b = planner
            .solve(&case.solvable, v, &budget(), &mut self.rng(4))
            .map_err(|e| format!("{name}: determinism run 2 failed: {e}"))?;
        if bits(&a) != bits(&b) || a.goal_index != b.goal_index {
            return Err(format!("{name}: the same seed gave different paths"));
        }

        // A set of goals, the first one invalid.
        let mixed = planner
            .solve(&case.mixed_goals, v, &budget(), &mut self.rng(5))
            .map_err(|e| format!("{name}: mixed goals failed: {e}"))?;
        Self::check_solution(case, &case.mixed_goals, &mixed)?;
        if mixed.goal_index != 1 {
            return Err(format!("{name}: reached an invalid goal"));
        }

        // Invalid queries.
        let mut expect = |p: &Problem, want: &str, ok: fn(&PlanError) -> bool| match planner_solve(
            planner,
            p,
            v,
            &budget(),
            &mut self.rng(6),
        ) {
            Err(e) if ok(&e) => Ok(()),
            other => Err(format!("{name}: expected {want}, got {other:?}")),
        };
        expect(&case.invalid_start, "InvalidStart", |e| {
            matches!(e, PlanError::InvalidStart)
        })?;
        expect(&case.invalid_goal, "InvalidGoal", |e| {
            matches!(e, PlanError::InvalidGoal)
        })?;
        let no_goals = Problem {
            start: case.solvable.start.clone(),
            goals: vec![],
        };
        expect(&no_goals, "InvalidGoal", |e| {
            matches!(e, PlanError::InvalidGoal)
        })?;
        let mut short = case.solvable.clone();
        short.start.pop();
        expect(&short, "BadProblem", |e| {
            matches!(e, PlanError::BadProblem(_))
        })?;
        let mut nan = case.solvable.clone();
        nan.goals[0][0] = f64::NAN;
        expect(&nan, "BadProblem", |e| {
            matches!(e, PlanError::BadProblem(_))
        })?;

        // Termination: iteration cap, cancel token, timeout.
        let t = Termination::iterations(self.max_iterations);
        match planner.solve(&case.unsolvable, v, &t, &mut self.rng(7)) {
            Err(PlanError::Timeout { stats }) if stats.iterations <= self.max_iterations => {}
            other => {
                return Err(format!(
                    "{name}: iteration cap {}: expected Timeout, got {other:?}",
                    self.max_iterations
                ));
            }
        }
        let t = Termination::timeout(Duration::from_secs(30));
        t.cancel_token().store(true, Ordering::Relaxed);
        let t0 = Instant::now();
        match planner.solve(&case.unsolvable, v, &t, &mut self.rng(8)) {
            Err(PlanError::Timeout { .. }) if t0.elapsed() < Duration::from_secs(1) => {}
            other => {
                return Err(format!(
                    "{name}: cancelled: expected a quick Timeout, got {other:?}"
                ));
            }
        }
        let t0 = Instant::now();
        let t = Termination::timeout(self.timeout);
        let r = planner.solve(&case.unsolvable, v, &t, &mut self.rng(9));
        let elapsed = t0.elapsed();
        if !matches!(r, Err(PlanError::Timeout { .. })) {
            return Err(format!("{name}: unsolvable: expected Timeout, got {r:?}"));
        }
        let max = self.timeout.mul_f64(1.0 + self.timeout_slack);
        if elapsed > max || elapsed < self.timeout {
            return Err(format!(
                "{name}: timeout {:?} answered after {elapsed:?} (allowed up to {max:?})",
                self.timeout
            ));
        }
        Ok(PlannerReport {
            first,
            timeout_elapsed: elapsed,
        })
    }
}

fn planner_solve(
    planner: &mut dyn MotionPlanner,
    p: &Problem,
    v: &dyn MotionValidator,
    t: &Termination,
    rng: &mut dyn rand::Rng,
) -> Result<Solution, PlanError> {
    planner.solve(p, v, t, rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cases_are_what_they_claim() {
        for case in [PlannerCase::disc_wall(), PlannerCase::disc_wall_on_plane()] {
            let v = &case.validator;
            assert!(v.is_valid(&case.solvable.start), "{}", case.name);
            assert!(v.is_valid(&case.solvable.goals[0]));
            assert!(
                !v.check_motion(&case.solvable.start, &case.solvable.goals[0])
                    .is_valid()
            );
            assert!(v.is_valid(&case.unsolvable.goals[0]));
            assert!(!v.is_valid(&case.invalid_start.start));
            assert!(!v.is_valid(&case.invalid_goal.goals[0]));
            assert!(!v.is_valid(&case.mixed_goals.goals[0]));
            if let Some(c) = &case.constraint {
                for q in [
                    &case.solvable.start,
                    &case.solvable.goals[0],
                    &case.unsolvable.goals[0],
                ] {
                    assert!(c.is_satisfied(q));
                }
                assert!(!c.is_satisfied(&[0.0, 0.0, 0.5]));
            }
        }
    }

    #[test]
    fn check_solution_rejects_a_path_through_the_wall() {
        let case = PlannerCase::disc_wall();
        let sol = Solution {
            path: vec![case.solvable.start.clone(), case.solvable.goals[0].clone()],
            goal_index: 0,
            stats: Default::default(),
        };
        assert!(PlannerSuite::check_solution(&case, &case.solvable, &sol).is_err());
    }
}

/// A serial arm of revolute joints, each given by the offset of its joint from the
/// previous link frame and its axis (in that frame): a kinematic double with any number
/// of joints for planners that need a [`Kinematics`](crate::Kinematics) (tool
/// constraints, IK continuation). Links: `base`, `link1` .. `linkN`, `tool` (fixed at
/// `tool_offset` in `linkN`).
///
/// ```
/// use tamp_core::{Kinematics, testing::SerialArm};
/// let arm = SerialArm::six_dof();
/// assert_eq!(arm.dof(), 6);
/// let tool = arm.link_pose(&[0.0; 6], arm.num_links() - 1).unwrap();
/// assert!((tool.translation.z - 1.3).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct SerialArm {
    joints: Vec<(
        nalgebra::Vector3<f64>,
        nalgebra::Unit<nalgebra::Vector3<f64>>,
    )>,
    tool_offset: nalgebra::Vector3<f64>,
    names: Vec<String>,
    links: Vec<String>,
    limits: Vec<crate::JointLimits>,
}

impl SerialArm {
    /// An arm from `(offset, axis)` per joint, the tool offset and the joint limits.
    pub fn new(
        joints: Vec<([f64; 3], [f64; 3])>,
        tool_offset: [f64; 3],
        limits: Vec<crate::JointLimits>,
    ) -> Self {
        let n = joints.len();
        Self {
            joints: joints
                .into_iter()
                .map(|(o, a)| {
                    (
                        nalgebra::Vector3::from(o),
                        nalgebra::Unit::new_normalize(nalgebra::Vector3::from(a)),
                    )
                })
                .collect(),
            tool_offset: tool_offset.into(),
            names: (1..=n).map(|i| format!("joint{i}")).collect(),
            links: std::iter::once("base".to_string())
                .chain((1..=n).map(|i| format!("link{i}")))
                .chain(std::iter::once("tool".to_string()))
                .collect(),
            limits,
        }
    }

    /// A 6-DoF anthropomorphic arm with a spherical wrist, about the size of an Indy7:
    /// shoulder 0.3 m above the base, upper arm 0.45 m, forearm 0.35 m, wrist to tool
    /// 0.2 m; limits +/-175 deg (joint 6 +/-215 deg), 2.6 rad/s, 10 rad/s^2.
    pub fn six_dof() -> Self {
        let d = std::f64::consts::PI / 180.0;
        let lim = |deg: f64| crate::JointLimits {
            velocity: 2.6,
            acceleration: 10.0,
            ..crate::JointLimits::new(-deg * d, deg * d)
        };
        let z = [0.0, 0.0, 1.0];
        let y = [0.0, 1.0, 0.0];
        Self::new(
            vec![
                ([0.0, 0.0, 0.3], z),
                ([0.0, 0.0, 0.0], y),
                ([0.0, 0.0, 0.45], y),
                ([0.0, 0.0, 0.35], z),
                ([0.0, 0.0, 0.0], y),
                ([0.0, 0.0, 0.1], z),
            ],
            [0.0, 0.0, 0.1],
            vec![
                lim(175.0),
                lim(175.0),
                lim(175.0),
                lim(175.0),
                lim(175.0),
                lim(215.0),
            ],
        )
    }
}

impl crate::Kinematics for SerialArm {
    fn dof(&self) -> usize {
        self.joints.len()
    }
    fn joint_names(&self) -> &[String] {
        &self.names
    }
    fn joint_limits(&self) -> &[crate::JointLimits] {
        &self.limits
    }
    fn link_names(&self) -> &[String] {
        &self.links
    }
    fn link_poses(&self, q: &[f64], poses: &mut [crate::Pose]) -> crate::Result<()> {
        crate::error::check_vector("q", q, self.joints.len())?;
        if poses.len() != self.links.len() {
            return Err(crate::Error::DimensionMismatch {
                what: "poses",
                expected: self.links.len(),
                got: poses.len(),
            });
        }
        let mut t = crate::Pose::identity();
        poses[0] = t;
        for (i, ((o, a), qi)) in self.joints.iter().zip(q).enumerate() {
            t *= crate::Pose::from_parts(
                nalgebra::Translation3::from(*o),
                nalgebra::UnitQuaternion::from_axis_angle(a, *qi),
            );
            poses[i + 1] = t;
        }
        let last = self.links.len() - 1;
        poses[last] = t * nalgebra::Translation3::from(self.tool_offset);
        Ok(())
    }
    fn jacobian(
        &self,
        q: &[f64],
        link: usize,
        jac: &mut nalgebra::Matrix6xX<f64>,
    ) -> crate::Result<()> {
        let n = self.joints.len();
        if link >= self.links.len() {
            return Err(crate::Error::IndexOutOfRange {
                what: "link",
                index: link,
                len: self.links.len(),
            });
        }
        let mut poses = vec![crate::Pose::identity(); self.links.len()];
        self.link_poses(q, &mut poses)?;
        if jac.ncols() != n {
            *jac = nalgebra::Matrix6xX::zeros(n);
        }
        jac.fill(0.0);
        let p = poses[link].translation.vector;
        // Joint j (0-based) sits at the origin of link j + 1 and moves links j + 1 ..
        for j in 0..n.min(link) {
            let f = &poses[j + 1];
            let z = f.rotation * self.joints[j].1.into_inner();
            let v = z.cross(&(p - f.translation.vector));
            jac.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
            jac.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
        }
        Ok(())
    }
}

#[cfg(test)]
mod serial_arm_tests {
    use super::*;
    use crate::testing::check_jacobian_fd;

    #[test]
    fn serial_arm_jacobian_matches_finite_differences() {
        let arm = SerialArm::six_dof();
        let q = [0.3, -0.7, 1.1, 0.4, -0.9, 0.2];
        for link in 0..8 {
            let r = check_jacobian_fd(&arm, &q, link, 1e-6).expect("valid query");
            assert!(r.max_error() < 1e-8, "link {link}: {r:?}");
        }
    }
}
