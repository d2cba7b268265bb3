//! The search's guidance on the closed-form double world: goal states hold
//! nothing, obstacles off the strips are left alone, grasp modes by face.
use super::*;
use crate::task_double::{
    DoubleStripPlanner, DoubleWorld, FreeFlyer, StraightLinePlanner, double_spec,
};
use rand::SeedableRng;

fn plan(spec: &TaskSpec, config: TaskPlannerConfig, seed: u64) -> Result<TaskPlan, TaskError> {
    plan_in(spec, &DoubleWorld::new(spec.clone()), config, seed)
}

/// A job planned on `geometry` (the double world or a narrowing of it), the plan
/// re-validated.
fn plan_in(
    spec: &TaskSpec,
    geometry: &dyn TaskGeometry,
    config: TaskPlannerConfig,
    seed: u64,
) -> Result<TaskPlan, TaskError> {
    let flyer = FreeFlyer::default();
    let arm = flyer.arm_models();
    let strip = DoubleStripPlanner {
        base: spec.arms[ArmId::Wiper.index()].base,
    };
    let planner = TaskPlanner::new(spec, [arm, arm], geometry, &strip, config);
    let mut wiper = StraightLinePlanner {
        limits: flyer.joint_limits().to_vec(),
    };
    let mut gripper = wiper.clone();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let r = planner.plan(&mut [&mut wiper, &mut gripper], &mut rng);
    if let Ok(p) = &r {
        assert_eq!(planner.validate_plan(p), Ok(()));
    }
    r
}

fn final_state(p: &TaskPlan) -> &TaskState {
    p.steps.last().map_or(&p.initial, |s| &s.state)
}

#[test]
fn a_state_holding_an_obstacle_is_no_goal() {
    let spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.0, 0.0)]);
    let mut s = TaskState::initial(&spec);
    s.wiped.iter_mut().for_each(|w| *w = true);
    assert!(s.is_goal());
    s.obstacles[0] = ObstacleState::Held {
        grasp: Pose::identity(),
        params: GraspParams {
            mode: grasp_modes(&spec.obstacles[0].size, &spec.grasp)[0].0,
            tilt: 0.0,
            slide: 0.0,
        },
    };
    assert!(!s.is_goal());
}

#[test]
fn plans_end_with_every_obstacle_put_down() {
    // the job of the `task_double` example, whose seed 1 used to end holding A2
    let spec = double_spec(&[
        ("A1", [0.05, 0.05, 0.05], 0.0, 0.05),
        ("A2", [0.05, 0.05, 0.05], -0.1, -0.12),
    ]);
    for seed in 0..20 {
        for rules in [RuleSwitches::ALL, RuleSwitches::NONE] {
            let cfg = TaskPlannerConfig {
                rules,
                ..Default::default()
            };
            let p = plan(&spec, cfg, seed).expect("a plan");
            let last = final_state(&p);
            assert!(last.wiped.iter().all(|w| *w));
            assert_eq!(last.held(), None, "seed {seed}: the plan ends holding");
            let mut held = None;
            for step in &p.steps {
                match step.transition {
                    Transition::Grasp { obstacle, .. } => held = Some(obstacle),
                    Transition::Place { obstacle, .. } => {
                        assert_eq!(held.take(), Some(obstacle));
                    }
                    _ => {}
                }
            }
            assert_eq!(held, None, "seed {seed}: a grasp without its place");
        }
    }
}

#[test]
fn obstacles_off_the_strips_stay_where_they_are_or_are_pruned() {
    // two cubes block strips, four rest beside the region: only the two move
    let spec = double_spec(&[
        ("A1", [0.05, 0.05, 0.05], 0.0, 0.1),
        ("A2", [0.05, 0.05, 0.05], -0.1, -0.15),
        ("F1", [0.05, 0.05, 0.05], 0.3, 0.3),
        ("F2", [0.05, 0.05, 0.05], 0.3, -0.3),
        ("F3", [0.05, 0.05, 0.05], -0.3, 0.3),
        ("F4", [0.05, 0.05, 0.05], -0.3, -0.3),
    ]);
    let moved = |p: &TaskPlan| -> Vec<usize> {
        p.steps
            .iter()
            .filter_map(|s| match s.transition {
                Transition::Grasp { obstacle, .. } | Transition::Push { obstacle, .. } => {
                    Some(obstacle)
                }
                _ => None,
            })
            .collect()
    };
    // the search alone takes one of them now and then; the pruning takes those out
    let (mut needless, mut unpruned, mut plans, mut pruned) = (0, 0, 0, 0);
    for seed in 0..20 {
        let raw = TaskPlannerConfig {
            prune: false,
            ..Default::default()
        };
        unpruned += moved(&plan(&spec, raw, seed).expect("a plan"))
            .iter()
            .filter(|o| **o >= 2)
            .count();
        let p = plan(&spec, TaskPlannerConfig::default(), seed).expect("a plan");
        plans += p.stats.motion_plans;
        pruned += p.stats.pruned_steps;
        let m = moved(&p);
        assert!(m.contains(&0) && m.contains(&1), "{m:?}");
        needless += m.iter().filter(|o| **o >= 2).count();
    }
    eprintln!(
        "{unpruned} needless moves unpruned, {needless} left after pruning ({pruned} steps out), {plans} motion plans in 20 jobs"
    );
    assert_eq!(needless, 0, "{needless} needless moves in 20 jobs");
    assert!(unpruned > 0 && pruned >= unpruned, "{unpruned} / {pruned}");
    assert!(plans <= 20 * 40, "{plans} motion plans in 20 jobs");
}

