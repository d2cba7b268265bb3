//! The MotionBenchMaker benchmark: RRT-Connect on every problem of a file, each path
//! re-checked at a finer resolution.
//!
//! Each problem's world is built from its boxes, cylinders and spheres (geom-gjk), with
//! the project's Panda (`assets/robots/panda/panda.urdf`, fingers fixed open at 0.065 m
//! each as the benchmark's README says: the URDF's 0.04 m finger travel is widened for
//! this purpose only). Problems marked `valid: false` are skipped; of the rest, those
//! whose start or every goal collides in our model are counted and skipped. Every path
//! (raw and simplified) is re-checked independently: states interpolated ten times finer
//! than the validator's resolution, each checked with the exact (parry) query.
//!
//! The planning validator (`--checker`): `batch` (default) is `geom_gjk::BatchChecker`
//! and `clearance` is `geom_gjk::ClearanceChecker`; both certify segments by distance
//! lower bounds (conservative advancement) and fall back to resolution steps only next
//! to states the bounds cannot clear, the batch checker eight states at a time in f32
//! lanes. `steps` is the `ArmChecker` with every resolution step checked, in bisection
//! order. All three accept exactly the same states.

use super::{ProblemFile, fine_check, world_for};
use crate::Progress;
use anyhow::Result;
use geom_gjk::{ArmChecker, BatchChecker, CheckerOptions, ClearanceChecker, RobotCollider};
use motion_rrt::{
    DynamicDomain, RrtConnect, RrtConnectConfig, SimplifyConfig, path_length, simplify,
};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tamp_core::planning::BoxSampler;
use tamp_core::{
    MotionCheck, MotionPlanner, MotionValidator, Problem, StateValidator, Termination,
};

/// The options of a benchmark run, as `cargo xtask bench-mbm` takes them.
#[derive(clap::Args, Debug, Clone)]
pub struct BenchOptions {
    /// MotionBenchMaker problem files (JSON, see shared/bench/mbm/README.md).
    #[arg(required = true)]
    pub problems: Vec<PathBuf>,
    /// Write the per-scene figures here as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Seed of the planner's RNG (each problem gets seed + index).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// RRT-Connect range (rad).
    #[arg(long, default_value_t = 2.0)]
    pub range: f64,
    /// Planning timeout per problem (ms).
    #[arg(long, default_value_t = 1000)]
    pub timeout_ms: u64,
    /// Runs per problem (the median run time is kept; the path is the first run's).
    #[arg(long, default_value_t = 1)]
    pub repeats: usize,
    /// Segment resolution of the planning validator: the most any robot point moves
    /// between two checked states (m). The fine re-check uses a tenth of it.
    #[arg(long, default_value_t = 0.005)]
    pub resolution: f64,
    /// Padding of the planning validator (m): states closer than this to anything are
    /// invalid. Half the resolution (the default) makes the segments between checked
    /// states provably collision-free: no point moves more than `resolution` between two
    /// checks, so none comes within `resolution / 2` of a checked state's surroundings.
    #[arg(long)]
    pub padding: Option<f64>,
    /// Only the first N problems of each file.
    #[arg(long)]
    pub limit: Option<usize>,
    /// Skip the independent fine re-check of the paths.
    #[arg(long)]
    pub no_fine_check: bool,
    /// The planning validator: `batch` (distance bounds of eight states at a time,
    /// segments certified by conservative advancement), `clearance` (the same one
    /// state at a time, f64) or `steps` (every resolution step checked, bisection
    /// order).
    #[arg(long, value_enum, default_value_t = CheckerKind::Batch)]
    pub checker: CheckerKind,
    /// Grow the smaller of the two trees (`RrtConnectConfig::balance`).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub balance: bool,
    /// Dynamic-domain radius (rad) of RRT-Connect's sampling
    /// (`RrtConnectConfig::dynamic_domain`, smallest radius 1 rad); 0: off.
    #[arg(long, default_value_t = 4.0)]
    pub dynamic_domain: f64,
}

/// The planning validator of `bench-mbm`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CheckerKind {
    /// `geom_gjk::ClearanceChecker`.
    Clearance,
    /// `geom_gjk::ArmChecker`, states in bisection order.
    Steps,
    /// `geom_gjk::BatchChecker`: clearance bounds of eight states at a time (f32
    /// lanes, compiled forward kinematics).
    Batch,
}

