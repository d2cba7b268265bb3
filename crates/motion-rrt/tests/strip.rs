//! The constrained wipe on a 6-DoF arm double: 100 seeded strips, every state on the
//! constraint, every segment valid, the strip followed from its start to its end.

use motion_rrt::{StripConfig, StripStrategy, ToolLineConstraint, ToolLinePlanner};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use std::sync::Arc;
use std::time::Duration;
use tamp_core::planning::uniform01;
use tamp_core::testing::SerialArm;
use tamp_core::{
    Constraint, Kinematics, MotionCheck, MotionPlanner, MotionValidator, Pose, Problem,
    StateValidator, Termination,
};

/// Joint limits, every link origin above the surface plane z = 0.1 (the tool's own
/// origin may touch it), an optional spherical obstacle; segments every 0.01 rad.
struct ArmWorld {
    arm: SerialArm,
    obstacle: Option<(Vector3<f64>, f64)>,
}

impl StateValidator for ArmWorld {
    fn dof(&self) -> usize {
        6
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        let lim = self.arm.joint_limits();
        if q.len() != 6 || !q.iter().zip(lim).all(|(x, l)| l.contains(*x)) {
            return false;
        }
        let mut poses = vec![Pose::identity(); self.arm.num_links()];
        if self.arm.link_poses(q, &mut poses).is_err() {
            return false;
        }
        let n = poses.len();
        poses.iter().enumerate().skip(2).all(|(i, p)| {
            let t = p.translation.vector;
            let above = i == n - 1 || t.z > 0.15;
            let free = self.obstacle.is_none_or(|(c, r)| (t - c).norm() > r);
            above && free
        })
    }
}

impl MotionValidator for ArmWorld {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let d = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        let steps = ((d / 0.01).ceil() as usize).max(1);
        let mut q = [0.0; 6];
        let mut last = 0.0;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            for k in 0..6 {
                q[k] = a[k] + t * (b[k] - a[k]);
            }
            if !self.is_valid(&q) {
                return MotionCheck::Invalid { last_valid: last };
            }
            last = t;
        }
        MotionCheck::Valid
    }
}

struct StripCase {
    planner: ToolLinePlanner<SerialArm>,
    start: Vec<f64>,
    end: Vector3<f64>,
}

/// A strip along y at x in [0.45, 0.6], 0.3 to 0.5 m long, tool axis down, random yaw.
fn strip_case(rng: &mut Pcg64, config: StripConfig) -> StripCase {
    let arm = Arc::new(SerialArm::six_dof());
    let x = 0.45 + 0.15 * uniform01(rng);
    let len = 0.3 + 0.2 * uniform01(rng);
    let y0 = -len / 2.0;
    let p0 = Vector3::new(x, y0, 0.1);
    let end = Vector3::new(x, y0 + len, 0.1);
    let c = ToolLineConstraint::new(
        arm.clone(),
        arm.num_links() - 1,
        Pose::identity(),
        p0,
        Vector3::y(),
        -Vector3::z(),
        1e-4,
        0.01,
    )
    .expect("valid constraint");
    let mut planner = ToolLinePlanner::new(Arc::new(c), config).expect("valid config");
    let yaw = (uniform01(rng) - 0.5) * 0.6;
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let target = Pose::from_parts(p0.into(), rot);
    let start = planner
        .reach(&[0.0, 0.6, 1.2, 0.0, 1.3, 0.0], &target)
        .expect("the strip start is reachable");
    StripCase {
        planner,
        start,
        end,
    }
}

fn check_strip(c: &StripCase, path: &[Vec<f64>], world: &ArmWorld) {
    let con = c.planner.constraint();
    assert_eq!(path.first(), Some(&c.start));
    for q in path {
        assert!(con.is_satisfied(q), "a state leaves the constraint");
    }
    for w in path.windows(2) {
        assert!(world.check_motion(&w[0], &w[1]).is_valid());
    }
    let last = path.last().expect("non-empty");
    let tip = con.tool_pose(last).expect("fk").translation.vector;
    assert!(
        (tip - c.end).norm() < 1e-5,
        "ends {:.2e} m from the strip end",
        (tip - c.end).norm()
    );
}

