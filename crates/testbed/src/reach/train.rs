//! Model selection, training and the figures of Table 1.

use super::data::{LabelledPose, labels_file, read_labels};
use super::options::{Spin, TrainOptions};
use anyhow::{Context, Result};
use feasibility_svm::{
    Accuracies, AnswerPath, Encoding, EncodingScore, FEATURE_VERSION, FeatureMap, Kernel,
    MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelFile, ReachPredictor, Scaler, TrainingInfo,
};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;
use svm_train::{
    Confusion, Dataset, GridPoint, GridSearch, HoldoutPoint, HoldoutResult, HoldoutSearch,
    SvcParams, pick_best, train, train_edited,
};

// ---------------------------------------------------------------------------
// Training and reporting

/// One row of Table 1.
#[derive(Debug, Clone, Serialize)]
pub struct TableRow {
    /// Robot name.
    pub robot: String,
    /// Feasible-class accuracy on the test set.
    pub feasible_acc: f64,
    /// Infeasible-class accuracy on the test set.
    pub infeasible_acc: f64,
    /// Overall accuracy on the test set.
    pub all_acc: f64,
    /// Training samples.
    pub n_train: usize,
    /// Test samples.
    pub n_test: usize,
    /// Support vectors.
    pub n_sv: usize,
    /// Training time of the final model (s).
    pub train_s: f64,
    /// Median prediction time per pose (ns), pose to label, fast path.
    pub predict_ns_median: f64,
    /// Mean prediction time per pose (ns), reference-path answers included.
    pub predict_ns_mean: f64,
    /// Test poses whose answer came from the f64 reference path (the fast path's
    /// error bound straddled the threshold).
    pub reference_fallbacks: usize,
    /// With `--spin free`: the accuracy on the same poses' fixed-spin labels, where
    /// a label file of that definition holds them all.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixed_spin_acc: Option<Accuracies>,
}

/// With `--spin free`: the predictor's accuracy on the fixed-spin labels of
/// `poses` (indices `first..`), read from that definition's label file `kind` when
/// it holds every one of them (the same sampler stream draws the same poses), and
/// printed; `None` otherwise.
pub fn fixed_spin_accuracy(
    robot: &str,
    p: &ReachPredictor,
    data_dir: &Path,
    kind: &str,
    args: &TrainOptions,
    first: u64,
    poses: &[LabelledPose],
) -> Result<Option<Accuracies>> {
    if args.spin == Spin::Fixed {
        return Ok(None);
    }
    let fixed_args = TrainOptions {
        spin: Spin::Fixed,
        ..args.clone()
    };
    let path = labels_file(data_dir, robot, kind, &fixed_args);
    let fixed = read_labels(&path)?;
    let mut old = Vec::with_capacity(poses.len());
    for (i, lp) in (first..).zip(poses) {
        match fixed.get(&i) {
            Some(f) if (f.pose.translation.vector - lp.pose.translation.vector).norm() < 1e-9 => {
                old.push(*f)
            }
            _ => return Ok(None),
        }
    }
    let acc = evaluate(p, &old).acc;
    eprintln!(
        "{robot}: on the fixed-spin labels of the same {} poses (`{}`, {} labels differ): all {:.2} %, feasible {:.2} %, infeasible {:.2} %",
        old.len(),
        path.display(),
        old.iter()
            .zip(poses)
            .filter(|(a, b)| a.feasible != b.feasible)
            .count(),
        100.0 * acc.all_acc,
        100.0 * acc.feasible_acc,
        100.0 * acc.infeasible_acc
    );
    Ok(Some(acc))
}

/// Table 1 as written to `table1.json`.
#[derive(Debug, Serialize)]
pub struct Table<'a> {
    /// One row per robot.
    pub robots: &'a [TableRow],
}

