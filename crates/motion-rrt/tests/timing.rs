//! Time parameterisation against closed-form profiles, limits, continuity and the wipe's
//! constant tool speed.

use motion_rrt::timing::{cruise, limit_usage, max_residual, min_jerk};
use motion_rrt::{
    Curve, StripConfig, TimingConfig, ToolLineConstraint, ToolLinePlanner, parameterize,
    wipe_trajectory,
};
use nalgebra::{UnitQuaternion, Vector3};
use std::sync::Arc;
use tamp_core::testing::SerialArm;
use tamp_core::{JointLimits, Kinematics, Pose, Termination};

fn lim(v: f64, a: f64) -> JointLimits {
    JointLimits {
        velocity: v,
        acceleration: a,
        ..JointLimits::new(-10.0, 10.0)
    }
}

#[test]
fn a_straight_segment_gets_the_trapezoidal_time_optimum() {
    // L = 1, v = 1, a = 2: 0.5 s ramp up, 0.5 s cruise, 0.5 s ramp down.
    let c = Curve::polyline(&[vec![0.0], vec![1.0]]).expect("valid");
    let t = parameterize(c, &[lim(1.0, 2.0)], &TimingConfig::default()).expect("ok");
    assert!((t.duration() - 1.5).abs() < 5e-3, "{}", t.duration());
    let (q, qd, _) = t.sample(0.75);
    assert!((q[0] - 0.5).abs() < 1e-3 && (qd[0] - 1.0).abs() < 1e-3);
    // Triangle: L = 0.1: 2 sqrt(L / a).
    let c = Curve::polyline(&[vec![0.0, 0.0], vec![0.1, 0.0]]).expect("valid");
    let t = parameterize(c, &[lim(1.0, 2.0), lim(1.0, 2.0)], &TimingConfig::default()).expect("ok");
    let want = 2.0 * (0.1f64 / 2.0).sqrt();
    assert!(
        (t.duration() - want).abs() < 2e-3 * want,
        "{} vs {want}",
        t.duration()
    );
}

#[test]
fn the_slowest_joint_sets_the_pace() {
    // Joint 1 moves 2 rad at 0.5 rad/s max, joint 0 moves 1 rad (fast limits).
    let c = Curve::polyline(&[vec![0.0, 0.0], vec![1.0, 2.0]]).expect("valid");
    let t = parameterize(
        c,
        &[lim(10.0, 100.0), lim(0.5, 100.0)],
        &TimingConfig::default(),
    )
    .expect("ok");
    // ~4 s cruise plus short ramps of 0.005 s; the first and last grid intervals
    // (0.005 in s) cost up to 2 ds / sd each, about 0.018 s.
    assert!(
        (t.duration() - (4.0 + 0.005)).abs() < 0.04,
        "{}",
        t.duration()
    );
    assert!(t.duration() >= 4.0);
}

#[test]
fn polyline_trajectories_stop_at_corners_and_respect_limits() {
    let pts = vec![vec![0.0, 0.0], vec![1.0, 0.0], vec![1.0, 1.0]];
    let limits = [lim(1.0, 3.0), lim(0.8, 2.0)];
    let t = parameterize(
        Curve::polyline(&pts).expect("ok"),
        &limits,
        &TimingConfig::default(),
    )
    .expect("ok");
    let (v, a) = limit_usage(&t, &limits, 1000.0).expect("ok");
    assert!(v <= 1.0 + 1e-9 && a <= 1.0 + 1e-9, "usage {v} {a}");
    assert!(
        v > 0.99,
        "time-optimal: some joint reaches its velocity limit"
    );
    // At the corner (q = (1, 0)) the robot is at rest.
    let samples = t.sample_at_rate(1000.0).expect("ok");
    let corner = samples
        .iter()
        .min_by(|p, q| {
            let d = |x: &motion_rrt::TrajectoryPoint| (x.q[0] - 1.0).abs() + x.q[1].abs();
            d(p).total_cmp(&d(q))
        })
        .expect("samples");
    assert!(corner.qd.iter().all(|v| v.abs() < 0.05), "{:?}", corner.qd);
    let last = samples.last().expect("samples");
    assert!((last.q[0] - 1.0).abs() < 1e-12 && (last.q[1] - 1.0).abs() < 1e-12);
    assert!(last.qd.iter().all(|v| v.abs() < 1e-9));
}

