//! Sweeps the IK restart heuristic on the Panda (fingers locked):
//! `cargo run --release -p kin-urdf --example ik_tune`. Prints success, median and mean
//! time, and iteration percentiles over 1000 seeded reachable targets per setting.

use kin_urdf::{IkConfig, IkSolver, RobotModel};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::time::Instant;
use tamp_core::{InverseKinematics, Kinematics};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/robots/panda/panda.urdf");
    let arm = RobotModel::from_urdf_file(path)?
        .with_locked_joints(&[("panda_finger_joint1", 0.04), ("panda_finger_joint2", 0.04)])?;
    let tcp = arm.link_id("panda_hand_tcp")?;
    let mut rng = Pcg64::seed_from_u64(3);
    let targets: Vec<_> = (0..1000)
        .map(|_| {
            let q: Vec<f64> = arm
                .joint_limits()
                .iter()
                .map(|l| rng.random_range(l.lower..l.upper))
                .collect();
            arm.link_pose(&q, tcp)
        })
        .collect::<Result<_, _>>()?;
    for (stall_iterations, stall_distance) in [
        (u32::MAX, 0.0),
        (6, 0.1),
        (8, 0.05),
        (10, 0.05),
        (12, 0.05),
        (16, 0.01),
    ] {
        let mut cfg = IkConfig::default();
        cfg.stall_iterations = stall_iterations;
        cfg.stall_distance = stall_distance;
        let ik = IkSolver::new(arm.clone(), "panda_hand_tcp", cfg)?;
        let mut rng = Pcg64::seed_from_u64(7);
        let mut times = Vec::new();
        let mut its = Vec::new();
        let mut ok = 0;
        for t in &targets {
            let t0 = Instant::now();
            let r = ik.solve(t, None, &mut rng);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            match r {
                Ok(s) => {
                    ok += 1;
                    its.push(s.iterations)
                }
                Err(_) => its.push(u32::MAX),
            }
        }
        times.sort_by(f64::total_cmp);
        its.sort();
        let mean: f64 = times.iter().sum::<f64>() / times.len() as f64;
        println!(
            "stall {stall_iterations:>10} it / {stall_distance:4} m: ok {ok:4}/1000, median {:6.1} us, mean {mean:6.1} us, p90 {:7.1} us, iterations p50 {} p90 {}",
            times[500], times[900], its[500], its[900]
        );
    }
    Ok(())
}