/// Encoding comparison and grid search on a subsample, then the weight of the best
/// encoding's azimuth columns on the same subsample, fine grid on (a prefix of) the
/// whole set, final training on all of it. Returns the model file (without test
/// figures) and the training time.
pub fn train_model(
    robot: &str,
    map: &FeatureMap,
    train_set: &Dataset,
    args: &TrainOptions,
) -> Result<(ModelFile, f64)> {
    let base = SvcParams::new(1.0, 1.0).cache_mb(200.0).check()?;
    let n_sub = args.cv_subsample.min(train_set.len());
    let sub = train_set.subset(&(0..n_sub).collect::<Vec<_>>());
    let coarse = GridSearch {
        log2_c: [1.0, 3.0, 5.0, 7.0, 9.0, 11.0]
            .into_iter()
            .filter(|&c| c <= args.max_log2_c)
            .collect(),
        log2_gamma: vec![-6.0, -4.0, -2.0, 0.0, 2.0],
        folds: args.folds,
        refine_rounds: 1,
        refine_step: 1.0,
        seed: args.seed,
    };
    // Scaled (and azimuth-weighted) design matrix of a data set.
    let design = |set: &Dataset, enc: Encoding, w: f64| -> Result<(Vec<f64>, Scaler)> {
        let mut x = set.encode(enc);
        let mut weights = vec![1.0; enc.dim()];
        for &k in enc.azimuth_columns() {
            weights[k] = w;
        }
        let scaler = Scaler::fit(&x, enc.dim())?.weighted(&weights)?;
        x.chunks_mut(enc.dim()).for_each(|r| scaler.apply(r));
        Ok((x, scaler))
    };
    let search = |enc: Encoding, w: f64| -> Result<(Encoding, f64, GridPoint)> {
        let t0 = Instant::now();
        let (x, _) = design(&sub, enc, w)?;
        let r = coarse.run(&x, enc.dim(), &sub.labels, &base)?;
        eprintln!(
            "{robot}: encoding {:<16} azimuth weight {w:<4} cv accuracy {:.4} at C = 2^{}, gamma = 2^{} ({} points, {:.1} s)",
            enc.name(),
            r.best.cv_accuracy,
            r.best.log2_c,
            r.best.log2_gamma,
            r.evaluated.len(),
            t0.elapsed().as_secs_f64()
        );
        Ok((enc, w, r.best))
    };
    let mut scores = Vec::new();
    for &enc in &args.encodings {
        scores.push(search(enc, 1.0)?);
    }
    let pick = |scores: &[(Encoding, f64, GridPoint)]| {
        scores
            .iter()
            .copied()
            .reduce(|a, b| {
                if b.2.cv_accuracy > a.2.cv_accuracy {
                    b
                } else {
                    a
                }
            })
            .context("no encoding")
    };
    // Azimuth weights for the best unweighted encoding that has azimuth columns.
    let with_azimuth: Vec<(Encoding, f64, GridPoint)> = scores
        .iter()
        .copied()
        .filter(|s| !s.0.azimuth_columns().is_empty())
        .collect();
    if let Ok((enc, _, _)) = pick(&with_azimuth) {
        for &w in &args.azimuth_weights {
            if w != 1.0 {
                scores.push(search(enc, w)?);
            }
        }
    }
    // The best few of the coarse stage each get a fine grid on the larger sample
    // (a small sample favours wide kernels and can misorder close candidates).
    let mut ranked = scores.clone();
    ranked.sort_by(|a, b| b.2.cv_accuracy.total_cmp(&a.2.cv_accuracy));
    let n_fine = args.fine_subsample.min(train_set.len());
    let mut fine_all: Vec<(Encoding, f64, GridPoint)> = Vec::new();
    for &(enc, weight, best) in ranked.iter().take(args.fine_candidates.max(1)) {
        let (x, _) = design(train_set, enc, weight)?;
        let t0 = Instant::now();
        let fine = GridSearch {
            log2_c: vec![best.log2_c],
            log2_gamma: vec![best.log2_gamma],
            folds: args.folds,
            refine_rounds: 1,
            refine_step: 0.5,
            seed: args.seed,
        }
        .run(
            &x[..n_fine * enc.dim()],
            enc.dim(),
            &train_set.labels[..n_fine],
            &base,
        )?;
        eprintln!(
            "{robot}: fine grid for {} (azimuth weight {weight}) on {n_fine} samples: cv accuracy {:.4} at C = 2^{}, gamma = 2^{} ({:.1} s)",
            enc.name(),
            fine.best.cv_accuracy,
            fine.best.log2_c,
            fine.best.log2_gamma,
            t0.elapsed().as_secs_f64()
        );
        fine_all.push((enc, weight, fine.best));
    }
    let best_fine = pick(&fine_all)?;
    // Held out: every fine candidate (encoding and weight) with its offsets, scored
    // at (nearly) the final size; the best within the SV budget across all of them.
    let (enc, weight, log2_c, log2_gamma, holdout_note) = if args.holdout > 0 {
        let mut all: Vec<(Encoding, f64, HoldoutPoint)> = Vec::new();
        for &(enc, w, fine) in &fine_all {
            let (x, _) = design(train_set, enc, w)?;
            let r = holdout_stage(robot, enc, w, &x, &train_set.labels, &fine, &base, args)?;
            all.extend(r.evaluated.into_iter().map(|p| (enc, w, p)));
        }
        let points: Vec<HoldoutPoint> = all.iter().map(|a| a.2.clone()).collect();
        let (enc, w, best) = all
            .get(pick_best(&points, args.max_sv))
            .cloned()
            .context("no held-out candidate")?;
        eprintln!(
            "{robot}: held-out pick {} (azimuth weight {w}), C = 2^{}, gamma = 2^{}: accuracy {:.4}, {} SVs",
            enc.name(),
            best.log2_c,
            best.log2_gamma,
            best.accuracy.all_acc,
            best.n_sv
        );
        let scores: Vec<String> = all
            .iter()
            .map(|(e, w, p)| {
                format!(
                    "{} w{w} 2^{}/2^{}: {:.4} ({} SVs)",
                    e.name(),
                    p.log2_c,
                    p.log2_gamma,
                    p.accuracy.all_acc,
                    p.n_sv
                )
            })
            .collect();
        let n_fit = holdout_fit_size(train_set.len(), args)?;
        let note = format!(
            "; encoding, C and gamma chosen on the last {} training poses held out (each \
             candidate trained on the first {n_fit}{}, at most {} SVs; encoding weight C/gamma: \
             accuracy): {}; the pick retrained on all",
            args.holdout,
            if args.edit { ", edited" } else { "" },
            args.max_sv,
            scores.join(", ")
        );
        (enc, w, best.log2_c, best.log2_gamma, note)
    } else {
        let (enc, w, f) = best_fine;
        (enc, w, f.log2_c, f.log2_gamma, String::new())
    };
    let fine = best_fine.2;
    let (x, scaler) = design(train_set, enc, weight)?;
    let params = base.with_c_gamma(log2_c.exp2(), log2_gamma.exp2())?;
    let t0 = Instant::now();
    let (model, edit_note) = if args.edit {
        let second = base.with_c_gamma(params.c(), params.gamma() * args.edit_gamma_factor)?;
        let e = train_edited(&x, enc.dim(), &train_set.labels, &params, &second)?;
        let note = format!(
            "; edited: the first model ({} SVs) misclassified {} of {} training samples, \
             the final model was trained on the rest at gamma x {}",
            e.first.n_sv(),
            train_set.len() - e.kept.len(),
            train_set.len(),
            args.edit_gamma_factor
        );
        eprintln!(
            "{robot}: edited: {} SVs -> {} SVs ({} samples dropped)",
            e.first.n_sv(),
            e.model.n_sv(),
            train_set.len() - e.kept.len()
        );
        (e.model, note)
    } else {
        (
            train(&x, enc.dim(), &train_set.labels, &params)?,
            String::new(),
        )
    };
    let train_s = t0.elapsed().as_secs_f64();
    let predicted: Vec<bool> = x.chunks(enc.dim()).map(|r| model.predict(r)).collect();
    let train_acc = Confusion::from_labels(&train_set.labels, &predicted).accuracies();
    let svm = model.to_rbf_svm()?;
    let file = ModelFile {
        format: MODEL_FORMAT.into(),
        format_version: MODEL_FORMAT_VERSION,
        robot: robot.into(),
        feature_version: FEATURE_VERSION,
        encoding: enc,
        feature_map: map.spec().clone(),
        scaler,
        kernel: Kernel::Rbf { gamma: svm.gamma() },
        support_vectors: svm
            .support_vectors()
            .chunks(enc.dim())
            .map(<[f64]>::to_vec)
            .collect(),
        coefficients: svm.coef().to_vec(),
        bias: svm.bias(),
        threshold: 0.0,
        training: TrainingInfo {
            set_hash: train_set.hash(),
            n_train: train_set.len(),
            c: params.c(),
            class_weights: params.class_weights(),
            cv_accuracy: Some(fine.cv_accuracy),
            train: Some(train_acc),
            test: None,
            encoding_scores: scores
                .iter()
                .map(|(e, w, b)| EncodingScore {
                    encoding: *e,
                    cv_accuracy: b.cv_accuracy,
                    c: b.c(),
                    gamma: b.gamma(),
                    azimuth_weight: *w,
                })
                .collect(),
            train_s: Some(train_s),
            notes: format!(
                "labels: IK ({} collision-free tries, 20 restarts) + RRT-Connect from home, \
                 {} ms timeout, up to {} passes, self-collision only, {}; poses uniform in a ball of 1.1x reach \
                 about the shoulder, uniform orientation; sampler seed {}; \
                 encodings and azimuth weights compared by {}-fold CV on {} samples, \
                 azimuth weight {} (folded into the scaler), fine grid on {} samples for each of the {} best coarse candidates, the best by fine CV kept",
                args.ik_tries(),
                args.plan_timeout_ms,
                args.label_passes,
                match args.spin {
                    Spin::Free =>
                        "feasible at some angle of the last joint (every IK try but the first turns the pose about its axis by a random angle)",
                    Spin::Fixed => "feasible as sampled (the last joint's angle fixed by the pose)",
                },
                args.seed,
                args.folds,
                n_sub,
                weight,
                n_fine,
                args.fine_candidates
            ) + &holdout_note
                + &edit_note,
        },
    };
    Ok((file, train_s))
}

