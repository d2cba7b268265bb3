//! Probe of the validator costs on one MotionBenchMaker problem (development aid):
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
    let t0 = Instant::now();
    let mut n = 0;
    for _ in 0..10000 {
        n += usize::from(checker.is_valid(&start));
    }
    println!(
        "is_valid(start) {:.3} us ({n})",
        t0.elapsed().as_secs_f64() * 100.0
    );
    // random-ish states along the segment
    let t0 = Instant::now();
    let mut m = 0;
    let k = 2000;
    let mut x = vec![0.0; 7];
    for i in 0..k {
        let t = i as f64 / k as f64;
        for j in 0..7 {
            x[j] = start[j] + t * (goal[j] - start[j]);
        }
        m += usize::from(checker.is_valid(&x));
    }
    println!(
        "is_valid along segment {:.3} us ({m}/{k} valid)",
        t0.elapsed().as_secs_f64() * 1e6 / k as f64
    );
    let t0 = Instant::now();
    let r = checker.check_motion(&start, &goal);
    println!(
        "check_motion {:?} in {:.1} us",
        r,
        t0.elapsed().as_secs_f64() * 1e6
    );
    let clear = geom_gjk::ClearanceChecker::from_checker(&checker);
    let reps = 200;
    let t0 = Instant::now();
    let mut ok = 0;
    for _ in 0..reps {
        ok += usize::from(clear.check_motion(&start, &goal).is_valid());
    }
    let (b, e) = clear.states_checked();
    println!(
        "clearance check_motion {ok}/{reps} valid, {:.1} us each, {:.0} states each ({:.1} exact), {:.3} us/state",
        t0.elapsed().as_secs_f64() * 1e6 / reps as f64,
        b as f64 / reps as f64,
        e as f64 / reps as f64,
        t0.elapsed().as_secs_f64() * 1e6 / b as f64
    );
    let t0 = Instant::now();
    let mut m = 0;
    for i in 0..k {
        let t = i as f64 / k as f64;
        for j in 0..7 {
            x[j] = start[j] + t * (goal[j] - start[j]);
        }
        m += usize::from(clear.is_valid(&x));
    }
    println!(
        "clearance is_valid along segment {:.3} us ({m}/{k} valid)",
        t0.elapsed().as_secs_f64() * 1e6 / k as f64
    );
    let batch = geom_gjk::BatchChecker::from_checker(&checker)?;
    if let Ok(mode) = std::env::var("PROBE") {
        let n = 20000;
        let t0 = Instant::now();
        let mut ok = 0;
        for _ in 0..n {
            ok += usize::from(match mode.as_str() {
                "valid" => batch.is_valid(&start),
                _ => batch.check_motion(&start, &goal).is_valid(),
            });
        }
        println!(
            "{mode}: {:.3} us ({ok}/{n}), {:?} states",
            t0.elapsed().as_secs_f64() * 1e6 / n as f64,
            batch.states_checked()
        );
        return Ok(());
    }
    println!("{batch:?}");
    let t0 = Instant::now();
    let mut ok = 0;
    for _ in 0..reps {
        ok += usize::from(batch.check_motion(&start, &goal).is_valid());
    }
    let (b, e) = batch.states_checked();
    println!(
        "batch check_motion {ok}/{reps} valid, {:.1} us each, {:.0} states each ({:.1} exact), {:.3} us/state",
        t0.elapsed().as_secs_f64() * 1e6 / reps as f64,
        b as f64 / reps as f64,
        e as f64 / reps as f64,
        t0.elapsed().as_secs_f64() * 1e6 / b as f64
    );
    let t0 = Instant::now();
    let mut ok = 0;
    for _ in 0..20000 {
        ok += usize::from(batch.is_valid(&start));
    }
    println!(
        "batch is_valid(start) {:.3} us ({ok})",
        t0.elapsed().as_secs_f64() * 1e6 / 20000.0
    );
    // agreement with the exact checker on random states
    let lim = checker.robot().kinematics().joint_limits().to_vec();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut agree, mut n, mut valid) = (0, 0, 0);
    let t0 = Instant::now();
    let mut tb = 0.0;
    for _ in 0..5000 {
        let q: Vec<f64> = lim
            .iter()
            .map(|l| l.lower + rnd() * (l.upper - l.lower))
            .collect();
        let a = checker.is_valid(&q);
        let t1 = Instant::now();
        let bb = batch.is_valid(&q);
        tb += t1.elapsed().as_secs_f64();
        agree += usize::from(a == bb);
        valid += usize::from(a);
        n += 1;
    }
    println!(
        "random states: {agree}/{n} agree ({valid} valid), batch is_valid {:.3} us, total {:.1} ms",
        tb * 1e6 / n as f64,
        t0.elapsed().as_secs_f64() * 1e3
    );
    Ok(())
}