#[test]
fn spline_trajectories_are_smooth_consistent_and_within_limits() {
    let pts = vec![
        vec![0.0, 0.0, 0.0],
        vec![0.5, 0.3, -0.2],
        vec![1.0, 0.2, 0.4],
        vec![1.2, -0.4, 0.9],
    ];
    let limits = [lim(1.0, 2.0), lim(1.5, 3.0), lim(0.7, 1.5)];
    let t = parameterize(
        Curve::spline(&pts).expect("ok"),
        &limits,
        &TimingConfig::default(),
    )
    .expect("ok");
    let (v, a) = limit_usage(&t, &limits, 1000.0).expect("ok");
    // Enforced at the grid points; between them the spline's q' varies by O(ds).
    assert!(v <= 1.0 + 1e-3, "velocity usage {v}");
    assert!(
        a <= 1.05,
        "acceleration usage {a} (enforced at grid points)"
    );
    assert!(v > 0.95 || a > 0.95, "time-optimal: a limit is active");
    // qd is the derivative of q, qdd that of qd (central differences).
    let h = 1e-5;
    for k in 1..20 {
        let tt = t.duration() * k as f64 / 20.0;
        let (qm, qdm, _) = t.sample(tt - h);
        let (qp, qdp, _) = t.sample(tt + h);
        let (_, qd, qdd) = t.sample(tt);
        for j in 0..3 {
            assert!(((qp[j] - qm[j]) / (2.0 * h) - qd[j]).abs() < 1e-4);
            assert!(((qdp[j] - qdm[j]) / (2.0 * h) - qdd[j]).abs() < 0.05 * limits[j].acceleration);
        }
    }
    // The spline passes through its waypoints.
    let c = t.curve();
    let (mut q, mut d1, mut d2) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
    if let Curve::Spline { s, .. } = c {
        for (p, si) in pts.iter().zip(s) {
            c.eval(*si, &mut q, &mut d1, &mut d2);
            assert!(q.iter().zip(p).all(|(a, b)| (a - b).abs() < 1e-12));
        }
    }
}

#[test]
fn bad_limits_and_rates_are_errors() {
    let c = Curve::polyline(&[vec![0.0], vec![1.0]]).expect("valid");
    assert!(
        parameterize(
            c.clone(),
            &[JointLimits::new(-1.0, 1.0)],
            &TimingConfig::default()
        )
        .is_err()
    );
    assert!(
        parameterize(
            c.clone(),
            &[lim(1.0, 1.0), lim(1.0, 1.0)],
            &TimingConfig::default()
        )
        .is_err()
    );
    let t = parameterize(c, &[lim(1.0, 1.0)], &TimingConfig::default()).expect("ok");
    assert!(t.sample_at_rate(0.0).is_err());
    assert!(Curve::polyline(&[vec![f64::NAN]]).is_err());
    assert!(Curve::spline(&[]).is_err());
}

#[test]
fn the_wipe_moves_the_tool_at_constant_speed_on_the_constraint() {
    let arm = Arc::new(SerialArm::six_dof());
    let p0 = Vector3::new(0.5, -0.2, 0.1);
    let end = Vector3::new(0.5, 0.2, 0.1);
    let c = Arc::new(
        ToolLineConstraint::new(
            arm.clone(),
            arm.num_links() - 1,
            Pose::identity(),
            p0,
            Vector3::y(),
            -Vector3::z(),
            1e-4,
            0.01,
        )
        .expect("valid"),
    );
    let mut planner = ToolLinePlanner::new(c.clone(), StripConfig::default()).expect("ok");
    let rot = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let start = planner
        .reach(
            &[0.0, 0.6, 1.2, 0.0, 1.3, 0.0],
            &Pose::from_parts(p0.into(), rot),
        )
        .expect("reachable");
    struct Free;
    impl tamp_core::StateValidator for Free {
        fn dof(&self) -> usize {
            6
        }
        fn is_valid(&self, _: &[f64]) -> bool {
            true
        }
    }
    impl tamp_core::MotionValidator for Free {
        fn check_motion(&self, _: &[f64], _: &[f64]) -> tamp_core::MotionCheck {
            tamp_core::MotionCheck::Valid
        }
    }
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    use rand::SeedableRng;
    let plan = planner
        .plan(&start, &end, &Free, &Termination::never(), &mut rng)
        .expect("strip solved");
    let limits = arm.joint_limits().to_vec();
    let tool = |q: &[f64]| c.tool_pose(q).map(|p| p.translation.vector);
    let traj =
        wipe_trajectory(&plan.path, tool, &limits, 0.1, &TimingConfig::default()).expect("timed");
    // 0.4 m at 0.1 m/s: about 4 s plus short ramps.
    assert!(
        traj.duration() > 4.0 && traj.duration() < 4.3,
        "{}",
        traj.duration()
    );
    let samples = traj.sample_at_rate(1000.0).expect("ok");
    let mid = samples.len() / 2;
    for k in [mid / 2, mid, 3 * mid / 2] {
        let a = c
            .tool_pose(&samples[k - 1].q)
            .expect("fk")
            .translation
            .vector;
        let b = c
            .tool_pose(&samples[k + 1].q)
            .expect("fk")
            .translation
            .vector;
        let v = (b - a).norm() / (samples[k + 1].t - samples[k - 1].t);
        assert!((v - 0.1).abs() < 1e-3, "tool speed {v} at sample {k}");
    }
    let (vu, au) = limit_usage(&traj, &limits, 1000.0).expect("ok");
    assert!(vu <= 1.0 + 1e-6 && au <= 1.05, "{vu} {au}");
    let r = max_residual(&traj, c.as_ref(), 1000.0).expect("ok");
    assert!(r <= c.as_ref().tolerance_value(), "residual {r}");
}

