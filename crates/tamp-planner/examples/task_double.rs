//! tamp-planner's task planner (the paper's Algorithm 1) on its own, on the closed-form
//! double world of `tamp_planner::task_double`: free-flying tool "arms", disc
//! obstacles, a straight-line motion planner and a line-following strip planner. Two
//! obstacles block the strips; the planner moves them and wipes every strip.
//!
//! `cargo run -p tamp-planner --example task_double -- [SEED]`
//!
//! The real test bed plugs kin-urdf, geom-gjk, motion-rrt and feasibility-svm into the
//! same `TaskPlanner::new` (see the `testbed` crate).

use rand::SeedableRng;
use tamp_core::Kinematics;
use tamp_planner::task_double::{
    DoubleStripPlanner, DoubleWorld, FreeFlyer, StraightLinePlanner, double_spec,
};
use tamp_planner::{ArmId, ArmModels, TaskPlanner, TaskPlannerConfig, Transition};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    // Two 5 cm cubes: one on the middle strip, one on the first.
    let spec = double_spec(&[
        ("A1", [0.05, 0.05, 0.05], 0.0, 0.05),
        ("A2", [0.05, 0.05, 0.05], -0.1, -0.12),
    ]);
    let world = DoubleWorld::new(spec.clone());
    let flyer = FreeFlyer::default();
    let arm = ArmModels {
        kinematics: &flyer,
        ik: &flyer,
        tool_link: 1,
        predictor: None,
    };
    let strip = DoubleStripPlanner {
        base: spec.arms[ArmId::Wiper.index()].base,
    };
    let planner = TaskPlanner::new(
        &spec,
        [arm, arm],
        &world,
        &strip,
        TaskPlannerConfig::default(),
    );
    let mut wiper = StraightLinePlanner {
        limits: flyer.joint_limits().to_vec(),
    };
    let mut gripper = wiper.clone();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let plan = planner.plan(&mut [&mut wiper, &mut gripper], &mut rng)?;
    for (i, step) in plan.steps.iter().enumerate() {
        let what = match &step.transition {
            Transition::Grasp { obstacle, .. } => {
                format!("grasp {}", spec.obstacles[*obstacle].name)
            }
            Transition::Place { obstacle, .. } => {
                format!("place {}", spec.obstacles[*obstacle].name)
            }
            Transition::Wipe { strip, .. } => format!("wipe strip {strip}"),
            Transition::Home { arm } => format!("{} home", arm.name()),
            Transition::Push {
                obstacle, distance, ..
            } => format!(
                "push {} by {:.0} mm",
                spec.obstacles[*obstacle].name,
                distance * 1e3
            ),
        };
        let segs: Vec<String> = step
            .segments
            .iter()
            .map(|s| {
                format!(
                    "{} {} {} waypoints",
                    s.arm.name(),
                    s.kind.name(),
                    s.path.len()
                )
            })
            .collect();
        println!("step {i:2}: {what:14} [{}]", segs.join(", "));
    }
    let s = &plan.stats;
    println!(
        "plan: {} steps, {} obstacle moves, {} waypoints; search {:.1} ms, {} nodes, {} motion plans ({} found), prunes: swept box {}, object/tool {}",
        plan.steps.len(),
        plan.obstacle_moves(),
        plan.segments().map(|s| s.path.len()).sum::<usize>(),
        s.time.as_secs_f64() * 1e3,
        s.nodes,
        s.motion_plans,
        s.motion_successes,
        s.swept_box.prunes,
        s.object_tool.prunes
    );
    planner
        .validate_plan(&plan)
        .map_err(|(step, seg)| format!("re-validation failed at step {step}, segment {seg}"))?;
    println!("re-validated: every segment passes its validator");
    Ok(())
}
