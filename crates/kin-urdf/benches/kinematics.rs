//! Criterion benches on the Panda (tests/fixtures/robots/panda/panda.urdf, a copy of assets/robots/panda): FK of all links,
//! the TCP Jacobian, RNEA, CRBA, forward dynamics, and IK (fingers locked, 7 dof).
//!
//! `cargo bench -p kin-urdf`. Before the criterion groups the IK per-solve median over
//! 2000 seeded random reachable targets is printed (criterion's figure for IK is a mean
//! over a cycle of targets, which the slow tail of restarts pulls up).

use criterion::{Criterion, criterion_group, criterion_main};
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;
use tamp_core::{Dynamics, InverseKinematics, Kinematics, Pose};

fn panda() -> RobotModel {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/robots/panda/panda.urdf");
    RobotModel::from_urdf_file(&path).expect("the Panda fixture loads")
}

fn random_q(m: &RobotModel, rng: &mut Pcg64) -> Vec<f64> {
    m.joint_limits()
        .iter()
        .map(|l| rng.random_range(l.lower..l.upper))
        .collect()
}

fn print_ik_median(ik: &IkSolver, arm: &RobotModel, tcp: usize) {
    let mut rng = Pcg64::seed_from_u64(99);
    let mut times = Vec::new();
    let mut iters = Vec::new();
    let mut fails = 0;
    for _ in 0..2000 {
        let q = random_q(arm, &mut rng);
        let target = arm.link_pose(&q, tcp).expect("fk");
        let t0 = Instant::now();
        let r = ik.solve(&target, None, &mut rng);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        match r {
            Ok(s) => iters.push(s.iterations),
            Err(_) => fails += 1,
        }
    }
    times.sort_by(f64::total_cmp);
    iters.sort();
    println!(
        "ik_panda_per_solve: median {:.2} us, p90 {:.2} us, p99 {:.2} us, median iterations {}, failures {fails}/2000",
        times[1000],
        times[1800],
        times[1980],
        iters.get(iters.len() / 2).copied().unwrap_or(0)
    );
}

fn benches(c: &mut Criterion) {
    let m = panda();
    let n = m.dof();
    let tcp = m.link_id("panda_hand_tcp").expect("tcp");
    let mut rng = Pcg64::seed_from_u64(1);
    let qs: Vec<Vec<f64>> = (0..64).map(|_| random_q(&m, &mut rng)).collect();
    let qd: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let qdd: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut poses = vec![Pose::identity(); m.num_links()];
    let mut jac = Matrix6xX::zeros(n);
    let mut mm = DMatrix::zeros(n, n);
    let mut tau = DVector::zeros(n);
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % 64;
        k
    };
    c.bench_function("panda9/fk_all_links", |b| {
        b.iter(|| m.link_poses(black_box(&qs[next()]), &mut poses))
    });
    c.bench_function("panda9/jacobian_tcp", |b| {
        b.iter(|| m.jacobian(black_box(&qs[next()]), tcp, &mut jac))
    });
    c.bench_function("panda9/rnea", |b| {
        b.iter(|| m.inverse_dynamics(black_box(&qs[next()]), &qd, &qdd, &mut tau))
    });
    c.bench_function("panda9/gravity", |b| {
        b.iter(|| m.gravity(black_box(&qs[next()]), &mut tau))
    });
    c.bench_function("panda9/mass_matrix", |b| {
        b.iter(|| m.mass_matrix(black_box(&qs[next()]), &mut mm))
    });
    c.bench_function("panda9/forward_dynamics", |b| {
        b.iter(|| m.forward_dynamics(black_box(&qs[next()]), &qd, &qdd, &mut tau))
    });

    let arm = m
        .with_locked_joints(&[("panda_finger_joint1", 0.04), ("panda_finger_joint2", 0.04)])
        .expect("lock");
    let q7: Vec<Vec<f64>> = qs.iter().map(|q| q[..7].to_vec()).collect();
    let mut jac7 = Matrix6xX::zeros(7);
    let mut mm7 = DMatrix::zeros(7, 7);
    let mut tau7 = DVector::zeros(7);
    let qd7 = &qd[..7];
    let qdd7 = &qdd[..7];
    c.bench_function("panda7/fk_all_links", |b| {
        b.iter(|| arm.link_poses(black_box(&q7[next()]), &mut poses))
    });
    c.bench_function("panda7/jacobian_tcp", |b| {
        b.iter(|| arm.jacobian(black_box(&q7[next()]), tcp, &mut jac7))
    });
    c.bench_function("panda7/rnea", |b| {
        b.iter(|| arm.inverse_dynamics(black_box(&q7[next()]), qd7, qdd7, &mut tau7))
    });
    c.bench_function("panda7/mass_matrix", |b| {
        b.iter(|| arm.mass_matrix(black_box(&q7[next()]), &mut mm7))
    });

    let ik = IkSolver::new(arm.clone(), "panda_hand_tcp", IkConfig::default()).expect("ik");
    print_ik_median(&ik, &arm, tcp);
    let targets: Vec<Pose> = q7
        .iter()
        .map(|q| arm.link_pose(q, tcp).expect("fk"))
        .collect();
    let mut irng = Pcg64::seed_from_u64(5);
    c.bench_function("panda7/ik_solve_mean_over_targets", |b| {
        b.iter(|| ik.solve(black_box(&targets[next()]), None, &mut irng))
    });
}

criterion_group! {
    name = kinematics;
    config = Criterion::default()
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(kinematics);
