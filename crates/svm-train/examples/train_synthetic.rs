//! svm-train on its own: the whole training recipe of `cargo xtask train-svm` on
//! synthetic reachability data (no robot needed): compare two feature encodings by
//! cross-validation, search C and gamma on a coarse-to-fine grid, train the C-SVC by
//! SMO, measure held-out accuracy, and raise the decision threshold so that at most
//! 1 % of the infeasible training samples are called feasible.
//!
//! `cargo run --release -p svm-train --example train_synthetic -- [N_TRAIN] [SEED]`
//! (defaults 2000 and 1; a debug build works too, about 10x slower).

use feasibility_svm::{Encoding, Scaler};
use std::time::Instant;
use svm_train::{
    Confusion, Dataset, GridSearch, SvcParams, cross_validate, synthetic,
    threshold_for_false_feasible_rate, train,
};

/// Encoded and standardised rows of `data` with their scaler (`scaler`, or one fitted
/// on `data`).
fn encode(
    data: &Dataset,
    enc: Encoding,
    scaler: Option<&Scaler>,
) -> svm_train::Result<(Vec<f64>, Scaler)> {
    let mut x = data.encode(enc);
    let scaler = match scaler {
        Some(s) => s.clone(),
        None => Scaler::fit(&x, enc.dim())?,
    };
    x.chunks_mut(enc.dim()).for_each(|r| scaler.apply(r));
    Ok((x, scaler))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args().nth(1).map_or(Ok(2000), |s| s.parse())?;
    let seed: u64 = std::env::args().nth(2).map_or(Ok(1), |s| s.parse())?;
    let train_set = synthetic::reach_shell(n, seed);
    let test_set = synthetic::reach_shell(2000, seed + 1000);
    println!(
        "synthetic reach shell: {} training samples ({} feasible), {} test samples, set hash {}",
        train_set.len(),
        train_set.n_feasible(),
        test_set.len(),
        train_set.hash()
    );
    let base = SvcParams::new(1.0, 1.0).check()?;

    // 1. Encodings compared by 3-fold cross-validation at one (C, gamma).
    let mut best_enc = (Encoding::Raw, 0.0);
    for enc in [Encoding::Raw, Encoding::SinCos, Encoding::Cartesian] {
        let (x, _) = encode(&train_set, enc, None)?;
        let acc = cross_validate(
            &x,
            enc.dim(),
            &train_set.labels,
            &base.with_c_gamma(16.0, 0.5)?,
            3,
            seed,
        )?;
        println!(
            "  encoding {:10} 3-fold CV accuracy {:.1} %",
            enc.name(),
            100.0 * acc
        );
        if acc > best_enc.1 {
            best_enc = (enc, acc);
        }
    }
    let enc = best_enc.0;

    // 2. Coarse grid over log2 C and log2 gamma, then one refinement round.
    let (x, scaler) = encode(&train_set, enc, None)?;
    let grid = GridSearch {
        log2_c: vec![0.0, 3.0, 6.0, 9.0],
        log2_gamma: vec![-4.0, -2.0, 0.0, 2.0],
        folds: 3,
        refine_rounds: 1,
        refine_step: 1.0,
        seed,
    };
    let t0 = Instant::now();
    let found = grid.run(&x, enc.dim(), &train_set.labels, &base)?;
    println!(
        "  grid: {} points in {:.2} s, best C = {}, gamma = {}, CV accuracy {:.1} %",
        found.evaluated.len(),
        t0.elapsed().as_secs_f64(),
        found.best.c(),
        found.best.gamma(),
        100.0 * found.best.cv_accuracy
    );

    // 3. The final model on the whole training set.
    let params = base.with_c_gamma(found.best.c(), found.best.gamma())?;
    let t0 = Instant::now();
    let model = train(&x, enc.dim(), &train_set.labels, &params)?;
    println!(
        "  SMO: {} support vectors, {} iterations, objective {:.3}, {:.3} s",
        model.n_sv(),
        model.iterations(),
        model.objective(),
        t0.elapsed().as_secs_f64()
    );

    // 4. Held-out accuracy at threshold 0, then at the 1 % false-feasible threshold.
    let (xt, _) = encode(&test_set, enc, Some(&scaler))?;
    let d_test: Vec<f64> = xt.chunks(enc.dim()).map(|r| model.decision(r)).collect();
    let d_train: Vec<f64> = x.chunks(enc.dim()).map(|r| model.decision(r)).collect();
    let t = threshold_for_false_feasible_rate(&d_train, &train_set.labels, 0.01);
    for (name, threshold) in [("0", 0.0), ("1 % false feasible", t)] {
        let predicted: Vec<bool> = d_test.iter().map(|d| *d > threshold).collect();
        let c = Confusion::from_labels(&test_set.labels, &predicted);
        let a = c.accuracies();
        println!(
            "  test at threshold {name} ({threshold:.3}): accuracy {:.1} %, feasible {:.1} %, infeasible {:.1} %, false feasible {}",
            100.0 * a.all_acc,
            100.0 * a.feasible_acc,
            100.0 * a.infeasible_acc,
            c.false_feasible
        );
    }

    // 5. The same model as feasibility-svm's reference SVM: identical decisions.
    let svm = model.to_rbf_svm()?;
    let worst = xt
        .chunks(enc.dim())
        .zip(&d_test)
        .map(|(r, d)| (svm.decision(r) - d).abs())
        .fold(0.0, f64::max);
    println!("  as feasibility_svm::RbfSvm: largest decision difference {worst:.1e}");
    Ok(())
}
