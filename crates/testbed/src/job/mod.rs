//! A planned job as a file: the timed two-arm plan that [`crate::exec::Executor`] runs,
//! that `cargo xtask plan` writes and `cargo xtask execute` reads, and that a robot, a
//! viewer or another program can take. Its JSON Schema is `docs/plan.schema.json`.
//!
//! A [`JobPlan`] holds what the plan was made for (both arms with their joint names and
//! start configurations, the strips, the obstacles as the planner was told them), the
//! execution settings (force, wipe speed, speed scale), every step (the task planner's
//! [`Transition`], its timed motions and the task state after it) and the job's totals
//! (planning time, the execution time as planned, path lengths, moves).
//!
//! Each [`Motion`] is a list of knots (time from the motion's start, positions,
//! velocities, accelerations) with its interpolation named:
//! - [`Interpolation::ConstantAcceleration`] (free motions: transit, transfer, the
//!   approach to a grasp, the retreat after a place): between two knots every joint
//!   moves at the first knot's acceleration
//!   ([`motion_rrt::timing::sample_knots`]); rest to rest, time-optimal under the joint
//!   limits scaled by the speed scale. The executor follows them as they are.
//! - [`Interpolation::ForceControlled`] (the wiper's approach, wipe and retreat): the
//!   knots are the tool path in joint space with nominal times (the approach and lift
//!   at the executor's speeds, the wipe at the wipe speed); the executor runs the wipe
//!   skill along them (guarded touch-down, force ramp to the motion's `force_n`, the
//!   wipe, release and lift), so its times follow the contact, not the knots.
//!
//! Read back, a file is checked before it runs ([`JobPlan::check`]): what it was made
//! for against the test bed, every knot against the joint limits, the knots against
//! their interpolation, each motion starting where the last one of its arm ended, and
//! every motion against the scene's collision model.
//!
//! ```no_run
//! use testbed::bed::Testbed;
//! use testbed::job::{JobPlan, JobSettings};
//! use tamp_planner::TaskSpec;
//! # fn main() -> anyhow::Result<()> {
//! let root = testbed::repo_root();
//! let bed = Testbed::load(&root.join("assets/scenes/testbed.toml"), &root.join("assets/models"))?;
//! let spec = TaskSpec::from_scene(&bed.scene, bed.scene.placed_obstacles()?)?;
//! let mut rng = rand::rngs::StdRng::seed_from_u64(0);
//! # use rand::SeedableRng;
//! let plan = bed
//!     .plan_job(&spec, &bed.strip_planner(), nalgebra::Vector3::zeros(), 10.0, &mut rng)
//!     .map_err(anyhow::Error::msg)?;
//! let job = JobPlan::new(&bed, &spec, &plan, JobSettings::default(), 0.0, nalgebra::Vector3::zeros())?;
//! let text = job.to_json()?;
//! let back = JobPlan::from_json(&text)?;
//! assert_eq!(back, job);
//! back.check(&bed, &spec.obstacles)?;
//! # Ok(()) }
//! ```

mod check;

pub use check::PlanFileError;

use crate::Testbed;
use crate::exec::{WIPE_BLEND, WIPE_SPEED};
use anyhow::{Context, Result};
use motion_rrt::timing::{Curve, TimingConfig, TrajectoryPoint, cruise, parameterize};
use serde::{Deserialize, Serialize};
use tamp_core::{JointLimits, Kinematics, Pose};
use tamp_planner::{
    ArmId, ObstacleSpec, ObstacleState, SegmentKind, TaskPlan, TaskSpec, TaskState, Transition,
};

/// The format a plan file declares.
pub const FORMAT: &str = "clear-and-wipe-plan/1";

/// One knot of a motion (time from the motion's start, s; rad, rad/s, rad/s^2).
pub type Knot = TrajectoryPoint;

/// How the executor moves between a motion's knots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Each joint at the first knot's acceleration until the next knot.
    ConstantAcceleration,
    /// The wipe skill along the knots' path, timed by the contact (see the module docs).
    ForceControlled,
}

/// One timed motion of one arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// The arm that moves.
    pub arm: ArmId,
    /// What the motion does.
    pub segment: SegmentKind,
    /// How to move between the knots.
    pub interpolation: Interpolation,
    /// Normal force asked for (N): the wipe only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_n: Option<f64>,
    /// The knots, times increasing from 0.
    pub knots: Vec<Knot>,
}

impl Motion {
    /// Duration (s): the last knot's time.
    pub fn duration(&self) -> f64 {
        self.knots.last().map_or(0.0, |k| k.t)
    }
    /// The joint path through the knots.
    pub fn path(&self) -> Vec<Vec<f64>> {
        self.knots.iter().map(|k| k.q.clone()).collect()
    }
    /// Length of the path in joint space (rad).
    pub fn length(&self) -> f64 {
        self.knots
            .windows(2)
            .map(|w| {
                w[0].q
                    .iter()
                    .zip(&w[1].q)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt()
            })
            .sum()
    }
}

