//! A task-planning test bed with closed-form pieces: free-flying "arms" (a tool that
//! can be put at any pose within a box), point-tool collisions, disc-shaped obstacle
//! footprints, a straight-line motion planner and a line-following strip planner.
//! Small enough to reason about, rich enough to exercise every branch of the task
//! planner: blocked strips, arms in each other's way, places off the surface.

use crate::{
    ArmId, ArmModels, ArmSpec, ObstacleSpec, ObstacleState, Strip, StripPlanner, SurfaceSpec,
    TaskGeometry, TaskSpec, TaskState,
};
use nalgebra::{Matrix6xX, Point3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use std::time::Instant;
use tamp_core::planning::{
    MotionCheck, MotionPlanner, MotionValidator, PlanError, PlanStats, Problem, Solution,
    StateValidator, Termination, uniform01,
};
use tamp_core::{
    IkError, IkSolution, InverseKinematics, JointLimits, Kinematics, Pose, Result,
    error::check_vector,
};

/// A free-flying tool: `q = [x, y, z, rx, ry, rz]`, the tool pose in the base frame
/// being the translation times the rotation vector's exponential. Links: `base`, `tool`.
#[derive(Debug, Clone)]
pub struct FreeFlyer {
    names: Vec<String>,
    links: Vec<String>,
    limits: Vec<JointLimits>,
}

impl FreeFlyer {
    /// The flyer as the task planner sees an arm: its own kinematics and IK, the tool
    /// link, no reachability predictor.
    pub fn arm_models(&self) -> ArmModels<'_> {
        ArmModels {
            kinematics: self,
            ik: self,
            tool_link: 1,
            predictor: None,
        }
    }
}

impl Default for FreeFlyer {
    fn default() -> Self {
        let pi = std::f64::consts::PI;
        let mut limits = vec![JointLimits::new(-1.5, 1.5); 3];
        limits[2] = JointLimits::new(-0.5, 1.0);
        limits.extend([JointLimits::new(-pi - 0.5, pi + 0.5); 3]);
        for l in &mut limits {
            l.velocity = 1.0;
            l.acceleration = 4.0;
        }
        Self {
            names: ["x", "y", "z", "rx", "ry", "rz"].map(String::from).to_vec(),
            links: vec!["base".into(), "tool".into()],
            limits,
        }
    }
}

fn flyer_pose(q: &[f64]) -> Pose {
    Pose::from_parts(
        Translation3::new(q[0], q[1], q[2]),
        UnitQuaternion::from_scaled_axis(Vector3::new(q[3], q[4], q[5])),
    )
}

impl Kinematics for FreeFlyer {
    fn dof(&self) -> usize {
        6
    }
    fn joint_names(&self) -> &[String] {
        &self.names
    }
    fn joint_limits(&self) -> &[JointLimits] {
        &self.limits
    }
    fn link_names(&self) -> &[String] {
        &self.links
    }
    fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> Result<()> {
        check_vector("q", q, 6)?;
        if poses.len() != 2 {
            return Err(tamp_core::Error::DimensionMismatch {
                what: "poses",
                expected: 2,
                got: poses.len(),
            });
        }
        poses[0] = Pose::identity();
        poses[1] = flyer_pose(q);
        Ok(())
    }
    fn jacobian(&self, q: &[f64], link: usize, jac: &mut Matrix6xX<f64>) -> Result<()> {
        check_vector("q", q, 6)?;
        if jac.ncols() != 6 {
            *jac = Matrix6xX::zeros(6);
        }
        jac.fill(0.0);
        if link == 0 {
            return Ok(());
        }
        // finite differences: this is a test double, not a kinematics library
        let h = 1e-7;
        let mut qp = q.to_vec();
        for i in 0..6 {
            qp[i] = q[i] + h;
            let a = flyer_pose(&qp);
            qp[i] = q[i] - h;
            let b = flyer_pose(&qp);
            qp[i] = q[i];
            let dp = (a.translation.vector - b.translation.vector) / (2.0 * h);
            let dr = (a.rotation * b.rotation.inverse()).scaled_axis() / (2.0 * h);
            for r in 0..3 {
                jac[(r, i)] = dp[r];
                jac[(r + 3, i)] = dr[r];
            }
        }
        Ok(())
    }
}

