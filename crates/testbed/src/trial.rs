//! One trial of the clear-and-wipe evaluation, and the figures of many: the obstacles
//! drawn at random on the region, seen with the perception error, the whole job
//! planned (with the plan margins, else without them in the time left), executed in
//! simulation and scored. [`TrialReport`] is a trial's row of `results.json`,
//! [`Summary`] the rows' figures (paper Table 3).

use crate::bed::PlanFailure;
use crate::exec::{self, ExecConfig, ExecResult, Executor, Faults};
use crate::job::{JobPlan, JobSettings};
use crate::{StripAdapter, Testbed};
use anyhow::{Context, Result};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use std::time::Instant;
use tamp_planner::{ObstacleSpec, TaskPlan, TaskSpec, job_obstacles};

/// How the trials are run.
#[derive(Debug, Clone)]
pub struct TrialConfig {
    /// Obstacles per type, drawn at random on the region (beside the scene's placed
    /// ones).
    pub counts: Vec<(String, u32)>,
    /// Planning time per trial (s).
    pub plan_timeout: f64,
    /// What the planner allows for not knowing where the obstacles truly are (m):
    /// their boxes grown by x, y in the plane and z in height, and the gripper kept z
    /// above the surface it believes in.
    pub margins: Vector3<f64>,
    /// Force, wipe speed and speed scale of the plans.
    pub settings: JobSettings,
    /// Rate of the recorded snapshots (Hz).
    pub record_hz: f64,
    /// What the planner does not know.
    pub faults: Faults,
}

/// Where a trial is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// The job is being planned.
    Planning,
    /// No plan within the margins: planned again without them.
    PlannedWithoutMargins,
    /// Step `step` of `of` of the plan is being executed.
    Executing {
        /// The step.
        step: usize,
        /// Steps in the plan.
        of: usize,
    },
}

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Status {
    /// Planned and executed.
    #[serde(rename = "ok")]
    Ok,
    /// No plan within the planning time.
    #[serde(rename = "no plan")]
    NoPlan,
    /// The executor stopped.
    #[serde(rename = "execution failed")]
    ExecutionFailed,
}

impl Status {
    /// The words `results.json` uses for it.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NoPlan => "no plan",
            Status::ExecutionFailed => "execution failed",
        }
    }
}

/// A trial's row of `results.json`: the figures of an executed trial, or the error of
/// one that was not.
#[derive(Debug, Clone, Serialize)]
pub struct TrialReport {
    /// Trial index.
    pub trial: usize,
    /// Seed of the trial's scene, planner and sensor noise.
    pub seed: u64,
    /// How it ended.
    pub status: Status,
    /// Why it did not complete.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Planning wall time (s).
    pub plan_s: f64,
    /// The figures of an executed trial.
    #[serde(flatten)]
    pub executed: Option<Executed>,
}

impl TrialReport {
    /// Why the trial falls short of a complete one (planned, executed, collision-free,
    /// at least `min_coverage_pct` of the region pressed); empty when it is complete.
    pub fn shortfalls(&self, min_coverage_pct: f64) -> Vec<String> {
        let mut out = Vec::new();
        if self.status != Status::Ok {
            let what = self.status.as_str();
            out.push(match &self.error {
                Some(e) => format!("{what}: {e}"),
                None => what.to_owned(),
            });
        }
        if let Some(e) = &self.executed {
            if e.collisions > 0 {
                let first = e.collision_details.first().map_or(String::new(), |c| {
                    format!(
                        " (first at {:.2} s: the {} in {}, {})",
                        c.t, c.arm, c.segment, c.what
                    )
                });
                out.push(format!(
                    "{} control ticks in collision{first}",
                    e.collisions
                ));
            }
            if e.coverage_pct < min_coverage_pct {
                out.push(format!(
                    "coverage {:.2} % below the {min_coverage_pct} % asked",
                    e.coverage_pct
                ));
            }
        }
        out
    }
}

