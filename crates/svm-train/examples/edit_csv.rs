//! Editing on a held-out slice: trains a C-SVC on one CSV, drops the training
//! samples it misclassifies, trains again at gamma x 1 and x 2, and prints support
//! vectors, the sum of |coefficients| and the accuracies of each model on a second
//! CSV. This is how `cargo xtask train-svm --edit-gamma-factor` was chosen: on the
//! first 140k of the 150k Panda training poses against the last 10k (never the test
//! set).
//!
//! `cargo run --release -p svm-train --example edit_csv -- TRAIN.csv VALID.csv C GAMMA AZIMUTH_WEIGHT`
//!
//! Inputs: the `axis_vector` columns computed from the raw columns, standardised on
//! the training file, the azimuth columns weighted by AZIMUTH_WEIGHT.

use feasibility_svm::{Encoding, Scaler};
use std::path::Path;
use std::time::Instant;
use svm_train::{Confusion, Dataset, SvcModel, SvcParams, correctly_classified, train};

fn arg<T: std::str::FromStr>(a: &[String], i: usize, what: &str) -> Result<T, String> {
    a.get(i)
        .ok_or_else(|| format!("missing {what}"))?
        .parse()
        .map_err(|_| format!("{what} is not a number"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() != 5 {
        return Err("usage: edit_csv TRAIN.csv VALID.csv C GAMMA AZIMUTH_WEIGHT".into());
    }
    let tr = Dataset::read_csv_file(Path::new(&a[0]))?;
    let va = Dataset::read_csv_file(Path::new(&a[1]))?;
    let c: f64 = arg(&a, 2, "C")?;
    let gamma: f64 = arg(&a, 3, "GAMMA")?;
    let w: f64 = arg(&a, 4, "AZIMUTH_WEIGHT")?;
    let enc = Encoding::AxisVector;
    let d = enc.dim();
    let mut weights = vec![1.0; d];
    for &k in enc.azimuth_columns() {
        weights[k] = w;
    }
    let mut x = tr.encode(enc);
    let scaler = Scaler::fit(&x, d)?.weighted(&weights)?;
    x.chunks_mut(d).for_each(|r| scaler.apply(r));
    let mut xv = va.encode(enc);
    xv.chunks_mut(d).for_each(|r| scaler.apply(r));
    let report = |name: &str, m: &SvcModel, s: f64| {
        let pred: Vec<bool> = xv.chunks(d).map(|r| m.predict(r)).collect();
        let acc = Confusion::from_labels(&va.labels, &pred).accuracies();
        let l1: f64 = m.coef().iter().map(|v| v.abs()).sum();
        println!(
            "{name}: {s:.1} s, {} SVs, sum |coef| {l1:.0}, held-out accuracy {:.4} (feasible {:.4}, infeasible {:.4})",
            m.n_sv(),
            acc.all_acc,
            acc.feasible_acc,
            acc.infeasible_acc
        );
    };
    let t0 = Instant::now();
    let first = train(&x, d, &tr.labels, &SvcParams::new(c, gamma).check()?)?;
    report("all samples", &first, t0.elapsed().as_secs_f64());
    let kept = correctly_classified(&first, &x, d, &tr.labels)?;
    let xe: Vec<f64> = kept
        .iter()
        .flat_map(|&i| x[i * d..(i + 1) * d].iter().copied())
        .collect();
    let ye: Vec<bool> = kept.iter().map(|&i| tr.labels[i]).collect();
    for factor in [1.0, 2.0] {
        let t0 = Instant::now();
        let m = train(&xe, d, &ye, &SvcParams::new(c, gamma * factor).check()?)?;
        report(
            &format!(
                "edited ({} of {} kept), gamma x {factor}",
                kept.len(),
                tr.len()
            ),
            &m,
            t0.elapsed().as_secs_f64(),
        );
    }
    Ok(())
}