/// Either planning validator.
enum Planning<'a> {
    Clearance(Box<ClearanceChecker>),
    Steps(Bisecting<'a>),
    Batch(Box<BatchChecker>),
}

impl StateValidator for Planning<'_> {
    fn dof(&self) -> usize {
        match self {
            Planning::Clearance(c) => c.dof(),
            Planning::Steps(c) => c.dof(),
            Planning::Batch(c) => c.dof(),
        }
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        match self {
            Planning::Clearance(c) => c.is_valid(q),
            Planning::Steps(c) => c.is_valid(q),
            Planning::Batch(c) => c.is_valid(q),
        }
    }
}

impl MotionValidator for Planning<'_> {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        match self {
            Planning::Clearance(c) => c.check_motion(a, b),
            Planning::Steps(c) => c.check_motion(a, b),
            Planning::Batch(c) => c.check_motion(a, b),
        }
    }
}

/// Per-scene figures.
#[derive(Serialize, Debug, Clone)]
pub struct SceneReport {
    /// The scene's name.
    pub scene: String,
    /// Problems in the file.
    pub problems: usize,
    /// Problems whose start and some goal are valid in the model.
    pub valid: usize,
    /// Valid problems solved within the timeout.
    pub solved: usize,
    /// Median planning time (us).
    pub plan_us_median: f64,
    /// 95th percentile of the planning time (us).
    pub plan_us_p95: f64,
    /// Median simplification time (us).
    pub simplify_us_median: f64,
    /// Median length of the simplified paths (rad).
    pub path_len_median: f64,
    /// Segments found in collision by the independent fine check (must be 0).
    pub fine_check_failures: usize,
    /// Problems marked invalid in the file.
    pub marked_invalid: usize,
}

/// The JSON report: one entry per scene.
#[derive(Serialize)]
pub struct Report {
    /// The scenes.
    pub scenes: Vec<SceneReport>,
}

/// The checker's states in a different order: a segment's `motion_steps` states
/// (the same resolution guarantee as `ArmChecker::check_motion`) visited end points
/// first, then by bisection (van der Corput order), so that a blocked segment is
/// usually found blocked after a few states instead of after every state up to the
/// obstacle.
struct Bisecting<'a> {
    checker: &'a ArmChecker,
}

impl StateValidator for Bisecting<'_> {
    fn dof(&self) -> usize {
        self.checker.dof()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.checker.is_valid(q)
    }
}

impl MotionValidator for Bisecting<'_> {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let n = a.len();
        if n != self.checker.dof() || b.len() != n {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        if !self.checker.is_valid(b) {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        if !self.checker.is_valid(a) {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        let steps = self.checker.motion_steps(a, b);
        let mut q = [0.0f64; 16];
        let q = &mut q[..n.min(16)];
        if n > 16 {
            return self.checker.check_motion(a, b);
        }
        // Interior states i = 1 .. steps-1 in bit-reversed order of a power of two.
        let bits = usize::BITS - steps.leading_zeros();
        let span = 1usize << bits;
        for k in 0..span {
            let i = k.reverse_bits() >> (usize::BITS - bits);
            if i == 0 || i >= steps {
                continue;
            }
            let t = i as f64 / steps as f64;
            for j in 0..n {
                q[j] = a[j] + t * (b[j] - a[j]);
            }
            if !self.checker.is_valid(q) {
                // No prefix is known valid in this order.
                return MotionCheck::Invalid { last_valid: 0.0 };
            }
        }
        MotionCheck::Valid
    }
}

fn quantile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * p).round() as usize;
    v[i]
}

