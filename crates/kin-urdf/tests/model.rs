//! Kinematics and dynamics properties: Franka's DH chain, Jacobians against finite
//! differences, rigid-body identities, reduced models, armature, geometry, sidecars.

mod common;

use kin_urdf::RobotModel;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix6xX, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use tamp_core::testing::{check_dynamics_identities, check_jacobian_fd};
use tamp_core::{Dynamics, Kinematics, Pose};

/// Franka's modified (Craig) DH table: (a_{i-1}, d_i, alpha_{i-1}) per joint, then the
/// flange d = 0.107 (Franka docs "robot specifications", shared/robots/panda.toml).
const PANDA_DH: [(f64, f64, f64); 7] = [
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.316, std::f64::consts::FRAC_PI_2),
    (0.0825, 0.0, std::f64::consts::FRAC_PI_2),
    (-0.0825, 0.384, -std::f64::consts::FRAC_PI_2),
    (0.0, 0.0, std::f64::consts::FRAC_PI_2),
    (0.088, 0.0, std::f64::consts::FRAC_PI_2),
];

fn dh_flange(q: &[f64]) -> Isometry3<f64> {
    let mut t = Isometry3::identity();
    for (i, &(a, d, alpha)) in PANDA_DH.iter().enumerate() {
        t *= Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
        ) * Isometry3::translation(a, 0.0, 0.0)
            * Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), q[i]),
            )
            * Isometry3::translation(0.0, 0.0, d);
    }
    t * Isometry3::translation(0.0, 0.0, 0.107)
}

#[test]
fn panda_fk_equals_franka_dh_chain() {
    let panda = common::asset_model("panda");
    let flange = panda.link_id("panda_link8").expect("flange link");
    let mut rng = Pcg64::seed_from_u64(11);
    let mut poses = vec![Pose::identity(); panda.num_links()];
    for _ in 0..500 {
        let q = common::random_q(&panda, &mut rng);
        panda.link_poses(&q, &mut poses).expect("fk");
        let dh = dh_flange(&q[..7]);
        let dp = (poses[flange].translation.vector - dh.translation.vector).norm();
        let dr = poses[flange].rotation.angle_to(&dh.rotation);
        assert!(dp < 1e-12 && dr < 1e-12, "q = {q:?}: {dp:e} m, {dr:e} rad");
        // The chain-only pose agrees with the all-links pass.
        let p = panda.frame_pose(&q, flange).expect("pose");
        assert!((p.translation.vector - dh.translation.vector).norm() < 1e-12);
    }
}

fn models() -> Vec<(&'static str, RobotModel, &'static str)> {
    vec![
        ("wiper_arm6", common::wiper_arm(), "wiper_pad"),
        ("panda", common::asset_model("panda"), "panda_hand_tcp"),
        ("indy7", common::asset_model("indy7"), "wiper_pad"),
    ]
}

#[test]
fn jacobians_match_central_finite_differences() {
    let mut rng = Pcg64::seed_from_u64(3);
    for (name, model, tool) in models() {
        let links = [model.link_id(tool).expect("tool"), model.num_links() / 2];
        for _ in 0..30 {
            let q = common::random_q(&model, &mut rng);
            for &l in &links {
                let r = check_jacobian_fd(&model, &q, l, 1e-6).expect("fd");
                assert!(r.max_error() <= 1e-6, "{name} link {l}: {r:?}");
            }
        }
    }
}

#[test]
fn dynamics_identities_hold() {
    let mut rng = Pcg64::seed_from_u64(5);
    for (name, model, _) in models() {
        let arm: Vec<f64> = (0..model.dof()).map(|i| 0.05 * i as f64).collect();
        for m in [model.clone(), model.with_armature(&arm).expect("armature")] {
            for _ in 0..10 {
                let q = common::random_q(&m, &mut rng);
                let qd = common::random_vec(m.dof(), &mut rng);
                let qdd = common::random_vec(m.dof(), &mut rng);
                let r = check_dynamics_identities(&m, &q, &qd, &qdd, 1e-6).expect("identities");
                assert!(r.mass_asymmetry < 1e-12, "{name}: {r:?}");
                assert!(r.mass_min_eigenvalue > 0.0, "{name}: {r:?}");
                assert!(r.rnea_residual < 1e-9, "{name}: {r:?}");
                assert!(r.forward_residual < 1e-7, "{name}: {r:?}");
                assert!(r.passivity_residual < 1e-6, "{name}: {r:?}");
            }
        }
    }
}

