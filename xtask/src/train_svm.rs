//! `cargo xtask train-svm`: labels reachability data by planning, trains the per-robot
//! SVMs and prints Table 1 (the pipeline is `testbed::reach`).

use crate::progress::Bar;
use anyhow::Result;
use testbed::reach::{self, TableRow, TrainOptions};

/// Arguments of `train-svm`.
pub type Args = TrainOptions;

fn print_table(rows: &[TableRow]) {
    outln!(
        "{:<8} {:>9} {:>11} {:>8} {:>8} {:>7} {:>6} {:>9} {:>12} {:>10} {:>9}",
        "robot",
        "feasible",
        "infeasible",
        "all",
        "n_train",
        "n_test",
        "n_sv",
        "train_s",
        "predict_ns",
        "mean_ns",
        "fallback"
    );
    for r in rows {
        outln!(
            "{:<8} {:>8.2}% {:>10.2}% {:>7.2}% {:>8} {:>7} {:>6} {:>9.2} {:>12.0} {:>10.0} {:>9}",
            r.robot,
            100.0 * r.feasible_acc,
            100.0 * r.infeasible_acc,
            100.0 * r.all_acc,
            r.n_train,
            r.n_test,
            r.n_sv,
            r.train_s,
            r.predict_ns_median,
            r.predict_ns_mean,
            r.reference_fallbacks
        );
    }
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let rows = reach::run(&args, &crate::repo_root(), &Bar::labelling())?;
    if !args.label_only {
        print_table(&rows);
    }
    Ok(())
}