impl InverseKinematics for FreeFlyer {
    fn dof(&self) -> usize {
        6
    }
    fn solve(
        &self,
        target: &Pose,
        _seed: Option<&[f64]>,
        _rng: &mut dyn Rng,
    ) -> std::result::Result<IkSolution, IkError> {
        let t = target.translation.vector;
        let r = target.rotation.scaled_axis();
        let q = vec![t.x, t.y, t.z, r.x, r.y, r.z];
        check_vector("target", &q, 6)?;
        let sol = IkSolution {
            q: q.clone(),
            position_error: 0.0,
            orientation_error: 0.0,
            iterations: 1,
        };
        if q.iter().zip(&self.limits).all(|(x, l)| l.contains(*x)) {
            Ok(sol)
        } else {
            Err(IkError::NotConverged { best: sol })
        }
    }
}

/// Radius of the double's wiper pad, seen from above (m): half a strip's width.
pub const WIPER_RADIUS: f64 = 0.05;

/// The double's world: arms are their tool points (the wiper a disc of
/// [`WIPER_RADIUS`]), obstacles are discs on the surface.
#[derive(Debug, Clone)]
pub struct DoubleWorld {
    /// The job.
    pub spec: TaskSpec,
    /// Tool points of the two arms must stay this far apart (m).
    pub arm_clearance: f64,
}

/// The standard test job: a 0.8 x 0.9 m surface at z = 0, three 10 cm strips along y
/// over a 30 x 50 cm region, the wiper's base at x = -0.6 and the gripper's at
/// x = +0.6, homes 40 cm above their bases, and the obstacles given as
/// `(name, size, x, y)` resting on the surface.
pub fn double_spec(obstacles: &[(&str, [f64; 3], f64, f64)]) -> TaskSpec {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let home = |x: f64| {
        let r = down.scaled_axis();
        vec![x, 0.0, 0.4, r.x, r.y, r.z]
    };
    let strips = (0..3)
        .map(|k| {
            let x = -0.1 + 0.1 * k as f64;
            Strip {
                start: Point3::new(x, -0.25, 0.0),
                end: Point3::new(x, 0.25, 0.0),
                width: 0.1,
            }
        })
        .collect();
    TaskSpec {
        surface: SurfaceSpec {
            center: Point3::origin(),
            half_size: [0.4, 0.45],
            yaw: 0.0,
        },
        strips,
        obstacles: obstacles
            .iter()
            .map(|(name, s, x, y)| ObstacleSpec {
                name: (*name).into(),
                size: Vector3::from(*s),
                mass: 0.1,
                initial: Pose::translation(*x, *y, s[2] / 2.0),
            })
            .collect(),
        arms: [
            ArmSpec {
                name: "wiper".into(),
                base: Pose::translation(-0.6, 0.0, 0.0),
                home: home(0.1),
            },
            ArmSpec {
                name: "gripper".into(),
                base: Pose::translation(0.6, 0.0, 0.0),
                home: home(-0.1),
            },
        ],
        grasp: Default::default(),
        hover: 0.03,
        swept_height: 0.05,
        approach: 0.05,
    }
}

impl DoubleWorld {
    /// A world for `spec`.
    pub fn new(spec: TaskSpec) -> Self {
        Self {
            spec,
            arm_clearance: 0.15,
        }
    }
    fn footprint_radius(&self, i: usize) -> f64 {
        let s = self.spec.obstacles[i].size;
        0.5 * (s.x * s.x + s.y * s.y).sqrt()
    }
    fn tool_point(&self, arm: ArmId, q: &[f64]) -> Point3<f64> {
        (self.spec.arms[arm.index()].base * flyer_pose(q))
            .translation
            .vector
            .into()
    }
    fn resting(&self, state: &TaskState) -> Vec<(usize, Point3<f64>)> {
        state
            .obstacles
            .iter()
            .enumerate()
            .filter_map(|(i, o)| match o {
                ObstacleState::Resting { pose } => Some((i, pose.translation.vector.into())),
                ObstacleState::Held { .. } => None,
            })
            .collect()
    }
    fn disc_on_strip(&self, k: usize, c: &Point3<f64>, r: f64) -> bool {
        let s = &self.spec.strips[k];
        let d = s.direction();
        let t = (c - s.start).dot(&d).clamp(0.0, s.length());
        let closest = s.start + d * t;
        let off = Vector3::new(c.x - closest.x, c.y - closest.y, 0.0).norm();
        off < s.width / 2.0 + r
    }
}

