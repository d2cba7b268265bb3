//! `cargo xtask bench-plan`: the paper's Table 2 on the test bed. For each obstacle
//! count and each prediction setting, whole clear-and-wipe jobs are planned on seeded
//! random scenes (the same scenes with and without prediction) and the planning time,
//! success rate, motion plans tried and rule prunes are reported.

use crate::testbed::{Testbed, TestbedGeometry};
use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use motion_rrt::{RrtConnect, RrtConnectConfig};
use nalgebra::{Translation3, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Duration;
use tamp_core::planning::BoxSampler;
use tamp_core::task::grasp::{GraspParams, grasp_modes, grasp_pose};
use tamp_core::task::{
    ArmId, ObstacleState, RuleSwitches, TaskGeometry, TaskPlanner, TaskPlannerConfig, TaskSpec,
    TaskState, TrapezoidTimer, random_obstacles,
};
use tamp_core::{FeasibilityPredictor, InverseKinematics, Kinematics, MotionPlanner};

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
    /// Mean planning time of the solved jobs (s).
    pub time_s_mean: f64,
    /// Largest planning time of the solved jobs (s).
    pub time_s_max: f64,
    /// Mean motion plans tried per job.
    pub motion_plans: f64,
    /// Mean prunes per job: swept box, object / tool, robot scope.
    pub prunes: [f64; 3],
}

/// Obstacle mix for a count: (A, B).
pub fn mix(n: u32) -> (u32, u32) {
    match n {
        0 => (0, 0),
        1 => (1, 0),
        2 => (1, 1),
        3 => (2, 1),
        n => (n - n / 3, n / 3),
    }
}

