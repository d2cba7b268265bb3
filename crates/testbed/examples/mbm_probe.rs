//! Probe of the validator costs on one MotionBenchMaker problem (development aid): the
//! exact, clearance and batch checkers timed on its start state, along its start-goal
//! segment and on the segment, and their agreement on random states:
//! `cargo run --release -p motion-rrt --example mbm_probe -- FILE INDEX`.

use geom_gjk::{CollisionWorld, RobotCollider};
use kin_urdf::RobotModel;
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use std::time::Instant;
use tamp_core::{Kinematics, MotionValidator, Pose, Shape, StateValidator};

fn pose(p: &serde_json::Value, q: &serde_json::Value) -> Pose {
    let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap_or(0.0);
    let rot = UnitQuaternion::from_quaternion(Quaternion::new(f(q, 3), f(q, 0), f(q, 1), f(q, 2)));
    Pose::from_parts(Translation3::new(f(p, 0), f(p, 1), f(p, 2)), rot)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let file = args.get(1).ok_or("FILE")?;
    let index: usize = args.get(2).map_or(Ok(0), |s| s.parse())?;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let urdf = root.join("assets/robots/panda/panda.urdf");
    let loaded = RobotModel::load(&urdf)?;
    let text = std::fs::read_to_string(&urdf)?.replace(
        r#"<limit lower="0" upper="0.04""#,
        r#"<limit lower="0" upper="0.065""#,
    );
    let model = RobotModel::from_urdf_str(&text)?.with_locked_joints(&[
        ("panda_finger_joint1", 0.065),
        ("panda_finger_joint2", 0.065),
    ])?;
    let mut geometry = model.geometry();
    geometry.allowed = loaded.geometry.allowed.clone();
    println!(
        "{} shapes, {} links",
        geometry.shapes.len(),
        model.num_links()
    );
    let robot = Arc::new(RobotCollider::from_kinematics(model, &geometry)?);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(file)?)?;
    let p = &v["problems"][index];
    let mut w = CollisionWorld::new();
    let empty = vec![];
    for (i, b) in p["box"].as_array().unwrap_or(&empty).iter().enumerate() {
        let h = &b["half_extents"];
        let he = Vector3::new(
            h[0].as_f64().unwrap_or(0.0),
            h[1].as_f64().unwrap_or(0.0),
            h[2].as_f64().unwrap_or(0.0),
        );
        w.add_static(
            &format!("b{i}"),
            &Shape::Box { half_extents: he },
            pose(&b["position"], &b["orientation_quat_xyzw"]),
        )?;
    }
    for (i, c) in p["cylinder"]
        .as_array()
        .unwrap_or(&empty)
        .iter()
        .enumerate()
    {
        let shape = Shape::Cylinder {
            half_length: 0.5 * c["length"].as_f64().unwrap_or(0.0),
            radius: c["radius"].as_f64().unwrap_or(0.0),
        };
        w.add_static(
            &format!("c{i}"),
            &shape,
            pose(&c["position"], &c["orientation_quat_xyzw"]),
        )?;
    }
    let q = |x: &serde_json::Value| -> Vec<f64> {
        x.as_array()
            .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
            .unwrap_or_default()
    };
    let start = q(&p["start"]);
    let goal = q(&p["goals"][0]);
    let id = w.add_robot("panda", robot, Pose::identity(), &start)?;
    let checker = geom_gjk::ArmChecker::new(
        &w,
        id,
        geom_gjk::CheckerOptions::default()
            .with_resolution(0.005)
            .with_padding(0.0025),
    )?;
    println!("reach {:?}", checker.joint_reach());
    println!("steps start->goal {}", checker.motion_steps(&start, &goal));
    let clear = geom_gjk::ClearanceChecker::from_checker(&checker);
    let batch = geom_gjk::BatchChecker::from_checker(&checker)?;
    let no_counts = || (0, 0);
    probe("exact", &checker, &no_counts, &start, &goal);
    probe(
        "clearance",
        &clear,
        &|| clear.states_checked(),
        &start,
        &goal,
    );
    probe("batch", &batch, &|| batch.states_checked(), &start, &goal);
    // agreement with the exact checker on random states (xorshift, seeded)
    let lim = checker.robot().kinematics().joint_limits().to_vec();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut agree, mut valid, n) = (0, 0, 5000);
    for _ in 0..n {
        let q: Vec<f64> = lim
            .iter()
            .map(|l| l.lower + rnd() * (l.upper - l.lower))
            .collect();
        let a = checker.is_valid(&q);
        agree += usize::from(a == clear.is_valid(&q) && a == batch.is_valid(&q));
        valid += usize::from(a);
    }
    println!("random states: all three agree on {agree}/{n} ({valid} valid)");
    // the batch checker on random segments of at most 2 rad from valid states: the
    // cost per check_motion and per bounded state
    let mut segs = Vec::new();
    while segs.len() < 400 {
        let a: Vec<f64> = lim
            .iter()
            .map(|l| l.lower + rnd() * (l.upper - l.lower))
            .collect();
        if !checker.is_valid(&a) {
            continue;
        }
        let d: Vec<f64> = a.iter().map(|_| rnd() - 0.5).collect();
        let len = d.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-9);
        let f = 2.0 * rnd() / len;
        let b: Vec<f64> = a
            .iter()
            .zip(&d)
            .zip(&lim)
            .map(|((x, dx), l)| (x + f * dx).clamp(l.lower, l.upper))
            .collect();
        segs.push((a, b));
    }
    let before = batch.states_checked();
    let reps = 20;
    let t0 = Instant::now();
    let mut ok = 0;
    for _ in 0..reps {
        for (a, b) in &segs {
            ok += usize::from(batch.check_motion(a, b).is_valid());
        }
    }
    let us = t0.elapsed().as_secs_f64() * 1e6 / (reps * segs.len()) as f64;
    let after = batch.states_checked();
    let states = (after.0 - before.0) as f64 / (reps * segs.len()) as f64;
    println!(
        "batch on {} random segments (<= 2 rad): {us:.2} us per check_motion, {states:.1} states each, {:.0} ns per state, {:.0} % valid",
        segs.len(),
        1e3 * us / states,
        100.0 * ok as f64 / (reps * segs.len()) as f64
    );
    Ok(())
}

