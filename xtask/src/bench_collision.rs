//! `cargo xtask bench-collision [--json OUT]`: speed of geom-gjk's collision checks in
//! the test-bed world (`assets/scenes/testbed.toml`, the kin-urdf arms, 3 seeded
//! obstacles on the region).
//!
//! Measured, each call timed on its own (`Instant` around one call; the timer's own cost
//! is reported as `timer_ns_median` and not subtracted), each input timed 3 times and
//! its fastest time kept (the machine is shared), median over seeded inputs:
//! - `<arm>_config_ns_median`: a full configuration check of the arm (forward
//!   kinematics, self-collision with the allowed pairs, the world with the obstacles, the
//!   other arm at home) on random configurations within the joint limits;
//! - `naive_config_ns_median` (and per arm): the same check with every pair through
//!   parry, no broad phase and no fast path, same configurations, same run;
//! - `object_rule_ns_median`: an obstacle at a random place pose on the surface against
//!   the surface edges and the other obstacles ([`geom_gjk::TaskRules::place_ok`]);
//!   `tool_rule_ns_median`: the Panda's hand at a random pose over the region against the
//!   obstacles;
//! - `swept_rule_ns_median`: a strip's 5 cm swept box against the obstacles, over
//!   random obstacle layouts and the 3 strips.

use anyhow::{Context, Result};
use geom_gjk::{ArmChecker, CheckerOptions, RobotCollider, ToolModel};
use indicatif::ProgressBar;
use kin_urdf::RobotModel;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use serde_json::{Map, Value, json};
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;
use tamp_core::planning::{BoxSampler, uniform01};
use tamp_core::{Pose, StateSampler};
use tamp_planner::scene::Scene;
use testbed::SceneWorld;