/// The figures of an executed trial.
#[derive(Debug, Clone, Serialize)]
pub struct Executed {
    /// Share of the region's cells pressed with at least 2 N (%).
    pub coverage_pct: f64,
    /// Powder removed under the Preston law (%).
    pub removal_pct: f64,
    /// Steps of the plan.
    pub plan_steps: usize,
    /// Motion plans the task planner made.
    pub motion_plans: u64,
    /// Simulated time of the job (s).
    pub exec_sim_s: f64,
    /// Wall time of the execution (s).
    pub exec_wall_s: f64,
    /// Strips wiped.
    pub strips: usize,
    /// Obstacle moves.
    pub obstacle_moves: usize,
    /// Control ticks in collision.
    pub collisions: usize,
    /// What collided.
    pub collision_details: Vec<exec::Collision>,
    /// Lowest normal force after the ramps (N).
    pub force_min_n: f64,
    /// Highest normal force after the ramps (N).
    pub force_max_n: f64,
    /// Lowest normal force from touch-down to lift-off (N).
    pub force_min_contact_n: f64,
    /// RMS force error after the ramps (N).
    pub force_rms_error_n: f64,
    /// Largest joint tracking error of free motions (rad).
    pub tracking_max_rad: f64,
    /// Largest drift of an idle arm (rad).
    pub idle_drift_max_rad: f64,
    /// Every strip's figures.
    pub strip_details: Vec<exec::StripLog>,
    /// Every obstacle move.
    pub moves: Vec<exec::Move>,
    /// The margins the plan was made with (m).
    pub plan_margins_m: [f64; 3],
}

impl Executed {
    fn new(job: &JobPlan, exec_wall_s: f64, r: &ExecResult) -> Self {
        let after = &r.powder_after;
        let post: Vec<_> = r.strips.iter().filter(|s| s.samples > 0).collect();
        let n: usize = post.iter().map(|s| s.samples).sum();
        let se: f64 = post
            .iter()
            .map(|s| s.force_rms_error_n.powi(2) * s.samples as f64)
            .sum();
        Self {
            coverage_pct: after.coverage_pct(),
            removal_pct: after.removal_pct(),
            plan_steps: job.steps.len(),
            motion_plans: job.totals.motion_plans,
            exec_sim_s: r.sim_s,
            exec_wall_s,
            strips: r.strips.len(),
            obstacle_moves: r.moves.len(),
            collisions: r.collision_ticks,
            collision_details: r.collisions.clone(),
            force_min_n: post
                .iter()
                .map(|s| s.force_min_n)
                .fold(f64::INFINITY, f64::min),
            force_max_n: post
                .iter()
                .map(|s| s.force_max_n)
                .fold(f64::NEG_INFINITY, f64::max),
            force_min_contact_n: r
                .strips
                .iter()
                .map(|s| s.force_min_contact_n)
                .fold(f64::INFINITY, f64::min),
            force_rms_error_n: if n > 0 {
                (se / n as f64).sqrt()
            } else {
                f64::NAN
            },
            tracking_max_rad: r.tracking_max_rad,
            idle_drift_max_rad: r.idle_drift_max_rad,
            strip_details: r.strips.clone(),
            moves: r.moves.clone(),
            plan_margins_m: job.totals.plan_margins_m,
        }
    }
}

/// The seed of trial `trial` of a run seeded `seed`.
pub fn trial_seed(seed: u64, trial: usize) -> u64 {
    seed.wrapping_mul(1000).wrapping_add(trial as u64)
}

/// A trial planned: the obstacles as they truly are, the job as the planner was told
/// it, and the timed plan (or why there is none).
#[derive(Debug, Clone)]
pub struct PlannedTrial {
    /// The trial's index.
    pub trial: usize,
    /// The trial's seed (of its scene, planner and sensor noise).
    pub seed: u64,
    /// The obstacles as they truly are.
    pub truth: Vec<ObstacleSpec>,
    /// The job as the planner was told it.
    pub spec: TaskSpec,
    /// Planning wall time (s).
    pub plan_s: f64,
    /// The timed plan.
    pub plan: std::result::Result<JobPlan, PlanFailure>,
}

/// The obstacles of a trial seeded `seed` (the trial's seed) on the scene's surface, and
/// the generator as the draw leaves it.
fn draw(bed: &Testbed, cfg: &TrialConfig, seed: u64) -> Result<(Vec<ObstacleSpec>, Pcg64Mcg)> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let counts: Vec<(&str, u32)> = cfg.counts.iter().map(|(k, n)| (k.as_str(), *n)).collect();
    let sampled = job_obstacles(&bed.scene, &counts, &mut rng).context("placing the obstacles")?;
    Ok((sampled, rng))
}

