//! Criterion benches of the configuration check of both test-bed arms (fast path and
//! the naive every-pair-through-parry reference) and of the task rules, on seeded
//! inputs. `cargo xtask bench-collision` gives the same figures as a table and JSON.

use criterion::{Criterion, criterion_group, criterion_main};
use geom_gjk::{ArmChecker, CheckerOptions, RobotCollider};
use kin_urdf::RobotModel;
use rand_pcg::Pcg64;
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use tamp_core::rand::SeedableRng;
use tamp_core::{StateSampler, planning::BoxSampler};
use tamp_planner::scene::Scene;
use testbed::SceneWorld;

fn bench(c: &mut Criterion) {
    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let scene = Scene::from_file(assets.join("scenes/testbed.toml")).expect("scene");
    let mut models = Vec::new();
    for r in &scene.robots {
        let loaded = RobotModel::load(r.urdf_path(&assets)).expect("urdf");
        let locked: Vec<(&str, f64)> = r
            .locked_joints
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let model = loaded.model.with_locked_joints(&locked).expect("lock");
        let rc = RobotCollider::from_kinematics(model, &loaded.geometry).expect("collider");
        models.push((r.name.clone(), Arc::new(rc)));
    }
    let refs: Vec<(&str, Arc<RobotCollider>)> = models
        .iter()
        .map(|(n, m)| (n.as_str(), Arc::clone(m)))
        .collect();
    let mut bed = SceneWorld::new(&scene, &refs).expect("testbed");
    let mut rng = Pcg64::seed_from_u64(0);
    bed.place_obstacles(&scene, &mut rng).expect("obstacles");
    for (name, model) in &models {
        let checker = ArmChecker::new(&bed.world, bed.robots[name], CheckerOptions::default())
            .expect("checker");
        let kin = model.kinematics();
        let sampler = BoxSampler::new(kin.joint_limits().to_vec());
        let mut q = vec![0.0; kin.dof()];
        let qs: Vec<Vec<f64>> = (0..1024)
            .map(|_| {
                sampler.sample(&mut rng, &mut q);
                q.clone()
            })
            .collect();
        let mut i = 0;
        c.bench_function(&format!("{name} configuration check"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(checker.collides(&qs[i]).expect("check"))
            })
        });
        c.bench_function(&format!("{name} naive check"), |b| {
            b.iter(|| {
                i = (i + 1) % qs.len();
                black_box(checker.collides_exact(&qs[i]).expect("check"))
            })
        });
    }
    let rules = testbed::world::task_rules(&scene).expect("rules");
    let mut k = 0;
    c.bench_function("swept rule", |b| {
        b.iter(|| {
            k = (k + 1) % 3;
            black_box(rules.strip_clear(&bed.world, k, &[]).expect("rule"))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