/// Rows the held-out selection trains on: the first `--holdout-fit` (all but the
/// held-out slice when 0 or larger).
pub fn holdout_fit_size(n: usize, args: &TrainOptions) -> Result<usize> {
    let avail = n
        .checked_sub(args.holdout)
        .filter(|&k| k > 0)
        .with_context(|| format!("--holdout {} leaves no training poses of {n}", args.holdout))?;
    Ok(if args.holdout_fit == 0 {
        avail
    } else {
        args.holdout_fit.min(avail)
    })
}

/// The held-out selection (`--holdout`) for one encoding: candidates around its
/// fine grid's pick trained on the first rows of `x` (see [`holdout_fit_size`]),
/// scored on the last `args.holdout` rows.
#[allow(clippy::too_many_arguments)]
pub fn holdout_stage(
    robot: &str,
    enc: Encoding,
    weight: f64,
    x: &[f64],
    labels: &[bool],
    fine: &GridPoint,
    base: &svm_train::SvcValidParams,
    args: &TrainOptions,
) -> Result<HoldoutResult> {
    let dim = enc.dim();
    let n_fit = holdout_fit_size(labels.len(), args)?;
    let n_val = labels.len() - args.holdout;
    let mut candidates = Vec::new();
    for &dc in &args.holdout_log2_c {
        for &dg in &args.holdout_log2_gamma {
            let g0 = if args.holdout_gamma_absolute {
                0.0
            } else {
                fine.log2_gamma
            };
            candidates.push((fine.log2_c + dc, g0 + dg));
        }
    }
    let search = HoldoutSearch {
        candidates,
        edit_gamma_factor: args.edit.then_some(args.edit_gamma_factor),
        max_sv: args.max_sv,
    };
    let t0 = Instant::now();
    let r = search.run(
        &x[..n_fit * dim],
        &labels[..n_fit],
        &x[n_val * dim..],
        &labels[n_val..],
        dim,
        base,
    )?;
    for p in &r.evaluated {
        eprintln!(
            "{robot}: held out {} ({} w{weight}, trained on {n_fit}): C = 2^{}, gamma = 2^{}: accuracy {:.4} (feasible {:.4}), {} SVs",
            args.holdout,
            enc.name(),
            p.log2_c,
            p.log2_gamma,
            p.accuracy.all_acc,
            p.accuracy.feasible_acc,
            p.n_sv
        );
    }
    eprintln!(
        "{robot}: held-out search for {} took {:.1} s",
        enc.name(),
        t0.elapsed().as_secs_f64()
    );
    Ok(r)
}