/// The task state after a step (arms where their last motions end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateAfter {
    /// Each obstacle, index-aligned with [`JobPlan::obstacles`].
    pub obstacles: Vec<ObstacleState>,
    /// Which strips are wiped, index-aligned with [`JobPlan::strips`].
    pub wiped: Vec<bool>,
}

/// One step: a transition and its motions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    /// The transition, with its continuous variables (a grasp's mode and pose
    /// parameters, a place's pose, a push, a wipe's strip).
    pub transition: Transition,
    /// Its motions, in order.
    pub motions: Vec<Motion>,
    /// The state after it.
    pub after: StateAfter,
}

/// One arm as the plan was made for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanArm {
    /// Which arm.
    pub role: ArmId,
    /// The robot's name in the scene.
    pub name: String,
    /// Its moving joints, in the order of every configuration of the file.
    pub joints: Vec<String>,
    /// Where it starts.
    pub initial: Vec<f64>,
}

/// A strip as the plan was made for it (world frame, m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanStrip {
    /// Start of the centre line.
    pub start: [f64; 3],
    /// End of the centre line.
    pub end: [f64; 3],
    /// Width (m).
    pub width: f64,
}

/// An obstacle as the planner was told it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanObstacle {
    /// Its name.
    pub name: String,
    /// Full side lengths (m).
    pub size: [f64; 3],
    /// Mass (kg).
    pub mass: f64,
    /// World pose of its centre, resting on the surface.
    pub pose: Pose,
}

/// How the plan is to be executed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobSettings {
    /// Normal force of the wipes (N).
    pub force_n: f64,
    /// The pad's speed along a strip (m/s).
    pub wipe_speed_m_s: f64,
    /// Free motions at this fraction of the joint velocity and acceleration limits.
    pub speed_scale: f64,
}

impl Default for JobSettings {
    /// The test bed's: 10 N, [`WIPE_SPEED`], 0.3 of the limits.
    fn default() -> Self {
        Self {
            force_n: 10.0,
            wipe_speed_m_s: WIPE_SPEED,
            speed_scale: 0.3,
        }
    }
}

/// The job's figures.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Totals {
    /// Planning wall time (s).
    pub planning_s: f64,
    /// Sum of the motions' durations (s), the wipes' at their nominal times.
    pub motion_s: f64,
    /// The job's execution time when everything goes as planned (s): the motions, the
    /// dwells and the wipe skill's phases ([`crate::exec::nominal_duration`]).
    pub execution_s: f64,
    /// Joint-space path length per arm, wiper first (rad).
    pub path_length_rad: [f64; 2],
    /// Obstacles put somewhere else (places).
    pub obstacle_moves: usize,
    /// Pushes.
    pub pushes: usize,
    /// Steps.
    pub steps: usize,
    /// Motion plans the task planner made to find the plan.
    pub motion_plans: u64,
    /// What the planner allowed for not knowing the obstacles' poses: their boxes grown
    /// by x, y in the plane and z in height (m).
    pub plan_margins_m: [f64; 3],
}

/// A planned job, timed (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobPlan {
    /// [`FORMAT`].
    pub format: String,
    /// Both arms, wiper first.
    pub arms: [PlanArm; 2],
    /// The strips, by index.
    pub strips: Vec<PlanStrip>,
    /// The obstacles as the planner was told them, by index.
    pub obstacles: Vec<PlanObstacle>,
    /// How to execute it.
    pub settings: JobSettings,
    /// The steps, in order.
    pub steps: Vec<Step>,
    /// The job's figures.
    pub totals: Totals,
}

/// Joint limits of `arm` with velocity and acceleration scaled by `scale`.
pub(crate) fn scaled_limits(bed: &Testbed, arm: ArmId, scale: f64) -> Vec<JointLimits> {
    bed.arm(arm)
        .model
        .joint_limits()
        .iter()
        .map(|l| JointLimits {
            velocity: l.velocity * scale,
            acceleration: l.acceleration * scale,
            ..*l
        })
        .collect()
}

/// The knots of `path` timed rest to rest under `limits` (one knot for a path that
/// does not move).
pub fn time_path(path: &[Vec<f64>], limits: &[JointLimits]) -> Result<Vec<Knot>> {
    let curve = Curve::polyline(path)?;
    let traj = parameterize(curve, limits, &TimingConfig::default())?;
    Ok(traj.knots())
}

