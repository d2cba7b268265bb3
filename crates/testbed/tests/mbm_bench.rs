//! The MotionBenchMaker benchmark on a few problems: every checker solves them and the
//! paths pass the fine re-check; bad problem files are errors.

use clap::Parser;
use std::path::PathBuf;
use testbed::NoProgress;
use testbed::mbm::bench::{BenchOptions, bench_file};
use testbed::mbm::panda;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: BenchOptions,
}

/// A MotionBenchMaker file of `../shared/bench/mbm` (beside the checkout), or `None`
/// (said on stderr) where the project's shared files are not there.
fn shared_scene(name: &str) -> Option<PathBuf> {
    let p = testbed::repo_root().join("../shared/bench/mbm").join(name);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("{} is not here: test skipped", p.display());
        None
    }
}

#[test]
fn every_checker_solves_and_passes_the_fine_check() {
    let Some(path) = shared_scene("panda_table_pick.json") else {
        return;
    };
    let (robot, names) = panda(&testbed::repo_root()).expect("panda");
    for checker in ["batch", "clearance", "steps"] {
        let cli = Cli::try_parse_from([
            "bench-mbm",
            path.to_str().expect("path"),
            "--limit",
            "8",
            "--checker",
            checker,
        ])
        .expect("arguments");
        let r = bench_file(&path, &cli.args, &robot, &names, &NoProgress).expect("bench");
        assert!(r.valid >= 3, "{checker}: {} valid", r.valid);
        assert_eq!(r.solved, r.valid, "{checker}: every valid problem solved");
        assert_eq!(r.fine_check_failures, 0, "{checker}: fine check");
        assert!(r.path_len_median > 0.0);
    }
}

#[test]
fn bad_problem_files_are_errors() {
    let (robot, names) = panda(&testbed::repo_root()).expect("panda");
    let dir = std::env::temp_dir().join(format!("bench_mbm_test_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        "{\"joints\": [\"a\"], \"scene\": \"x\", \"problems\": []}",
    )
    .expect("write");
    let cli = Cli::try_parse_from(["bench-mbm", bad.to_str().expect("path")]).expect("args");
    let e =
        bench_file(&bad, &cli.args, &robot, &names, &NoProgress).expect_err("joint names differ");
    assert!(e.to_string().contains("joints"), "{e}");
    std::fs::write(&bad, "not json").expect("write");
    assert!(bench_file(&bad, &cli.args, &robot, &names, &NoProgress).is_err());
    std::fs::remove_dir_all(&dir).ok();
}
