//! Unit tests of the lane operations and the batch.

use super::*;
use tamp_core::{MotionValidator, Pose, Shape, StateValidator};

#[test]
fn sin_cos_is_accurate() {
    let mut worst = 0.0f64;
    for i in -20000..=20000 {
        let x = i as f64 * 1e-3;
        let (s, c) = sin_cos(splat(x as f32));
        let xf = f64::from(x as f32);
        worst = worst
            .max((f64::from(s[0]) - xf.sin()).abs())
            .max((f64::from(c[0]) - xf.cos()).abs());
    }
    assert!(worst < 3e-7, "worst error {worst:e}");
}

/// The AVX2 lane operations compute what the portable lane loops do, and so
/// do the forward kinematics built on them (skipped on CPUs without AVX2 + FMA).
#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_operations_and_forward_kinematics_match_the_portable_ones() {
    use crate::{CheckerOptions, CollisionWorld, RobotCollider};
    let Some(simd) = pulp::x86::V3::try_new() else {
        eprintln!("no AVX2 + FMA on this CPU: nothing to check");
        return;
    };
    let avx = Avx2Ops(simd);
    let mut state = 3u64;
    let mut next = || {
        state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
        ((state >> 11) as f64 / (1u64 << 53) as f64) as f32 * 2.0 - 1.0
    };
    let mut v = || -> V {
        let mut x = [0.0f32; LANES];
        x.iter_mut().for_each(|x| *x = 3.0 * next());
        x
    };
    for _ in 0..1000 {
        let (a, b, c) = (v(), v(), v());
        let p = Portable;
        assert_eq!(avx.add(a, b), p.add(a, b));
        assert_eq!(avx.sub(a, b), p.sub(a, b));
        assert_eq!(avx.mul(a, b), p.mul(a, b));
        assert_eq!(avx.muls(a, b[0]), p.muls(a, b[0]));
        assert_eq!(avx.vmin(a, b), p.vmin(a, b));
        assert_eq!(avx.vmax(a, b), p.vmax(a, b));
        assert_eq!(avx.vabs(a), p.vabs(a));
        assert_eq!(avx.vsqrt(avx.vabs(a)), p.vsqrt(p.vabs(a)));
        // fused: within one rounding of the separate operations
        let (f, u) = (avx.mad(a, b, c), p.mad(a, b, c));
        for l in 0..LANES {
            assert!((f[l] - u[l]).abs() <= 1e-6 * (1.0 + (a[l] * b[l]).abs()));
        }
    }
    let mut worst = 0.0f64;
    for i in -2500..=2500 {
        let x: V = lanes(|l| (i * 8 + l as i32) as f32 * 1e-3);
        let (s, c) = avx.sin_cos(x);
        let (sp, cp) = sin_cos(x);
        for l in 0..LANES {
            let xf = f64::from(x[l]);
            worst = worst
                .max((f64::from(s[l]) - xf.sin()).abs())
                .max((f64::from(c[l]) - xf.cos()).abs())
                .max((f64::from(s[l]) - f64::from(sp[l])).abs())
                .max((f64::from(c[l]) - f64::from(cp[l])).abs());
        }
    }
    assert!(worst < 3e-7, "worst error {worst:e}");
    // revolute joints about tilted axes, a prismatic joint, a fixed link
    let urdf = r#"<robot name="arm">
  <link name="base"/>
  <link name="l1"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="l3"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="tip"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
<origin xyz="0 0 0.3" rpy="0.2 0 0"/><axis xyz="0 0 1"/>
<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
<origin xyz="0.4 0 0" rpy="-1.5707963 0 0.3"/><axis xyz="0.6 0 0.8"/>
<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
<origin xyz="0 0.2 0" rpy="0 0.4 0"/><axis xyz="0 1 0"/>
<limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="fixed" type="fixed"><parent link="l3"/><child link="tip"/>
<origin xyz="0.1 0.1 0.05" rpy="0.3 -0.2 0.1"/></joint>
</robot>"#;
    let model = model_from_urdf(urdf);
    let geometry = model.geometry();
    let robot = Arc::new(RobotCollider::from_kinematics(model, &geometry).expect("robot"));
    let mut world = CollisionWorld::new();
    // obstacles of every kind near the arm
    let obstacles = [
        (
            Shape::Box {
                half_extents: nalgebra::Vector3::new(0.1, 0.2, 0.05),
            },
            Pose::translation(0.3, 0.3, 0.5),
        ),
        (
            Shape::Cylinder {
                half_length: 0.2,
                radius: 0.05,
            },
            Pose::translation(-0.3, 0.2, 0.4),
        ),
        (
            Shape::Capsule {
                half_length: 0.15,
                radius: 0.04,
            },
            Pose::translation(0.2, -0.4, 0.3),
        ),
        (
            Shape::Sphere { radius: 0.08 },
            Pose::translation(-0.2, -0.3, 0.6),
        ),
    ];
    for (k, (shape, pose)) in obstacles.iter().enumerate() {
        world
            .add_static(&format!("o{k}"), shape, *pose)
            .expect("obstacle");
    }
    let id = world
        .add_robot("arm", robot, Pose::identity(), &[0.0; 3])
        .expect("arm");
    let c = BatchChecker::new(&world, id, CheckerOptions::default()).expect("checker");
    assert!(c.fk.iter().any(|l| matches!(l.joint, Joint::Prismatic(_))));
    // the whole checker on both: the same answers, bounds within rounding
    let mut portable = c.clone();
    portable.v3 = None;
    // (the prismatic joint within its limits)
    let mut q = || -> Vec<f64> {
        let x = v();
        vec![
            0.8 * f64::from(x[0]),
            0.8 * f64::from(x[1]),
            0.15 * f64::from(x[2]),
        ]
    };
    let (mut differ, mut valid, mut moves) = (0, 0, 0);
    for _ in 0..300 {
        let (a, b) = (q(), q());
        assert_eq!(c.is_valid(&a), portable.is_valid(&a), "{a:?}");
        valid += usize::from(c.is_valid(&a));
        moves += usize::from(c.check_motion(&a, &b).is_valid());
        let (x, y) = (
            c.clearance_bounds(&a).unwrap(),
            portable.clearance_bounds(&a).unwrap(),
        );
        assert!(
            (x.env - y.env).abs() < 1e-5 && (x.own - y.own).abs() < 1e-5,
            "{x:?} vs {y:?}"
        );
        differ += usize::from(
            c.check_motion(&a, &b).is_valid() != portable.check_motion(&a, &b).is_valid(),
        );
    }
    // (a segment certified by one rounding and refuted by the other is possible
    // only at a graze; none of these is one)
    assert_eq!(differ, 0);
    assert!(
        valid > 30 && valid < 270 && moves > 10 && moves < 270,
        "{valid} {moves}"
    );
    with_scratch(|s| {
        c.prepare(s);
        for _ in 0..200 {
            for j in 0..3 {
                s.q[j] = v();
            }
            c.forward(Portable, s);
            let (rot, pos) = (s.rot.clone(), s.pos.clone());
            c.forward(avx, s);
            for (a, b) in rot.iter().flatten().zip(s.rot.iter().flatten()) {
                for l in 0..LANES {
                    assert!((a[l] - b[l]).abs() < 2e-6, "{} vs {}", a[l], b[l]);
                }
            }
            for (a, b) in pos.iter().flatten().zip(s.pos.iter().flatten()) {
                for l in 0..LANES {
                    assert!((a[l] - b[l]).abs() < 2e-6, "{} vs {}", a[l], b[l]);
                }
            }
        }
    });
}

