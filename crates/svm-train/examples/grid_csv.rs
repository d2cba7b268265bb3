//! Cross-validated accuracy of a grid of (C, gamma) on a CSV dataset, every point
//! printed (a tool for choosing grid ranges).
//!
//! `cargo run --release -p svm-train --example grid_csv -- FILE.csv ENCODING FOLDS "log2 C list" "log2 gamma list" [SEED]`
//! e.g. `... data.csv cartesian 3 "5 7 9" "-5 -4 -3"`.

use feasibility_svm::{Encoding, Scaler};
use std::path::Path;
use std::time::Instant;
use svm_train::{Dataset, GridSearch, SvcParams};

fn list(s: &str) -> Result<Vec<f64>, std::num::ParseFloatError> {
    s.split_whitespace().map(str::parse).collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 5 {
        return Err(
            "usage: grid_csv FILE.csv ENCODING FOLDS \"log2 C\" \"log2 gamma\" [SEED]".into(),
        );
    }
    let data = Dataset::read_csv_file(Path::new(&a[0]))?;
    let enc = Encoding::from_name(&a[1]).ok_or("unknown encoding")?;
    let d = enc.dim();
    let mut x = data.encode(enc);
    let scaler = Scaler::fit(&x, d)?;
    x.chunks_mut(d).for_each(|r| scaler.apply(r));
    let grid = GridSearch {
        log2_c: list(&a[3])?,
        log2_gamma: list(&a[4])?,
        folds: a[2].parse()?,
        refine_rounds: 0,
        refine_step: 1.0,
        seed: a.get(5).map_or(Ok(0), |s| s.parse())?,
    };
    let t0 = Instant::now();
    let r = grid.run(
        &x,
        d,
        &data.labels,
        &SvcParams::new(1.0, 1.0).cache_mb(200.0).check()?,
    )?;
    for p in &r.evaluated {
        println!(
            "log2 C {:5.2}  log2 gamma {:5.2}  cv accuracy {:.4}",
            p.log2_c, p.log2_gamma, p.cv_accuracy
        );
    }
    println!(
        "best: log2 C {} log2 gamma {} cv {:.4} ({:.1} s)",
        r.best.log2_c,
        r.best.log2_gamma,
        r.best.cv_accuracy,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}
