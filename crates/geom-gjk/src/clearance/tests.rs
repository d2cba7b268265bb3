//! Unit tests of the bounded checker against the exact one.

use super::*;
use crate::Collider;
use rand::{RngExt, SeedableRng};

fn shapes() -> Vec<Shape> {
    vec![
        Shape::Sphere { radius: 0.05 },
        Shape::Box {
            half_extents: Vector3::new(0.1, 0.03, 0.05),
        },
        Shape::Capsule {
            half_length: 0.08,
            radius: 0.04,
        },
        Shape::Cylinder {
            half_length: 0.12,
            radius: 0.05,
        },
    ]
}

#[test]
fn covers_contain_their_shapes_and_stay_tight() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    for shape in shapes() {
        let col = Collider::new("s", &shape).expect("shape");
        let cov = cover(&shape);
        let pose = Pose::identity();
        let mut tried = 0;
        while tried < 5000 {
            let r = shape.bounding_radius();
            let p = Vector3::new(
                rng.random_range(-r..r),
                rng.random_range(-r..r),
                rng.random_range(-r..r),
            );
            let inside = col.parry_shape().as_ref().contains_point(
                &col.parry_pose(&pose),
                parry3d_f64::math::Vector::new(p.x, p.y, p.z),
            );
            if !inside {
                continue;
            }
            tried += 1;
            assert!(
                cov.iter().any(|(c, r)| (p - c).norm() <= *r + 1e-12),
                "{shape:?}: {p:?} not covered"
            );
        }
        // no sphere reaches far beyond the shape (a cylinder: its capsule)
        let limit = match &shape {
            Shape::Cylinder {
                half_length,
                radius,
            } => half_length + radius,
            _ => shape.bounding_radius(),
        };
        for (c, r) in &cov {
            let reach = c.norm() + r;
            assert!(reach <= 1.05 * limit, "{shape:?}: {reach}");
        }
    }
}

#[test]
fn segment_box_distance_matches_parry() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let half = Vector3::new(0.2, 0.05, 0.1);
    let cuboid =
        parry3d_f64::shape::Cuboid::new(parry3d_f64::math::Vector::new(half.x, half.y, half.z));
    let mut near = 0;
    for _ in 0..5000 {
        let mut pt = || {
            Vector3::new(
                rng.random_range(-0.4..0.4),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            )
        };
        let (p, q) = (pt(), pt());
        let ours = segment_box_dist2(&p, &q, &half).sqrt();
        let mid = 0.5 * (p + q);
        let axis = q - p;
        let len = axis.norm();
        let seg_pose = Pose::from_parts(
            nalgebra::Translation3::from(mid),
            nalgebra::UnitQuaternion::rotation_between(&Vector3::z(), &axis).unwrap_or_else(|| {
                nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            }),
        );
        let capsule = parry3d_f64::shape::Capsule::new_z(0.5 * len, 1e-12);
        let d = parry3d_f64::query::distance(
            &crate::collider::to_parry(&seg_pose),
            &capsule,
            &crate::collider::to_parry(&Pose::identity()),
            &cuboid,
        )
        .expect("distance")
        .distance;
        assert!(ours <= d + 1e-9, "ours {ours} > parry {d} for {p:?} {q:?}");
        if d > 1e-6 {
            near += usize::from(d < 0.05);
            assert!(
                (ours - d).abs() < 1e-6,
                "ours {ours}, parry {d} for {p:?} {q:?}"
            );
        }
    }
    assert!(near > 100, "{near} segments near the box");
}

#[test]
fn point_distances_match_parry() {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(4);
    for shape in shapes() {
        let col = Collider::new("s", &shape).expect("shape");
        let pose = Pose::translation(0.1, -0.2, 0.3) * Pose::rotation(Vector3::new(0.3, -0.5, 0.9));
        let env = env_shape(&shape, &pose);
        for _ in 0..2000 {
            let p = Vector3::new(
                rng.random_range(-0.2..0.4),
                rng.random_range(-0.5..0.1),
                rng.random_range(0.0..0.6),
            );
            let ball = parry3d_f64::shape::Ball::new(1e-9);
            let d = parry3d_f64::query::distance(
                &crate::collider::to_parry(&Pose::translation(p.x, p.y, p.z)),
                &ball,
                &col.parry_pose(&pose),
                col.parry_shape().as_ref(),
            )
            .expect("distance")
            .distance;
            let ours = env.point_dist(&p);
            assert!(ours <= d + 1e-7, "{shape:?}: ours {ours} > parry {d}");
            if d > 1e-6 {
                assert!((ours - d).abs() < 1e-6, "{shape:?}: ours {ours}, parry {d}");
            }
        }
    }
}