/// What [`evaluate`] measures.
pub struct Evaluation {
    /// Accuracy on all, feasible and infeasible test poses.
    pub acc: Accuracies,
    /// Median and mean time per prediction (pose to label), ns.
    pub ns_median: f64,
    /// Mean time per prediction, ns.
    pub ns_mean: f64,
    /// Labels on which the predictor's answer differs from the f64 reference path.
    pub disagree: usize,
    /// Answers the fast path left to the reference path (its error bound straddled
    /// the threshold).
    pub fallbacks: usize,
}

/// Accuracies of a predictor on a labelled set, its time per prediction (pose to
/// label), how often it differs from the f64 reference and how often the
/// reference path answered.
pub fn evaluate(p: &ReachPredictor, poses: &[LabelledPose]) -> Evaluation {
    let mut times = Vec::with_capacity(poses.len());
    let mut predicted = Vec::with_capacity(poses.len());
    let (mut disagree, mut fallbacks) = (0, 0);
    for lp in poses {
        let t0 = Instant::now();
        let (pred, path) = p.predict_certified(std::hint::black_box(&lp.pose));
        times.push(t0.elapsed().as_nanos() as f64);
        predicted.push(pred.feasible);
        fallbacks += usize::from(path == AnswerPath::Reference);
        if (p.decision_reference(&lp.pose) > p.threshold()) != pred.feasible {
            disagree += 1;
        }
    }
    let ns_mean = times.iter().sum::<f64>() / times.len().max(1) as f64;
    times.sort_by(f64::total_cmp);
    let ns_median = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
    let truth: Vec<bool> = poses.iter().map(|l| l.feasible).collect();
    Evaluation {
        acc: Confusion::from_labels(&truth, &predicted).accuracies(),
        ns_median,
        ns_mean,
        disagree,
        fallbacks,
    }
}
