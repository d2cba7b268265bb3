//! `cargo xtask plan`: plans one clear-and-wipe job (the scene's placed obstacles, a
//! detections file's, or trial 0's random draw for the seed, as `eval-wipe` draws it)
//! and writes the timed two-arm plan as a file (testbed::job, schema in
//! `docs/plan.schema.json`). Without a plan it writes the typed cause beside and fails.

use crate::eval_wipe::args::{BedArgs, PlanArgs, trial_config};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use testbed::trial::plan_trial;

/// Options of `plan`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The test bed.
    #[command(flatten)]
    pub bed: BedArgs,
    /// The planning.
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Plan file to write (default target/plan/plan.json); without a plan, the cause
    /// goes to the same name with `.failure.json`.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Writes `text` to `path` through a partial file and a rename.
pub(crate) fn write_atomic(path: &Path, text: &str) -> Result<()> {
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    args.plan.validate()?;
    let bed = args.bed.load()?;
    args.bed.require_models(&bed)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| crate::repo_root().join("target/plan/plan.json"));
    let failure = out.with_extension("failure.json");
    // nothing of an earlier run passes for this one's
    for p in [&out, &failure] {
        if p.exists() {
            std::fs::remove_file(p).with_context(|| format!("removing {}", p.display()))?;
        }
    }
    let cfg = trial_config(&bed, Some(&args.plan), None);
    let planned = plan_trial(&bed, &bed.strip_planner(), &cfg, args.bed.seed, 0, &|_| {})?;
    let names: Vec<&str> = planned
        .spec
        .obstacles
        .iter()
        .map(|o| o.name.as_str())
        .collect();
    match &planned.plan {
        Ok(job) => {
            write_atomic(&out, &job.to_json()?)?;
            let t = &job.totals;
            outln!(
                "planned {} obstacles ({}) and {} strips in {:.3} s: {} steps, {} obstacle moves, {} pushes",
                names.len(),
                names.join(", "),
                job.strips.len(),
                t.planning_s,
                t.steps,
                t.obstacle_moves,
                t.pushes
            );
            outln!(
                "execution {:.1} s as planned ({:.1} s of motion); joint path {:.2} rad (wiper) + {:.2} rad (gripper)",
                t.execution_s,
                t.motion_s,
                t.path_length_rad[0],
                t.path_length_rad[1]
            );
            outln!("wrote {}", out.display());
            Ok(())
        }
        Err(e) => {
            let mut doc = e.to_json();
            doc["obstacles"] = serde_json::json!(names);
            doc["planning_s"] = serde_json::json!(planned.plan_s);
            write_atomic(&failure, &serde_json::to_string_pretty(&doc)?)?;
            bail!("no plan: {e} (cause written to {})", failure.display())
        }
    }
}
