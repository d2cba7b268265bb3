//! Reachability data and models for [`feasibility_svm`]: samples tool poses in and
//! beyond an arm's workspace, labels them by planning from home (IK, then a
//! collision-free RRT-Connect with a short timeout, as the paper's labeller), trains
//! the per-robot RBF-SVMs ([`svm_train`]) and reports Table 1.
//!
//! Labelling is resumable: every finished sample is appended to a label file named by
//! the robot, the seed and the label definition ([`data::labels_file`]); poses depend
//! only on the seed and the sample index, and a rerun labels only what is missing.

mod data;
mod label;
mod options;
mod train;

pub use data::{LabelledPose, label_range, labels_file, read_labels, split_poses, to_dataset};
pub use label::{
    Labeller, LastAxisSpin, PlanningLabeller, RobotSetup, SamplingBall, feature_map_of,
    relabel_check, sample_pose, sample_rng, setup_robot,
};
pub use options::{Spin, TrainOptions};
pub use train::{Evaluation, Table, TableRow, evaluate, fixed_spin_accuracy, train_model};

use crate::Progress;
use anyhow::{Context, Result, bail};
use feasibility_svm::{Encoding, ReachPredictor};
use std::path::{Path, PathBuf};
use std::time::Instant;
use tamp_planner::scene::Scene;