/// The tool point's distance travelled along `path` of `arm` at each waypoint (m,
/// from 0): the wipe's arc length, as planned, timed and executed.
pub(crate) fn tool_arc_lengths(bed: &Testbed, arm: ArmId, path: &[Vec<f64>]) -> Result<Vec<f64>> {
    let a = bed.arm(arm);
    let mut s = Vec::with_capacity(path.len());
    let mut last: Option<nalgebra::Vector3<f64>> = None;
    for q in path {
        let p = a.model.link_pose(q, a.tool_link)?.translation.vector;
        s.push(s.last().copied().unwrap_or(0.0) + last.map_or(0.0, |l| (p - l).norm()));
        last = Some(p);
    }
    Ok(s)
}

/// Nominal time of the guarded descent or the lift over `d` metres of tool travel (s):
/// the executor's minimum-jerk moves at 4 cm/s peak, at least 1 s.
pub(crate) fn contact_move_time(d: f64) -> f64 {
    (1.875 * d.abs() / 0.04).max(1.0)
}

/// Knots along `path` at times `t` with velocities and accelerations by differences.
fn nominal_knots(path: &[Vec<f64>], t: &[f64]) -> Vec<Knot> {
    let n = path.len();
    let diff = |a: &[f64], b: &[f64], dt: f64| -> Vec<f64> {
        a.iter()
            .zip(b)
            .map(|(x, y)| if dt > 0.0 { (y - x) / dt } else { 0.0 })
            .collect()
    };
    let qd: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            if i == 0 || i + 1 == n {
                vec![0.0; path[i].len()]
            } else {
                diff(&path[i - 1], &path[i + 1], t[i + 1] - t[i - 1])
            }
        })
        .collect();
    (0..n)
        .map(|i| Knot {
            t: t[i],
            q: path[i].clone(),
            qd: qd[i].clone(),
            qdd: if i + 1 < n {
                diff(&qd[i], &qd[i + 1], t[i + 1] - t[i])
            } else {
                vec![0.0; path[i].len()]
            },
        })
        .collect()
}

