//! The task planner on the closed-form test bed of `testing::task_double`.

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::time::{Duration, Instant};
use tamp_core::Kinematics;
use tamp_planner::task_double::{
    DoubleStripPlanner, DoubleWorld, FreeFlyer, StraightLinePlanner, double_spec,
};
use tamp_planner::{
    ArmId, FailureCause, ObstacleState, RuleSwitches, TaskError, TaskGeometry, TaskPlan,
    TaskPlanner, TaskPlannerConfig, TaskSpec, Transition,
};

fn plan(
    spec: &TaskSpec,
    config: TaskPlannerConfig,
    seed: u64,
) -> (Result<TaskPlan, TaskError>, DoubleWorld) {
    let world = DoubleWorld::new(spec.clone());
    let flyer = FreeFlyer::default();
    let arm = flyer.arm_models();
    let strip = DoubleStripPlanner {
        base: spec.arms[ArmId::Wiper.index()].base,
    };
    let planner = TaskPlanner::new(spec, [arm, arm], &world, &strip, config);
    let mut wiper = StraightLinePlanner {
        limits: flyer.joint_limits().to_vec(),
    };
    let mut gripper = wiper.clone();
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let result = planner.plan(&mut [&mut wiper, &mut gripper], &mut rng);
    if let Ok(p) = &result {
        assert_eq!(planner.validate_plan(p), Ok(()), "plan re-validation");
    }
    (result, world)
}

/// Replays the plan: every strip wiped, each wipe done with its strip clear, held
/// objects consistent (grasped before placed, one at a time).
fn check_plan(plan: &TaskPlan, world: &DoubleWorld) {
    let mut state = plan.initial.clone();
    for step in &plan.steps {
        match &step.transition {
            Transition::Wipe { strip, .. } => {
                // obstacles only: the gripper parked at home is out of the way
                let mut parked = state.clone();
                parked.arms[1] = world.spec.arms[1].home.clone();
                assert!(
                    world.strip_clear(&parked, *strip, 0.05),
                    "wiped a blocked strip"
                );
            }
            Transition::Place { obstacle, .. } => {
                assert_eq!(state.held(), Some(*obstacle), "placed what was not held");
            }
            Transition::Grasp { obstacle, .. } => {
                assert_eq!(state.held(), None, "grasped while holding");
                assert!(matches!(
                    state.obstacles[*obstacle],
                    ObstacleState::Resting { .. }
                ));
            }
            Transition::Home { .. } => {}
            Transition::Push { obstacle, .. } => {
                assert_eq!(state.held(), None, "pushed while holding");
                assert!(matches!(
                    state.obstacles[*obstacle],
                    ObstacleState::Resting { .. }
                ));
            }
        }
        for seg in &step.segments {
            assert!(seg.path.len() >= 2, "a motion of fewer than two waypoints");
            assert_eq!(seg.arm, step.transition.arm());
        }
        state = step.state.clone();
    }
    assert!(state.is_goal());
}

#[test]
fn an_empty_surface_is_wiped_strip_by_strip() {
    let spec = double_spec(&[]);
    let (r, world) = plan(&spec, TaskPlannerConfig::default(), 1);
    let p = r.expect("plan");
    check_plan(&p, &world);
    let wipes = p
        .steps
        .iter()
        .filter(|s| matches!(s.transition, Transition::Wipe { .. }))
        .count();
    assert_eq!(wipes, 3);
    assert_eq!(p.obstacle_moves(), 0);
}

#[test]
fn obstacles_on_strips_are_moved_before_wiping() {
    let spec = double_spec(&[
        ("A1", [0.05, 0.05, 0.05], 0.0, 0.1),
        ("B1", [0.10, 0.05, 0.05], -0.1, -0.15),
    ]);
    let (r, world) = plan(&spec, TaskPlannerConfig::default(), 7);
    let p = r.expect("plan");
    check_plan(&p, &world);
    assert!(p.obstacle_moves() >= 2, "both obstacles block a strip");
    let s = &p.stats;
    for rule in [s.swept_box, s.object_tool] {
        assert!(rule.runs > 0 && rule.prunes <= rule.runs);
    }
    assert!(s.motion_plans >= s.motion_successes && s.motion_successes as usize + 1 >= s.nodes);
}

#[test]
fn the_same_seed_gives_the_same_plan() {
    let spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.1, 0.0)]);
    let (a, _) = plan(&spec, TaskPlannerConfig::default(), 3);
    let (b, _) = plan(&spec, TaskPlannerConfig::default(), 3);
    let (a, b) = (a.expect("plan"), b.expect("plan"));
    assert_eq!(a.steps, b.steps);
    assert_eq!(a.stats.motion_plans, b.stats.motion_plans);
}

#[test]
fn without_rules_the_job_is_still_solved_but_more_motion_plans_fail() {
    let spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.0, 0.0)]);
    let mut with = 0;
    let mut without = 0;
    for seed in 0..10 {
        let (a, world) = plan(&spec, TaskPlannerConfig::default(), seed);
        let a = a.expect("plan with rules");
        check_plan(&a, &world);
        with += a.stats.motion_plans - a.stats.motion_successes;
        let cfg = TaskPlannerConfig {
            rules: RuleSwitches::NONE,
            ..Default::default()
        };
        let (b, world) = plan(&spec, cfg, seed);
        let b = b.expect("plan without rules");
        check_plan(&b, &world);
        without += b.stats.motion_plans - b.stats.motion_successes;
        assert_eq!(b.stats.swept_box.runs, 0);
    }
    assert!(
        without > 2 * with,
        "rules should save failed motion plans: {with} vs {without}"
    );
}

#[test]
fn an_obstacle_too_wide_to_grasp_is_reported_at_once() {
    let spec = double_spec(&[("big", [0.10, 0.10, 0.10], 0.0, 0.0)]);
    let t0 = Instant::now();
    let (r, _) = plan(&spec, TaskPlannerConfig::default(), 1);
    match r {
        Err(TaskError::Ungraspable {
            obstacle, strip, ..
        }) => {
            assert_eq!(obstacle, "big");
            assert!(strip <= 2);
        }
        other => panic!("expected Ungraspable, got {other:?}"),
    }
    assert!(t0.elapsed() < Duration::from_millis(100));
}

#[test]
fn nowhere_to_put_an_obstacle_times_out_naming_it() {
    // a surface 20 cm wide: wherever the cube goes it overlaps the middle strip, which
    // it blocks, so it can never be put out of the way
    let mut spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.0, 0.0)]);
    spec.surface.half_size = [0.1, 0.25];
    let timeout = Duration::from_millis(300);
    let cfg = TaskPlannerConfig {
        timeout,
        ..Default::default()
    };
    let t0 = Instant::now();
    let (r, _) = plan(&spec, cfg, 1);
    let elapsed = t0.elapsed();
    match r {
        Err(TaskError::Timeout { cause, stats }) => {
            assert_eq!(cause, FailureCause::NoFreePlace("A1".into()));
            assert!(stats.swept_box.prunes > 0);
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(
        elapsed < timeout + Duration::from_millis(100),
        "{elapsed:?}"
    );
}
