//! RRT-Connect on the DiscWorld wall problem, the Rust side of
//! `bench/ompl_disc_wall.py` (same world, query, range and resolution):
//! `cargo run --release -p motion-rrt --example disc_wall -- [RUNS]`.

use motion_rrt::{RrtConnect, RrtConnectConfig};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::time::Instant;
use tamp_core::planning::BoxSampler;
use tamp_core::testing::DiscWorld;
use tamp_core::{MotionPlanner, Problem, Termination};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: u64 = std::env::args().nth(1).map_or(Ok(2000), |s| s.parse())?;
    let world = DiscWorld::wall();
    let cfg = RrtConnectConfig {
        range: 0.5,
        ..Default::default()
    };
    let mut planner = RrtConnect::new(BoxSampler::new(world.limits()), cfg)?;
    let problem = Problem::new(vec![-0.5, 0.0], vec![0.5, 0.0]);
    let mut times = Vec::new();
    let mut checks = Vec::new();
    for seed in 1..=runs {
        let mut rng = Pcg64::seed_from_u64(seed);
        let before = world.checks();
        let t0 = Instant::now();
        let sol = planner.solve(&problem, &world, &Termination::never(), &mut rng)?;
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        checks.push((world.checks() - before) as f64);
        assert!(sol.path.len() >= 3);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    println!(
        "motion-rrt RrtConnect disc_wall: {runs}/{runs} solved, median {:.1} us, median checks {:.0}",
        median(&mut times),
        median(&mut checks)
    );
    Ok(())
}