/// Arguments of `cargo xtask bench-collision`.
#[derive(clap::Args)]
pub struct Args {
    /// Write the figures as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Configurations per arm.
    #[arg(long, default_value_t = 20_000)]
    pub configs: usize,
    /// Seed of every random input.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Every input is timed this many times; its fastest time counts (the machine is
/// shared: the minimum drops the other users' interference).
const PASSES: usize = 3;

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn time_ns<R>(f: impl FnOnce() -> R) -> f64 {
    let t = Instant::now();
    black_box(f());
    t.elapsed().as_nanos() as f64
}

fn load(scene: &Scene, assets: &std::path::Path) -> Result<Vec<(String, Arc<RobotCollider>)>> {
    let mut models = Vec::new();
    for r in &scene.robots {
        let path = r.urdf_path(assets);
        let loaded =
            RobotModel::load(&path).with_context(|| format!("loading `{}`", path.display()))?;
        let locked: Vec<(&str, f64)> = r
            .locked_joints
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let model = loaded.model.with_locked_joints(&locked)?;
        models.push((
            r.name.clone(),
            Arc::new(RobotCollider::from_kinematics(model, &loaded.geometry)?),
        ));
    }
    Ok(models)
}

/// Runs the benchmark.
pub fn run(args: Args) -> Result<()> {
    if args.configs == 0 {
        anyhow::bail!("--configs must be at least 1");
    }
    let assets = crate::repo_root().join("assets");
    let scene = Scene::from_file(assets.join("scenes/testbed.toml"))?;
    let models = load(&scene, &assets)?;
    let refs: Vec<(&str, Arc<RobotCollider>)> = models
        .iter()
        .map(|(n, m)| (n.as_str(), Arc::clone(m)))
        .collect();
    let mut bed = SceneWorld::new(&scene, &refs)?;
    let mut rng = Pcg64::seed_from_u64(args.seed);
    bed.place_obstacles(&scene, &mut rng)?;

    let mut out = Map::new();
    let mut timer: Vec<f64> = (0..10_000).map(|_| time_ns(|| 0)).collect();
    out.insert("timer_ns_median".into(), json!(median(&mut timer)));
    let bar = ProgressBar::new((PASSES * models.len() * args.configs) as u64);
    let mut naive_all = Vec::new();
    let mut rows = Vec::new();
    for (name, model) in &models {
        let id = bed.robots[name];
        let checker = ArmChecker::new(&bed.world, id, CheckerOptions::default())?;
        let kin = model.kinematics();
        let sampler = BoxSampler::new(kin.joint_limits().to_vec());
        let mut q = vec![0.0; kin.dof()];
        let qs: Vec<Vec<f64>> = (0..args.configs)
            .map(|_| {
                sampler.sample(&mut rng, &mut q);
                q.clone()
            })
            .collect();
        // warm up
        for q in qs.iter().take(1000) {
            black_box(checker.collides(q)?);
        }
        let mut fast = vec![f64::INFINITY; qs.len()];
        let mut naive = vec![f64::INFINITY; qs.len()];
        let mut fk = vec![f64::INFINITY; qs.len()];
        let mut poses = vec![Pose::identity(); kin.num_links()];
        let mut colliding = 0usize;
        for pass in 0..PASSES {
            for (i, q) in qs.iter().enumerate() {
                let mut hit = false;
                fast[i] = fast[i].min(time_ns(|| {
                    hit = matches!(checker.collides(q), Ok(true));
                }));
                let mut exact = false;
                naive[i] = naive[i].min(time_ns(|| {
                    exact = matches!(checker.collides_exact(q), Ok(true));
                }));
                anyhow::ensure!(
                    hit == exact,
                    "{name}: fast and exact checks disagree at {q:?}"
                );
                if pass == 0 {
                    colliding += usize::from(hit);
                }
                fk[i] = fk[i].min(time_ns(|| kin.link_poses(q, &mut poses)));
                bar.inc(1);
            }
        }
        naive_all.extend_from_slice(&naive);
        let (f, n, k) = (median(&mut fast), median(&mut naive), median(&mut fk));
        out.insert(format!("{name}_config_ns_median"), json!(f));
        out.insert(format!("{name}_naive_config_ns_median"), json!(n));
        out.insert(format!("{name}_fk_ns_median"), json!(k));
        out.insert(format!("{name}_speedup_vs_naive"), json!(n / f));
        out.insert(
            format!("{name}_colliding_fraction"),
            json!(colliding as f64 / qs.len() as f64),
        );
        out.insert(
            format!("{name}_pairs"),
            json!({
                "parts": checker.num_parts(),
                "self_pairs": checker.num_self_pairs(),
                "env_items": checker.num_env_items(),
            }),
        );
        rows.push((
            format!("{name} configuration check"),
            f,
            format!(
                "naive {n:.0} ns ({:.1}x), FK alone {k:.0} ns, {:.0} % colliding",
                n / f,
                100.0 * colliding as f64 / qs.len() as f64
            ),
        ));
    }
    bar.finish_and_clear();
    let naive_med = median(&mut naive_all);
    out.insert("naive_config_ns_median".into(), json!(naive_med));

    // the rules
    let rules = testbed::world::task_rules(&scene)?;
    let top = scene.surface_height();
    let half = [scene.surface.size[0] / 2.0, scene.surface.size[1] / 2.0];
    let sc = scene.surface.center;
    let random_pose = |rng: &mut Pcg64, z: f64| -> Pose {
        let x = sc[0] + (2.0 * uniform01(rng) - 1.0) * half[0];
        let y = sc[1] + (2.0 * uniform01(rng) - 1.0) * half[1];
        let yaw = (2.0 * uniform01(rng) - 1.0) * std::f64::consts::PI;
        Isometry3::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        )
    };
    let n_rule = 20_000;
    let inputs: Vec<(geom_gjk::ObjectId, Pose)> = (0..n_rule)
        .map(|i| -> Result<_> {
            let o = bed.obstacles[i % bed.obstacles.len()];
            let h = match bed.world.collider(o)?.shape() {
                tamp_core::Shape::Box { half_extents } => half_extents.z,
                _ => 0.025,
            };
            Ok((o, random_pose(&mut rng, top + h)))
        })
        .collect::<Result<_>>()?;
    let mut object = vec![f64::INFINITY; n_rule];
    let mut ok_count = 0usize;
    for pass in 0..PASSES {
        for (i, (o, p)) in inputs.iter().enumerate() {
            let mut ok = false;
            object[i] = object[i].min(time_ns(|| {
                ok = matches!(
                    rules.place_ok(&bed.world, *o, p, scene.obstacles.min_gap),
                    Ok(true)
                );
            }));
            if pass == 0 {
                ok_count += usize::from(ok);
            }
        }
    }
    let obj_med = median(&mut object);
    out.insert("object_rule_ns_median".into(), json!(obj_med));
    out.insert(
        "object_rule_feasible_fraction".into(),
        json!(ok_count as f64 / n_rule as f64),
    );
    rows.push((
        "object rule (place pose)".into(),
        obj_med,
        format!("{:.0} % feasible", 100.0 * ok_count as f64 / n_rule as f64),
    ));

