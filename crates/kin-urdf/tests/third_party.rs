//! Robots as users bring them, read in place from `../shared` beside the checkout
//! (`CARGO_MANIFEST_DIR/../../../shared`): the UR5 and the Panda of example-robot-data
//! (STL meshes behind `package://`, MoveIt SRDFs) and the MotionBenchMaker sphere
//! Panda. Run with `cargo test -p kin-urdf --test third_party -- --ignored`; they panic
//! when the directory is absent.

mod common;

use common::mesh::assert_hull_contains;
use kin_urdf::srdf::Srdf;
use kin_urdf::{LoadOptions, MeshMode, RobotModel, WarningKind};
use rand::SeedableRng;
use std::path::PathBuf;
use tamp_core::{Kinematics, Pose, Shape};

fn shared() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared");
    match d.canonicalize() {
        Ok(d) if d.is_dir() => d,
        _ => panic!(
            "these tests need the shared data beside the checkout: {} does not exist",
            d.display()
        ),
    }
}

fn third_party() -> PathBuf {
    shared().join("robots/third-party")
}

fn erd(path: &str) -> PathBuf {
    let p = third_party().join("example-robot-data/robots").join(path);
    assert!(p.is_file(), "{} is missing", p.display());
    p
}

/// `<collision>` elements per link, and which of them are meshes, read with roxmltree.
fn collisions(urdf: &std::path::Path) -> Vec<(String, usize, usize)> {
    let text = std::fs::read_to_string(urdf).expect("read URDF");
    let doc = roxmltree::Document::parse(&text).expect("URDF is XML");
    doc.root_element()
        .children()
        .filter(|n| n.has_tag_name("link"))
        .map(|l| {
            let cs: Vec<_> = l
                .children()
                .filter(|n| n.has_tag_name("collision"))
                .collect();
            let meshes = cs
                .iter()
                .filter(|c| c.descendants().any(|n| n.has_tag_name("mesh")))
                .count();
            (
                l.attribute("name").unwrap_or("").to_owned(),
                cs.len(),
                meshes,
            )
        })
        .collect()
}

/// Loads a URDF of example-robot-data with meshes as hulls, checks that every
/// `<collision>` became exactly one shape, that every mesh is reported as a hull that
/// contains all its vertices, and that kinematics do not depend on the meshes.
fn check_hulls(urdf: PathBuf, expect_meshes: usize, opts: &LoadOptions) -> RobotModel {
    let t0 = std::time::Instant::now();
    let (m, report) = RobotModel::from_urdf_file_with(&urdf, opts).expect("loads");
    eprintln!("{}: loaded in {:?}\n{report}", urdf.display(), t0.elapsed());
    assert_eq!(report.skipped().count(), 0, "{report}");
    let g = m.geometry();
    let per_link = collisions(&urdf);
    let mut total_meshes = 0;
    for (link, n, meshes) in &per_link {
        let id = m.link_id(link).expect("link");
        let shapes: Vec<_> = g.shapes.iter().filter(|s| s.link == id).collect();
        assert_eq!(
            shapes.len(),
            *n,
            "link {link}: every <collision> is one shape"
        );
        let hulls: Vec<_> = report.warnings.iter().filter(|w| &w.link == link).collect();
        assert_eq!(
            hulls.len(),
            *meshes,
            "link {link}: one report line per mesh"
        );
        total_meshes += meshes;
        for w in hulls {
            let WarningKind::MeshHull {
                file, hull_points, ..
            } = &w.kind
            else {
                panic!("{w}");
            };
            // The collision's shape: the w.collision-th <collision> of the link.
            let Shape::Convex { points } = &shapes[w.collision].shape else {
                panic!("link {link}: collision {} is not a hull", w.collision);
            };
            assert_eq!(points.len(), *hull_points);
            assert!(points.len() >= 4 && shapes[w.collision].shape.is_valid());
            let mesh = kin_urdf::mesh::read_mesh(file).expect("mesh reads");
            assert!(points.len() <= mesh.vertices.len(), "{w}");
            let worst = assert_hull_contains(points, &mesh.vertices, 1e-9);
            eprintln!("  {link}: largest vertex distance outside the hull {worst:e} m");
        }
    }
    assert_eq!(total_meshes, expect_meshes);
    assert_eq!(report.meshes_converted(), expect_meshes);
    // FK does not depend on the collision geometry.
    let (plain, _) = RobotModel::from_urdf_file_with(
        &urdf,
        &LoadOptions::new()
            .without_ros_package_path()
            .with_mesh_mode(MeshMode::Skip),
    )
    .expect("loads without meshes");
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let (mut a, mut b) = (
        vec![Pose::identity(); m.num_links()],
        vec![Pose::identity(); m.num_links()],
    );
    for _ in 0..100 {
        let q = common::random_q(&m, &mut rng);
        m.link_poses(&q, &mut a).expect("fk");
        plain.link_poses(&q, &mut b).expect("fk");
        assert_eq!(a, b);
    }
    m
}