/// The double's validator for one arm in one task state.
pub struct DoubleValidator<'a> {
    world: &'a DoubleWorld,
    arm: ArmId,
    other: Point3<f64>,
    discs: Vec<(Point3<f64>, f64, f64)>,
}

impl StateValidator for DoubleValidator<'_> {
    fn dof(&self) -> usize {
        6
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        if q.len() != 6 || q.iter().any(|x| !x.is_finite()) {
            return false;
        }
        let p = self.world.tool_point(self.arm, q);
        if p.z < self.world.spec.surface.height() - 1e-6 {
            return false;
        }
        if (p - self.other).norm() < self.world.arm_clearance {
            return false;
        }
        if self.arm == ArmId::Wiper {
            // the wiper may not run into an obstacle
            for (c, r, top) in &self.discs {
                let off = Vector3::new(p.x - c.x, p.y - c.y, 0.0).norm();
                if off < *r + WIPER_RADIUS && p.z < *top {
                    return false;
                }
            }
        }
        true
    }
}

impl MotionValidator for DoubleValidator<'_> {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        let n = ((d / 0.01).ceil() as usize).max(1);
        let mut q = vec![0.0; 6];
        let mut last = 0.0;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            for k in 0..6 {
                q[k] = a[k] + t * (b[k] - a[k]);
            }
            if !self.is_valid(&q) {
                return MotionCheck::Invalid { last_valid: last };
            }
            last = t;
        }
        MotionCheck::Valid
    }
}

impl TaskGeometry for DoubleWorld {
    fn motion_validator<'a>(
        &'a self,
        state: &TaskState,
        arm: ArmId,
    ) -> Box<dyn MotionValidator + 'a> {
        let other = self.tool_point(arm.other(), state.arm(arm.other()));
        let discs = self
            .resting(state)
            .into_iter()
            .map(|(i, c)| {
                (
                    c,
                    self.footprint_radius(i),
                    c.z + self.spec.obstacles[i].size.z / 2.0,
                )
            })
            .collect();
        Box::new(DoubleValidator {
            world: self,
            arm,
            other,
            discs,
        })
    }
    fn contact_validator<'a>(
        &'a self,
        state: &TaskState,
        arm: ArmId,
        _obstacle: usize,
    ) -> Box<dyn MotionValidator + 'a> {
        // the double's tool is a point: it touches nothing
        self.motion_validator(state, arm)
    }
    fn place_clear(&self, state: &TaskState, obstacle: usize, pose: &Pose) -> bool {
        let c: Point3<f64> = pose.translation.vector.into();
        let r = self.footprint_radius(obstacle);
        let [u, v] = self.spec.surface.local(&c);
        let [hu, hv] = self.spec.surface.half_size;
        if u.abs() + r > hu || v.abs() + r > hv {
            return false;
        }
        self.resting(state)
            .iter()
            .filter(|(i, _)| *i != obstacle)
            .all(|(i, p)| {
                Vector3::new(p.x - c.x, p.y - c.y, 0.0).norm()
                    > r + self.footprint_radius(*i) + 0.01
            })
    }
    fn grasp_clear(&self, _state: &TaskState, _obstacle: usize, tool: &Pose) -> bool {
        // a grasp from below would put the hand into the surface
        (tool.rotation * Vector3::z()).z < 0.5
    }
    fn wiper_clear(&self, state: &TaskState, tool: &Pose) -> bool {
        let p: Point3<f64> = tool.translation.vector.into();
        self.resting(state).iter().all(|(i, c)| {
            Vector3::new(p.x - c.x, p.y - c.y, 0.0).norm()
                > self.footprint_radius(*i) + WIPER_RADIUS
        })
    }
    fn strip_clear(&self, state: &TaskState, strip: usize, _height: f64) -> bool {
        let gripper = self.tool_point(ArmId::Gripper, state.arm(ArmId::Gripper));
        let gripper_clear =
            gripper.z > 0.3 || !self.disc_on_strip(strip, &gripper, self.arm_clearance);
        gripper_clear
            && self
                .resting(state)
                .iter()
                .all(|(i, c)| !self.disc_on_strip(strip, c, self.footprint_radius(*i)))
    }
    fn obstacle_clear_of_strip(
        &self,
        obstacle: usize,
        pose: &Pose,
        strip: usize,
        _height: f64,
    ) -> bool {
        let c: Point3<f64> = pose.translation.vector.into();
        !self.disc_on_strip(strip, &c, self.footprint_radius(obstacle))
    }
}

