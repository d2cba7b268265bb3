//! `cargo xtask eval-wipe`: the paper's wiping experiment (Fig. 7, Fig. 8, Table 3),
//! planned and executed in simulation. Each trial places 2 A + 1 B obstacles at random
//! on the powdered region, plans the whole clear-and-wipe job (tamp-core on the test
//! bed), executes it in wipe-sim ([`exec`]) and measures the powder left once the
//! obstacles are lifted off.

pub mod args;

use anyhow::{Context, Result, bail};
use args::{BedArgs, PlanArgs, RunArgs, trial_config};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use serde_json::json;
use std::path::Path;
use std::time::Instant;
use testbed::bed::Testbed;
use testbed::exec::{self, ExecResult};
use testbed::trial::{Phase, Summary, TrialReport, run_trial};
use testbed::{figures, record};

/// Options of `eval-wipe`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Number of trials.
    #[arg(long, default_value_t = 10)]
    pub trials: usize,
    /// The test bed.
    #[command(flatten)]
    pub bed: BedArgs,
    /// The planning.
    #[command(flatten)]
    pub plan: PlanArgs,
    /// The execution.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs the command.
pub fn run(mut args: Args) -> Result<()> {
    let wall = Instant::now();
    if args.run.faults {
        if args.plan.pose_error_mm == 0.0 {
            args.plan.pose_error_mm = 5.0;
        }
        if args.plan.yaw_error_deg == 0.0 {
            args.plan.yaw_error_deg = 3.0;
        }
    }
    if args.trials == 0 {
        bail!("--trials must be at least 1");
    }
    args.plan.validate()?;
    args.run.resolve()?;
    let bed = args.bed.load()?;
    args.bed.require_models(&bed)?;
    let out_dir = args.run.out_dir("eval-wipe");
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    clear_previous_run(&out_dir)?;
    // each finished trial is appended here as it ends: a killed run keeps them
    let jsonl_path = out_dir.join("trials.jsonl");
    let mut jsonl = std::fs::File::create(&jsonl_path)
        .with_context(|| format!("creating {}", jsonl_path.display()))?;
    let cfg = trial_config(&bed, Some(&args.plan), Some(&args.run));
    let bars = MultiProgress::new();
    let style =
        |t: &str| ProgressStyle::with_template(t).unwrap_or_else(|_| ProgressStyle::default_bar());
    let trials_bar = bars.add(
        ProgressBar::new(args.trials as u64)
            .with_style(style("trials {bar:30} {pos}/{len} [{elapsed}] {msg}")),
    );
    let phase_bar =
        bars.add(ProgressBar::new(1).with_style(style("  {msg:20} {bar:30} {pos}/{len}")));
    let strip = bed.strip_planner();
    let mut trials: Vec<TrialReport> = Vec::new();
    let mut results: Vec<Option<ExecResult>> = Vec::new();
    for trial in 0..args.trials {
        trials_bar.set_message(format!("trial {trial}"));
        let on_phase = |p: Phase| match p {
            Phase::Planning => {
                phase_bar.set_message("planning");
                phase_bar.set_length(1);
                phase_bar.set_position(0);
            }
            Phase::PlannedWithoutMargins => {
                let _ = say(
                    &bars,
                    format!("trial {trial}: planned without the margins (none found with them)"),
                );
            }
            Phase::Executing { step, of } => {
                phase_bar.set_message("executing");
                phase_bar.set_length(of as u64);
                phase_bar.set_position(step as u64);
            }
        };
        let (report, result) = run_trial(&bed, &strip, &cfg, args.bed.seed, trial, &on_phase)?;
        match (&report.executed, &result) {
            (Some(e), Some(r)) => say(
                &bars,
                format!(
                    "trial {trial}: coverage {:.2} %, removal {:.2} %, {} strips, {} moves, {} collision ticks, plan {:.2} s, sim {:.1} s in {:.1} s",
                    e.coverage_pct,
                    e.removal_pct,
                    r.strips.len(),
                    r.moves.len(),
                    r.collision_ticks,
                    report.plan_s,
                    r.sim_s,
                    e.exec_wall_s
                ),
            )?,
            _ => say(
                &bars,
                format!(
                    "trial {trial}: {}: {}",
                    report.status.as_str(),
                    report.error.as_deref().unwrap_or("")
                ),
            )?,
        }
        {
            use std::io::Write as _;
            writeln!(jsonl, "{}", serde_json::to_string(&report)?)
                .and_then(|()| jsonl.flush())
                .with_context(|| format!("writing {}", jsonl_path.display()))?;
        }
        trials.push(report);
        results.push(result);
        trials_bar.inc(1);
    }
    trials_bar.finish_and_clear();
    phase_bar.finish_and_clear();
    let config = json!({
        "scene": args.bed.scene_path().display().to_string(), "trials": args.trials, "seed": args.bed.seed,
        "force_n": args.plan.force, "speed_scale": args.plan.speed_scale, "plan_timeout_s": args.plan.plan_timeout,
        "min_coverage_pct": args.run.min_coverage, "faults": cfg.faults,
        "plan_margins_m": [cfg.margins.x, cfg.margins.y, cfg.margins.z],
        "sponge_n_m": bed.wiper_tool().stiffness, "control_hz": 1.0 / exec::DT,
    });
    write_run(
        &out_dir,
        &bed,
        config,
        &trials,
        &results,
        &args.run,
        args.plan.force,
        wall,
    )
}

