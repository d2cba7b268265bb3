//! `cargo xtask bench-plan`: the paper's Table 2 on the test bed. For each obstacle
//! count and each prediction setting, whole clear-and-wipe jobs are planned on seeded
//! random scenes (the same scenes with and without prediction) and the planning time
//! (the search; re-validation and timing excluded), success rate, motion plans tried,
//! rule prunes and the plans' quality (obstacle moves, pushes, execution time as
//! planned) are
//! reported. `--detections FILE` plans one job at known poses instead, with different
//! planner seeds.

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Duration;
use tamp_core::MotionPlanner;
use tamp_planner::{RuleSwitches, TaskPlanner, TaskPlannerConfig, TaskSpec, random_obstacles};
use testbed::Testbed;
use testbed::bed::{mix, motion_planners};
use testbed::census::census;
use testbed::job::{JobPlan, JobSettings};

/// The longest job timeout taken (s): a day.
const MAX_TIMEOUT_S: f64 = 86_400.0;

/// Arguments of `cargo xtask bench-plan`.
#[derive(clap::Args)]
pub struct Args {
    /// Jobs per row.
    #[arg(long, default_value_t = 10)]
    pub trials: usize,
    /// Obstacle counts: 0, 1 (1 A), 2 (1 A + 1 B), 3 (2 A + 1 B); larger counts mix
    /// A and B two to one.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2,3")]
    pub obstacles: Vec<u32>,
    /// Prediction settings to run: on (every feasibility rule), off (none).
    #[arg(long, value_delimiter = ',', default_value = "on,off")]
    pub prediction: Vec<String>,
    /// Seed of the scenes and the planner.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Plan the job of this detections file (obstacles at known poses) instead of
    /// random ones, `--trials` times with different planner seeds (`--obstacles` is
    /// then ignored).
    #[arg(long)]
    pub detections: Option<PathBuf>,
    /// Obstacles grown by this in the plane and in height while planning (mm, as
    /// `cargo xtask plan` and `eval-wipe` do with 5,10; Table 2 with none).
    #[arg(long, value_delimiter = ',', default_value = "0,0")]
    pub margins_mm: Vec<f64>,
    /// Whole-job timeout (s).
    #[arg(long, default_value_t = 10.0)]
    pub timeout: f64,
    /// Scene file.
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Folder of the reachability models.
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Write the table as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Print one line per job.
    #[arg(long)]
    pub verbose: bool,
    /// Iteration cap of one free motion plan (the planner's default when not given).
    #[arg(long)]
    pub motion_iterations: Option<u64>,
    /// Before each job, print per obstacle how many grasps of a grid (modes, tilts,
    /// slides) pass each stage: tool rule alone, with the other obstacles, robot
    /// scope, pre-grasp IK, straight approach.
    #[arg(long)]
    pub census: bool,
}