/// The free-motion planners of both arms.
pub fn motion_planners(bed: &Testbed) -> Result<[RrtConnect<BoxSampler>; 2]> {
    let make = |id: ArmId| -> Result<RrtConnect<BoxSampler>> {
        let limits = bed.arm(id).model.joint_limits().to_vec();
        Ok(RrtConnect::new(
            BoxSampler::new(limits),
            RrtConnectConfig::default(),
        )?)
    };
    Ok([make(ArmId::Wiper)?, make(ArmId::Gripper)?])
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let root = crate::repo_root();
    let scene = args
        .scene
        .unwrap_or_else(|| root.join("assets/scenes/testbed.toml"));
    let models = args.models.unwrap_or_else(|| root.join("assets/models"));
    let bed = Testbed::load(&scene, &models)?;
    if !(args.timeout > 0.0 && args.timeout.is_finite()) {
        bail!("--timeout must be a positive number of seconds");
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
    let total = (args.obstacles.len() * settings.len() * args.trials) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} jobs {msg} [{elapsed}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let strip = bed.strip_planner();
    let mut rows = Vec::new();
    for &n in &args.obstacles {
        let (a, b) = mix(n);
        for &prediction in &settings {
            bar.set_message(format!(
                "{n} obstacles, prediction {}",
                if prediction { "on" } else { "off" }
            ));
            let mut times = Vec::new();
            let mut plans = 0u64;
            let mut prunes = [0u64; 3];
            for t in 0..args.trials {
                let scene_seed = args.seed ^ (u64::from(n) << 32) ^ t as u64;
                let mut srng = Pcg64Mcg::seed_from_u64(scene_seed);
                let obstacles = random_obstacles(&bed.scene, &[("A", a), ("B", b)], &mut srng)
                    .with_context(|| format!("placing {n} obstacles"))?;
                let spec = TaskSpec::from_scene(&bed.scene, obstacles)?;
                let geometry = bed.geometry(&spec)?;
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
                let planner = TaskPlanner::new(
                    &spec,
                    bed.arm_models(prediction),
                    &geometry,
                    &strip,
                    &TrapezoidTimer,
                    config,
                );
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
                        (plan.stats, true)
                    }
                    Err(tamp_core::task::TaskError::Timeout { stats, cause }) => {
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
            let (lo, mean, hi) = summary(&times);
            rows.push(Row {
                obstacles: n,
                a,
                b,
                prediction,
                trials: args.trials,
                success: times.len() as f64 / k,
                time_s_min: lo,
                time_s_mean: mean,
                time_s_max: hi,
                motion_plans: plans as f64 / k,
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
    println!(
        "{:>10} {:>6} {:>10} {:>8} {:>9} {:>9} {:>9} {:>8} {:>22}",
        "obstacles",
        "(A,B)",
        "prediction",
        "success",
        "min s",
        "mean s",
        "max s",
        "motions",
        "prunes swept/obj/robot"
    );
    for r in rows {
        println!(
            "{:>10} {:>6} {:>10} {:>7.0}% {:>9.3} {:>9.3} {:>9.3} {:>8.1} {:>8.1}/{:.1}/{:.1}",
            r.obstacles,
            format!("({},{})", r.a, r.b),
            if r.prediction { "yes" } else { "no" },
            100.0 * r.success,
            r.time_s_min,
            r.time_s_mean,
            r.time_s_max,
            r.motion_plans,
            r.prunes[0],
            r.prunes[1],
            r.prunes[2],
        );
    }
}

/// Where an obstacle taken off the board is put by the census (far from everything).
fn far_away() -> tamp_core::Pose {
    tamp_core::Pose::translation(1e6, 1e6, -1e6)
}

/// The stages of [`grasp_funnel`], in order.
const FUNNEL: [&str; 6] = [
    "grasps",
    "tool rule alone",
    "with the others",
    "robot scope",
    "pre-grasp IK",
    "approach",
];

/// How many grasps of obstacle `i` in `state`, on a grid of its modes (the face it
/// rests on left out), 9 tilts and 5 slides, pass each stage of [`FUNNEL`] in turn: the
/// tool rule with the other obstacles away, the tool rule, the robot-scope
/// prediction (grasp and pre-grasp), a valid IK solution of the pre-grasp (3 tries),
/// a valid straight approach from it to the grasp.
fn grasp_funnel(
    bed: &Testbed,
    spec: &TaskSpec,
    geometry: &TestbedGeometry<'_>,
    state: &TaskState,
    i: usize,
    rng: &mut dyn rand::Rng,
) -> [u32; 6] {
    let arm = bed.arm(ArmId::Gripper);
    let base_inv = arm.base.inverse();
    let validator = geometry.motion_validator(state, ArmId::Gripper);
    let contact = geometry.contact_validator(state, ArmId::Gripper, i);
    let o = &spec.obstacles[i];
    let ObstacleState::Resting { pose } = state.obstacles[i] else {
        return [0; 6];
    };
    let mut alone = state.clone();
    for (j, st) in alone.obstacles.iter_mut().enumerate() {
        if j != i {
            *st = ObstacleState::Resting { pose: far_away() };
        }
    }
    let mut n = [0u32; 6];
    for (mode, slide_half) in grasp_modes(&o.size, &spec.grasp) {
        let sign = if mode.positive { 1.0 } else { -1.0 };
        if (pose.rotation * Vector3::ith(mode.normal_axis, sign)).z < -0.5 {
            continue;
        }
        for ti in -4..=4 {
            for si in -2..=2 {
                let params = GraspParams {
                    mode,
                    tilt: f64::from(ti) / 4.0 * spec.grasp.max_tilt,
                    slide: f64::from(si) / 2.0 * slide_half,
                };
                let tool = pose * grasp_pose(&o.size, &params, &spec.grasp);
                let pre = tool * Translation3::new(0.0, 0.0, -spec.approach);
                n[0] += 1;
                if !geometry.grasp_clear(&alone, i, &tool) {
                    continue;
                }
                n[1] += 1;
                if !geometry.grasp_clear(state, i, &tool) {
                    continue;
                }
                n[2] += 1;
                if let Some(p) = &arm.predictor
                    && !(p.predict(&(base_inv * tool)).feasible
                        && p.predict(&(base_inv * pre)).feasible)
                {
                    continue;
                }
                n[3] += 1;
                let Some(qp) = (0..3).find_map(|_| {
                    arm.ik
                        .solve(&(base_inv * pre), None, rng)
                        .ok()
                        .filter(|s| validator.is_valid(&s.q))
                }) else {
                    continue;
                };
                n[4] += 1;
                let Ok(qg) = arm.ik.solve(&(base_inv * tool), Some(&qp.q), rng) else {
                    continue;
                };
                if contact.check_motion(&qp.q, &qg.q).is_valid() {
                    n[5] += 1;
                }
            }
        }
    }
    n
}

/// What `bench-plan --census` finds in one job.
struct Census {
    /// The report, one line per obstacle and a verdict.
    lines: Vec<String>,
    /// The obstacles that can never be taken: after every other one that can has been
    /// taken off the board (one by one, each as soon as one grid grasp of it passes
    /// every stage of [`grasp_funnel`]), none of their grid grasps does.
    stuck: Vec<usize>,
}

/// The census of one job: per obstacle its [`grasp_funnel`], then the obstacles taken
/// off the board one by one while one can be, and those left (see [`Census::stuck`]).
fn census(
    bed: &Testbed,
    spec: &TaskSpec,
    geometry: &TestbedGeometry<'_>,
    rng: &mut dyn rand::Rng,
) -> Census {
    let mut state = TaskState::initial(spec);
    let funnel_line = |name: &str, n: [u32; 6]| {
        let stages: Vec<String> = FUNNEL
            .iter()
            .zip(n)
            .map(|(s, k)| format!("{s} {k}"))
            .collect();
        format!("  {name}: {}", stages.join(" | "))
    };
    let mut lines = Vec::new();
    for (i, o) in spec.obstacles.iter().enumerate() {
        let n = grasp_funnel(bed, spec, geometry, &state, i, rng);
        let t = o.initial.translation;
        let name = format!(
            "{} at ({:.3}, {:.3}) yaw {:.2}",
            o.name,
            t.x,
            t.y,
            o.initial.rotation.euler_angles().2
        );
        lines.push(funnel_line(&name, n));
    }
    let on_board = |st: &TaskState, i: usize| matches!(st.obstacles[i], ObstacleState::Resting { pose } if pose.translation.z > -1.0);
    let mut order = Vec::new();
    while let Some(i) = (0..spec.obstacles.len())
        .find(|&i| on_board(&state, i) && grasp_funnel(bed, spec, geometry, &state, i, rng)[5] > 0)
    {
        state.obstacles[i] = ObstacleState::Resting { pose: far_away() };
        order.push(spec.obstacles[i].name.as_str());
    }
    let stuck: Vec<usize> = (0..spec.obstacles.len())
        .filter(|&i| on_board(&state, i))
        .collect();
    for &i in &stuck {
        let n = grasp_funnel(bed, spec, geometry, &state, i, rng);
        let name = format!("{} once the others are off", spec.obstacles[i].name);
        lines.push(funnel_line(&name, n));
    }
    let names: Vec<&str> = stuck
        .iter()
        .map(|&i| spec.obstacles[i].name.as_str())
        .collect();
    lines.push(format!(
        "  taken off one by one: {}; never graspable: {}",
        if order.is_empty() {
            "none".to_string()
        } else {
            order.join(" ")
        },
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(" ")
        }
    ));
    Census { lines, stuck }
}

#[cfg(test)]
mod tests {
    use super::mix;

    #[test]
    fn obstacle_mixes_follow_the_paper_then_two_to_one() {
        assert_eq!(mix(0), (0, 0));
        assert_eq!(mix(1), (1, 0));
        assert_eq!(mix(2), (1, 1));
        assert_eq!(mix(3), (2, 1));
        assert_eq!(mix(6), (4, 2));
        assert_eq!(mix(10), (7, 3));
    }
}

#[cfg(test)]
mod testbed_tests {
    //! The task planner on the real test bed: plans valid end to end, deterministic,
    //! timeouts honoured, infeasible jobs named.
    use super::*;
    use tamp_core::task::{TaskError, TaskPlan, Transition};

    fn bed() -> Testbed {
        let root = crate::repo_root();
        Testbed::load(
            &root.join("assets/scenes/testbed.toml"),
            &root.join("assets/models"),
        )
        .expect("the bundled test bed loads")
    }

    fn plan(
        bed: &Testbed,
        spec: &TaskSpec,
        timeout: f64,
        seed: u64,
    ) -> Result<TaskPlan, TaskError> {
        let geometry = bed.geometry(spec).expect("geometry");
        let strip = bed.strip_planner();
        let config = TaskPlannerConfig {
            timeout: Duration::from_secs_f64(timeout),
            ..Default::default()
        };
        let planner = TaskPlanner::new(
            spec,
            bed.arm_models(true),
            &geometry,
            &strip,
            &TrapezoidTimer,
            config,
        );
        let [mut w, mut g] = motion_planners(bed).expect("planners");
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let result = planner.plan(&mut [&mut w, &mut g], &mut rng);
        if let Ok(p) = &result {
            assert_eq!(
                planner.validate_plan(p),
                Ok(()),
                "every segment re-validates"
            );
        }
        result
    }

    #[test]
    fn plans_with_three_obstacles_are_valid_end_to_end_and_deterministic() {
        let bed = bed();
        let mut srng = Pcg64Mcg::seed_from_u64(11);
        let obstacles =
            random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        let p = plan(&bed, &spec, 30.0, 5).expect("a plan");
        let mut state = p.initial.clone();
        for step in &p.steps {
            match &step.transition {
                Transition::Place { obstacle, .. } => assert_eq!(state.held(), Some(*obstacle)),
                Transition::Grasp { obstacle, .. } => {
                    assert_eq!(state.held(), None);
                    assert!(matches!(
                        state.obstacles[*obstacle],
                        ObstacleState::Resting { .. }
                    ));
                }
                _ => {}
            }
            for seg in &step.segments {
                assert_eq!(seg.arm, step.transition.arm());
                assert!(seg.times.windows(2).all(|w| w[1] >= w[0]));
            }
            state = step.state.clone();
        }
        assert!(state.is_goal(), "every strip wiped");
        let again = plan(&bed, &spec, 30.0, 5).expect("a plan");
        assert_eq!(p.steps, again.steps, "same seed, same plan");
    }

    #[test]
    fn ten_obstacles_are_cleared_and_the_plan_ends_holding_nothing() {
        let bed = bed();
        // the first 10-obstacle scene of `bench-plan --obstacles 10`
        let mut srng = Pcg64Mcg::seed_from_u64(10 << 32);
        let obstacles =
            random_obstacles(&bed.scene, &[("A", 7), ("B", 3)], &mut srng).expect("room");
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        let p = plan(&bed, &spec, 30.0, 2).expect("a plan");
        let last = p.steps.last().map_or(&p.initial, |s| &s.state);
        assert!(last.wiped.iter().all(|w| *w), "every strip wiped");
        assert_eq!(last.held(), None, "nothing held at the end");
        assert!(
            last.obstacles
                .iter()
                .all(|o| matches!(o, ObstacleState::Resting { .. }))
        );
        assert!(p.obstacle_moves() >= 1);
        // guided by which obstacles block which strips, the search stays small
        assert!(
            p.stats.motion_plans < 1000,
            "{} motion plans",
            p.stats.motion_plans
        );
    }

    #[test]
    fn the_job_timeout_is_honoured() {
        let bed = bed();
        let mut srng = Pcg64Mcg::seed_from_u64(3);
        let obstacles =
            random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        let t0 = std::time::Instant::now();
        let r = plan(&bed, &spec, 0.02, 1);
        let elapsed = t0.elapsed().as_secs_f64();
        assert!(matches!(r, Err(TaskError::Timeout { .. })), "{r:?}");
        // one motion plan may run past the deadline by its own (iteration-capped) length
        assert!(elapsed < 0.02 + 0.3, "took {elapsed} s");
    }

    #[test]
    fn the_failing_three_obstacle_scene_is_a_true_deadlock() {
        // `bench-plan --trials 100 --obstacles 3`'s one failure (job 99): each obstacle
        // alone has grasps, but with the other two in place the open fingers or the
        // hand meet a neighbour in every one of them
        let bed = bed();
        let mut srng = Pcg64Mcg::seed_from_u64(99 ^ (3 << 32));
        let obstacles =
            random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        let geometry = bed.geometry(&spec).expect("geometry");
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let c = census(&bed, &spec, &geometry, &mut rng);
        assert_eq!(c.stuck, vec![0, 1, 2], "{:#?}", c.lines);
        let state = TaskState::initial(&spec);
        for i in 0..3 {
            let mut alone = state.clone();
            for (j, o) in alone.obstacles.iter_mut().enumerate() {
                if j != i {
                    *o = ObstacleState::Resting { pose: far_away() };
                }
            }
            let n = grasp_funnel(&bed, &spec, &geometry, &alone, i, &mut rng);
            assert!(n[5] > 0, "obstacle {i} alone: {n:?}");
            let n = grasp_funnel(&bed, &spec, &geometry, &state, i, &mut rng);
            assert!(n[1] > 0 && n[2] == 0, "obstacle {i} with the others: {n:?}");
        }
        // a solvable scene: every obstacle can be taken off in turn
        let mut srng = Pcg64Mcg::seed_from_u64(3 << 32);
        let obstacles =
            random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        let geometry = bed.geometry(&spec).expect("geometry");
        let c = census(&bed, &spec, &geometry, &mut rng);
        assert!(c.stuck.is_empty(), "{:#?}", c.lines);
    }

    #[test]
    fn the_deadlocked_scene_is_solved_with_a_push_and_executed() {
        use crate::eval_wipe::exec::{ExecConfig, Executor, Faults};
        // `bench-plan --trials 100 --obstacles 3`'s job 99 (see the test above): no
        // pick-and-place plan exists; a push frees it
        let bed = bed();
        let scene_seed = 99 ^ (3u64 << 32);
        let mut srng = Pcg64Mcg::seed_from_u64(scene_seed);
        let obstacles =
            random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        let strip = bed.strip_planner();
        // planned as eval-wipe plans: obstacles 5 mm larger in the plane, 10 mm taller
        let geometry = bed
            .geometry_with_margins(&spec, Vector3::new(0.005, 0.005, 0.01))
            .expect("geometry");
        let run = |push: bool, timeout: f64| {
            let config = TaskPlannerConfig {
                timeout: Duration::from_secs_f64(timeout),
                push,
                ..Default::default()
            };
            let planner = TaskPlanner::new(
                &spec,
                bed.arm_models(true),
                &geometry,
                &strip,
                &TrapezoidTimer,
                config,
            );
            let [mut w, mut g] = motion_planners(&bed).expect("planners");
            let mut rng = Pcg64Mcg::seed_from_u64(7);
            let r = planner.plan(&mut [&mut w, &mut g], &mut rng);
            if let Ok(p) = &r {
                assert_eq!(
                    planner.validate_plan(p),
                    Ok(()),
                    "every segment re-validates"
                );
            }
            r
        };
        match run(false, 1.0) {
            Err(TaskError::Timeout { cause, .. }) => assert!(
                matches!(cause, tamp_core::task::FailureCause::GraspBlocked(_)),
                "{cause}"
            ),
            other => panic!("expected a timeout without pushes, got {other:?}"),
        }
        let p = run(true, 20.0).expect("a plan with a push");
        assert!(p.pushes() >= 1, "solved without a push");
        let last = p.steps.last().map_or(&p.initial, |s| &s.state);
        assert!(last.is_goal());
        // executed in simulation: the pushed box slides with the hand, no collision,
        // every box ends where the plan put it, every strip wiped
        let cfg = ExecConfig {
            force: 10.0,
            wipe_speed: TaskPlannerConfig::default().wipe_speed,
            speed_scale: 0.3,
            record_hz: 5.0,
            faults: Faults::default(),
            seed: 1,
        };
        let r = Executor::new(&bed, &spec, &spec.obstacles, cfg)
            .and_then(|e| e.run(&p, &|_, _| {}))
            .expect("executes");
        assert_eq!(r.collision_ticks, 0, "{:#?}", r.collisions);
        assert_eq!(r.moves.len(), p.obstacle_moves() + p.pushes());
        for m in &r.moves {
            let off = (m.to[0] - m.planned[0]).hypot(m.to[1] - m.planned[1]);
            assert!(
                off < 0.005,
                "obstacle {} ends {off} m from the plan",
                m.obstacle
            );
        }
        assert_eq!(r.strips.len(), spec.strips.len());
    }

    #[test]
    fn the_tool_rule_keeps_the_fingers_out_of_the_surface() {
        let bed = bed();
        let mut srng = Pcg64Mcg::seed_from_u64(3);
        let mut obstacles = random_obstacles(&bed.scene, &[("A", 1)], &mut srng).expect("room");
        obstacles[0].initial = tamp_core::Pose::translation(0.0, 0.0, 0.035);
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        let geometry = bed.geometry(&spec).expect("geometry");
        let state = TaskState::initial(&spec);
        let size = spec.obstacles[0].size;
        let tool_of = |normal_axis: usize, closing_axis: usize, tilt: f64| {
            let mode = grasp_modes(&size, &spec.grasp)
                .into_iter()
                .map(|(m, _)| m)
                .find(|m| {
                    m.normal_axis == normal_axis && m.positive && m.closing_axis == closing_axis
                })
                .expect("mode");
            let params = GraspParams {
                mode,
                tilt,
                slide: 0.0,
            };
            spec.obstacles[0].initial * grasp_pose(&size, &params, &spec.grasp)
        };
        // from the top, closing along x: clear
        assert!(geometry.grasp_clear(&state, 0, &tool_of(2, 0, 0.0)));
        // from the side, closing up and down: a finger under the cube, in the surface
        assert!(!geometry.grasp_clear(&state, 0, &tool_of(0, 2, 0.0)));
        // from the side, closing across and tilted 45 deg from above: clear
        let above = tool_of(0, 1, std::f64::consts::FRAC_PI_4);
        let below = tool_of(0, 1, -std::f64::consts::FRAC_PI_4);
        let (hi, lo) = if (above.rotation * Vector3::z()).z < (below.rotation * Vector3::z()).z {
            (above, below)
        } else {
            (below, above)
        };
        assert!(geometry.grasp_clear(&state, 0, &hi), "approach from above");
        // the same tilt from below puts the hand into the surface
        assert!(!geometry.grasp_clear(&state, 0, &lo), "approach from below");
    }

    #[test]
    fn an_obstacle_too_wide_to_grasp_is_named() {
        let bed = bed();
        let mut srng = Pcg64Mcg::seed_from_u64(3);
        let mut obstacles = random_obstacles(&bed.scene, &[("A", 1)], &mut srng).expect("room");
        // every face 9 x 9 cm: wider than the open gripper
        obstacles[0].size = nalgebra::Vector3::new(0.09, 0.09, 0.09);
        obstacles[0].initial.translation.vector = nalgebra::Vector3::new(0.0, 0.0, 0.055);
        obstacles[0].name = "wide".into();
        let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
        match plan(&bed, &spec, 5.0, 1) {
            Err(TaskError::Ungraspable { obstacle, .. }) => assert_eq!(obstacle, "wide"),
            other => panic!("expected Ungraspable, got {other:?}"),
        }
    }
}