/// Runs a training (or, with `test_only`, a test) of the robots `args.robot` names in
/// the test-bed scene of `root` (the workspace root): labels, trains and writes each
/// model and `table1.json` (or `table1-test-only.json`), and returns Table 1's rows
/// (none with `label_only`).
pub fn run(args: &TrainOptions, root: &Path, progress: &dyn Progress) -> Result<Vec<TableRow>> {
    let robots: Vec<&str> = match args.robot.as_str() {
        "all" => vec!["indy7", "panda"],
        "indy7" => vec!["indy7"],
        "panda" => vec!["panda"],
        other => bail!("unknown robot `{other}` (indy7, panda or all)"),
    };
    if args.models.is_some() && !args.test_only {
        bail!("--models names the models a --test-only run tests; a training writes into --out");
    }
    let (out, models) = output_folders(args, root);
    let data_dir = args
        .data_dir
        .clone()
        .unwrap_or_else(|| root.join("target/train-svm"));
    std::fs::create_dir_all(&out)?;
    std::fs::create_dir_all(&data_dir)?;
    let scene = Scene::from_file(root.join("assets/scenes/testbed.toml"))?;
    let mut rows = Vec::new();
    for name in robots {
        let setup = setup_robot(name, &scene, root, args)?;
        eprintln!(
            "{name}: sampling ball radius {:.3} m about {:?}",
            setup.ball.radius,
            setup.ball.centre.as_slice()
        );
        let model_path = models.join(format!("{name}-reach.json"));
        if args.test_only {
            let text = std::fs::read_to_string(&model_path)
                .with_context(|| format!("reading `{}`", model_path.display()))?;
            let predictor = ReachPredictor::from_json(&text)?;
            // A stream of its own: fresh poses, not the training ones.
            let stream = args.seed ^ 0x7e57_0000_0000_0000;
            let t0 = Instant::now();
            let poses = label_range(
                name,
                &setup.ball,
                &setup.labeller,
                stream,
                0..args.samples as u64,
                &labels_file(&data_dir, name, "labels-test", args),
                progress,
            )?;
            eprintln!(
                "{name}: {} poses labelled in {:.1} s",
                poses.len(),
                t0.elapsed().as_secs_f64()
            );
            let ev = evaluate(&predictor, &poses);
            eprintln!(
                "{name}: answers differ from the f64 reference on {} of {} labels; the reference path answered {}",
                ev.disagree,
                poses.len(),
                ev.fallbacks
            );
            let fixed_spin_acc =
                fixed_spin_accuracy(name, &predictor, &data_dir, "labels-test", args, 0, &poses)?;
            let acc = &ev.acc;
            rows.push(TableRow {
                robot: name.into(),
                feasible_acc: acc.feasible_acc,
                infeasible_acc: acc.infeasible_acc,
                all_acc: acc.all_acc,
                n_train: predictor.model().training.n_train,
                n_test: poses.len(),
                n_sv: predictor.n_sv(),
                train_s: predictor.model().training.train_s.unwrap_or(f64::NAN),
                predict_ns_median: ev.ns_median,
                predict_ns_mean: ev.ns_mean,
                reference_fallbacks: ev.fallbacks,
                fixed_spin_acc,
            });
            continue;
        }
        let total = (args.samples + args.test + args.extra_samples) as u64;
        let t0 = Instant::now();
        let poses = label_range(
            name,
            &setup.ball,
            &setup.labeller,
            args.seed,
            0..total,
            &labels_file(&data_dir, name, "labels", args),
            progress,
        )?;
        eprintln!(
            "{name}: {} poses labelled ({:.1} % feasible) in {:.1} s (resumed samples included)",
            poses.len(),
            100.0 * poses.iter().filter(|p| p.feasible).count() as f64 / poses.len().max(1) as f64,
            t0.elapsed().as_secs_f64()
        );
        let (train_poses, test_poses) = split_poses(&poses, args.samples, args.test);
        let (train_poses, test_poses) = (train_poses.as_slice(), test_poses);
        if args.relabel_check > 0 {
            relabel_check(
                name,
                &setup.labeller,
                &setup.map,
                test_poses,
                args.relabel_check,
                args.seed,
            );
        }
        let train_set = to_dataset(&setup.map, train_poses)?;
        let test_set = to_dataset(&setup.map, test_poses)?;
        let csv_encoding = Some(Encoding::AxisVector);
        train_set.write_csv_file(&data_dir.join(format!("{name}-train.csv")), csv_encoding)?;
        test_set.write_csv_file(&data_dir.join(format!("{name}-test.csv")), csv_encoding)?;
        if args.label_only {
            continue;
        }
        let (mut file, train_s) = train_model(name, &setup.map, &train_set, args)?;
        let predictor = ReachPredictor::from_model(file.clone())?;
        let ev = evaluate(&predictor, test_poses);
        eprintln!(
            "{name}: answers differ from the f64 reference on {} of {} test labels; the reference path answered {}",
            ev.disagree,
            test_poses.len(),
            ev.fallbacks
        );
        let fixed_spin_acc = fixed_spin_accuracy(
            name,
            &predictor,
            &data_dir,
            "labels",
            args,
            args.samples as u64,
            test_poses,
        )?;
        let acc = &ev.acc;
        file.training.test = Some(acc.clone());
        std::fs::write(&model_path, file.to_json()?)?;
        eprintln!("{name}: wrote {}", model_path.display());
        rows.push(TableRow {
            robot: name.into(),
            feasible_acc: acc.feasible_acc,
            infeasible_acc: acc.infeasible_acc,
            all_acc: acc.all_acc,
            n_train: train_set.len(),
            n_test: test_set.len(),
            n_sv: predictor.n_sv(),
            train_s,
            predict_ns_median: ev.ns_median,
            predict_ns_mean: ev.ns_mean,
            reference_fallbacks: ev.fallbacks,
            fixed_spin_acc,
        });
    }
    if args.label_only {
        return Ok(rows);
    }
    let table_path = out.join(if args.test_only {
        "table1-test-only.json"
    } else {
        "table1.json"
    });
    std::fs::write(
        &table_path,
        serde_json::to_string_pretty(&Table { robots: &rows })?,
    )?;
    eprintln!("wrote {}", table_path.display());
    if let Some(json) = &args.json {
        if let Some(dir) = json.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        std::fs::write(
            json,
            serde_json::to_string_pretty(&Table { robots: &rows })?,
        )
        .with_context(|| format!("writing `{}`", json.display()))?;
        eprintln!("wrote {}", json.display());
    }
    Ok(rows)
}

/// Where a run writes (the table, and the models when it trains) and where its models
/// are: a training writes its models into `--out` (default `assets/models`); a test
/// reads them from `--models` (default `assets/models`) and writes only its table, into
/// `--out` (default `target/train-svm/test-only`).
fn output_folders(args: &TrainOptions, root: &Path) -> (PathBuf, PathBuf) {
    let committed = root.join("assets/models");
    if args.test_only {
        let out = args
            .out
            .clone()
            .unwrap_or_else(|| root.join("target/train-svm/test-only"));
        (out, args.models.clone().unwrap_or(committed))
    } else {
        let out = args.out.clone().unwrap_or(committed);
        (out.clone(), out)
    }
}

#[cfg(test)]
mod tests;