/// Plans every problem of the file at `path` with `robot` and checks the paths.
pub fn bench_file(
    path: &Path,
    args: &BenchOptions,
    robot: &Arc<RobotCollider>,
    joint_names: &[String],
    progress: &dyn Progress,
) -> Result<SceneReport> {
    let file = ProblemFile::load(path, joint_names)?;
    let limits = robot.kinematics().joint_limits().to_vec();
    let cfg = RrtConnectConfig {
        range: args.range,
        balance: args.balance,
        dynamic_domain: (args.dynamic_domain > 0.0).then(|| DynamicDomain {
            radius: args.dynamic_domain,
            min_radius: args.dynamic_domain.min(DynamicDomain::default().min_radius),
            ..Default::default()
        }),
        ..Default::default()
    };
    let mut planner = RrtConnect::new(BoxSampler::new(limits), cfg)?;
    let simplify_cfg = SimplifyConfig::default();
    progress.start(&file.scene, file.problems.len() as u64);
    let (mut plan_us, mut simp_us, mut lens) = (Vec::new(), Vec::new(), Vec::new());
    let (mut valid, mut solved, mut marked_invalid, mut fine_fail) = (0, 0, 0, 0);
    let take = args.limit.unwrap_or(usize::MAX);
    let mut fine_us = 0.0;
    for (k, p) in file.problems.iter().enumerate().take(take) {
        progress.inc(1);
        if !p.valid {
            marked_invalid += 1;
            continue;
        }
        let (world, id) = world_for(p, robot)?;
        let padding = args.padding.unwrap_or(0.5 * args.resolution);
        let options = CheckerOptions::default()
            .with_resolution(args.resolution)
            .with_padding(padding);
        let checker = ArmChecker::new(&world, id, options)?;
        let planning = match args.checker {
            CheckerKind::Clearance => {
                Planning::Clearance(Box::new(ClearanceChecker::from_checker(&checker)))
            }
            CheckerKind::Steps => Planning::Steps(Bisecting { checker: &checker }),
            CheckerKind::Batch => Planning::Batch(Box::new(BatchChecker::from_checker(&checker)?)),
        };
        // The independent re-check: no padding, a tenth of the resolution.
        let fine = ArmChecker::new(
            &world,
            id,
            CheckerOptions::default().with_resolution(args.resolution / 10.0),
        )?;
        if !planning.is_valid(&p.start) || !p.goals.iter().any(|g| planning.is_valid(g)) {
            continue;
        }
        valid += 1;
        let problem = Problem {
            start: p.start.clone(),
            goals: p.goals.clone(),
        };
        let seed = p.seed(args.seed, k);
        let mut times = Vec::new();
        let mut first = None;
        for _ in 0..args.repeats.max(1) {
            let mut rng = Pcg64::seed_from_u64(seed);
            planner.clear();
            let term = Termination::timeout(Duration::from_millis(args.timeout_ms));
            let t0 = Instant::now();
            let r = planner.solve(&problem, &planning, &term, &mut rng);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            if first.is_none() {
                first = Some((r, rng));
            }
        }
        let planned_states = match &planning {
            Planning::Clearance(c) => c.states_checked(),
            Planning::Steps(_) => (0, 0),
            Planning::Batch(c) => c.states_checked(),
        };
        let Some((r, mut rng)) = first else { continue };
        let Ok(sol) = r else { continue };
        solved += 1;
        plan_us.push(quantile(&mut times, 0.5));
        let t0 = Instant::now();
        let (short, _) = simplify(&sol.path, &planning, &simplify_cfg, &mut rng)?;
        simp_us.push(t0.elapsed().as_secs_f64() * 1e6);
        lens.push(path_length(&short));
        if !args.no_fine_check {
            let t0 = Instant::now();
            fine_fail += fine_check(&sol.path, &fine)? + fine_check(&short, &fine)?;
            fine_us += t0.elapsed().as_secs_f64() * 1e6;
        }
        if std::env::var_os("BENCH_MBM_DEBUG").is_some() {
            eprintln!(
                "{} #{}: {:.1} us, {:?} states (bounded, exact) in {} runs, {} checks, {} iterations, {} waypoints, fine check so far {:.0} ms",
                file.scene,
                p.index,
                plan_us[plan_us.len() - 1],
                planned_states,
                args.repeats.max(1),
                sol.stats.checks,
                sol.stats.iterations,
                sol.path.len(),
                fine_us / 1e3
            );
        }
    }
    progress.finish();
    Ok(SceneReport {
        scene: file.scene,
        problems: file.problems.len(),
        valid,
        solved,
        plan_us_median: quantile(&mut plan_us.clone(), 0.5),
        plan_us_p95: quantile(&mut plan_us, 0.95),
        simplify_us_median: quantile(&mut simp_us, 0.5),
        path_len_median: quantile(&mut lens, 0.5),
        fine_check_failures: fine_fail,
        marked_invalid,
    })
}
