//! The task planner on the real test bed: plans valid end to end, deterministic,
//! timeouts honoured, infeasible jobs named.

use nalgebra::Vector3;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use std::time::Duration;
use tamp_planner::grasp::{GraspParams, grasp_modes, grasp_pose};
use tamp_planner::{
    ObstacleState, TaskError, TaskGeometry, TaskPlan, TaskPlanner, TaskPlannerConfig, TaskSpec,
    TaskState, Transition, random_obstacles,
};
use testbed::Testbed;
use testbed::bed::motion_planners;
use testbed::census::{census, far_away, grasp_funnel};

fn bed() -> Testbed {
    let root = testbed::repo_root();
    Testbed::load(
        &root.join("assets/scenes/testbed.toml"),
        &root.join("assets/models"),
    )
    .expect("the bundled test bed loads")
}

fn plan(bed: &Testbed, spec: &TaskSpec, timeout: f64, seed: u64) -> Result<TaskPlan, TaskError> {
    let geometry = bed.geometry(spec).expect("geometry");
    let strip = bed.strip_planner();
    let config = TaskPlannerConfig {
        timeout: Duration::from_secs_f64(timeout),
        ..Default::default()
    };
    let planner = TaskPlanner::new(spec, bed.arm_models(true), &geometry, &strip, config);
    let [mut w, mut g] = motion_planners(bed).expect("planners");
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let result = planner.plan(&mut [&mut w, &mut g], &mut rng);
    if let Ok(p) = &result {
        assert_eq!(
            planner.validate_plan(p),
            Ok(()),
            "every segment re-validates"
        );
    }
    result
}

#[test]
fn plans_with_three_obstacles_are_valid_end_to_end_and_deterministic() {
    let bed = bed();
    let mut srng = Pcg64Mcg::seed_from_u64(11);
    let obstacles = random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let p = plan(&bed, &spec, 30.0, 5).expect("a plan");
    let mut state = p.initial.clone();
    for step in &p.steps {
        match &step.transition {
            Transition::Place { obstacle, .. } => assert_eq!(state.held(), Some(*obstacle)),
            Transition::Grasp { obstacle, .. } => {
                assert_eq!(state.held(), None);
                assert!(matches!(
                    state.obstacles[*obstacle],
                    ObstacleState::Resting { .. }
                ));
            }
            _ => {}
        }
        for seg in &step.segments {
            assert_eq!(seg.arm, step.transition.arm());
            assert!(seg.path.len() >= 2, "a motion of fewer than two waypoints");
        }
        state = step.state.clone();
    }
    assert!(state.is_goal(), "every strip wiped");
    let again = plan(&bed, &spec, 30.0, 5).expect("a plan");
    assert_eq!(p.steps, again.steps, "same seed, same plan");
}

#[test]
fn ten_obstacles_are_cleared_and_the_plan_ends_holding_nothing() {
    let bed = bed();
    // the first 10-obstacle scene of `bench-plan --obstacles 10`
    let mut srng = Pcg64Mcg::seed_from_u64(10 << 32);
    let obstacles = random_obstacles(&bed.scene, &[("A", 7), ("B", 3)], &mut srng).expect("room");
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let p = plan(&bed, &spec, 30.0, 2).expect("a plan");
    let last = p.steps.last().map_or(&p.initial, |s| &s.state);
    assert!(last.wiped.iter().all(|w| *w), "every strip wiped");
    assert_eq!(last.held(), None, "nothing held at the end");
    assert!(
        last.obstacles
            .iter()
            .all(|o| matches!(o, ObstacleState::Resting { .. }))
    );
    assert!(p.obstacle_moves() >= 1);
    // guided by which obstacles block which strips, the search stays small
    assert!(
        p.stats.motion_plans < 1000,
        "{} motion plans",
        p.stats.motion_plans
    );
}