/// Writes a run's table, figures, recording and `results.json` into `out_dir`; fails,
/// naming the trials, unless every trial is complete (planned, executed,
/// collision-free, at least `run.min_coverage` of the region pressed).
#[allow(clippy::too_many_arguments)]
pub(crate) fn write_run(
    out_dir: &Path,
    bed: &Testbed,
    config: serde_json::Value,
    trials: &[TrialReport],
    results: &[Option<ExecResult>],
    run: &RunArgs,
    force: f64,
    wall: Instant,
) -> Result<()> {
    let summary = Summary::of(trials, wall.elapsed().as_secs_f64());
    let shortfalls: Vec<(usize, Vec<String>)> = trials
        .iter()
        .map(|t| (t.trial, t.shortfalls(run.min_coverage)))
        .filter(|(_, s)| !s.is_empty())
        .collect();
    let failed = shortfalls.len();
    print_table(trials, &summary, trials.len() - failed);
    let doc = json!({
        "complete": failed == 0,
        "config": config,
        "trials": trials,
        "summary": summary,
    });
    // figures and the recording
    let mut written = Vec::new();
    let all: Vec<&exec::StripLog> = results
        .iter()
        .flatten()
        .flat_map(|r| r.strips.iter())
        .collect();
    if !all.is_empty() {
        let p = out_dir.join("fig7_force.svg");
        figures::force(
            &p,
            &format!(
                "Normal force of every strip ({} strips, {} trials; cf. paper Fig. 7)",
                all.len(),
                results.iter().flatten().count()
            ),
            &all,
            force,
        )?;
        written.push(p);
    }
    for (k, r) in results.iter().enumerate() {
        let Some(r) = r else { continue };
        let k = trials.get(k).map_or(k, |t| t.trial);
        let p = out_dir.join(format!("trial{k}_force.svg"));
        let strips: Vec<_> = r.strips.iter().collect();
        figures::force(
            &p,
            &format!("Trial {k}: normal force per strip"),
            &strips,
            force,
        )?;
        written.push(p);
        let p = out_dir.join(format!("trial{k}_powder.svg"));
        figures::powder(
            &p,
            &format!("Trial {k}: powder before and after, obstacle moves (cf. paper Fig. 8)"),
            bed,
            r,
        )?;
        written.push(p);
    }
    if !run.no_record {
        let p = out_dir.join("run.mcap");
        let tmp = out_dir.join("run.mcap.partial");
        let table_dz = run.table_error_mm * 1e-3;
        let n = record::write(&tmp, bed, results, table_dz)?;
        std::fs::rename(&tmp, &p).with_context(|| format!("writing {}", p.display()))?;
        outln!("recorded {n} messages");
        written.push(p);
    }
    for p in &written {
        outln!("wrote {}", p.display());
    }
    let path = out_dir.join("results.json");
    let tmp = out_dir.join("results.json.partial");
    std::fs::write(&tmp, serde_json::to_string_pretty(&doc)?)
        .with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
    outln!("wrote {}", path.display());
    if failed > 0 {
        let lines: Vec<String> = shortfalls
            .iter()
            .map(|(t, s)| format!("trial {t}: {}", s.join("; ")))
            .collect();
        bail!(
            "{failed} of {} trials did not complete (see {}):\n{}",
            trials.len(),
            path.display(),
            lines.join("\n")
        );
    }
    Ok(())
}