    if let Some(sp) = scene.robot_with_role(tamp_planner::scene::RobotRole::Gripper) {
        let model = &models
            .iter()
            .find(|(n, _)| *n == sp.name)
            .context("gripper model")?
            .1;
        let tool = ToolModel::from_robot(model, &sp.tool_link, &sp.home)?;
        let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let poses: Vec<Pose> = (0..n_rule)
            .map(|_| {
                let z = top + 0.02 + 0.1 * uniform01(&mut rng);
                random_pose(&mut rng, z) * down
            })
            .collect();
        let mut tool_t = vec![f64::INFINITY; n_rule];
        for _ in 0..PASSES {
            for (i, p) in poses.iter().enumerate() {
                tool_t[i] = tool_t[i].min(time_ns(|| rules.tool_ok(&bed.world, &tool, p, &[])));
            }
        }
        let m = median(&mut tool_t);
        out.insert("tool_rule_ns_median".into(), json!(m));
        rows.push((
            "tool rule (gripper at a pose)".into(),
            m,
            format!("{} primitives", tool.len()),
        ));
    }

    let mut swept = Vec::new();
    let strips = scene.strips().len();
    let mut clear = 0usize;
    for layout in 0..500u64 {
        let mut b2 = SceneWorld::new(&scene, &refs)?;
        let mut r2 = Pcg64::seed_from_u64(args.seed.wrapping_add(1000 + layout));
        b2.place_obstacles(&scene, &mut r2)?;
        for k in 0..strips {
            let mut best = f64::INFINITY;
            let mut ok = false;
            for _ in 0..PASSES {
                best = best.min(time_ns(|| {
                    ok = matches!(rules.strip_clear(&b2.world, k, &[]), Ok(true));
                }));
            }
            swept.push(best);
            clear += usize::from(ok);
        }
    }
    let total = swept.len();
    let sw_med = median(&mut swept);
    out.insert("swept_rule_ns_median".into(), json!(sw_med));
    out.insert(
        "swept_rule_clear_fraction".into(),
        json!(clear as f64 / total as f64),
    );
    rows.push((
        "swept rule (strip box)".into(),
        sw_med,
        format!(
            "{:.0} % of strips clear over 500 layouts",
            100.0 * clear as f64 / total as f64
        ),
    ));
    rows.push((
        "naive configuration check (both arms)".into(),
        naive_med,
        "every pair through parry, no broad phase".into(),
    ));
    out.insert("configs_per_arm".into(), json!(args.configs));
    out.insert("seed".into(), json!(args.seed));

    outln!("{:<40} {:>12}  notes", "check", "median ns");
    for (what, ns, note) in &rows {
        outln!("{what:<40} {ns:>12.0}  {note}");
    }
    let v = Value::Object(out);
    if let Some(p) = &args.json {
        std::fs::write(p, serde_json::to_string_pretty(&v)?)
            .with_context(|| format!("writing `{}`", p.display()))?;
        eprintln!("written {}", p.display());
    }
    Ok(())
}
