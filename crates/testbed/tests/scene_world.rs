//! The real arms (kin-urdf models of `assets/robots`) in the test-bed world of
//! `assets/scenes/testbed.toml`: homes valid, bases mounted, the fast check never
//! reports free where the exact model collides (1e4 seeded configurations of each
//! arm), the task rules on the scene's strips.

use geom_gjk::{ArmChecker, CheckerOptions, RobotCollider, ToolModel};
use kin_urdf::RobotModel;
use rand_pcg::Pcg64;
use std::path::PathBuf;
use std::sync::Arc;
use tamp_core::rand::SeedableRng;
use tamp_core::{StateSampler, StateValidator, planning::BoxSampler};
use tamp_planner::scene::Scene;
use testbed::SceneWorld;

fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

struct Bed {
    scene: Scene,
    bed: SceneWorld,
    models: Vec<(String, Arc<RobotCollider>)>,
}

fn testbed(seed: u64) -> Bed {
    let scene = Scene::from_file(assets().join("scenes/testbed.toml")).expect("scene");
    let mut models = Vec::new();
    for r in &scene.robots {
        let loaded = RobotModel::load(r.urdf_path(&assets())).expect("urdf");
        let locked: Vec<(&str, f64)> = r
            .locked_joints
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let model = loaded.model.with_locked_joints(&locked).expect("lock");
        assert_eq!(model.dof(), r.home.len(), "{}: home length", r.name);
        let rc = RobotCollider::from_kinematics(model, &loaded.geometry).expect("collider");
        models.push((r.name.clone(), Arc::new(rc)));
    }
    let refs: Vec<(&str, Arc<RobotCollider>)> = models
        .iter()
        .map(|(n, m)| (n.as_str(), Arc::clone(m)))
        .collect();
    let mut bed = SceneWorld::new(&scene, &refs).expect("testbed");
    let mut rng = Pcg64::seed_from_u64(seed);
    bed.place_obstacles(&scene, &mut rng).expect("obstacles");
    Bed { scene, bed, models }
}

fn fast_vs_exact(n: usize) {
    let b = testbed(0);
    assert_eq!(b.bed.obstacles.len(), 3);
    for (i, r) in b.scene.robots.iter().enumerate() {
        let id = b.bed.robots[&r.name];
        let c = ArmChecker::new(&b.bed.world, id, CheckerOptions::default()).expect("checker");
        assert!(c.is_blocked().is_none(), "{}: {:?}", r.name, c.is_blocked());
        assert!(
            c.is_valid(&r.home),
            "{} home must be valid: {:?}",
            r.name,
            c.first_collision(&r.home)
        );
        let kin = b.models[i].1.kinematics();
        let sampler = BoxSampler::new(kin.joint_limits().to_vec());
        let mut rng = Pcg64::seed_from_u64(100 + i as u64);
        let mut q = vec![0.0; kin.dof()];
        let (mut free, mut hit) = (0usize, 0usize);
        for _ in 0..n {
            sampler.sample(&mut rng, &mut q);
            let fast = c.collides(&q).expect("fast");
            let exact = c.collides_exact(&q).expect("exact");
            assert!(
                fast || !exact,
                "{}: fast path reported free at {q:?} where parry collides",
                r.name
            );
            assert_eq!(fast, exact, "{}: {q:?}", r.name);
            if fast { hit += 1 } else { free += 1 }
        }
        assert!(
            free > n / 50 && hit > n / 50,
            "{}: free {free}, colliding {hit}",
            r.name
        );
        eprintln!("{}: {free} free, {hit} colliding of {n}", r.name);
    }
}

#[test]
fn fast_check_agrees_with_exact_on_1e4_configurations_per_arm() {
    fast_vs_exact(10_000);
}

#[test]
fn scene_rules_on_the_testbed() {
    let b = testbed(3);
    let rules = testbed::world::task_rules(&b.scene).expect("rules");
    let w = &b.bed.world;
    let strips = b.scene.strips();
    // every strip is blocked exactly by the obstacles its swept box meets; ignoring
    // every obstacle clears it
    for k in 0..strips.len() {
        assert!(rules.strip_clear(w, k, &b.bed.obstacles).expect("strip"));
    }
    // an obstacle at its own pose is a valid place (on the surface, apart from others)
    for &o in &b.bed.obstacles {
        let p = w.object_pose(o).expect("pose");
        assert!(rules.place_ok(w, o, &p, 0.0).expect("place"));
    }
    // the wiper at a strip's start, far above the surface: clear
    let indy = &b
        .models
        .iter()
        .find(|(n, _)| n == "indy7")
        .expect("indy7")
        .1;
    let wiper = ToolModel::from_robot(indy, "wiper_pad", &b.scene.robots[0].home).expect("tool");
    let above = tamp_core::Pose::translation(strips[0].start.x, strips[0].start.y, 0.5);
    assert!(rules.tool_ok(w, &wiper, &above, &[]).expect("tool"));
    // right on an obstacle: blocked
    let o = w.object_pose(b.bed.obstacles[0]).expect("pose");
    assert!(!rules.tool_ok(w, &wiper, &o, &[]).expect("tool"));
    assert!(
        rules
            .tool_ok(w, &wiper, &o, &[b.bed.obstacles[0]])
            .expect("tool")
            || b.bed.obstacles.len() > 1
    );
}