#[test]
fn the_job_timeout_is_honoured() {
    let bed = bed();
    let mut srng = Pcg64Mcg::seed_from_u64(3);
    let obstacles = random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let t0 = std::time::Instant::now();
    let r = plan(&bed, &spec, 0.02, 1);
    let elapsed = t0.elapsed().as_secs_f64();
    assert!(matches!(r, Err(TaskError::Timeout { .. })), "{r:?}");
    // one motion plan may run past the deadline by its own (iteration-capped) length
    assert!(elapsed < 0.02 + 0.3, "took {elapsed} s");
}

#[test]
fn the_failing_three_obstacle_scene_is_a_true_deadlock() {
    // `bench-plan --trials 100 --obstacles 3`'s one failure (job 99): each obstacle
    // alone has grasps, but with the other two in place the open fingers or the
    // hand meet a neighbour in every one of them
    let bed = bed();
    let mut srng = Pcg64Mcg::seed_from_u64(99 ^ (3 << 32));
    let obstacles = random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let geometry = bed.geometry(&spec).expect("geometry");
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let c = census(&bed, &spec, &geometry, &mut rng);
    assert_eq!(c.stuck, vec![0, 1, 2], "{:#?}", c.lines);
    let state = TaskState::initial(&spec);
    for i in 0..3 {
        let mut alone = state.clone();
        for (j, o) in alone.obstacles.iter_mut().enumerate() {
            if j != i {
                *o = ObstacleState::Resting { pose: far_away() };
            }
        }
        let n = grasp_funnel(&bed, &spec, &geometry, &alone, i, &mut rng);
        assert!(n[5] > 0, "obstacle {i} alone: {n:?}");
        let n = grasp_funnel(&bed, &spec, &geometry, &state, i, &mut rng);
        assert!(n[1] > 0 && n[2] == 0, "obstacle {i} with the others: {n:?}");
    }
    // a solvable scene: every obstacle can be taken off in turn
    let mut srng = Pcg64Mcg::seed_from_u64(3 << 32);
    let obstacles = random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let geometry = bed.geometry(&spec).expect("geometry");
    let c = census(&bed, &spec, &geometry, &mut rng);
    assert!(c.stuck.is_empty(), "{:#?}", c.lines);
}

#[test]
fn the_deadlocked_scene_is_solved_with_a_push_and_executed() {
    use testbed::exec::{ExecConfig, Executor, Faults};
    // `bench-plan --trials 100 --obstacles 3`'s job 99 (see the test above): no
    // pick-and-place plan exists; a push frees it
    let bed = bed();
    let scene_seed = 99 ^ (3u64 << 32);
    let mut srng = Pcg64Mcg::seed_from_u64(scene_seed);
    let obstacles = random_obstacles(&bed.scene, &[("A", 2), ("B", 1)], &mut srng).expect("room");
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let strip = bed.strip_planner();
    // planned as eval-wipe plans: obstacles 5 mm larger in the plane, 10 mm taller
    let geometry = bed
        .geometry_with_margins(&spec, Vector3::new(0.005, 0.005, 0.01))
        .expect("geometry");
    let run = |push: bool, timeout: f64| {
        let config = TaskPlannerConfig {
            timeout: Duration::from_secs_f64(timeout),
            push,
            ..Default::default()
        };
        let planner = TaskPlanner::new(&spec, bed.arm_models(true), &geometry, &strip, config);
        let [mut w, mut g] = motion_planners(&bed).expect("planners");
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let r = planner.plan(&mut [&mut w, &mut g], &mut rng);
        if let Ok(p) = &r {
            assert_eq!(
                planner.validate_plan(p),
                Ok(()),
                "every segment re-validates"
            );
        }
        r
    };
    match run(false, 1.0) {
        Err(TaskError::Timeout { cause, .. }) => assert!(
            matches!(cause, tamp_planner::FailureCause::GraspBlocked(_)),
            "{cause}"
        ),
        other => panic!("expected a timeout without pushes, got {other:?}"),
    }
    let p = run(true, 20.0).expect("a plan with a push");
    assert!(p.pushes() >= 1, "solved without a push");
    let last = p.steps.last().map_or(&p.initial, |s| &s.state);
    assert!(last.is_goal());
    // executed in simulation: the pushed box slides with the hand, no collision,
    // every box ends where the plan put it, every strip wiped
    let cfg = ExecConfig {
        record_hz: 5.0,
        faults: Faults::default(),
        seed: 1,
    };
    let job = testbed::job::JobPlan::new(
        &bed,
        &spec,
        &p,
        testbed::job::JobSettings::default(),
        0.0,
        Vector3::zeros(),
    )
    .expect("timed");
    let r = Executor::new(&bed, &job, &spec.obstacles, cfg)
        .and_then(|e| e.run(&job, &|_, _| {}))
        .expect("executes");
    assert_eq!(r.collision_ticks, 0, "{:#?}", r.collisions);
    assert_eq!(r.moves.len(), p.obstacle_moves() + p.pushes());
    for m in &r.moves {
        let off = (m.to[0] - m.planned[0]).hypot(m.to[1] - m.planned[1]);
        assert!(
            off < 0.005,
            "obstacle {} ends {off} m from the plan",
            m.obstacle
        );
    }
    assert_eq!(r.strips.len(), spec.strips.len());
}