/// Removes what an earlier run wrote into `dir` (results, trial lines, figures, the
/// recording, and their partial files), so that none of it passes for this run's.
/// Files of other names are left alone.
pub(crate) fn clear_previous_run(dir: &std::path::Path) -> Result<()> {
    let ours = |name: &str| {
        let name = name.strip_suffix(".partial").unwrap_or(name);
        matches!(
            name,
            "results.json" | "trials.jsonl" | "run.mcap" | "fig7_force.svg"
        ) || name.strip_prefix("trial").is_some_and(|rest| {
            let digits = rest.trim_start_matches(|c: char| c.is_ascii_digit());
            digits.len() < rest.len() && matches!(digits, "_force.svg" | "_powder.svg")
        })
    };
    for entry in std::fs::read_dir(dir).with_context(|| format!("reading {}", dir.display()))? {
        let entry = entry?;
        if entry.file_type()?.is_file() && entry.file_name().to_str().is_some_and(ours) {
            std::fs::remove_file(entry.path())
                .with_context(|| format!("removing {}", entry.path().display()))?;
        }
    }
    Ok(())
}

/// A line above the progress bars, or on stderr when they are hidden (no terminal).
pub(crate) fn say(bars: &MultiProgress, line: String) -> Result<()> {
    if bars.is_hidden() {
        eprintln!("{line}");
    } else {
        bars.println(line)?;
    }
    Ok(())
}

fn print_table(trials: &[TrialReport], s: &Summary, complete: usize) {
    outln!();
    outln!(
        "{:>5} {:>9} {:>9} {:>7} {:>7} {:>6} {:>5} {:>7} {:>7} {:>7} {:>5}",
        "trial",
        "coverage",
        "removal",
        "plan s",
        "exec s",
        "strips",
        "moves",
        "F min",
        "F max",
        "F rms",
        "coll"
    );
    for t in trials {
        let Some(e) = &t.executed else {
            let status = t.status.as_str();
            outln!("{:>5} {status}", t.trial);
            continue;
        };
        outln!(
            "{:>5} {:>8.2}% {:>8.2}% {:>7.2} {:>7.1} {:>6} {:>5} {:>7.2} {:>7.2} {:>7.3} {:>5}",
            t.trial,
            e.coverage_pct,
            e.removal_pct,
            t.plan_s,
            e.exec_sim_s,
            e.strips,
            e.obstacle_moves,
            e.force_min_n,
            e.force_max_n,
            e.force_rms_error_n,
            e.collisions
        );
    }
    outln!();
    outln!(
        "Table 3 (paper, camera-measured powder removal over 10 trials: 91.5 / 97.4 / 100 % min / mean / max)"
    );
    outln!("{:>22} {:>8} {:>8} {:>8}", "", "min", "mean", "max");
    outln!(
        "{:>22} {:>7.2}% {:>7.2}% {:>7.2}%",
        "coverage",
        s.coverage_pct_min,
        s.coverage_pct_mean,
        s.coverage_pct_max
    );
    outln!(
        "{:>22} {:>7.2}% {:>7.2}% {:>7.2}%",
        "removal (Preston)",
        s.removal_pct_min,
        s.removal_pct_mean,
        s.removal_pct_max
    );
    if s.trials_ok > 0 {
        outln!(
            "force after the ramp: {:.2} .. {:.2} N (RMS error {:.3} N); lowest in contact {:.2} N",
            s.force_min_n,
            s.force_max_n,
            s.force_rms_error_n,
            s.force_min_contact_n,
        );
    }
    outln!(
        "collisions {}; planning {:.2} s mean; wall {:.1} s; {} of {} trials executed, {complete} complete",
        s.collisions,
        s.plan_s_mean,
        s.wall_s,
        s.trials_ok,
        s.trials
    );
}

