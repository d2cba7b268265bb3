//! Trains one C-SVC on a CSV dataset with fixed C and gamma and prints a JSON line
//! (training time, support vectors, objective, training accuracy), for the speed
//! comparison with libsvm (`scripts/compare_libsvm.py`).
//!
//! `cargo run --release -p svm-train --example train_csv -- FILE.csv C GAMMA [ENCODING] [EPS] [CACHE_MB]`
//!
//! Inputs: the columns of ENCODING (default sin_cos) computed from the raw columns,
//! standardised (mean, population standard deviation), as the script does.
//! `synthetic N SEED OUT.csv` instead writes a synthetic dataset.

use feasibility_svm::{Encoding, Scaler};
use std::path::Path;
use std::time::Instant;
use svm_train::{Confusion, Dataset, SvcParams, synthetic, train};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("synthetic") {
        let n: usize = args.get(1).ok_or("N")?.parse()?;
        let seed: u64 = args.get(2).ok_or("SEED")?.parse()?;
        let out = args.get(3).ok_or("OUT.csv")?;
        synthetic::reach_shell(n, seed).write_csv_file(Path::new(out), Some(Encoding::SinCos))?;
        return Ok(());
    }
    let path = args
        .first()
        .ok_or("usage: train_csv FILE.csv C GAMMA [ENCODING] [EPS] [CACHE_MB]")?;
    let c: f64 = args.get(1).ok_or("C")?.parse()?;
    let gamma: f64 = args.get(2).ok_or("GAMMA")?.parse()?;
    let enc = match args.get(3) {
        Some(name) => Encoding::from_name(name).ok_or("unknown encoding")?,
        None => Encoding::SinCos,
    };
    let eps: f64 = args.get(4).map_or(Ok(1e-3), |s| s.parse())?;
    let cache_mb: f64 = args.get(5).map_or(Ok(200.0), |s| s.parse())?;
    let data = Dataset::read_csv_file(Path::new(path))?;
    let d = enc.dim();
    let mut x = data.encode(enc);
    let scaler = Scaler::fit(&x, d)?;
    x.chunks_mut(d).for_each(|r| scaler.apply(r));
    let params = SvcParams::new(c, gamma)
        .eps(eps)
        .cache_mb(cache_mb)
        .check()?;
    let t0 = Instant::now();
    let m = train(&x, d, &data.labels, &params)?;
    let train_s = t0.elapsed().as_secs_f64();
    let pred: Vec<bool> = x.chunks(d).map(|r| m.predict(r)).collect();
    let acc = Confusion::from_labels(&data.labels, &pred).accuracies();
    println!(
        "{{\"train_s\": {train_s}, \"n_sv\": {}, \"objective\": {}, \"rho\": {}, \"iterations\": {}, \"train_acc\": {}}}",
        m.n_sv(),
        m.objective(),
        m.rho(),
        m.iterations(),
        acc.all_acc
    );
    Ok(())
}