#[test]
fn armature_is_on_the_mass_matrix_diagonal_and_in_rnea() {
    let m0 = common::wiper_arm();
    let arm = [0.2, 0.2, 0.2, 0.1, 0.1, 0.1];
    let m1 = m0.with_armature(&arm).expect("armature");
    assert_eq!(m1.armature(), &arm);
    let q = [0.1, -0.4, 0.9, 0.3, -1.2, 0.5];
    let qd = [0.3, 0.1, -0.2, 0.5, 0.0, 1.0];
    let qdd = [1.0, -1.0, 0.5, 0.25, 2.0, -0.5];
    let (mut a, mut b) = (DMatrix::zeros(6, 6), DMatrix::zeros(6, 6));
    m0.mass_matrix(&q, &mut a).expect("M");
    m1.mass_matrix(&q, &mut b).expect("M");
    let diff = b - a;
    for i in 0..6 {
        for j in 0..6 {
            let want = if i == j { arm[i] } else { 0.0 };
            assert!((diff[(i, j)] - want).abs() < 1e-14);
        }
    }
    let (mut t0, mut t1) = (DVector::zeros(6), DVector::zeros(6));
    m0.inverse_dynamics(&q, &qd, &qdd, &mut t0).expect("rnea");
    m1.inverse_dynamics(&q, &qd, &qdd, &mut t1).expect("rnea");
    for i in 0..6 {
        assert!((t1[i] - t0[i] - arm[i] * qdd[i]).abs() < 1e-12);
    }
    // Gravity and Coriolis do not see the armature.
    let (mut g0, mut g1) = (DVector::zeros(6), DVector::zeros(6));
    m0.gravity(&q, &mut g0).expect("g");
    m1.gravity(&q, &mut g1).expect("g");
    assert!((g0 - g1).amax() < 1e-14);
    assert!(m0.with_armature(&[0.1; 5]).is_err());
    assert!(m0.with_armature(&[-0.1, 0.0, 0.0, 0.0, 0.0, 0.0]).is_err());
}

#[test]
fn gravity_is_configurable() {
    let m = common::wiper_arm();
    let q = [0.1, -0.4, 0.9, 0.3, -1.2, 0.5];
    let mut g = DVector::zeros(6);
    m.gravity(&q, &mut g).expect("g");
    assert!(g.amax() > 1.0);
    let zero = m.with_gravity(Vector3::zeros()).expect("g = 0");
    zero.gravity(&q, &mut g).expect("g");
    assert!(g.amax() < 1e-15);
    let double = m.with_gravity(Vector3::new(0.0, 0.0, -19.62)).expect("2g");
    let mut g2 = DVector::zeros(6);
    double.gravity(&q, &mut g2).expect("g");
    m.gravity(&q, &mut g).expect("g");
    assert!((g2 - 2.0 * g).amax() < 1e-12);
    assert!(m.with_gravity(Vector3::new(f64::NAN, 0.0, 0.0)).is_err());
}

#[test]
fn locked_fingers_give_the_seven_dof_arm() {
    let panda = common::asset_model("panda");
    assert_eq!(panda.dof(), 9);
    let mimic = panda.mimic_joints();
    assert_eq!(mimic.len(), 1);
    assert_eq!(mimic[0].joint, "panda_finger_joint2");
    assert_eq!(mimic[0].mimicked, "panda_finger_joint1");
    let arm = panda
        .with_locked_joints(&[("panda_finger_joint1", 0.03), ("panda_finger_joint2", 0.03)])
        .expect("lock");
    assert_eq!(arm.dof(), 7);
    assert_eq!(arm.joint_names(), &panda.joint_names()[..7]);
    assert_eq!(arm.link_names(), panda.link_names());
    let mut rng = Pcg64::seed_from_u64(9);
    let mut pf = vec![Pose::identity(); panda.num_links()];
    let mut pa = vec![Pose::identity(); arm.num_links()];
    for _ in 0..20 {
        let q7 = common::random_q(&arm, &mut rng);
        let mut q9 = q7.clone();
        q9.extend([0.03, 0.03]);
        panda.link_poses(&q9, &mut pf).expect("fk");
        arm.link_poses(&q7, &mut pa).expect("fk");
        for (a, b) in pf.iter().zip(&pa) {
            assert!((a.translation.vector - b.translation.vector).norm() < 1e-13);
            assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
        }
        // The locked fingers still count in the arm's dynamics.
        let (mut gf, mut ga) = (DVector::zeros(9), DVector::zeros(7));
        panda.gravity(&q9, &mut gf).expect("g");
        arm.gravity(&q7, &mut ga).expect("g");
        for i in 0..7 {
            assert!((gf[i] - ga[i]).abs() < 1e-12);
        }
    }
    assert!(matches!(
        panda.with_locked_joints(&[("no_such_joint", 0.0)]),
        Err(kin_urdf::Error::UnknownName { .. })
    ));
    assert!(matches!(
        panda.with_locked_joints(&[("panda_finger_joint1", 0.5)]),
        Err(kin_urdf::Error::OutOfRange { .. })
    ));
}

