//! Inverse kinematics: success rate on reachable targets, accuracy, limits, failures.

mod common;

use kin_urdf::{IkConfig, IkSolver, RobotModel};
use nalgebra::{Isometry3, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::time::Instant;
use tamp_core::{IkError, InverseKinematics, Kinematics};

/// Solves 1000 targets made by FK of random in-limit configurations.
fn success_rate(name: &str, model: RobotModel, tool: &str) {
    let ik = IkSolver::new(model.clone(), tool, IkConfig::default()).expect("solver");
    let link = model.link_id(tool).expect("tool");
    let mut rng = Pcg64::seed_from_u64(2024);
    let trials = 1000;
    let mut ok = 0;
    let mut times = Vec::with_capacity(trials);
    for _ in 0..trials {
        let q = common::random_q(&model, &mut rng);
        let target = model.link_pose(&q, link).expect("fk");
        let t0 = Instant::now();
        let res = ik.solve(&target, None, &mut rng);
        times.push(t0.elapsed().as_secs_f64());
        if let Ok(sol) = res {
            // Check independently of the solver's own report.
            let reached = model.link_pose(&sol.q, link).expect("fk");
            let pe = (reached.translation.vector - target.translation.vector).norm();
            let oe = reached.rotation.angle_to(&target.rotation);
            assert!(pe <= 1e-4 && oe <= 1e-3, "{name}: {pe} m, {oe} rad");
            assert!((pe - sol.position_error).abs() < 1e-9);
            for (x, l) in sol.q.iter().zip(model.joint_limits()) {
                assert!(l.contains(*x), "{name}: {x} outside {l:?}");
            }
            ok += 1;
        }
    }
    times.sort_by(f64::total_cmp);
    let rate = ok as f64 / trials as f64;
    eprintln!(
        "{name}: {ok}/{trials} solved, median {:.1} us, p95 {:.1} us",
        times[trials / 2] * 1e6,
        times[trials * 95 / 100] * 1e6
    );
    assert!(rate >= 0.995, "{name}: success rate {rate}");
}

#[test]
fn panda_with_locked_fingers_reaches_random_poses() {
    let panda = common::asset_model("panda");
    let arm = panda
        .with_locked_joints(&[("panda_finger_joint1", 0.04), ("panda_finger_joint2", 0.04)])
        .expect("lock");
    success_rate("panda", arm, "panda_hand_tcp");
}

#[test]
fn indy7_reaches_random_wiper_poses() {
    let indy = common::asset_model("indy7");
    success_rate("indy7", indy, "wiper_pad");
}

#[test]
fn wiper_arm_reaches_random_poses() {
    success_rate("wiper_arm6", common::wiper_arm(), "wiper_pad");
}

#[test]
fn a_seed_at_the_solution_converges_at_once() {
    let m = common::wiper_arm();
    let ik = IkSolver::new(m.clone(), "wiper_pad", IkConfig::default()).expect("solver");
    let q = [0.3, -0.7, 1.1, 0.2, 0.5, -0.4];
    let target = m
        .link_pose(&q, m.link_id("wiper_pad").expect("pad"))
        .expect("fk");
    let mut rng = Pcg64::seed_from_u64(1);
    let sol = ik.solve(&target, Some(&q), &mut rng).expect("solved");
    assert_eq!(sol.iterations, 0);
    assert_eq!(sol.q, q.to_vec());
}

#[test]
fn unreachable_and_bad_queries_fail_with_types() {
    let m = common::wiper_arm();
    let cfg = IkConfig::default().with_attempts(3);
    let ik = IkSolver::new(m, "wiper_pad", cfg).expect("solver");
    let mut rng = Pcg64::seed_from_u64(1);
    let far = Isometry3::translation(5.0, 0.0, 0.0);
    match ik.solve(&far, None, &mut rng) {
        Err(IkError::NotConverged { best }) => {
            assert!(best.position_error > 3.0);
            assert_eq!(best.q.len(), 6);
            assert!(best.iterations > 0);
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    let nan = Isometry3::translation(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        ik.solve(&nan, None, &mut rng),
        Err(IkError::BadQuery(_))
    ));
    let seed = [0.0; 4];
    assert!(matches!(
        ik.solve(&Isometry3::identity(), Some(&seed), &mut rng),
        Err(IkError::BadQuery(_))
    ));
    assert!(IkSolver::new(common::wiper_arm(), "nope", IkConfig::default()).is_err());
    assert!(
        IkSolver::new(
            common::wiper_arm(),
            "wiper_pad",
            IkConfig::default().with_tolerances(0.0, 1e-3)
        )
        .is_err()
    );
}

#[test]
fn the_generic_path_solves_too() {
    // A model behind a wrapper takes the generic Kinematics path, not the fused one.
    #[derive(Clone)]
    struct Wrapped(RobotModel);
    impl Kinematics for Wrapped {
        fn dof(&self) -> usize {
            self.0.dof()
        }
        fn joint_names(&self) -> &[String] {
            self.0.joint_names()
        }
        fn joint_limits(&self) -> &[tamp_core::JointLimits] {
            self.0.joint_limits()
        }
        fn link_names(&self) -> &[String] {
            self.0.link_names()
        }
        fn link_poses(&self, q: &[f64], poses: &mut [tamp_core::Pose]) -> tamp_core::Result<()> {
            self.0.link_poses(q, poses)
        }
        fn jacobian(
            &self,
            q: &[f64],
            link: usize,
            jac: &mut nalgebra::Matrix6xX<f64>,
        ) -> tamp_core::Result<()> {
            self.0.jacobian(q, link, jac)
        }
    }
    let m = common::wiper_arm();
    let ik = IkSolver::new(Wrapped(m.clone()), "wiper_pad", IkConfig::default()).expect("solver");
    let q = [0.3, -0.7, 1.1, 0.2, 0.5, -0.4];
    let target = m
        .link_pose(&q, m.link_id("wiper_pad").expect("pad"))
        .expect("fk");
    let mut rng = Pcg64::seed_from_u64(4);
    let sol = ik.solve(&target, None, &mut rng).expect("solved");
    assert!(sol.position_error <= 1e-5);
    let _ = Vector3::<f64>::zeros();
}

#[test]
fn unusable_limits_are_rejected_not_panicked_on() {
    #[derive(Clone)]
    struct BadLimits(RobotModel, Vec<tamp_core::JointLimits>);
    impl Kinematics for BadLimits {
        fn dof(&self) -> usize {
            self.0.dof()
        }
        fn joint_names(&self) -> &[String] {
            self.0.joint_names()
        }
        fn joint_limits(&self) -> &[tamp_core::JointLimits] {
            &self.1
        }
        fn link_names(&self) -> &[String] {
            self.0.link_names()
        }
        fn link_poses(&self, q: &[f64], poses: &mut [tamp_core::Pose]) -> tamp_core::Result<()> {
            self.0.link_poses(q, poses)
        }
        fn jacobian(
            &self,
            q: &[f64],
            link: usize,
            jac: &mut nalgebra::Matrix6xX<f64>,
        ) -> tamp_core::Result<()> {
            self.0.jacobian(q, link, jac)
        }
    }
    let m = common::wiper_arm();
    let mut limits = m.joint_limits().to_vec();
    limits[2] = tamp_core::JointLimits::new(1.0, -1.0);
    let r = IkSolver::new(
        BadLimits(m.clone(), limits.clone()),
        "wiper_pad",
        IkConfig::default(),
    );
    assert!(matches!(r, Err(kin_urdf::Error::InvalidLimits { .. })));
    limits[2] = tamp_core::JointLimits::new(f64::NAN, 1.0);
    let r = IkSolver::new(BadLimits(m, limits), "wiper_pad", IkConfig::default());
    assert!(matches!(r, Err(kin_urdf::Error::InvalidLimits { .. })));
}