/// One row of the table.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Obstacles in all.
    pub obstacles: u32,
    /// Cubes (A).
    pub a: u32,
    /// Boxes (B).
    pub b: u32,
    /// Prediction on.
    pub prediction: bool,
    /// Jobs planned.
    pub trials: usize,
    /// Fraction solved (0..1).
    pub success: f64,
    /// Planning time of the solved jobs (s).
    pub time_s_min: f64,
    /// Median planning time of the solved jobs (s).
    pub time_s_median: f64,
    /// Mean planning time of the solved jobs (s).
    pub time_s_mean: f64,
    /// Largest planning time of the solved jobs (s).
    pub time_s_max: f64,
    /// Mean motion plans tried per job.
    pub motion_plans: f64,
    /// Mean obstacle moves (places) per solved job.
    pub moves: f64,
    /// Mean pushes per solved job.
    pub pushes: f64,
    /// Mean execution time of the solved jobs as planned (s; `testbed::job`: free
    /// motions at 0.3 of the limits, wipes at 0.1 m/s, the executor's dwells and wipe
    /// phases).
    pub execution_s: f64,
    /// Mean prunes per job: swept box, object / tool, robot scope.
    pub prunes: [f64; 3],
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let root = crate::repo_root();
    let scene = args
        .scene
        .unwrap_or_else(|| root.join("assets/scenes/testbed.toml"));
    let models = args.models.unwrap_or_else(|| root.join("assets/models"));
    let mut bed = Testbed::load(&scene, &models)?;
    if let Some(p) = &args.detections {
        let d = tamp_planner::known::Detections::from_file(p)?;
        bed.scene = bed
            .scene
            .with_detections(d)
            .with_context(|| format!("detections {}", p.display()))?;
    }
    let known = bed.scene.placed_obstacles()?;
    let counts = if args.detections.is_some() {
        vec![known.len() as u32]
    } else {
        args.obstacles.clone()
    };
    let margins = match args.margins_mm[..] {
        [xy, z] if (0.0..50.0).contains(&xy) && (0.0..50.0).contains(&z) => {
            nalgebra::Vector3::new(xy, xy, z) * 1e-3
        }
        _ => bail!(
            "--margins-mm takes XY,Z in [0, 50) mm, got {:?}",
            args.margins_mm
        ),
    };
    if args.trials == 0 {
        bail!("--trials must be at least 1");
    }
    if !(args.timeout > 0.0 && args.timeout <= MAX_TIMEOUT_S) {
        bail!(
            "--timeout must be in (0, {MAX_TIMEOUT_S}] s, got {}",
            args.timeout
        );
    }
    let mut settings = Vec::new();
    for p in &args.prediction {
        match p.as_str() {
            "on" => settings.push(true),
            "off" => settings.push(false),
            other => bail!("--prediction takes on and/or off, not `{other}`"),
        }
    }
    if settings.contains(&true) && bed.arms.iter().any(|a| a.predictor.is_none()) {
        eprintln!(
            "note: no reachability model in {} for some arm: its robot-scope rule is off",
            models.display()
        );
    }
    let total = (counts.len() * settings.len() * args.trials) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} jobs {msg} [{elapsed}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let strip = bed.strip_planner();
    let mut rows = Vec::new();
    for &n in &counts {
        let (a, b) = if args.detections.is_some() {
            (0, 0)
        } else {
            mix(n)
        };
        for &prediction in &settings {
            bar.set_message(format!(
                "{n} obstacles, prediction {}",
                if prediction { "on" } else { "off" }
            ));
            let mut times = Vec::new();
            let (mut moves, mut pushes, mut execution_s) = (0usize, 0usize, 0.0);
            let mut plans = 0u64;
            let mut prunes = [0u64; 3];
            for t in 0..args.trials {
                let scene_seed = args.seed ^ (u64::from(n) << 32) ^ t as u64;
                let mut srng = Pcg64Mcg::seed_from_u64(scene_seed);
                let obstacles = if args.detections.is_some() {
                    known.clone()
                } else {
                    random_obstacles(&bed.scene, &[("A", a), ("B", b)], &mut srng)
                        .with_context(|| format!("placing {n} obstacles"))?
                };
                let spec = TaskSpec::from_scene(&bed.scene, obstacles)?;
                let geometry = bed.geometry_with_margins(&spec, margins)?;
                let mut stuck = Vec::new();
                if args.census {
                    let mut crng = Pcg64Mcg::seed_from_u64(scene_seed);
                    say(
                        &bar,
                        format!("job {t} ({n} obstacles), scene seed {scene_seed}:"),
                    );
                    let c = census(&bed, &spec, &geometry, &mut crng);
                    for line in c.lines {
                        say(&bar, line);
                    }
                    stuck = c.stuck;
                }
                let defaults = TaskPlannerConfig::default();
                let config = TaskPlannerConfig {
                    timeout: Duration::from_secs_f64(args.timeout),
                    motion_iterations: args.motion_iterations.unwrap_or(defaults.motion_iterations),
                    rules: if prediction {
                        RuleSwitches::ALL
                    } else {
                        RuleSwitches::NONE
                    },
                    ..defaults
                };
                let planner =
                    TaskPlanner::new(&spec, bed.arm_models(prediction), &geometry, &strip, config);
                let [mut w, mut g] = motion_planners(&bed)?;
                let mut motions: [&mut dyn MotionPlanner; 2] = [&mut w, &mut g];
                let mut rng =
                    Pcg64Mcg::seed_from_u64(scene_seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
                let (stats, ok) = match planner.plan(&mut motions, &mut rng) {
                    Ok(plan) => {
                        if let Err((i, j)) = planner.validate_plan(&plan) {
                            bail!(
                                "job {t} with {n} obstacles: segment {j} of step {i} fails re-validation"
                            );
                        }
                        let job =
                            JobPlan::new(&bed, &spec, &plan, JobSettings::default(), 0.0, margins)?;
                        moves += job.totals.obstacle_moves;
                        pushes += job.totals.pushes;
                        execution_s += job.totals.execution_s;
                        (plan.stats, true)
                    }
                    Err(tamp_planner::TaskError::Timeout { stats, cause }) => {
                        if !stuck.is_empty() {
                            say(
                                &bar,
                                format!(
                                    "job {t} ({n} obstacles): no plan; the census found {} obstacle(s) no grid grasp can take",
                                    stuck.len()
                                ),
                            );
                        }
                        if args.verbose {
                            say(&bar, format!("job {t} ({n} obstacles): no plan: {cause}"));
                        }
                        (*stats, false)
                    }
                    Err(e) => {
                        say(&bar, format!("job {t} ({n} obstacles): {e}"));
                        bar.inc(1);
                        continue;
                    }
                };
                if ok {
                    times.push(stats.time.as_secs_f64());
                }
                if args.verbose {
                    say(
                        &bar,
                        format!(
                            "job {t} ({n} obstacles): {} in {:.3} s, {} motion plans ({} found), {} nodes; per kind tried/found/ms: {}, push {}/{}/{:.0}",
                            if ok { "solved" } else { "failed" },
                            stats.time.as_secs_f64(),
                            stats.motion_plans,
                            stats.motion_successes,
                            stats.nodes,
                            ["grasp", "place", "wipe", "home"]
                                .iter()
                                .zip(&stats.per_kind)
                                .map(|(k, s)| format!(
                                    "{k} {}/{}/{:.0}",
                                    s.tried,
                                    s.found,
                                    s.time.as_secs_f64() * 1e3
                                ))
                                .collect::<Vec<_>>()
                                .join(", "),
                            stats.push.tried,
                            stats.push.found,
                            stats.push.time.as_secs_f64() * 1e3
                        ),
                    );
                }
                plans += stats.motion_plans;
                prunes[0] += stats.swept_box.prunes;
                prunes[1] += stats.object_tool.prunes;
                prunes[2] += stats.robot_scope.prunes;
                bar.inc(1);
            }
            let k = args.trials.max(1) as f64;
            let solved = times.len().max(1) as f64;
            let (lo, mean, hi) = summary(&times);
            times.sort_by(f64::total_cmp);
            let median = match times.len() {
                0 => f64::NAN,
                n if n % 2 == 1 => times[n / 2],
                n => 0.5 * (times[n / 2 - 1] + times[n / 2]),
            };
            rows.push(Row {
                obstacles: n,
                a,
                b,
                prediction,
                trials: args.trials,
                success: times.len() as f64 / k,
                time_s_min: lo,
                time_s_median: median,
                time_s_mean: mean,
                time_s_max: hi,
                motion_plans: plans as f64 / k,
                moves: moves as f64 / solved,
                pushes: pushes as f64 / solved,
                execution_s: execution_s / solved,
                prunes: prunes.map(|p| p as f64 / k),
            });
        }
    }
    bar.finish_and_clear();
    print_table(&rows);
    if let Some(path) = args.json {
        let text = serde_json::to_string_pretty(&serde_json::json!({ "rows": rows }))?;
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// Prints above the progress bar, or plainly when the bar is hidden (no terminal).
fn say(bar: &ProgressBar, msg: String) {
    if bar.is_hidden() {
        eprintln!("{msg}");
    } else {
        bar.println(msg);
    }
}

fn summary(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (lo, v.iter().sum::<f64>() / v.len() as f64, hi)
}

fn print_table(rows: &[Row]) {
    outln!(
        "{:>10} {:>6} {:>10} {:>8} {:>9} {:>9} {:>9} {:>9} {:>8} {:>6} {:>6} {:>8} {:>22}",
        "obstacles",
        "(A,B)",
        "prediction",
        "success",
        "min s",
        "median s",
        "mean s",
        "max s",
        "motions",
        "moves",
        "pushes",
        "exec s",
        "prunes swept/obj/robot"
    );
    for r in rows {
        outln!(
            "{:>10} {:>6} {:>10} {:>7.0}% {:>9.3} {:>9.3} {:>9.3} {:>9.3} {:>8.1} {:>6.2} {:>6.2} {:>8.1} {:>8.1}/{:.1}/{:.1}",
            r.obstacles,
            if r.a + r.b == 0 && r.obstacles > 0 {
                "known".to_owned()
            } else {
                format!("({},{})", r.a, r.b)
            },
            if r.prediction { "yes" } else { "no" },
            100.0 * r.success,
            r.time_s_min,
            r.time_s_median,
            r.time_s_mean,
            r.time_s_max,
            r.motion_plans,
            r.moves,
            r.pushes,
            r.execution_s,
            r.prunes[0],
            r.prunes[1],
            r.prunes[2],
        );
    }
}