#[test]
fn large_angles_of_wide_revolute_joints_are_wrapped() {
    use crate::{CheckerOptions, CollisionWorld, RobotCollider};
    let urdf = r#"<robot name="arm">
  <link name="base"/>
  <link name="l1"><collision><origin xyz="0.5 0 0" rpy="0 1.5707963 0"/>
<geometry><capsule radius="0.05" length="0.8"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.5 0 0" rpy="0 1.5707963 0"/>
<geometry><capsule radius="0.05" length="0.8"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
<axis xyz="0 0 1"/><limit lower="-1e7" upper="1e7" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
<origin xyz="1 0 0"/><axis xyz="0 0 1"/>
<limit lower="-1e7" upper="1e7" effort="1" velocity="1"/></joint>
</robot>"#;
    let model = model_from_urdf(urdf);
    let geometry = model.geometry();
    let robot = Arc::new(RobotCollider::from_kinematics(model, &geometry).expect("robot"));
    let mut world = CollisionWorld::new();
    let post = Shape::Cylinder {
        half_length: 0.5,
        radius: 0.1,
    };
    world
        .add_static("post", &post, Pose::translation(1.5, 0.0, 0.0))
        .expect("post");
    let id = world
        .add_robot("arm", robot, Pose::identity(), &[1.5, 0.0])
        .expect("arm");
    let c = BatchChecker::new(&world, id, CheckerOptions::default()).expect("checker");
    let exact = ArmChecker::new(&world, id, CheckerOptions::default()).expect("exact");
    let turns = 1.0e5 * std::f64::consts::TAU;
    for q in [[0.0, 0.0], [1.5, 0.0], [0.12, 0.3], [-0.15, 0.2]] {
        let far = [q[0] + turns, q[1] - turns];
        assert_eq!(c.is_valid(&q), exact.is_valid(&q), "{q:?}");
        assert_eq!(c.is_valid(&far), exact.is_valid(&far), "{far:?}");
        assert_eq!(c.is_valid(&q), c.is_valid(&far), "{q:?}");
        let (a, b) = (
            c.clearance_bounds(&q).unwrap(),
            c.clearance_bounds(&far).unwrap(),
        );
        assert!((a.env - b.env).abs() < 1e-4, "{q:?}: {a:?} vs {b:?}");
    }
    assert!(!c.is_valid(&[turns, 0.0]));
}

/// A model from URDF text (kin-urdf is a dev-dependency only).
fn model_from_urdf(urdf: &str) -> kin_urdf::RobotModel {
    kin_urdf::RobotModel::from_urdf_str(urdf).expect("model")
}

#[test]
fn point_box_distance_is_signed_euclidean() {
    let rot = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let h = [0.1, 0.2, 0.3];
    let cases = [
        ([0.3f32, 0.0, 0.0], 0.2f32),
        ([0.0, 0.0, 0.0], -0.1),
        ([0.2, 0.3, 0.3], (0.01f32 + 0.01).sqrt()),
        ([0.05, 0.15, 0.0], -0.05),
    ];
    for (p, want) in cases {
        let d = point_box(Portable, &v3s(&p), &[0.0; 3], &rot, &h);
        assert!((d[0] - want).abs() < 1e-6, "{p:?}: {} vs {want}", d[0]);
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = pulp::x86::V3::try_new() {
            let d = point_box(Avx2Ops(simd), &v3s(&p), &[0.0; 3], &rot, &h);
            assert!((d[0] - want).abs() < 1e-6, "{p:?}: {} vs {want}", d[0]);
        }
    }
}