#[test]
fn places_keep_room_for_the_fingers_around_obstacles_still_to_move() {
    let spec = double_spec(&[
        ("A1", [0.05, 0.05, 0.05], 0.0, 0.0),
        ("A2", [0.05, 0.05, 0.05], 0.3, 0.3),
    ]);
    let world = DoubleWorld::new(spec.clone());
    let flyer = FreeFlyer::default();
    let arm = flyer.arm_models();
    let strip = DoubleStripPlanner::default();
    let planner = TaskPlanner::new(
        &spec,
        [arm, arm],
        &world,
        &strip,
        TaskPlannerConfig::default(),
    );
    let mut state = TaskState::initial(&spec);
    state.obstacles[1] = ObstacleState::Held {
        grasp: Pose::identity(),
        params: GraspParams {
            mode: grasp_modes(&spec.obstacles[1].size, &spec.grasp)[0].0,
            tilt: 0.0,
            slide: 0.0,
        },
    };
    let blocking = planner.blocking_of(&state);
    assert_eq!(blocking, vec![0b010, 0]);
    let r = footprint_radius(&spec.obstacles[0].size);
    assert!((r - 0.5 * 0.05f64.hypot(0.05)).abs() < 1e-12);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let (mut places, mut close) = (0, 0);
    for _ in 0..2000 {
        if let Some(Transition::Place { x, y, .. }) =
            planner.sample_transition(&state, &blocking, &mut rng)
        {
            places += 1;
            if x.hypot(y) < 2.0 * r + FINGER_ROOM {
                close += 1;
            }
        }
    }
    // the disc kept clear is 5 % of the surface: all 8 draws land in it 4e-11 of the time
    assert!(places > 500, "{places} places");
    assert_eq!(
        close, 0,
        "{close} of {places} places crowd the cube on the strip"
    );
}

#[test]
fn grasp_modes_follow_the_face_directions() {
    assert_eq!(face_weight(1.0), 1.0);
    assert_eq!(face_weight(0.0), 0.25);
    assert_eq!(face_weight(-1.0), 0.0);
    // sampled grasps never take the face the obstacle rests on
    let spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.0, 0.0)]);
    let world = DoubleWorld::new(spec.clone());
    let flyer = FreeFlyer::default();
    let arm = flyer.arm_models();
    let strip = DoubleStripPlanner::default();
    let planner = TaskPlanner::new(
        &spec,
        [arm, arm],
        &world,
        &strip,
        TaskPlannerConfig::default(),
    );
    let state = TaskState::initial(&spec);
    let blocking = planner.blocking_of(&state);
    assert_eq!(
        blocking,
        vec![0b010],
        "the cube at the centre blocks strip 1"
    );
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let (mut top, mut side) = (0, 0);
    for _ in 0..2000 {
        if let Some(Transition::Grasp { params, .. }) =
            planner.sample_transition(&state, &blocking, &mut rng)
        {
            let m = params.mode;
            assert!(m.normal_axis != 2 || m.positive, "bottom face sampled");
            if m.normal_axis == 2 {
                top += 1;
            } else {
                side += 1;
            }
        }
    }
    // 4 top modes at weight 1 against 16 side modes at 0.25: even odds
    let f = f64::from(top) / f64::from(top + side);
    assert!((f - 0.5).abs() < 0.06, "top share {f}");
}

/// The double world with its tool rule narrowed by `clear` (a grasp or push pose
/// passes only when the double world's rule and `clear` both pass).
struct Narrowed<F> {
    world: DoubleWorld,
    clear: F,
}