impl PlannedTrial {
    /// Trial `trial` of a run seeded `seed` with `job` as its plan (a plan read from a
    /// file): the obstacles drawn as [`plan_trial`] draws them, so that the plan of
    /// that trial, written and read back, executes as [`run_trial`] executes it.
    pub fn from_job(
        bed: &Testbed,
        cfg: &TrialConfig,
        job: JobPlan,
        seed: u64,
        trial: usize,
    ) -> Result<Self> {
        let seed = trial_seed(seed, trial);
        let (sampled, _) = draw(bed, cfg, seed)?;
        let spec = TaskSpec::from_scene(&bed.scene, job.obstacle_specs())?;
        Ok(Self {
            trial,
            seed,
            truth: exec::on_true_surface(&sampled, &cfg.faults),
            spec,
            plan_s: job.totals.planning_s,
            plan: Ok(job),
        })
    }
}

/// Plans trial `trial` of a run seeded `seed`: the scene's placed obstacles and the
/// counts drawn at random on the region, seen with the perception error, planned with
/// the margins (else without them in the time left) and timed. Errors are the test
/// bed's (a scene whose region cannot hold the obstacles); no plan is a
/// [`PlannedTrial`] without one.
pub fn plan_trial(
    bed: &Testbed,
    strip: &StripAdapter,
    cfg: &TrialConfig,
    seed: u64,
    trial: usize,
    on_phase: &dyn Fn(Phase),
) -> Result<PlannedTrial> {
    let seed = trial_seed(seed, trial);
    let (sampled, mut rng) = draw(bed, cfg, seed)?;
    let truth = exec::on_true_surface(&sampled, &cfg.faults);
    let seen = exec::perceived(&sampled, &cfg.faults, &mut rng);
    let spec = TaskSpec::from_scene(&bed.scene, seen)?;
    on_phase(Phase::Planning);
    // plan with the margins; where that finds nothing in half the time, without
    let t_plan = Instant::now();
    let mut plan: std::result::Result<TaskPlan, PlanFailure> =
        Err(PlanFailure::Setup(String::new()));
    let mut used = cfg.margins;
    let attempts: &[Vector3<f64>] = if cfg.margins == Vector3::zeros() {
        &[cfg.margins]
    } else {
        &[cfg.margins, Vector3::zeros()]
    };
    for (k, m) in attempts.iter().enumerate() {
        let left = cfg.plan_timeout - t_plan.elapsed().as_secs_f64();
        let budget = if k + 1 < attempts.len() {
            left / 2.0
        } else {
            left
        };
        used = *m;
        plan = bed.plan_job(&spec, strip, *m, budget, &mut rng);
        if plan.is_ok() {
            break;
        }
    }
    let plan_s = t_plan.elapsed().as_secs_f64();
    if plan.is_ok() && used != cfg.margins {
        on_phase(Phase::PlannedWithoutMargins);
    }
    let plan = match plan {
        Ok(p) => Ok(JobPlan::new(bed, &spec, &p, cfg.settings, plan_s, used)?),
        Err(e) => Err(e),
    };
    Ok(PlannedTrial {
        trial,
        seed,
        truth,
        spec,
        plan_s,
        plan,
    })
}

/// Executes a planned trial (its plan, or `job` in its place: a plan read from a file)
/// and scores it: its report, and the execution's result when it executed. A trial
/// without a plan or whose execution stopped is a report, not an error.
pub fn execute_trial(
    bed: &Testbed,
    cfg: &TrialConfig,
    planned: &PlannedTrial,
    on_phase: &dyn Fn(Phase),
) -> (TrialReport, Option<ExecResult>) {
    let failed = |status, error| TrialReport {
        trial: planned.trial,
        seed: planned.seed,
        status,
        error: Some(error),
        plan_s: planned.plan_s,
        executed: None,
    };
    let job = match &planned.plan {
        Ok(p) => p,
        Err(e) => return (failed(Status::NoPlan, e.to_string()), None),
    };
    let exec_cfg = ExecConfig {
        record_hz: cfg.record_hz,
        faults: cfg.faults,
        seed: planned.seed,
    };
    let t_exec = Instant::now();
    let on_step = |step: usize, of: usize| on_phase(Phase::Executing { step, of });
    let res = Executor::new(bed, job, &planned.truth, exec_cfg).and_then(|e| e.run(job, &on_step));
    let exec_wall_s = t_exec.elapsed().as_secs_f64();
    match res {
        Ok(r) => (
            TrialReport {
                trial: planned.trial,
                seed: planned.seed,
                status: Status::Ok,
                error: None,
                plan_s: planned.plan_s,
                executed: Some(Executed::new(job, exec_wall_s, &r)),
            },
            Some(r),
        ),
        Err(e) => (failed(Status::ExecutionFailed, format!("{e:#}")), None),
    }
}

