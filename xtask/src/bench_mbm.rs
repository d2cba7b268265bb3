//! `cargo xtask bench-mbm`: RRT-Connect on MotionBenchMaker problems (the benchmark
//! is `testbed::mbm::bench`): the per-scene table, the JSON report.

use crate::progress::Bar;
use anyhow::{Context, Result, bail};
use testbed::mbm::bench::{BenchOptions, Report, bench_file};
use testbed::mbm::panda;

/// Arguments of `bench-mbm`.
pub type Args = BenchOptions;

/// Runs the benchmark.
pub fn run(args: Args) -> Result<()> {
    let (robot, names) = panda(&crate::repo_root())?;
    let mut scenes = Vec::new();
    for f in &args.problems {
        scenes.push(bench_file(
            f,
            &args,
            &robot,
            &names,
            &Bar::new("{prefix} [{bar:30}] {pos}/{len}"),
        )?);
    }
    outln!(
        "{:<18} {:>8} {:>6} {:>7} {:>12} {:>11} {:>13} {:>9} {:>6}",
        "scene",
        "problems",
        "valid",
        "solved",
        "plan med us",
        "plan p95 us",
        "simplify us",
        "path len",
        "fine!"
    );
    for s in &scenes {
        outln!(
            "{:<18} {:>8} {:>6} {:>7} {:>12.1} {:>11.1} {:>13.1} {:>9.3} {:>6}",
            s.scene,
            s.problems,
            s.valid,
            s.solved,
            s.plan_us_median,
            s.plan_us_p95,
            s.simplify_us_median,
            s.path_len_median,
            s.fine_check_failures
        );
    }
    if let Some(out) = &args.json {
        std::fs::write(
            out,
            serde_json::to_string_pretty(&Report {
                scenes: scenes.clone(),
            })?,
        )
        .with_context(|| format!("writing {}", out.display()))?;
    }
    if let Some(s) = scenes.iter().find(|s| s.fine_check_failures > 0) {
        bail!(
            "{}: {} path segments failed the fine re-check",
            s.scene,
            s.fine_check_failures
        );
    }
    // a problem turned away as invalid in this robot model is not solved either
    let short: Vec<String> = scenes
        .iter()
        .filter(|s| s.solved < s.problems)
        .map(|s| {
            format!(
                "{}: {} of {} solved ({} invalid in this robot model)",
                s.scene,
                s.solved,
                s.problems,
                s.problems - s.valid
            )
        })
        .collect();
    if !short.is_empty() {
        bail!("not every problem was solved:\n{}", short.join("\n"));
    }
    Ok(())
}