fn erd_options() -> LoadOptions {
    LoadOptions::new()
        .without_ros_package_path()
        .with_package_root(third_party())
}

#[test]
#[ignore = "needs ../shared beside the checkout"]
fn ur5_loads_with_every_collision_mesh_as_a_hull() {
    let m = check_hulls(erd("ur_description/urdf/ur5_robot.urdf"), 7, &erd_options());
    assert_eq!(m.dof(), 6);
    // The UR5's zero pose: tool 0.425 + 0.39225 m out, 0.10915 + 0.0823 m to the side.
    let ee = m.link_id("ee_link").expect("ee_link");
    let p = m.frame_pose(&[0.0; 6], ee).expect("fk");
    let t = p.translation.vector;
    eprintln!("ur5 ee_link at zero: {t:?}");
    assert!((t.x.abs() - 0.81725).abs() < 1e-9, "{t:?}");
    assert!((t.y.abs() - 0.19145).abs() < 1e-9, "{t:?}");
}

#[test]
#[ignore = "needs ../shared beside the checkout"]
fn erd_panda_loads_with_every_collision_mesh_as_a_hull() {
    // Through an explicit package mapping this time.
    let opts = LoadOptions::new().without_ros_package_path().with_package(
        "example-robot-data",
        third_party().join("example-robot-data"),
    );
    let m = check_hulls(erd("panda_description/urdf/panda.urdf"), 9, &opts);
    // Franka's zero pose: the flange 0.088 m forward, 0.333 + 0.316 + 0.384 - 0.107 up.
    let flange = m.link_id("panda_link8").expect("flange");
    let p = m.frame_pose(&vec![0.0; m.dof()], flange).expect("fk");
    let t = p.translation.vector;
    assert!(
        (t - nalgebra::Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-9,
        "{t:?}"
    );
}

#[test]
#[ignore = "needs ../shared beside the checkout"]
fn erd_srdfs_read_and_match_their_urdfs() {
    for (urdf, srdf, pairs) in [
        (
            "ur_description/urdf/ur5_robot.urdf",
            "ur_description/srdf/ur5.srdf",
            10,
        ),
        (
            "panda_description/urdf/panda.urdf",
            "panda_description/srdf/panda.srdf",
            35,
        ),
    ] {
        let s = Srdf::from_file(erd(srdf)).expect("SRDF reads");
        assert_eq!(s.disabled_collisions.len(), pairs, "{srdf}");
        assert_eq!(
            s.allowed_collisions().len(),
            pairs,
            "{srdf}: pairs are distinct"
        );
        let (m, _) = RobotModel::from_urdf_file_with(erd(urdf), &erd_options()).expect("loads");
        let check = s.check(&m);
        assert!(check.is_ok(), "{srdf}:\n{check}");
        assert_eq!(check.robot_name, None);
        let again: Srdf = s.to_xml().parse().expect("written SRDF reads");
        assert_eq!(again, s, "{srdf}: round trip");
    }
    let s = Srdf::from_file(erd("panda_description/srdf/panda.srdf")).expect("reads");
    assert_eq!(s.groups.len(), 3);
    assert_eq!(s.group("arm").expect("arm").joints.len(), 7);
    assert_eq!(
        s.group("arm_and_hand").expect("group").subgroups,
        ["arm", "hand"]
    );
    let default = s.group_state("arm_and_hand", "default").expect("state");
    assert_eq!(default.value("panda_joint4"), Some(-2.35619));
    assert_eq!(s.end_effectors[0].parent_link, "panda_hand_tcp");
    let reasons: Vec<_> = s
        .disabled_collisions
        .iter()
        .map(|d| d.reason_kind())
        .collect();
    assert!(reasons.iter().all(Option::is_some));
}

#[test]
#[ignore = "needs ../shared beside the checkout"]
fn mbm_srdf_has_34_disabled_pairs() {
    let path = shared().join("bench/mbm/panda-spheres/panda.srdf");
    let s = Srdf::from_file(&path).expect("reads");
    assert_eq!(s.robot_name, "panda");
    assert_eq!(s.disabled_collisions.len(), 34);
    assert_eq!(s.allowed_collisions().len(), 34);
    assert!(
        s.allowed_collisions()
            .is_allowed("panda_link1", "panda_link0")
    );
    assert_eq!(s.virtual_joints[0].joint_type, "floating");
    assert_eq!(
        s.group("panda_arm").expect("arm").chains[0].tip_link,
        "panda_link8"
    );
    assert_eq!(s.group_states.len(), 5);
    // Its passive joint sits inside a group, where MoveIt's parser ignores it too.
    assert!(s.passive_joints.is_empty());
    assert_eq!(s.unsupported.len(), 1, "{:?}", s.unsupported);
    assert!(s.unsupported[0].starts_with("<passive_joint> in <group name=\"hand\">"));
    let again: Srdf = s.to_xml().parse().expect("round trip");
    assert_eq!(again.unsupported, Vec::<String>::new());
    assert_eq!(
        again,
        Srdf {
            unsupported: Vec::new(),
            ..s.clone()
        }
    );
    let urdf = shared().join("bench/mbm/panda-spheres/panda_spherized.urdf");
    let m = RobotModel::from_urdf_file(&urdf).expect("loads");
    let check = s.check(&m);
    eprintln!("MBM SRDF against its URDF:\n{check}");
    assert!(check.unknown_groups.is_empty(), "{check}");
}

#[test]
#[ignore = "needs ../shared beside the checkout"]
fn mbm_sphere_panda_has_59_spheres_and_hard_limits() {
    let urdf = shared().join("bench/mbm/panda-spheres/panda_spherized.urdf");
    let (m, report) = RobotModel::from_urdf_file_with(&urdf, &LoadOptions::new()).expect("loads");
    assert!(report.is_empty(), "{report}");
    let g = m.geometry();
    assert_eq!(g.shapes.len(), 59);
    assert!(
        g.shapes
            .iter()
            .all(|s| matches!(s.shape, Shape::Sphere { .. }))
    );
    let expected: usize = collisions(&urdf).iter().map(|(_, n, _)| n).sum();
    assert_eq!(expected, 59);
    assert_eq!(m.dof(), 7, "fingers are fixed");
    let j4 = m.joint_index("panda_joint4").expect("joint 4");
    let l = m.joint_limits()[j4];
    // The file's numbers exactly (the lower one is "-3.1416" as written, not pi).
    let lower: f64 = "-3.1416".parse().expect("number");
    assert_eq!(
        (l.lower, l.upper),
        (lower, 0.0873),
        "hard limits, not the safety controller's soft limits"
    );
    let j6 = m.joint_index("panda_joint6").expect("joint 6");
    assert_eq!(m.joint_limits()[j6].upper, 3.8223);
    assert_eq!(m.joint_limits()[j6].velocity, 2.871);
}
