//! The test bed's collision world over geom-gjk: the collision world
//! of `assets/scenes/testbed.toml` with both arms at home and three seeded obstacles;
//! the fast configuration check of each arm against the exact (parry) check on random
//! configurations, the first colliding pair of one, a joint-space motion check, and
//! the task rules (place, swept box over each strip).
//!
//! `cargo run -p testbed --example testbed_world -- [SEED]`

use geom_gjk::{ArmChecker, CheckerOptions, CollisionPair, PartSource, RobotCollider};
use kin_urdf::RobotModel;
use rand::SeedableRng;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;
use tamp_core::planning::BoxSampler;
use tamp_core::{MotionValidator, Pose, StateSampler, StateValidator};
use tamp_planner::scene::Scene;
use testbed::SceneWorld;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(0), |s| s.parse())?;
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let scene = Scene::from_file(assets.join("scenes/testbed.toml"))?;

    // One collision model per scene robot: the URDF's primitives, the allowed pairs of
    // allowed_collisions.toml, the locked joints of the scene (the Panda's fingers).
    let mut models = Vec::new();
    for r in &scene.robots {
        let loaded = RobotModel::load(r.urdf_path(&assets))?;
        let locked: Vec<(&str, f64)> = r
            .locked_joints
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let model = loaded.model.with_locked_joints(&locked)?;
        let collider = RobotCollider::from_kinematics(model, &loaded.geometry)?;
        println!(
            "{}: {} primitives, {} self pairs checked",
            r.name,
            collider.parts().len(),
            collider.self_pairs().len()
        );
        models.push((r.name.as_str(), Arc::new(collider)));
    }
    let mut bed = SceneWorld::new(&scene, &models)?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    bed.place_obstacles(&scene, &mut rng)?;
    for &id in &bed.obstacles {
        let p = bed.world.object_pose(id)?.translation.vector;
        println!(
            "obstacle {} at ({:.3}, {:.3})",
            bed.world.object_name(id)?,
            p.x,
            p.y
        );
    }

    for r in &scene.robots {
        let checker = ArmChecker::new(&bed.world, bed.robots[&r.name], CheckerOptions::default())?;
        let kin = Arc::clone(checker.robot().kinematics());
        println!(
            "\n{}: home valid {}, smallest distance of any checked pair at home (self pairs included) {:.3} m",
            r.name,
            checker.is_valid(&r.home),
            checker.min_distance(&r.home)?
        );
        // Random configurations in the joint limits: fast check vs exact check.
        let sampler = BoxSampler::new(kin.joint_limits().to_vec());
        let mut q = vec![0.0; kin.dof()];
        let n = 2000;
        let (mut hits, mut disagree, mut first) = (0, 0, None);
        let (mut t_fast, mut t_exact) = (0.0, 0.0);
        for _ in 0..n {
            sampler.sample(&mut rng, &mut q);
            let t0 = Instant::now();
            let fast = checker.collides(&q)?;
            t_fast += t0.elapsed().as_secs_f64();
            let t0 = Instant::now();
            let exact = checker.collides_exact(&q)?;
            t_exact += t0.elapsed().as_secs_f64();
            hits += usize::from(fast);
            disagree += usize::from(fast != exact);
            if fast && first.is_none() {
                first = checker.first_collision(&q)?;
            }
        }
        println!(
            "  {n} random configurations: {:.1} % in collision, fast and exact disagree on {disagree}; {:.2} us vs {:.2} us per check (this build)",
            100.0 * hits as f64 / n as f64,
            1e6 * t_fast / n as f64,
            1e6 * t_exact / n as f64
        );
        if let Some(pair) = &first {
            println!(
                "  first colliding pair of the first hit: {}",
                describe(&bed, &checker, pair)?
            );
        }
        // A straight joint-space motion from home to a random configuration.
        sampler.sample(&mut rng, &mut q);
        let m = checker.check_motion(&r.home, &q);
        println!(
            "  home -> random configuration: {} ({} states checked at 5 mm)",
            if m.is_valid() { "free" } else { "blocked" },
            checker.motion_steps(&r.home, &q)
        );
    }

    // The task rules: place an obstacle, and the 5 cm swept box over each strip.
    let rules = testbed::world::task_rules(&scene)?;
    let a1 = bed.obstacles[0];
    let z = rules.surface_height() + 0.025;
    for (x, y) in [(0.25, 0.35), (0.0, 0.0), (0.5, 0.0)] {
        let ok = rules.place_ok(&bed.world, a1, &Pose::translation(x, y, z), 0.005)?;
        println!("place A1 at ({x:.2}, {y:.2}): {ok}");
    }
    for k in 0..scene.strips().len() {
        println!(
            "strip {k} clear of obstacles: {}",
            rules.strip_clear(&bed.world, k, &[])?
        );
    }
    Ok(())
}

/// Names the two sides of a colliding pair.
fn describe(
    bed: &SceneWorld,
    checker: &ArmChecker,
    pair: &CollisionPair,
) -> Result<String, geom_gjk::Error> {
    let robot = checker.robot();
    let part = |p: &PartSource| -> Result<String, geom_gjk::Error> {
        Ok(match p {
            PartSource::Link(i) => robot.geometry().link_names[robot.parts()[*i].link].clone(),
            PartSource::Object(id) => bed.world.object_name(*id)?.to_owned(),
        })
    };
    Ok(match pair {
        CollisionPair::SelfCollision(a, b) => format!("self: {} - {}", part(a)?, part(b)?),
        CollisionPair::Environment(a, e) | CollisionPair::Blocked(a, e) => {
            let other = match e {
                geom_gjk::EnvSource::Object(id) => bed.world.object_name(*id)?.to_owned(),
                geom_gjk::EnvSource::Robot(id, _) => bed
                    .robots
                    .iter()
                    .find(|(_, r)| *r == id)
                    .map_or_else(|| "another robot".to_owned(), |(n, _)| n.clone()),
            };
            format!("{} - {other}", part(a)?)
        }
    })
}
