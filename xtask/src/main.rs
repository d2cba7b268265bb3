//! `cargo xtask`: the project's commands (evaluation, training, benchmarks, model
//! inspection). Each subcommand lives in its own module; this file only wires them.

use anyhow::Result;
use clap::{Parser, Subcommand};

/// `println!` that ends printing, not the run, when stdout is closed (`| head`): the
/// results are files, written whatever becomes of the console.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// `print!` likewise.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

mod acm;
mod bench_collision;
mod bench_mbm;
mod bench_plan;
mod eval_wipe;
mod execute;
mod kin;
mod plan;
mod progress;
mod train_svm;
mod wipe_strip;

/// The clear-and-wipe project's commands.
#[derive(Parser)]
#[command(name = "cargo xtask", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect a robot model: pose, Jacobian and dynamics of one frame as JSON.
    Kin(kin::Args),
    /// Plan MotionBenchMaker problems with RRT-Connect: per-scene solve rate and timings.
    BenchMbm(bench_mbm::Args),
    /// Simulate the Indy7 wiping one strip under NRIC force control; figures as JSON, force plot as SVG.
    WipeStrip(wipe_strip::Args),
    /// Sample a URDF's configurations and write its allowed-collision list (sidecar format).
    Acm(acm::Args),
    /// Time geom-gjk's configuration check and task rules in the test bed; table and JSON.
    BenchCollision(bench_collision::Args),
    /// Label reachability data by planning, train the per-robot SVMs, print Table 1.
    TrainSvm(train_svm::Args),
    /// Plan whole clear-and-wipe jobs with and without feasibility prediction: Table 2.
    BenchPlan(bench_plan::Args),
    /// The ten-trial clear-and-wipe evaluation, planned and executed in simulation: Table 3.
    EvalWipe(eval_wipe::Args),
    /// Plan one clear-and-wipe job and write the timed two-arm plan as a file.
    Plan(plan::Args),
    /// Check a plan file and run it in the simulator: results, figures, recording.
    Execute(execute::Args),
}

/// The repository root, where `assets/` lies.
pub use testbed::repo_root;

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Kin(args) => kin::run(args),
        Command::BenchMbm(args) => bench_mbm::run(args),
        Command::WipeStrip(args) => wipe_strip::run(args),
        Command::Acm(args) => acm::run(args),
        Command::BenchCollision(args) => bench_collision::run(args),
        Command::TrainSvm(args) => train_svm::run(args),
        Command::BenchPlan(args) => bench_plan::run(args),
        Command::EvalWipe(args) => eval_wipe::run(args),
        Command::Plan(args) => plan::run(args),
        Command::Execute(args) => execute::run(args),
    }
}
