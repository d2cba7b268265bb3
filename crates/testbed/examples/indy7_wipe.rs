//! motion-rrt on a real arm (kin-urdf supplies the model, geom-gjk the collision
//! checker, both as dev-dependencies): the Indy7 of the test bed plans a free motion
//! from home to 2 mm above the start of strip 1 (RRT-Connect to a goal set of IK
//! solutions, then shortcutting and TOPP-RA timing), then the constrained wipe along
//! the strip (the strip planner on a `ToolLineConstraint`), timed at 0.1 m/s.
//!
//! `cargo run -p motion-rrt --example indy7_wipe -- [SEED]`

use geom_gjk::RobotCollider;
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::{
    RrtConnect, SimplifyConfig, StripConfig, TimingConfig, ToolLineConstraint, ToolLinePlanner,
    free_trajectory, path_length, simplify, wipe_trajectory,
};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tamp_core::{
    InverseKinematics, Kinematics, MotionPlanner, Pose, Problem, StateValidator, Termination,
};
use tamp_planner::scene::Scene;
use testbed::SceneWorld;

/// The pad's height above the whiteboard along the planned path (force control makes
/// the contact in the simulator).
const HOVER: f64 = 0.002;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let scene = Scene::from_file(assets.join("scenes/testbed.toml"))?;

    // Both arms' collision models (the Panda stands at home as an obstacle).
    let mut colliders = Vec::new();
    let mut indy = None;
    for r in &scene.robots {
        let loaded = RobotModel::load(r.urdf_path(&assets))?;
        let locked: Vec<(&str, f64)> = r
            .locked_joints
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        let model = loaded.model.with_locked_joints(&locked)?;
        let c = RobotCollider::from_kinematics(model.clone(), &loaded.geometry)?;
        colliders.push((r.name.as_str(), Arc::new(c)));
        if r.name == "indy7" {
            indy = Some(model);
        }
    }
    let model = Arc::new(indy.ok_or("the scene has no indy7")?);
    let bed = SceneWorld::new(&scene, &colliders)?;
    let checker = bed.world.checker(bed.robots["indy7"])?;
    let spec = scene.robot("indy7").ok_or("no indy7")?;
    let limits = model.joint_limits().to_vec();
    let tool = model.link_id(&spec.tool_link)?;

    // Strip 1 in the Indy7's base frame; the pad's z into the surface, y along the strip.
    let base_inv = spec.base_pose().inverse();
    let strip = scene.strips()[1];
    let lift = Vector3::z() * HOVER;
    let a = base_inv * (strip.start + lift);
    let b = base_inv * (strip.end + lift);
    let along = base_inv.rotation * strip.direction();
    let normal = base_inv.rotation * Vector3::z();
    let rot = UnitQuaternion::face_towards(&-normal, &along);
    let start_pose = Pose::from_parts(a.coords.into(), rot);

    // The goal set: a few collision-free IK solutions at the strip's start.
    let ik = IkSolver::new((*model).clone(), &spec.tool_link, IkConfig::default())?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let mut goals: Vec<Vec<f64>> = Vec::new();
    for k in 0..20 {
        let seed_q = (k == 0).then_some(spec.home.as_slice());
        if let Ok(sol) = ik.solve(&start_pose, seed_q, &mut rng)
            && checker.is_valid(&sol.q)
        {
            goals.push(sol.q);
        }
        if goals.len() == 3 {
            break;
        }
    }
    if goals.is_empty() {
        return Err("no collision-free IK solution at the strip's start".into());
    }
    println!("goal set: {} IK solutions at the strip start", goals.len());

    // Free motion: RRT-Connect to any goal, then shortcutting and timing.
    let mut rrt = RrtConnect::with_limits(limits.clone());
    let problem = Problem {
        start: spec.home.clone(),
        goals,
    };
    let t0 = Instant::now();
    let sol = rrt.solve(
        &problem,
        &checker,
        &Termination::timeout(Duration::from_secs(2)),
        &mut rng,
    )?;
    let t_plan = t0.elapsed();
    let (short, stats) = simplify(&sol.path, &checker, &SimplifyConfig::default(), &mut rng)?;
    let traj = free_trajectory(&short, &limits, &checker, &TimingConfig::default())?;
    println!(
        "RRT-Connect: {} waypoints, {:.2} rad, {:.1} ms, {} iterations (0: the direct start-goal attempt succeeded), {} validator calls; simplified to {} waypoints, {:.2} rad; TOPP-RA {:.2} s",
        sol.path.len(),
        path_length(&sol.path),
        t_plan.as_secs_f64() * 1e3,
        sol.stats.iterations,
        sol.stats.checks,
        short.len(),
        stats.length,
        traj.duration()
    );

    // The wipe: tool point on the strip's line, tool z along -normal within 0.01 rad.
    let q_start = short.last().ok_or("empty path")?.clone();
    let constraint = Arc::new(ToolLineConstraint::new(
        Arc::clone(&model),
        tool,
        Pose::identity(),
        a.coords,
        along,
        -normal,
        1e-4,
        0.01,
    )?);
    let mut strip_planner = ToolLinePlanner::new(Arc::clone(&constraint), StripConfig::default())?;
    let t0 = Instant::now();
    let wipe = strip_planner.plan(
        &q_start,
        &b.coords,
        &checker,
        &Termination::timeout(Duration::from_secs(2)),
        &mut rng,
    )?;
    let t_strip = t0.elapsed();
    let worst = wipe
        .path
        .iter()
        .map(|q| {
            let p = constraint.tool_pose(q)?.translation.vector - a.coords;
            Ok((p - along * p.dot(&along)).norm())
        })
        .collect::<Result<Vec<f64>, motion_rrt::Error>>()?
        .into_iter()
        .fold(0.0, f64::max);
    let tool_position = |q: &[f64]| -> motion_rrt::Result<Vector3<f64>> {
        Ok(constraint.tool_pose(q)?.translation.vector)
    };
    let wipe_traj = wipe_trajectory(
        &wipe.path,
        tool_position,
        &limits,
        0.1,
        &TimingConfig::default(),
    )?;
    let samples = wipe_traj.sample_at_rate(1000.0)?;
    println!(
        "strip 1 ({:.2} m): {:?} strategy, {} states in {:.2} ms, largest distance off the line {:.1e} m; timed at 0.1 m/s: {:.2} s, {} samples at 1 kHz",
        strip.length(),
        wipe.strategy,
        wipe.path.len(),
        t_strip.as_secs_f64() * 1e3,
        worst,
        wipe_traj.duration(),
        samples.len()
    );
    Ok(())
}