#[test]
fn wrong_inputs_are_typed_errors() {
    let m = common::wiper_arm();
    let mut poses = vec![Pose::identity(); m.num_links()];
    let mut jac = Matrix6xX::zeros(6);
    let mut v = DVector::zeros(6);
    let mut mm = DMatrix::zeros(6, 6);
    let short = [0.0; 5];
    let ok = [0.0; 6];
    let nan = [0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0];
    use tamp_core::Error as E;
    assert!(matches!(
        m.link_poses(&short, &mut poses),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        m.link_poses(&nan, &mut poses),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        m.link_poses(&ok, &mut poses[..3]),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        m.jacobian(&short, 1, &mut jac),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        m.jacobian(&ok, 99, &mut jac),
        Err(E::IndexOutOfRange { .. })
    ));
    assert!(matches!(
        m.mass_matrix(&short, &mut mm),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        m.inverse_dynamics(&ok, &short, &ok, &mut v),
        Err(E::DimensionMismatch { .. })
    ));
    assert!(matches!(
        m.forward_dynamics(&ok, &ok, &nan, &mut v),
        Err(E::NonFinite { .. })
    ));
    assert!(matches!(
        m.coriolis(&ok, &nan, &mut v),
        Err(E::NonFinite { .. })
    ));
    // Output buffers of the wrong size are resized, not rejected.
    let mut small = DVector::zeros(2);
    m.gravity(&ok, &mut small).expect("resized");
    assert_eq!(small.len(), 6);
    let mut j2 = Matrix6xX::zeros(1);
    m.jacobian(&ok, 3, &mut j2).expect("resized");
    assert_eq!(j2.ncols(), 6);
}

#[test]
fn collision_primitives_come_with_their_links() {
    let panda = common::asset_model("panda");
    let g = panda.geometry();
    assert_eq!(g.link_names, panda.link_names());
    assert!(g.shapes.len() >= 15, "{} shapes", g.shapes.len());
    assert!(g.shapes.iter().all(|s| s.shape.is_valid()));
    let hand = panda.link_id("panda_hand").expect("hand");
    assert_eq!(g.shapes.iter().filter(|s| s.link == hand).count(), 2);
    assert!(panda.warnings().is_empty(), "{:?}", panda.warnings());
}