#[cfg(test)]
mod tests {
    //! The evaluation end to end on the bundled test bed (one trial each, a few seconds),
    //! and its answers to bad input.
    use super::*;
    use clap::Parser;
    use serde_json::Value;
    use std::path::PathBuf;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: Args,
    }

    fn args(extra: &[&str], out: &std::path::Path) -> Args {
        let mut v = vec!["eval-wipe", "--out", out.to_str().expect("utf-8 path")];
        v.extend_from_slice(extra);
        Cli::try_parse_from(v).expect("valid arguments").args
    }

    fn out_dir(name: &str) -> PathBuf {
        let d = crate::repo_root().join("target/test-eval-wipe").join(name);
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn results(dir: &std::path::Path) -> Value {
        let text = std::fs::read_to_string(dir.join("results.json")).expect("results.json");
        serde_json::from_str(&text).expect("results.json is JSON")
    }

    #[test]
    fn one_trial_clears_and_wipes_the_region_without_collision_and_records_it() {
        let dir = out_dir("nominal");
        run(args(&["--trials", "1", "--seed", "3"], &dir)).expect("the trial runs");
        let doc = results(&dir);
        assert_eq!(doc["complete"], true);
        let s = &doc["summary"];
        for key in [
            "coverage_pct_min",
            "coverage_pct_mean",
            "coverage_pct_max",
            "removal_pct_min",
            "removal_pct_mean",
            "removal_pct_max",
            "force_min_n",
            "force_rms_error_n",
            "collisions",
            "plan_s_mean",
            "wall_s",
        ] {
            assert!(s.get(key).is_some(), "summary lacks {key}");
        }
        let t = &doc["trials"][0];
        assert_eq!(t["status"], "ok");
        assert!(t["coverage_pct"].as_f64().unwrap() >= 99.5, "{t}");
        let removal = t["removal_pct"].as_f64().unwrap();
        assert!(removal > 90.0 && removal < 100.0, "{removal}");
        assert_eq!(t["collisions"], 0, "{}", t["collision_details"]);
        assert_eq!(t["strips"], 3);
        assert!(t["obstacle_moves"].as_u64().unwrap() >= 1);
        // the force after the ramp within +/- 1 N of 10 N, contact never lost
        let (lo, hi) = (
            t["force_min_n"].as_f64().unwrap(),
            t["force_max_n"].as_f64().unwrap(),
        );
        assert!(lo > 9.0 && hi < 11.0, "{lo} .. {hi}");
        assert!(t["force_min_contact_n"].as_f64().unwrap() > 0.0);
        // every place came to rest where the plan put it
        for m in t["moves"].as_array().unwrap() {
            let (a, b) = (&m["to"], &m["planned"]);
            let d = (a[0].as_f64().unwrap() - b[0].as_f64().unwrap())
                .hypot(a[1].as_f64().unwrap() - b[1].as_f64().unwrap());
            assert!(d < 0.003, "placed {d} m from the plan");
        }
        // figures
        for f in ["fig7_force.svg", "trial0_force.svg", "trial0_powder.svg"] {
            let text = std::fs::read_to_string(dir.join(f)).expect(f);
            assert!(text.contains("<svg") && text.contains("</svg>"), "{f}");
        }
        // the recording reads back: every topic, Foxglove schema names, times in order
        let bytes = std::fs::read(dir.join("run.mcap")).expect("run.mcap");
        let mut topics = std::collections::BTreeMap::<String, (String, usize)>::new();
        let mut last_tf = 0u64;
        for m in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
            let m = m.expect("a message");
            let schema = m
                .channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default();
            let e = topics.entry(m.channel.topic.clone()).or_insert((schema, 0));
            e.1 += 1;
            if m.channel.topic == "/tf" {
                assert!(m.log_time >= last_tf);
                last_tf = m.log_time;
                let v: Value = serde_json::from_slice(&m.data).expect("JSON");
                // 2 arms' links and 3 obstacles
                assert!(v["transforms"].as_array().unwrap().len() > 20);
            }
        }
        assert_eq!(topics["/tf"].0, "foxglove.FrameTransforms");
        assert_eq!(topics["/scene"].0, "foxglove.SceneUpdate");
        assert_eq!(topics["/obstacles"].0, "foxglove.SceneUpdate");
        assert_eq!(topics["/powder"].0, "foxglove.Grid");
        let sim = t["exec_sim_s"].as_f64().unwrap();
        // 50 Hz snapshots of the whole trial
        let n_tf = topics["/tf"].1 as f64;
        assert!(
            (n_tf - 50.0 * sim).abs() < 0.02 * 50.0 * sim + 5.0,
            "{n_tf} for {sim} s"
        );
        assert_eq!(topics["/force"].1, topics["/tf"].1);
        assert!(topics["/powder"].1 >= 2);
    }

    #[test]
    fn a_lower_surface_and_a_biased_sensor_are_absorbed_by_the_guarded_touch_down() {
        let dir = out_dir("faults");
        run(args(
            &[
                "--trials",
                "1",
                "--seed",
                "1",
                "--table-error-mm",
                "-10",
                "--ft-bias",
                "0.5",
                "--mass-error",
                "0.1",
                "--no-record",
            ],
            &dir,
        ))
        .expect("the trial runs");
        let t = &results(&dir)["trials"][0];
        assert_eq!(t["status"], "ok", "{t}");
        assert_eq!(t["collisions"], 0, "{}", t["collision_details"]);
        assert!(t["coverage_pct"].as_f64().unwrap() >= 99.0);
        for s in t["strip_details"].as_array().unwrap() {
            // touch-down found the surface 1 cm below where the plan had it
            let off = s["touchdown_offset_m"].as_f64().unwrap();
            assert!((off + 0.010).abs() < 0.001, "{off}");
            // the tare took the 0.5 N bias out: the true force sits on 10 N
            assert!(s["force_rms_error_n"].as_f64().unwrap() < 0.1, "{s}");
        }
        assert!(!dir.join("run.mcap").exists());
    }

    #[test]
    fn bad_input_is_a_clear_error_and_leaves_no_results() {
        let root = crate::repo_root();
        let dir = out_dir("bad");
        std::fs::create_dir_all(&dir).unwrap();
        let text = std::fs::read_to_string(root.join("assets/scenes/testbed.toml")).unwrap();
        // a broken scene: the region bigger than the surface it lies on
        let broken = dir.join("broken.toml");
        std::fs::write(
            &broken,
            text.replace("size = [0.30, 0.50]", "size = [0.30, 2.50]"),
        )
        .unwrap();
        let err = run(args(
            &["--scene", broken.to_str().unwrap(), "--trials", "1"],
            &dir,
        ))
        .unwrap_err();
        let msg = format!("{err:#}");
        assert!(
            msg.contains("broken.toml") && msg.contains("region"),
            "{msg}"
        );
        // no reachability models
        let empty = dir.join("no-models");
        std::fs::create_dir_all(&empty).unwrap();
        let err = run(args(
            &["--models", empty.to_str().unwrap(), "--trials", "1"],
            &dir,
        ))
        .unwrap_err();
        assert!(format!("{err:#}").contains("train-svm"), "{err:#}");
        // nonsense options
        assert!(run(args(&["--trials", "0"], &dir)).is_err());
        assert!(run(args(&["--force=-3"], &dir)).is_err());
        assert!(run(args(&["--speed-scale", "1.5"], &dir)).is_err());
        assert!(run(args(&["--table-error-mm", "50"], &dir)).is_err());
        assert!(run(args(&["--min-coverage", "101"], &dir)).is_err());
        assert!(run(args(&["--force", "1e9"], &dir)).is_err());
        assert!(run(args(&["--speed-scale", "1e-6"], &dir)).is_err());
        assert!(!dir.join("results.json").exists());
    }

    #[test]
    fn a_trial_that_wipes_short_is_no_success() {
        // 1 N is below the 2 N a cell needs to count as pressed: the trial plans,
        // executes and collides with nothing, yet wipes nothing
        let dir = out_dir("short");
        // an earlier run's files in the folder, and one of the user's
        std::fs::create_dir_all(&dir).expect("out dir");
        for stale in [
            "trial5_powder.svg",
            "run.mcap",
            "results.json.partial",
            "notes.txt",
        ] {
            std::fs::write(dir.join(stale), "stale").expect("stale file");
        }
        let err = run(args(
            &[
                "--trials",
                "1",
                "--seed",
                "3",
                "--force",
                "1",
                "--no-record",
            ],
            &dir,
        ))
        .expect_err("a run that presses nothing fails");
        let m = format!("{err:#}");
        assert!(
            m.contains("trial 0: coverage") && m.contains("below the 99 %"),
            "{m}"
        );
        let doc = results(&dir);
        assert_eq!(doc["complete"], false);
        assert_eq!(doc["config"]["min_coverage_pct"], 99.0);
        // the trial's line as it ended; nothing of the earlier run left, the user's file kept
        let lines = std::fs::read_to_string(dir.join("trials.jsonl")).expect("trials.jsonl");
        let lines: Vec<Value> = lines
            .lines()
            .map(|l| serde_json::from_str(l).expect("a JSON line"))
            .collect();
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0]["trial"], 0);
        assert_eq!(lines[0]["coverage_pct"], doc["trials"][0]["coverage_pct"]);
        for stale in ["trial5_powder.svg", "run.mcap", "results.json.partial"] {
            assert!(!dir.join(stale).exists(), "{stale} left behind");
        }
        assert!(dir.join("notes.txt").exists());
    }
}
