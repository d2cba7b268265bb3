//! A job at known poses, library-first: the test bed loaded, three obstacles handed over
//! as a perception module would (`assets/scenes/known-job.json`), the whole job planned,
//! timed and written as a plan file, read back, checked and executed in simulation.
//!
//! `cargo run --release -p testbed --example plan_and_execute -- [OUT.json]`

use anyhow::{Context, Result};
use rand::SeedableRng;
use tamp_planner::TaskSpec;
use tamp_planner::known::Detections;
use testbed::Testbed;
use testbed::exec::{ExecConfig, Executor, Faults, on_true_surface};
use testbed::job::{JobPlan, JobSettings};

fn main() -> Result<()> {
    let root = testbed::repo_root();
    let out = std::env::args().nth(1).map_or_else(
        || std::env::temp_dir().join("known-job.plan.json"),
        Into::into,
    );
    let mut bed = Testbed::load(
        &root.join("assets/scenes/testbed.toml"),
        &root.join("assets/models"),
    )?;
    // the obstacles as perception sees them replace the scene's random ones
    let detections = Detections::from_file(root.join("assets/scenes/known-job.json"))?;
    bed.scene = bed.scene.with_detections(detections)?;
    let obstacles = bed.scene.placed_obstacles()?;
    let spec = TaskSpec::from_scene(&bed.scene, obstacles.clone())?;
    // plan, 5 mm / 10 mm margins around what perception saw
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
    let margins = nalgebra::Vector3::new(0.005, 0.005, 0.01);
    let t = std::time::Instant::now();
    let plan = bed
        .plan_job(&spec, &bed.strip_planner(), margins, 20.0, &mut rng)
        .context("planning")?;
    let planning_s = t.elapsed().as_secs_f64();
    let job = JobPlan::new(
        &bed,
        &spec,
        &plan,
        JobSettings::default(),
        planning_s,
        margins,
    )?;
    std::fs::write(&out, job.to_json()?)?;
    println!(
        "planned in {:.3} s: {} steps, {} obstacle moves, {:.1} s of motion; wrote {}",
        planning_s,
        job.totals.steps,
        job.totals.obstacle_moves,
        job.totals.motion_s,
        out.display()
    );
    // what another program would do with the file
    let job = JobPlan::from_file(&out)?;
    job.check(&bed, &obstacles)?;
    let cfg = ExecConfig {
        record_hz: 10.0,
        faults: Faults::default(),
        seed: 0,
    };
    let truth = on_true_surface(&obstacles, &cfg.faults);
    let result = Executor::new(&bed, &job, &truth, cfg)?.run(&job, &|_, _| {})?;
    println!(
        "executed: {:.1} s simulated, coverage {:.2} %, {} obstacle moves, {} collision ticks",
        result.sim_s,
        result.powder_after.coverage_pct(),
        result.moves.len(),
        result.collision_ticks
    );
    Ok(())
}