impl<F: Fn(&TaskState, usize, &Pose) -> bool + Send + Sync> TaskGeometry for Narrowed<F> {
    fn motion_validator<'a>(
        &'a self,
        state: &TaskState,
        arm: ArmId,
    ) -> Box<dyn MotionValidator + 'a> {
        self.world.motion_validator(state, arm)
    }
    fn contact_validator<'a>(
        &'a self,
        state: &TaskState,
        arm: ArmId,
        obstacle: usize,
    ) -> Box<dyn MotionValidator + 'a> {
        self.world.contact_validator(state, arm, obstacle)
    }
    fn place_clear(&self, state: &TaskState, obstacle: usize, pose: &Pose) -> bool {
        self.world.place_clear(state, obstacle, pose)
    }
    fn grasp_clear(&self, state: &TaskState, obstacle: usize, tool: &Pose) -> bool {
        self.world.grasp_clear(state, obstacle, tool) && (self.clear)(state, obstacle, tool)
    }
    fn wiper_clear(&self, state: &TaskState, tool: &Pose) -> bool {
        self.world.wiper_clear(state, tool)
    }
    fn strip_clear(&self, state: &TaskState, strip: usize, height: f64) -> bool {
        self.world.strip_clear(state, strip, height)
    }
    fn obstacle_clear_of_strip(
        &self,
        obstacle: usize,
        pose: &Pose,
        strip: usize,
        height: f64,
    ) -> bool {
        self.world
            .obstacle_clear_of_strip(obstacle, pose, strip, height)
    }
}