/// Times `v` on the start state, states along the start-goal segment and the segment
/// itself; `counts` gives its (bounded, exact) state counters.
fn probe<V: StateValidator + MotionValidator>(
    name: &str,
    v: &V,
    counts: &dyn Fn() -> (u64, u64),
    start: &[f64],
    goal: &[f64],
) {
    let n = 2000;
    let t0 = Instant::now();
    let ok = (0..n).filter(|_| v.is_valid(start)).count();
    let at_start = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
    let t0 = Instant::now();
    let along = (0..n)
        .filter(|i| {
            let t = *i as f64 / n as f64;
            let q: Vec<f64> = start
                .iter()
                .zip(goal)
                .map(|(a, b)| a + t * (b - a))
                .collect();
            v.is_valid(&q)
        })
        .count();
    let on_segment = t0.elapsed().as_secs_f64() * 1e6 / n as f64;
    let before = counts();
    let reps = 200;
    let t0 = Instant::now();
    let valid = (0..reps)
        .filter(|_| v.check_motion(start, goal).is_valid())
        .count();
    let motion = t0.elapsed().as_secs_f64() * 1e6 / reps as f64;
    let after = counts();
    println!(
        "{name}: is_valid(start) {at_start:.3} us ({ok}/{n}), along the segment {on_segment:.3} us \
         ({along}/{n} valid), check_motion {motion:.1} us ({valid}/{reps} valid, {:.0} states, \
         {:.1} exact each)",
        (after.0 - before.0) as f64 / reps as f64,
        (after.1 - before.1) as f64 / reps as f64,
    );
}