#[test]
fn the_tool_rule_keeps_the_fingers_out_of_the_surface() {
    let bed = bed();
    let mut srng = Pcg64Mcg::seed_from_u64(3);
    let mut obstacles = random_obstacles(&bed.scene, &[("A", 1)], &mut srng).expect("room");
    obstacles[0].initial = tamp_core::Pose::translation(0.0, 0.0, 0.035);
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    let geometry = bed.geometry(&spec).expect("geometry");
    let state = TaskState::initial(&spec);
    let size = spec.obstacles[0].size;
    let tool_of = |normal_axis: usize, closing_axis: usize, tilt: f64| {
        let mode = grasp_modes(&size, &spec.grasp)
            .into_iter()
            .map(|(m, _)| m)
            .find(|m| m.normal_axis == normal_axis && m.positive && m.closing_axis == closing_axis)
            .expect("mode");
        let params = GraspParams {
            mode,
            tilt,
            slide: 0.0,
        };
        spec.obstacles[0].initial * grasp_pose(&size, &params, &spec.grasp)
    };
    // from the top, closing along x: clear
    assert!(geometry.grasp_clear(&state, 0, &tool_of(2, 0, 0.0)));
    // from the side, closing up and down: a finger under the cube, in the surface
    assert!(!geometry.grasp_clear(&state, 0, &tool_of(0, 2, 0.0)));
    // from the side, closing across and tilted 45 deg from above: clear
    let above = tool_of(0, 1, std::f64::consts::FRAC_PI_4);
    let below = tool_of(0, 1, -std::f64::consts::FRAC_PI_4);
    let (hi, lo) = if (above.rotation * Vector3::z()).z < (below.rotation * Vector3::z()).z {
        (above, below)
    } else {
        (below, above)
    };
    assert!(geometry.grasp_clear(&state, 0, &hi), "approach from above");
    // the same tilt from below puts the hand into the surface
    assert!(!geometry.grasp_clear(&state, 0, &lo), "approach from below");
}

#[test]
fn an_obstacle_too_wide_to_grasp_is_named() {
    let bed = bed();
    let mut srng = Pcg64Mcg::seed_from_u64(3);
    let mut obstacles = random_obstacles(&bed.scene, &[("A", 1)], &mut srng).expect("room");
    // every face 9 x 9 cm: wider than the open gripper
    obstacles[0].size = nalgebra::Vector3::new(0.09, 0.09, 0.09);
    obstacles[0].initial.translation.vector = nalgebra::Vector3::new(0.0, 0.0, 0.055);
    obstacles[0].name = "wide".into();
    let spec = TaskSpec::from_scene(&bed.scene, obstacles).expect("spec");
    match plan(&bed, &spec, 5.0, 1) {
        Err(TaskError::Ungraspable { obstacle, .. }) => assert_eq!(obstacle, "wide"),
        other => panic!("expected Ungraspable, got {other:?}"),
    }
}