/// Follows the strip by IK at evenly spaced tool poses (the free flyer's IK is exact).
#[derive(Debug, Clone, Default)]
pub struct DoubleStripPlanner {
    /// The arm's base pose (world).
    pub base: Pose,
}

impl StripPlanner for DoubleStripPlanner {
    fn plan_strip(
        &self,
        q_start: &[f64],
        start: &Pose,
        end: &Pose,
        validator: &dyn MotionValidator,
        _termination: &Termination,
        rng: &mut dyn Rng,
    ) -> std::result::Result<Vec<Vec<f64>>, PlanError> {
        let ik = FreeFlyer::default();
        let mut path = vec![q_start.to_vec()];
        let n = 10;
        for i in 1..=n {
            let t = i as f64 / n as f64;
            let p = start.translation.vector.lerp(&end.translation.vector, t);
            let target =
                self.base.inverse() * Pose::from_parts(Translation3::from(p), start.rotation);
            let q = ik
                .solve(&target, None, rng)
                .map_err(|e| PlanError::BadProblem(e.to_string()))?
                .q;
            let prev = path.last().cloned().unwrap_or_default();
            if !validator.check_motion(&prev, &q).is_valid() {
                return Err(PlanError::Timeout {
                    stats: PlanStats::default(),
                });
            }
            path.push(q);
        }
        Ok(path)
    }
}

/// A planner that tries the straight segment, then two-segment detours through random
/// waypoints: enough for simple worlds, and a double for [`MotionPlanner`].
#[derive(Debug, Clone, Default)]
pub struct StraightLinePlanner {
    /// Waypoint bounds (one per joint).
    pub limits: Vec<JointLimits>,
}

impl MotionPlanner for StraightLinePlanner {
    fn solve(
        &mut self,
        problem: &Problem,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> std::result::Result<Solution, PlanError> {
        let t0 = Instant::now();
        if !validator.is_valid(&problem.start) {
            return Err(PlanError::InvalidStart);
        }
        let goals: Vec<usize> = (0..problem.goals.len())
            .filter(|i| validator.is_valid(&problem.goals[*i]))
            .collect();
        if goals.is_empty() {
            return Err(PlanError::InvalidGoal);
        }
        let mut it = 0;
        loop {
            for &g in &goals {
                let goal = &problem.goals[g];
                if it == 0 {
                    if validator.check_motion(&problem.start, goal).is_valid() {
                        return Ok(Solution {
                            path: vec![problem.start.clone(), goal.clone()],
                            goal_index: g,
                            stats: PlanStats {
                                iterations: 1,
                                checks: 0,
                                time: t0.elapsed(),
                            },
                        });
                    }
                    continue;
                }
                let mid: Vec<f64> = self
                    .limits
                    .iter()
                    .map(|l| l.lower + uniform01(rng) * l.span())
                    .collect();
                if validator.check_motion(&problem.start, &mid).is_valid()
                    && validator.check_motion(&mid, goal).is_valid()
                {
                    return Ok(Solution {
                        path: vec![problem.start.clone(), mid, goal.clone()],
                        goal_index: g,
                        stats: PlanStats {
                            iterations: it,
                            checks: 0,
                            time: t0.elapsed(),
                        },
                    });
                }
            }
            it += 1;
            if termination.should_stop(it) {
                return Err(PlanError::Timeout {
                    stats: PlanStats {
                        iterations: it,
                        checks: 0,
                        time: t0.elapsed(),
                    },
                });
            }
        }
    }
    fn clear(&mut self) {}
}
