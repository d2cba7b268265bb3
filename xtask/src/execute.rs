//! `cargo xtask execute`: checks a plan file (testbed::job) against the test bed and
//! runs it in the simulator as `eval-wipe` runs its own plans (same executor, collision
//! check and force control), with the same results.json, figures and recording.

use crate::eval_wipe::args::{BedArgs, RunArgs, trial_config};
use crate::eval_wipe::{clear_previous_run, write_run};
use anyhow::{Context, Result};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use testbed::exec;
use testbed::job::JobPlan;
use testbed::trial::{PlannedTrial, execute_trial};

/// Options of `execute`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The plan file (as `cargo xtask plan` writes it).
    pub plan: PathBuf,
    /// The test bed the plan runs on (its obstacles where the scene, the detections or
    /// trial 0's draw for the seed put them; the seed also seeds the sensor noise).
    #[command(flatten)]
    pub bed: BedArgs,
    /// The execution.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs the command.
pub fn run(mut args: Args) -> Result<()> {
    let wall = Instant::now();
    args.run.resolve()?;
    let bed = args.bed.load()?;
    let job = JobPlan::from_file(&args.plan)?;
    let cfg = trial_config(&bed, None, Some(&args.run));
    let planned = PlannedTrial::from_job(&bed, &cfg, job, args.bed.seed, 0)?;
    let job = planned.plan.as_ref().map_err(|e| anyhow::anyhow!("{e}"))?;
    job.check(&bed, &planned.truth)
        .with_context(|| format!("plan file {} refused", args.plan.display()))?;
    let out_dir = args.run.out_dir("execute");
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    clear_previous_run(&out_dir)?;
    let bar = indicatif::ProgressBar::new(job.steps.len() as u64).with_style(
        indicatif::ProgressStyle::with_template("executing {bar:30} {pos}/{len} steps [{elapsed}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let on_phase = |p: testbed::trial::Phase| {
        if let testbed::trial::Phase::Executing { step, .. } = p {
            bar.set_position(step as u64);
        }
    };
    let (report, result) = execute_trial(&bed, &cfg, &planned, &on_phase);
    bar.finish_and_clear();
    let s = job.settings;
    let m = job.totals.plan_margins_m;
    let config = json!({
        "scene": args.bed.scene_path().display().to_string(), "plan": args.plan.display().to_string(),
        "trials": 1, "seed": args.bed.seed, "force_n": s.force_n, "speed_scale": s.speed_scale,
        "min_coverage_pct": args.run.min_coverage, "faults": cfg.faults, "plan_margins_m": m,
        "sponge_n_m": bed.wiper_tool().stiffness, "control_hz": 1.0 / exec::DT,
    });
    write_run(
        &out_dir,
        &bed,
        config,
        &[report],
        &[result],
        &args.run,
        s.force_n,
        wall,
    )
}

#[cfg(test)]
mod tests {
    //! `plan` then `execute` against `eval-wipe`, and the refusals.
    use clap::Parser;
    use serde_json::Value;
    use std::path::{Path, PathBuf};

    #[derive(Parser)]
    enum Cli {
        Plan(crate::plan::Args),
        Execute(super::Args),
        EvalWipe(crate::eval_wipe::Args),
    }

    fn run(argv: &[&str]) -> anyhow::Result<()> {
        let mut v = vec!["xtask"];
        v.extend_from_slice(argv);
        match Cli::try_parse_from(v).expect("valid arguments") {
            Cli::Plan(a) => crate::plan::run(a),
            Cli::Execute(a) => super::run(a),
            Cli::EvalWipe(a) => crate::eval_wipe::run(a),
        }
    }

    fn dir(name: &str) -> PathBuf {
        let d = crate::repo_root().join("target/test-execute").join(name);
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("test folder");
        d
    }

    fn s(p: &Path) -> &str {
        p.to_str().expect("utf-8 path")
    }

    /// The document without its wall-clock figures.
    fn sim_only(v: &Value) -> Value {
        match v {
            Value::Object(m) => Value::Object(
                m.iter()
                    .filter(|(k, _)| {
                        !matches!(
                            k.as_str(),
                            "plan_s" | "exec_wall_s" | "wall_s" | "plan_s_mean"
                        )
                    })
                    .map(|(k, v)| (k.clone(), sim_only(v)))
                    .collect(),
            ),
            Value::Array(a) => Value::Array(a.iter().map(sim_only).collect()),
            other => other.clone(),
        }
    }

    fn results(d: &Path) -> Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("results.json")).expect("results"))
            .expect("JSON")
    }

    #[test]
    fn a_plan_file_executes_as_eval_wipe_executes_its_own_plan() {
        let d = dir("same");
        let plan = d.join("plan.json");
        run(&["plan", "--seed", "3", "--out", s(&plan)]).expect("planned");
        let (a, b) = (d.join("exec"), d.join("eval"));
        run(&[
            "execute",
            s(&plan),
            "--seed",
            "3",
            "--no-record",
            "--out",
            s(&a),
        ])
        .expect("executes");
        run(&[
            "eval-wipe",
            "--trials",
            "1",
            "--seed",
            "3",
            "--no-record",
            "--out",
            s(&b),
        ])
        .expect("evaluates");
        let (x, y) = (results(&a), results(&b));
        assert_eq!(x["complete"], true);
        assert_eq!(sim_only(&x["trials"]), sim_only(&y["trials"]));
        assert_eq!(sim_only(&x["summary"]), sim_only(&y["summary"]));
        assert!(a.join("trial0_powder.svg").exists());
    }

    #[test]
    fn broken_plan_files_and_unplannable_jobs_fail_before_anything_is_written() {
        let d = dir("broken");
        let plan = d.join("plan.json");
        run(&["plan", "--seed", "1", "--out", s(&plan)]).expect("planned");
        let text = std::fs::read_to_string(&plan).expect("plan");
        let cut = d.join("cut.json");
        std::fs::write(&cut, &text[..text.len() / 3]).expect("write");
        let out = d.join("out");
        let e = run(&["execute", s(&cut), "--seed", "1", "--out", s(&out)]).unwrap_err();
        assert!(format!("{e:#}").contains("does not parse at line"), "{e:#}");
        // the plan of another seed: other obstacles
        let e = run(&["execute", s(&plan), "--seed", "2", "--out", s(&out)]).unwrap_err();
        assert!(
            format!("{e:#}").contains("does not fit the test bed"),
            "{e:#}"
        );
        assert!(!out.join("results.json").exists());
        // a block wider than the open hand every way, on strip 0: no plan, the cause typed
        let det = d.join("slab.json");
        std::fs::write(
            &det,
            r#"{"obstacles": [{"name": "block", "size": [0.12, 0.12, 0.1], "mass": 1.0, "xy": [-0.1, 0.0], "yaw": 0.0}]}"#,
        )
        .expect("write");
        let e = run(&["plan", "--obstacles", s(&det), "--out", s(&plan)]).unwrap_err();
        assert!(format!("{e:#}").contains("block"), "{e:#}");
        assert!(!plan.exists(), "an earlier plan left behind");
        let cause: Value = serde_json::from_str(
            &std::fs::read_to_string(d.join("plan.failure.json")).expect("the cause"),
        )
        .expect("JSON");
        assert_eq!(cause["kind"], "ungraspable", "{cause}");
        assert_eq!(cause["obstacle"], "block");
        assert_eq!(cause["strip"], 0);
    }
}