#[test]
fn hundred_seeded_strips_are_all_solved_on_the_constraint() {
    let world = ArmWorld {
        arm: SerialArm::six_dof(),
        obstacle: None,
    };
    let mut rng = Pcg64::seed_from_u64(42);
    let mut cartesian = 0;
    for i in 0..100 {
        let mut c = strip_case(&mut rng, StripConfig::default());
        let t = Termination::timeout(Duration::from_secs(2));
        let plan = c
            .planner
            .plan(&c.start.clone(), &c.end, &world, &t, &mut rng)
            .unwrap_or_else(|e| panic!("strip {i}: {e}"));
        check_strip(&c, &plan.path, &world);
        if plan.strategy == StripStrategy::Cartesian {
            cartesian += 1;
        }
    }
    assert_eq!(
        cartesian, 100,
        "the Cartesian strategy must solve plain strips"
    );
}

#[test]
fn fallback_solves_a_strip_when_the_cartesian_strategy_is_disabled_by_a_tiny_step_budget() {
    // max_halvings 0 and a huge step make the Cartesian strategy fail (the first step
    // jumps too far in joint space); the projection RRT must still follow the line.
    let world = ArmWorld {
        arm: SerialArm::six_dof(),
        obstacle: None,
    };
    let mut rng = Pcg64::seed_from_u64(3);
    let cfg = StripConfig {
        step: 1.0,
        max_halvings: 0,
        max_joint_step: 0.05,
        ..Default::default()
    };
    let mut c = strip_case(&mut rng, cfg);
    let t = Termination::timeout(Duration::from_secs(10));
    let plan = c
        .planner
        .plan(&c.start.clone(), &c.end, &world, &t, &mut rng)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(plan.strategy, StripStrategy::ProjectedRrt);
    check_strip(&c, &plan.path, &world);
}

#[test]
fn strip_planner_as_motion_planner_reaches_the_goal_configuration() {
    let world = ArmWorld {
        arm: SerialArm::six_dof(),
        obstacle: None,
    };
    let mut rng = Pcg64::seed_from_u64(5);
    let mut c = strip_case(&mut rng, StripConfig::default());
    let goal_pose = {
        let p = c.planner.constraint().tool_pose(&c.start).expect("fk");
        Pose::from_parts(c.end.into(), p.rotation)
    };
    let goal = c
        .planner
        .reach(&c.start.clone(), &goal_pose)
        .expect("reachable");
    let problem = Problem::new(c.start.clone(), goal.clone());
    let t = Termination::timeout(Duration::from_secs(2));
    let sol = c
        .planner
        .solve(&problem, &world, &t, &mut rng)
        .expect("solved");
    assert_eq!(sol.path.last(), Some(&goal));
    check_strip(&c, &sol.path, &world);
    // A start off the constraint is an invalid start.
    let mut off = c.start.clone();
    off[1] += 0.2;
    let bad = Problem::new(off, goal);
    assert!(matches!(
        c.planner.solve(&bad, &world, &t, &mut rng),
        Err(tamp_core::PlanError::InvalidStart)
    ));
}

#[test]
fn a_strip_through_an_obstacle_is_reported_not_faked() {
    let mut rng = Pcg64::seed_from_u64(8);
    let cfg = StripConfig {
        fallback: None,
        ..Default::default()
    };
    let mut c = strip_case(&mut rng, cfg);
    let mid = (c.planner.constraint().line_point() + c.end) / 2.0 + Vector3::new(0.0, 0.0, 0.2);
    let world = ArmWorld {
        arm: SerialArm::six_dof(),
        obstacle: Some((mid, 0.12)),
    };
    let t = Termination::timeout(Duration::from_millis(200));
    let r = c
        .planner
        .plan(&c.start.clone(), &c.end, &world, &t, &mut rng);
    assert!(r.is_err(), "an obstacle on the strip must stop the plan");
    // Residuals of returned states are what the constraint says.
    let mut f = [0.0; 4];
    c.planner.constraint().residual(&c.start, &mut f);
    assert!(f.iter().all(|x| x.abs() < 1e-4));
}
