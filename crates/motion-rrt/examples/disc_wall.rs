//! RRT-Connect on the DiscWorld wall problem, the Rust side of
//! `bench/ompl_disc_wall.cpp` (OMPL's RRT-Connect in C++) and `bench/ompl_disc_wall.py`
//! (the same through OMPL's Python bindings): same world, query, range and resolution.
//! `cargo run --release -p motion-rrt --example disc_wall -- [RUNS]`.
//!
//! Two validators of the same world: `DiscWorld` (tamp-core's test double: every step
//! of a segment in order from its start) and `Bisecting`, which visits the steps as
//! OMPL's `DiscreteMotionValidator` does (the end first, then midpoints, coarse to
//! fine), plus the start (the `MotionValidator` contract checks both ends). The second
//! is the like-for-like run against OMPL. A third, `Clearance`, certifies segments by
//! distance (what `geom_gjk::ClearanceChecker` does for arms): the same world and
//! queries with the project's own kind of motion check.

use motion_rrt::{RrtConnect, RrtConnectConfig};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;
use tamp_core::planning::BoxSampler;
use tamp_core::testing::DiscWorld;
use tamp_core::{
    MotionCheck, MotionPlanner, MotionValidator, Problem, StateValidator, Termination,
};

/// The wall of `DiscWorld::wall()`: discs of radius 0.06 at x = 0, y = -1.0 .. 0.8.
struct Bisecting {
    checks: AtomicU64,
}

impl StateValidator for Bisecting {
    fn dof(&self) -> usize {
        2
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.checks.fetch_add(1, Ordering::Relaxed);
        let (x, y) = (q[0], q[1]);
        if !((-1.0..=1.0).contains(&x) && (-1.0..=1.0).contains(&y)) {
            return false;
        }
        (0..19).all(|i| {
            let cy = -1.0 + 0.1 * i as f64;
            x * x + (y - cy) * (y - cy) > 0.06 * 0.06
        })
    }
}

impl MotionValidator for Bisecting {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let invalid = MotionCheck::Invalid { last_valid: 0.0 };
        if a.len() != 2 || b.len() != 2 || !self.is_valid(b) {
            return invalid;
        }
        let d = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let n = ((d / 0.005).ceil() as usize).max(1);
        // interior steps 1 .. n-1 in bit-reversed order of a power of two
        let bits = usize::BITS - n.leading_zeros();
        for k in 0..1usize << bits {
            let i = k.reverse_bits() >> (usize::BITS - bits);
            if i == 0 || i >= n {
                continue;
            }
            let t = i as f64 / n as f64;
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            if !self.is_valid(&q) {
                return invalid;
            }
        }
        if self.is_valid(a) {
            MotionCheck::Valid
        } else {
            invalid
        }
    }
}

/// The same world checked by distance: a segment is certified when the clearances of
/// its two ends add up to more than its length (a point moving `D` along it cannot
/// reach a disc otherwise), else split at its midpoint, coarse to fine, down to the
/// resolution (conservative advancement, as `geom_gjk::ClearanceChecker` does for arms).
struct Clearance {
    checks: AtomicU64,
}

impl Clearance {
    /// Distance from `q` to the nearest disc or wall of the box (negative: invalid).
    fn clearance(&self, q: &[f64]) -> f64 {
        self.checks.fetch_add(1, Ordering::Relaxed);
        let (x, y) = (q[0], q[1]);
        let walls = (1.0 - x.abs()).min(1.0 - y.abs());
        // the discs share a radius: the nearest centre by squared distance, one root
        let d2 = (0..19).fold(f64::INFINITY, |d2: f64, i| {
            let cy = -1.0 + 0.1 * i as f64;
            d2.min(x * x + (y - cy) * (y - cy))
        });
        walls.min(d2.sqrt() - 0.06)
    }
}

impl StateValidator for Clearance {
    fn dof(&self) -> usize {
        2
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.clearance(q) > 0.0
    }
}

impl MotionValidator for Clearance {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let invalid = MotionCheck::Invalid { last_valid: 0.0 };
        let lerp = |t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
        let (db, da) = (self.clearance(b), self.clearance(a));
        if db <= 0.0 || da <= 0.0 {
            return invalid;
        }
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let mut queue = std::collections::VecDeque::from([(0.0, 1.0, da, db)]);
        while let Some((t0, t1, d0, d1)) = queue.pop_front() {
            let piece = len * (t1 - t0);
            // pieces at the resolution need no certificate (the step check's rule)
            if d0 + d1 > piece || piece <= 0.005 {
                continue;
            }
            let tm = 0.5 * (t0 + t1);
            let dm = self.clearance(&lerp(tm));
            if dm <= 0.0 {
                return invalid;
            }
            queue.push_back((t0, tm, d0, dm));
            queue.push_back((tm, t1, dm, d1));
        }
        MotionCheck::Valid
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn run<V: MotionValidator>(
    name: &str,
    runs: u64,
    validator: &V,
    checks: impl Fn() -> u64,
) -> Result<(), Box<dyn std::error::Error>> {
    let cfg = RrtConnectConfig {
        range: 0.5,
        ..Default::default()
    };
    let mut planner = RrtConnect::new(BoxSampler::new(DiscWorld::wall().limits()), cfg)?;
    let problem = Problem::new(vec![-0.5, 0.0], vec![0.5, 0.0]);
    let (mut times, mut counts) = (Vec::new(), Vec::new());
    for seed in 1..=runs {
        let mut rng = Pcg64::seed_from_u64(seed);
        let before = checks();
        let t0 = Instant::now();
        let sol = planner.solve(&problem, validator, &Termination::never(), &mut rng)?;
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        counts.push((checks() - before) as f64);
        assert!(sol.path.len() >= 3);
    }
    println!(
        "motion-rrt RrtConnect disc_wall ({name}): {runs}/{runs} solved, median {:.1} us, median checks {:.0}",
        median(&mut times),
        median(&mut counts)
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: u64 = std::env::args().nth(1).map_or(Ok(2000), |s| s.parse())?;
    let world = DiscWorld::wall();
    run("DiscWorld, steps in order", runs, &world, || world.checks())?;
    let bisecting = Bisecting {
        checks: AtomicU64::new(0),
    };
    run("bisection order, as OMPL", runs, &bisecting, || {
        bisecting.checks.load(Ordering::Relaxed)
    })?;
    let clearance = Clearance {
        checks: AtomicU64::new(0),
    };
    run("clearance-certified segments", runs, &clearance, || {
        clearance.checks.load(Ordering::Relaxed)
    })
}