#[test]
fn sidecars_are_loaded_beside_the_urdf() {
    let path = common::asset_urdf("panda");
    let loaded = RobotModel::load(&path).expect("load");
    let m = &loaded.model;
    assert_eq!(m.armature().len(), 9);
    assert!(m.armature()[0] > 0.0, "armature from extras.toml");
    assert!(m.joint_limits()[0].acceleration.is_finite());
    assert_eq!(loaded.home.len(), 9);
    assert!(
        loaded
            .geometry
            .allowed
            .is_allowed("panda_link0", "panda_link1")
    );
    assert!(!loaded.allowed_pairs.is_empty());
    // Round trip through the writer.
    let dir = std::env::temp_dir().join(format!("kin-urdf-acm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp dir");
    let file = dir.join("allowed_collisions.toml");
    kin_urdf::sidecar::write_allowed_collisions(
        &file,
        "panda",
        &loaded.geometry.allowed,
        |a, b| {
            loaded
                .allowed_pairs
                .iter()
                .find(|p| (p.a == a && p.b == b) || (p.a == b && p.b == a))
                .map_or(kin_urdf::Reason::Default, |p| p.reason)
        },
    )
    .expect("write");
    let back = kin_urdf::sidecar::read_allowed_collisions(&file).expect("read back");
    assert_eq!(back, loaded.geometry.allowed);
    let (robot, pairs) = kin_urdf::sidecar::read_allowed_pairs(&file).expect("pairs");
    assert_eq!(robot, "panda");
    assert_eq!(pairs.len(), loaded.allowed_pairs.len());
    std::fs::write(dir.join("extras.toml"), "[armature]\nj1 = -1.0\n").expect("write");
    assert!(matches!(
        kin_urdf::sidecar::read_extras(dir.join("extras.toml")),
        Err(kin_urdf::Error::Sidecar { .. })
    ));
    // a misspelt table is named, not ignored
    std::fs::write(dir.join("extras.toml"), "[armatures]\nj1 = 0.1\n").expect("write");
    let err = kin_urdf::sidecar::read_extras(dir.join("extras.toml")).unwrap_err();
    assert!(err.to_string().contains("armatures"), "{err}");
    std::fs::write(&file, "robot = \"x\"\n[[pair]]\na = 1\n").expect("write");
    assert!(kin_urdf::sidecar::read_allowed_collisions(&file).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn indy7_has_the_wiper_frame() {
    let indy = common::asset_model("indy7");
    assert_eq!(indy.dof(), 6);
    let pad = indy.link_id("wiper_pad").expect("pad");
    let tcp = indy.link_id("tcp").expect("tcp");
    let q = [0.0; 6];
    let p = indy.link_pose(&q, pad).expect("pose");
    let t = indy.link_pose(&q, tcp).expect("pose");
    // The pad sits beyond the flange, a few centimetres out.
    let d = (p.translation.vector - t.translation.vector).norm();
    assert!(d > 0.02 && d < 0.4, "pad {d} m from the flange");
}

#[test]
fn the_model_is_send_sync_clone() {
    fn assert_traits<T: Send + Sync + Clone + Kinematics + Dynamics>() {}
    assert_traits::<RobotModel>();
    fn assert_ik<T: Send + Sync + tamp_core::InverseKinematics>() {}
    assert_ik::<kin_urdf::IkSolver>();
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    /// For any configuration of the test arm: the chain-only pose equals the all-links
    /// pose, the Jacobian matches finite differences, and forward dynamics inverts RNEA.
    #[test]
    fn kinematics_and_dynamics_agree_everywhere(
        q in proptest::collection::vec(-3.1f64..3.1, 6),
        qd in proptest::collection::vec(-2.0f64..2.0, 6),
        tool in 1usize..9,
    ) {
        let m = common::wiper_arm();
        let mut poses = vec![Pose::identity(); m.num_links()];
        m.link_poses(&q, &mut poses).expect("fk");
        let p = m.frame_pose(&q, tool).expect("pose");
        proptest::prop_assert!((p.translation.vector - poses[tool].translation.vector).norm() < 1e-14);
        let r = check_jacobian_fd(&m, &q, tool, 1e-6).expect("fd");
        proptest::prop_assert!(r.max_error() < 1e-6);
        let mut tau = DVector::zeros(6);
        m.inverse_dynamics(&q, &qd, &qd, &mut tau).expect("rnea");
        let mut qdd = DVector::zeros(6);
        m.forward_dynamics(&q, &qd, tau.as_slice(), &mut qdd).expect("fd");
        proptest::prop_assert!((qdd - DVector::from_column_slice(&qd)).amax() < 1e-8);
    }
}

#[test]
fn kinematic_tree_reproduces_link_poses() {
    for name in ["panda", "indy7"] {
        let model = common::asset_model(name);
        let locked = model
            .with_locked_joints(&[(model.joint_names()[model.dof() - 1].as_str(), 0.01)])
            .expect("lock the last joint");
        for m in [model, locked] {
            let tree = m.kinematic_tree().expect("a URDF model is a tree");
            tree.validate(m.dof()).expect("valid tree");
            assert_eq!(tree.links.len(), m.num_links());
            let mut rng = Pcg64::seed_from_u64(5);
            let (mut a, mut b) = (
                vec![Pose::identity(); m.num_links()],
                vec![Pose::identity(); m.num_links()],
            );
            for _ in 0..200 {
                let q = common::random_q(&m, &mut rng);
                m.link_poses(&q, &mut a).expect("fk");
                tree.link_poses(&q, &mut b).expect("tree fk");
                for (x, y) in a.iter().zip(&b) {
                    let dp = (x.translation.vector - y.translation.vector).norm();
                    assert!(
                        dp < 1e-12 && x.rotation.angle_to(&y.rotation) < 1e-9,
                        "{name}"
                    );
                }
            }
        }
    }
}