#[test]
fn an_obstacle_whose_every_grasp_is_blocked_is_named() {
    let spec = double_spec(&[
        ("A1", [0.05, 0.05, 0.05], 0.0, 0.1),
        ("A2", [0.05, 0.05, 0.05], -0.1, -0.15),
    ]);
    // obstacle 1's every grasp blocked (as if its neighbours stood where the open
    // fingers go)
    let geometry = Narrowed {
        world: DoubleWorld::new(spec.clone()),
        clear: |_: &TaskState, obstacle: usize, _: &Pose| obstacle != 1,
    };
    let timeout = Duration::from_millis(200);
    let config = TaskPlannerConfig {
        timeout,
        ..Default::default()
    };
    let t0 = Instant::now();
    match plan_in(&spec, &geometry, config, 4) {
        Err(TaskError::Timeout { cause, stats }) => {
            assert_eq!(cause, FailureCause::GraspBlocked("A2".into()));
            assert!(stats.object_tool.prunes > 0);
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    assert!(t0.elapsed() < timeout + Duration::from_millis(100));
    // the blocking is the object / tool rule's finding: with that rule off the
    // double's motion validators, which do not model it, let A2 be taken
    let config = TaskPlannerConfig {
        timeout,
        rules: RuleSwitches {
            object_tool: false,
            ..RuleSwitches::ALL
        },
        ..Default::default()
    };
    assert!(plan_in(&spec, &geometry, config, 4).is_ok_and(|p| {
        p.steps
            .iter()
            .any(|s| matches!(s.transition, Transition::Grasp { obstacle: 1, .. }))
    }));
}

/// Room kept for the hand: a grasp (or push) pose whose tool point comes within this
/// of another resting obstacle's centre fails the tool rule, as the open fingers
/// would meet that neighbour.
const HAND_ROOM: f64 = 0.065;

fn hand_room(state: &TaskState, obstacle: usize, tool: &Pose) -> bool {
    let p = tool.translation.vector;
    state.obstacles.iter().enumerate().all(|(j, o)| match o {
        ObstacleState::Resting { pose } if j != obstacle => {
            (pose.translation.vector - p).xy().norm() >= HAND_ROOM
        }
        _ => true,
    })
}

#[test]
fn two_boxed_in_obstacles_are_freed_by_a_push() {
    // two cubes 6 cm apart (1 cm between their faces) on the strips: every grasp of
    // either puts the hand within 6.5 cm of the other's centre
    let spec = double_spec(&[
        ("A1", [0.05, 0.05, 0.05], 0.0, 0.03),
        ("A2", [0.05, 0.05, 0.05], 0.06, 0.03),
    ]);
    let geometry = Narrowed {
        world: DoubleWorld::new(spec.clone()),
        clear: hand_room,
    };
    let run = |push: bool, seed: u64| {
        let config = TaskPlannerConfig {
            timeout: Duration::from_millis(if push { 5000 } else { 300 }),
            push,
            ..Default::default()
        };
        plan_in(&spec, &geometry, config, seed)
    };
    // without pushes: no plan, the boxed-in obstacle named
    match run(false, 1) {
        Err(TaskError::Timeout { cause, .. }) => {
            assert!(matches!(cause, FailureCause::GraspBlocked(_)), "{cause:?}");
        }
        other => panic!("expected a timeout, got {other:?}"),
    }
    for seed in 0..5 {
        let p = run(true, seed).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(p.pushes() >= 1, "seed {seed}: solved without a push");
        assert!(p.stats.push.found as usize >= p.pushes());
        let mut state = p.initial.clone();
        for step in &p.steps {
            if let Transition::Push {
                obstacle,
                direction,
                distance,
                ..
            } = step.transition
            {
                assert_eq!(state.held(), None);
                // the obstacle moved by the distance along the direction, on the
                // surface, its orientation kept
                let (ObstacleState::Resting { pose: a }, ObstacleState::Resting { pose: b }) =
                    (&state.obstacles[obstacle], &step.state.obstacles[obstacle])
                else {
                    panic!("a push leaves its obstacle resting");
                };
                let moved = b.translation.vector - a.translation.vector;
                let want = Vector3::new(direction.cos(), direction.sin(), 0.0) * distance;
                assert!((moved - want).norm() < 1e-6, "{moved:?} vs {want:?}");
                assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
                let kinds: Vec<SegmentKind> = step.segments.iter().map(|s| s.kind).collect();
                assert_eq!(
                    kinds,
                    vec![
                        SegmentKind::Transit,
                        SegmentKind::Reach { obstacle },
                        SegmentKind::Transfer { obstacle },
                        SegmentKind::Release { obstacle },
                    ]
                );
            }
            state = step.state.clone();
        }
        assert!(state.is_goal());
        // the first grasp comes after a push
        let first_grasp = p
            .steps
            .iter()
            .position(|s| matches!(s.transition, Transition::Grasp { .. }));
        let first_push = p
            .steps
            .iter()
            .position(|s| matches!(s.transition, Transition::Push { .. }));
        assert!(first_push < first_grasp, "seed {seed}");
    }
}

/// Calls the tool poses at the ends of one strip unreachable (wrongly: the double
/// world reaches everything) and every other pose reachable.
struct BlindToStrip {
    /// The strip's end poses in the wiper's base frame.
    blind: Vec<Pose>,
    asked: std::sync::atomic::AtomicU64,
}

impl tamp_core::FeasibilityPredictor for BlindToStrip {
    fn predict(&self, tool_pose: &Pose) -> tamp_core::Prediction {
        self.asked
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let near = self
            .blind
            .iter()
            .any(|b| (b.translation.vector - tool_pose.translation.vector).norm() < 1e-6);
        tamp_core::Prediction {
            feasible: !near,
            margin: if near { -1.0 } else { 1.0 },
        }
    }
}

#[test]
fn a_strip_the_prediction_wrongly_calls_unreachable_is_still_wiped() {
    let spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.1, 0.1)]);
    let base_inv = spec.arms[ArmId::Wiper.index()].base.inverse();
    let s = &spec.strips[0];
    let blind = [false, true]
        .into_iter()
        .flat_map(|flip| [s.tool_pose(&s.start, flip), s.tool_pose(&s.end, flip)])
        .map(|p| base_inv * p)
        .collect();
    let predictor = BlindToStrip {
        blind,
        asked: Default::default(),
    };
    let world = DoubleWorld::new(spec.clone());
    let flyer = FreeFlyer::default();
    let gripper_arm = flyer.arm_models();
    let wiper_arm = ArmModels {
        predictor: Some(&predictor),
        ..flyer.arm_models()
    };
    let strip = DoubleStripPlanner {
        base: spec.arms[ArmId::Wiper.index()].base,
    };
    let run = |retry: u64| {
        let config = TaskPlannerConfig {
            prediction_retry: retry,
            timeout: Duration::from_millis(if retry == 0 { 300 } else { 5000 }),
            ..Default::default()
        };
        let planner = TaskPlanner::new(&spec, [wiper_arm, gripper_arm], &world, &strip, config);
        let mut wiper = StraightLinePlanner {
            limits: flyer.joint_limits().to_vec(),
        };
        let mut gripper = wiper.clone();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        planner.plan(&mut [&mut wiper, &mut gripper], &mut rng)
    };
    // without retries the wrong prediction prunes strip 0's wipe forever
    match run(0) {
        Err(TaskError::Timeout { .. }) => {}
        other => panic!("expected a timeout, got {other:?}"),
    }
    // with them the job is planned: strip 0 wiped after a bounded number of prunes
    let plan = run(8).expect("planned despite the wrong prediction");
    assert!(final_state(&plan).wiped.iter().all(|w| *w));
    assert!(plan.stats.prediction_retries >= 1, "{:?}", plan.stats);
    assert!(
        plan.stats.robot_scope.prunes >= 8,
        "the prediction was asked and pruned: {:?}",
        plan.stats.robot_scope
    );
    assert!(predictor.asked.load(std::sync::atomic::Ordering::Relaxed) > 0);
}