trait Tol {
    fn tolerance_value(&self) -> f64;
}
impl<K: Kinematics> Tol for ToolLineConstraint<K> {
    fn tolerance_value(&self) -> f64 {
        tamp_core::Constraint::tolerance(self)
    }
}

#[test]
fn the_wipe_profile_cruises_at_speed_and_ends_at_rest_at_the_end() {
    let (len, v, ta) = (0.5, 0.1, 0.25);
    let total = len / v + ta;
    assert_eq!(cruise(0.0, len, v, ta), 0.0);
    assert!((cruise(total, len, v, ta) - len).abs() < 1e-12);
    let dt = 1e-4;
    let speed = |t: f64| (cruise(t + dt, len, v, ta) - cruise(t, len, v, ta)) / dt;
    assert!((speed(total / 2.0) - v).abs() < 1e-9);
    assert!(speed(0.0) < 0.01 * v && speed(total - dt) < 0.01 * v);
    let mut prev = 0.0;
    for k in 0..=1000 {
        let s = cruise(total * k as f64 / 1000.0, len, v, ta);
        assert!(s >= prev - 1e-12);
        prev = s;
    }
    assert_eq!(min_jerk(-1.0), 0.0);
    assert_eq!(min_jerk(2.0), 1.0);
    assert!((min_jerk(0.5) - 0.5).abs() < 1e-12);
}

#[test]
fn a_polylines_knots_give_its_trajectory_back_at_every_instant() {
    use motion_rrt::timing::sample_knots;
    // three corners, one collinear interior point, limits that bind on different joints
    let path = vec![
        vec![0.0, 0.0, 0.0],
        vec![0.5, -0.2, 0.1],
        vec![1.0, -0.4, 0.2],
        vec![0.7, 0.9, -0.3],
        vec![-0.2, 0.4, 0.6],
    ];
    let limits = [lim(1.0, 2.0), lim(0.6, 3.0), lim(2.0, 0.8)];
    let traj = parameterize(
        Curve::polyline(&path).expect("valid"),
        &limits,
        &TimingConfig::default(),
    )
    .expect("timed");
    let knots = traj.knots();
    assert_eq!(knots[0].q, path[0]);
    let last = knots.last().expect("knots");
    assert!((last.t - traj.duration()).abs() < 1e-15);
    assert!(last.qd.iter().chain(&last.qdd).all(|x| *x == 0.0));
    let (mut q, mut qd, mut qdd) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let mut worst: f64 = 0.0;
    let n = 5000;
    for k in 0..=n {
        let t = traj.duration() * k as f64 / n as f64;
        let (q0, qd0, _) = traj.sample(t);
        sample_knots(&knots, t, &mut q, &mut qd, &mut qdd);
        for j in 0..3 {
            worst = worst.max((q[j] - q0[j]).abs()).max((qd[j] - qd0[j]).abs());
        }
    }
    assert!(worst < 1e-9, "knots off the trajectory by {worst}");
    // a corrupted acceleration shows
    let mut bad = knots.clone();
    bad[3].qdd[1] += 1.0;
    let t = 0.5 * (bad[3].t + bad[4].t);
    sample_knots(&bad, t, &mut q, &mut qd, &mut qdd);
    assert!((q[1] - traj.sample(t).0[1]).abs() > 1e-6);
}

#[test]
fn a_piece_shorter_than_the_grid_between_two_corners_is_timed() {
    // 1 mrad between two corners: shorter than the 5 mrad grid spacing
    let path = vec![
        vec![0.0, 0.0],
        vec![0.5, 0.0],
        vec![0.5, 0.001],
        vec![0.0, 0.4],
    ];
    let traj = parameterize(
        Curve::polyline(&path).expect("valid"),
        &[lim(1.0, 2.0), lim(1.0, 2.0)],
        &TimingConfig::default(),
    )
    .expect("timed");
    let (q, _, _) = traj.sample(traj.duration());
    assert!(
        (q[0] - 0.0).abs() < 1e-12 && (q[1] - 0.4).abs() < 1e-12,
        "{q:?}"
    );
}