/// Runs trial `trial` of a run seeded `seed` ([`plan_trial`], then [`execute_trial`]):
/// its report, and the execution's result when it executed. `on_phase` hears where it
/// is.
pub fn run_trial(
    bed: &Testbed,
    strip: &StripAdapter,
    cfg: &TrialConfig,
    seed: u64,
    trial: usize,
    on_phase: &dyn Fn(Phase),
) -> Result<(TrialReport, Option<ExecResult>)> {
    let planned = plan_trial(bed, strip, cfg, seed, trial, on_phase)?;
    Ok(execute_trial(bed, cfg, &planned, on_phase))
}

/// The figures of a run's trials (paper Table 3): a trial that did not complete scores
/// 0 % coverage and removal (it cleaned nothing).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Trials run.
    pub trials: usize,
    /// Trials planned and executed.
    pub trials_ok: usize,
    /// Least coverage (%).
    pub coverage_pct_min: f64,
    /// Mean coverage (%).
    pub coverage_pct_mean: f64,
    /// Most coverage (%).
    pub coverage_pct_max: f64,
    /// Least removal (%).
    pub removal_pct_min: f64,
    /// Mean removal (%).
    pub removal_pct_mean: f64,
    /// Most removal (%).
    pub removal_pct_max: f64,
    /// Lowest force after the ramps (N).
    pub force_min_n: f64,
    /// Highest force after the ramps (N).
    pub force_max_n: f64,
    /// Lowest force in contact (N).
    pub force_min_contact_n: f64,
    /// RMS force error after the ramps over every strip (N).
    pub force_rms_error_n: f64,
    /// Control ticks in collision, all trials.
    pub collisions: usize,
    /// Mean planning time (s).
    pub plan_s_mean: f64,
    /// Wall time of the run (s).
    pub wall_s: f64,
}

/// Least, mean and most of `v` (NaN when empty).
fn stats(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (min, v.iter().sum::<f64>() / v.len() as f64, max)
}

impl Summary {
    /// The figures of `trials`, with the run's wall time.
    pub fn of(trials: &[TrialReport], wall_s: f64) -> Self {
        let done: Vec<&Executed> = trials.iter().filter_map(|t| t.executed.as_ref()).collect();
        let all = |f: fn(&Executed) -> f64| -> Vec<f64> {
            trials
                .iter()
                .map(|t| t.executed.as_ref().map_or(0.0, f))
                .collect()
        };
        let (cmin, cmean, cmax) = stats(&all(|e| e.coverage_pct));
        let (rmin, rmean, rmax) = stats(&all(|e| e.removal_pct));
        let fold = |f: fn(&Executed) -> f64, init: f64, op: fn(f64, f64) -> f64| {
            done.iter()
                .map(|e| f(e))
                .filter(|x| x.is_finite())
                .fold(init, op)
        };
        let (mut se, mut n) = (0.0, 0usize);
        for s in done.iter().flat_map(|e| &e.strip_details) {
            se += s.force_rms_error_n.powi(2) * s.samples as f64;
            n += s.samples;
        }
        let plan: Vec<f64> = trials.iter().map(|t| t.plan_s).collect();
        Self {
            trials: trials.len(),
            trials_ok: done.len(),
            coverage_pct_min: cmin,
            coverage_pct_mean: cmean,
            coverage_pct_max: cmax,
            removal_pct_min: rmin,
            removal_pct_mean: rmean,
            removal_pct_max: rmax,
            force_min_n: fold(|e| e.force_min_n, f64::INFINITY, f64::min),
            force_max_n: fold(|e| e.force_max_n, f64::NEG_INFINITY, f64::max),
            force_min_contact_n: fold(|e| e.force_min_contact_n, f64::INFINITY, f64::min),
            force_rms_error_n: if n > 0 {
                (se / n as f64).sqrt()
            } else {
                f64::NAN
            },
            collisions: done.iter().map(|e| e.collisions).sum(),
            plan_s_mean: stats(&plan).1,
            wall_s,
        }
    }
}