/// The time at which [`cruise`] reaches `s` (bisection).
fn cruise_time(s: f64, len: f64, v: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, len / v + WIPE_BLEND);
    if s <= 0.0 {
        return 0.0;
    }
    if s >= len {
        return hi;
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if cruise(mid, len, v, WIPE_BLEND) < s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

impl JobPlan {
    /// Times `plan` (made for `spec` on `bed`) under `settings`; `planning_s` is the
    /// planning wall time to report.
    pub fn new(
        bed: &Testbed,
        spec: &TaskSpec,
        plan: &TaskPlan,
        settings: JobSettings,
        planning_s: f64,
        margins: nalgebra::Vector3<f64>,
    ) -> Result<Self> {
        let limits = ArmId::BOTH.map(|a| scaled_limits(bed, a, settings.speed_scale));
        let wiper = bed.arm(ArmId::Wiper);
        let tool_at =
            |q: &[f64]| -> Result<Pose> { Ok(wiper.model.link_pose(q, wiper.tool_link)?) };
        let mut steps = Vec::with_capacity(plan.steps.len());
        for (i, step) in plan.steps.iter().enumerate() {
            let mut motions = Vec::with_capacity(step.segments.len());
            for seg in &step.segments {
                let (interpolation, knots, force_n) = match seg.kind {
                    SegmentKind::Approach { .. } | SegmentKind::Retreat { .. } => {
                        let (a, b) = match (seg.path.first(), seg.path.last()) {
                            (Some(a), Some(b)) => (a, b),
                            _ => anyhow::bail!("step {i}: an empty {:?}", seg.kind),
                        };
                        let d = (tool_at(b)?.translation.vector - tool_at(a)?.translation.vector)
                            .norm();
                        let t = contact_move_time(d);
                        let times: Vec<f64> = (0..seg.path.len())
                            .map(|k| t * k as f64 / (seg.path.len() - 1).max(1) as f64)
                            .collect();
                        (
                            Interpolation::ForceControlled,
                            nominal_knots(&seg.path, &times),
                            None,
                        )
                    }
                    SegmentKind::Wipe { .. } => {
                        let s = tool_arc_lengths(bed, ArmId::Wiper, &seg.path)?;
                        let len = s.last().copied().unwrap_or(0.0);
                        let v = settings.wipe_speed_m_s;
                        let mut times: Vec<f64> =
                            s.iter().map(|x| cruise_time(*x, len, v)).collect();
                        // a waypoint repeated gets its own instant: times increase
                        for i in 1..times.len() {
                            times[i] = times[i].max(times[i - 1] + 1e-6);
                        }
                        (
                            Interpolation::ForceControlled,
                            nominal_knots(&seg.path, &times),
                            Some(settings.force_n),
                        )
                    }
                    _ => (
                        Interpolation::ConstantAcceleration,
                        time_path(&seg.path, &limits[seg.arm.index()])
                            .with_context(|| format!("timing step {i}'s {:?}", seg.kind))?,
                        None,
                    ),
                };
                motions.push(Motion {
                    arm: seg.arm,
                    segment: seg.kind,
                    interpolation,
                    force_n,
                    knots,
                });
            }
            steps.push(Step {
                transition: step.transition.clone(),
                motions,
                after: StateAfter {
                    obstacles: step.state.obstacles.clone(),
                    wiped: step.state.wiped.clone(),
                },
            });
        }
        let arms = ArmId::BOTH.map(|id| {
            let a = bed.arm(id);
            PlanArm {
                role: id,
                name: a.name.clone(),
                joints: a.model.joint_names().to_vec(),
                initial: plan.initial.arms[id.index()].clone(),
            }
        });
        let mut job = JobPlan {
            format: FORMAT.to_owned(),
            arms,
            strips: spec
                .strips
                .iter()
                .map(|s| PlanStrip {
                    start: s.start.coords.into(),
                    end: s.end.coords.into(),
                    width: s.width,
                })
                .collect(),
            obstacles: spec
                .obstacles
                .iter()
                .map(|o| PlanObstacle {
                    name: o.name.clone(),
                    size: o.size.into(),
                    mass: o.mass,
                    pose: o.initial,
                })
                .collect(),
            settings,
            steps,
            totals: Totals::default(),
        };
        job.totals = job.totals(bed, planning_s, plan.stats.motion_plans, margins.into())?;
        Ok(job)
    }

    /// The totals of the steps on `bed` (planning time, motion plans and margins as
    /// given).
    fn totals(
        &self,
        bed: &Testbed,
        planning_s: f64,
        motion_plans: u64,
        margins: [f64; 3],
    ) -> Result<Totals> {
        let mut length = [0.0; 2];
        let mut motion_s = 0.0;
        for m in self.motions() {
            length[m.arm.index()] += m.length();
            motion_s += m.duration();
        }
        let count =
            |f: fn(&Transition) -> bool| self.steps.iter().filter(|s| f(&s.transition)).count();
        Ok(Totals {
            planning_s,
            motion_s,
            execution_s: crate::exec::nominal_duration(bed, self)?,
            path_length_rad: length,
            obstacle_moves: count(|t| matches!(t, Transition::Place { .. })),
            pushes: count(|t| matches!(t, Transition::Push { .. })),
            steps: self.steps.len(),
            motion_plans,
            plan_margins_m: margins,
        })
    }

    /// Every motion, in order.
    pub fn motions(&self) -> impl Iterator<Item = &Motion> {
        self.steps.iter().flat_map(|s| s.motions.iter())
    }

    /// The obstacles as the planner was told them.
    pub fn obstacle_specs(&self) -> Vec<ObstacleSpec> {
        self.obstacles
            .iter()
            .map(|o| ObstacleSpec {
                name: o.name.clone(),
                size: o.size.into(),
                mass: o.mass,
                initial: o.pose,
            })
            .collect()
    }

    /// The plan as the task planner's [`TaskPlan`] (untimed, the knots as waypoints;
    /// search statistics empty), for its re-validation.
    pub fn task_plan(&self) -> TaskPlan {
        let mut arms = [self.arms[0].initial.clone(), self.arms[1].initial.clone()];
        let initial = TaskState {
            arms: arms.clone(),
            obstacles: self
                .obstacles
                .iter()
                .map(|o| ObstacleState::Resting { pose: o.pose })
                .collect(),
            wiped: vec![false; self.strips.len()],
        };
        let steps = self
            .steps
            .iter()
            .map(|s| {
                let segments: Vec<tamp_planner::Segment> = s
                    .motions
                    .iter()
                    .map(|m| tamp_planner::Segment::new(m.arm, m.segment, m.path()))
                    .collect();
                for m in &s.motions {
                    if let Some(k) = m.knots.last() {
                        arms[m.arm.index()].clone_from(&k.q);
                    }
                }
                tamp_planner::PlanStep {
                    transition: s.transition.clone(),
                    segments,
                    state: TaskState {
                        arms: arms.clone(),
                        obstacles: s.after.obstacles.clone(),
                        wiped: s.after.wiped.clone(),
                    },
                }
            })
            .collect();
        TaskPlan {
            initial,
            steps,
            stats: Default::default(),
        }
    }

    /// The file's text (JSON).
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// Reads a plan file's text; only the form is checked here (see [`JobPlan::check`]).
    pub fn from_json(text: &str) -> std::result::Result<Self, PlanFileError> {
        let job: JobPlan = serde_json::from_str(text).map_err(|e| PlanFileError::Parse {
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        if job.format != FORMAT {
            return Err(PlanFileError::plan(format!(
                "format `{}`, expected `{FORMAT}`",
                job.format
            )));
        }
        Ok(job)
    }

    /// Reads a plan file.
    pub fn from_file(path: &std::path::Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        Self::from_json(&text).with_context(|| format!("plan file {}", path.display()))
    }
}
