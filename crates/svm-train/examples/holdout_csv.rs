//! Hyperparameters for the size actually trained, on a held-out slice: trains on a
//! prefix of the first `N - HOLDOUT` rows of a CSV (for each size, C and gamma of
//! the lists) and prints the held-out accuracy on the last `HOLDOUT` rows, of the
//! plain model and, with `EDIT_FACTOR > 0`, of the edited one (retrained at
//! gamma x EDIT_FACTOR on the samples the plain model gets right). A learning curve
//! when several sizes are given. Points run two at a time (SMO is single-threaded).
//!
//! `cargo run --release -p svm-train --example holdout_csv -- TRAIN.csv ENCODING AZIMUTH_WEIGHT HOLDOUT "sizes" "log2 C" "log2 gamma" EDIT_FACTOR`
//! e.g. `... indy7-train.csv cartesian 1 20000 "130000" "9.5" "-6.5 -5.5 -4.5" 2`.
//!
//! Inputs standardised on the training rows, the azimuth columns weighted by
//! AZIMUTH_WEIGHT.

use feasibility_svm::{Encoding, Scaler};
use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;
use svm_train::{Confusion, Dataset, SvcModel, SvcParams, correctly_classified, train};

fn list(s: &str) -> Result<Vec<f64>, std::num::ParseFloatError> {
    s.split_whitespace().map(str::parse).collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() != 8 {
        return Err("usage: holdout_csv TRAIN.csv ENCODING AZIMUTH_WEIGHT HOLDOUT \"sizes\" \"log2 C\" \"log2 gamma\" EDIT_FACTOR".into());
    }
    let data = Dataset::read_csv_file(Path::new(&a[0]))?;
    let enc = Encoding::from_name(&a[1]).ok_or("unknown encoding")?;
    let w: f64 = a[2].parse()?;
    let holdout: usize = a[3].parse()?;
    let sizes: Vec<usize> = list(&a[4])?.into_iter().map(|s| s as usize).collect();
    let log2_c = list(&a[5])?;
    let log2_gamma = list(&a[6])?;
    let edit: f64 = a[7].parse()?;
    let n = data.len();
    if holdout >= n {
        return Err("HOLDOUT must be smaller than the data set".into());
    }
    let n_fit = n - holdout;
    let d = enc.dim();
    let mut weights = vec![1.0; d];
    for &k in enc.azimuth_columns() {
        weights[k] = w;
    }
    let mut x = data.encode(enc);
    let scaler = Scaler::fit(&x[..n_fit * d], d)?.weighted(&weights)?;
    x.chunks_mut(d).for_each(|r| scaler.apply(r));
    let (xf, xv) = x.split_at(n_fit * d);
    let (yf, yv) = data.labels.split_at(n_fit);
    let held_out = |m: &SvcModel| {
        let pred: Vec<bool> = xv.chunks(d).map(|r| m.predict(r)).collect();
        Confusion::from_labels(yv, &pred).accuracies()
    };
    let mut points = Vec::new();
    for &s in &sizes {
        for &c in &log2_c {
            for &g in &log2_gamma {
                points.push((s.min(n_fit), c, g));
            }
        }
    }
    let t_all = Instant::now();
    let lines: Vec<Result<String, String>> = points
        .par_iter()
        .with_max_len(1)
        .map(|&(s, lc, lg)| {
            let t0 = Instant::now();
            let p = SvcParams::new(lc.exp2(), lg.exp2())
                .cache_mb(300.0)
                .check()
                .map_err(|e| e.to_string())?;
            let (x, y) = (&xf[..s * d], &yf[..s]);
            let m = train(x, d, y, &p).map_err(|e| e.to_string())?;
            let a1 = held_out(&m);
            let mut line = format!(
                "n {s:6} log2 C {lc:5.2} log2 gamma {lg:5.2}: plain {:.4} (feasible {:.4}) {} SVs {:.0} s",
                a1.all_acc,
                a1.feasible_acc,
                m.n_sv(),
                t0.elapsed().as_secs_f64()
            );
            if edit > 0.0 {
                let t1 = Instant::now();
                let kept = correctly_classified(&m, x, d, y).map_err(|e| e.to_string())?;
                let xe: Vec<f64> = kept
                    .iter()
                    .flat_map(|&i| x[i * d..(i + 1) * d].iter().copied())
                    .collect();
                let ye: Vec<bool> = kept.iter().map(|&i| y[i]).collect();
                let p2 = SvcParams::new(lc.exp2(), lg.exp2() * edit)
                    .cache_mb(300.0)
                    .check()
                    .map_err(|e| e.to_string())?;
                let m2 = train(&xe, d, &ye, &p2).map_err(|e| e.to_string())?;
                let a2 = held_out(&m2);
                line += &format!(
                    " | edited x{edit}: {:.4} (feasible {:.4}) {} SVs {:.0} s",
                    a2.all_acc,
                    a2.feasible_acc,
                    m2.n_sv(),
                    t1.elapsed().as_secs_f64()
                );
            }
            println!("{line}");
            Ok(line)
        })
        .collect();
    for l in lines {
        l?;
    }
    println!(
        "{} points, {holdout} held out, {:.0} s",
        points.len(),
        t_all.elapsed().as_secs_f64()
    );
    Ok(())
}
