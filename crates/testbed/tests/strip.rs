//! The Indy7's constrained wipe on the test bed (assets/scenes/testbed.toml): 100 seeded
//! strips (one of the scene's three strips, shifted across by up to +/-2 cm, pad yawed
//! by up to +/-0.15 rad), start configurations by IK, the planner against geom-gjk's
//! checker of the whole test bed (table, whiteboard, the Panda at home). Every strip
//! must be solved, every state on the constraint, every segment valid; the median
//! planning time is printed (the target is 1 ms in an optimised build).

use geom_gjk::RobotCollider;
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::{StripConfig, ToolLineConstraint, ToolLinePlanner};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tamp_core::planning::uniform01;
use tamp_core::{
    Constraint, InverseKinematics, Kinematics, MotionValidator, Pose, StateValidator, Termination,
};
use tamp_planner::scene::Scene;
use testbed::SceneWorld;

/// Height of the planned tool path above the whiteboard: the pad hovers 2 mm above it
/// and force control makes the contact.
const HOVER: f64 = 0.002;

fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

fn collider(scene: &Scene, name: &str) -> (RobotModel, Arc<RobotCollider>) {
    let spec = scene.robot(name).expect("robot in scene");
    let loaded = RobotModel::load(spec.urdf_path(&assets())).expect("urdf loads");
    let locked: Vec<(&str, f64)> = spec
        .locked_joints
        .iter()
        .map(|(k, v)| (k.as_str(), *v))
        .collect();
    let model = if locked.is_empty() {
        loaded.model.clone()
    } else {
        loaded.model.with_locked_joints(&locked).expect("lockable")
    };
    let mut geometry = model.geometry();
    geometry.allowed = loaded.geometry.allowed.clone();
    let c = Arc::new(RobotCollider::from_kinematics(model.clone(), &geometry).expect("collider"));
    (model, c)
}

#[test]
fn indy7_wipes_hundred_seeded_testbed_strips() {
    let scene = Scene::from_file(assets().join("scenes/testbed.toml")).expect("scene");
    let (indy, indy_c) = collider(&scene, "indy7");
    let (_, panda_c) = collider(&scene, "panda");
    let bed = SceneWorld::new(&scene, &[("indy7", indy_c), ("panda", panda_c)]).expect("testbed");
    let checker = bed.world.checker(bed.robots["indy7"]).expect("checker");
    let spec = scene.robot("indy7").expect("indy7");
    let base_inv = spec.base_pose().inverse();
    let tool = spec.tool_link.clone();
    let link = indy.link_index(&tool).expect("tool link");
    let model = Arc::new(indy);
    let ik = IkSolver::new((*model).clone(), &tool, IkConfig::default()).expect("ik");
    let strips = scene.strips();
    let mut rng = Pcg64::seed_from_u64(2026);
    let mut times = Vec::new();
    let mut solved = 0;
    let mut cartesian = 0;
    for i in 0..100 {
        let s = &strips[(uniform01(&mut rng) * strips.len() as f64) as usize % strips.len()];
        let dir = s.direction();
        let across = Vector3::z().cross(&dir).normalize();
        let shift = across * (uniform01(&mut rng) - 0.5) * 0.04;
        let lift = Vector3::z() * HOVER;
        // Strip ends in the Indy7's base frame.
        let a = base_inv * (s.start + shift + lift);
        let b = base_inv * (s.end + shift + lift);
        let line_dir = base_inv.rotation * dir;
        let normal = base_inv.rotation * Vector3::z();
        let c = ToolLineConstraint::new(
            Arc::clone(&model),
            link,
            Pose::identity(),
            a.coords,
            line_dir,
            -normal,
            1e-4,
            0.01,
        )
        .expect("constraint");
        // Pad: z into the surface, y along the strip (x spans the strip's width).
        let yaw = (uniform01(&mut rng) - 0.5) * 0.3;
        let down = UnitQuaternion::face_towards(&-normal, &line_dir);
        let y_along = UnitQuaternion::rotation_between(&(down * Vector3::y()), &line_dir)
            .unwrap_or_else(UnitQuaternion::identity);
        let rot = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(normal), yaw)
            * y_along
            * down;
        let target = Pose::from_parts(a.coords.into(), rot);
        let start = (0..20)
            .filter_map(|_| ik.solve(&target, Some(&spec.home), &mut rng).ok())
            .map(|s| s.q)
            .find(|q| checker.is_valid(q))
            .unwrap_or_else(|| panic!("strip {i}: no valid IK at the start"));
        let mut planner =
            ToolLinePlanner::new(Arc::new(c), StripConfig::default()).expect("planner");
        let term = Termination::timeout(Duration::from_secs(2));
        let t0 = Instant::now();
        let plan = planner.plan(&start, &b.coords, &checker, &term, &mut rng);
        times.push(t0.elapsed().as_secs_f64() * 1e3);
        let plan = plan.unwrap_or_else(|e| panic!("strip {i}: {e}"));
        let con = planner.constraint();
        for q in &plan.path {
            assert!(
                con.is_satisfied(q),
                "strip {i}: a state leaves the constraint"
            );
        }
        for w in plan.path.windows(2) {
            assert!(
                checker.check_motion(&w[0], &w[1]).is_valid(),
                "strip {i}: invalid segment"
            );
        }
        let end = con
            .tool_pose(plan.path.last().expect("path"))
            .expect("fk")
            .translation
            .vector;
        assert!(
            (end - b.coords).norm() < 1e-5,
            "strip {i} ends off its end point"
        );
        solved += 1;
        cartesian += usize::from(plan.strategy == motion_rrt::StripStrategy::Cartesian);
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "testbed strips: {solved}/100 solved ({cartesian} by the Cartesian strategy), median {median:.3} ms, p95 {:.3} ms, max {:.3} ms",
        times[94], times[99]
    );
    assert_eq!(solved, 100);
    // The 1 ms target holds in release builds on an idle core; the test only guards
    // against a gross regression under a loaded test machine.
    assert!(median < 20.0, "median {median} ms");
}
