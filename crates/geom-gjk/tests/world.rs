//! The world's queries against parry's exact ones (property tests), attach / detach
//! continuity, moving objects, degenerate input, and the task rules.

mod common;

use geom_gjk::{
    ClosestPoints, CollisionWorld, Error, ObjectFilter, SweptBox, TaskRules, ToolModel,
};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use tamp_core::{Pose, Shape};

fn shape_strategy() -> impl Strategy<Value = Shape> {
    let size = 0.01f64..0.5;
    prop_oneof![
        size.clone().prop_map(|radius| Shape::Sphere { radius }),
        (size.clone(), size.clone(), size.clone()).prop_map(|(x, y, z)| Shape::Box {
            half_extents: Vector3::new(x, y, z)
        }),
        (0.0f64..0.5, size.clone()).prop_map(|(half_length, radius)| Shape::Capsule {
            half_length,
            radius
        }),
        (size.clone(), size.clone()).prop_map(|(half_length, radius)| Shape::Cylinder {
            half_length,
            radius
        }),
        prop::collection::vec((-0.3f64..0.3, -0.3f64..0.3, -0.3f64..0.3), 6..12).prop_map(|pts| {
            Shape::Convex {
                points: pts
                    .into_iter()
                    .map(|(x, y, z)| Point3::new(x, y, z))
                    .chain([
                        Point3::new(0.2, 0.0, 0.0),
                        Point3::new(0.0, 0.2, 0.0),
                        Point3::new(0.0, 0.0, 0.2),
                        Point3::new(-0.1, -0.1, -0.1),
                    ])
                    .collect(),
            }
        }),
    ]
}

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (
        (-0.8f64..0.8, -0.8f64..0.8, -0.8f64..0.8),
        (-3.2f64..3.2, -3.2f64..3.2, -3.2f64..3.2),
    )
        .prop_map(|((x, y, z), (a, b, c))| {
            Isometry3::from_parts(
                Translation3::new(x, y, z),
                UnitQuaternion::from_euler_angles(a, b, c),
            )
        })
}

fn parry_pair(w: &CollisionWorld, a: geom_gjk::ObjectId, b: geom_gjk::ObjectId) -> (bool, f64) {
    let (ca, cb) = (w.collider(a).expect("a"), w.collider(b).expect("b"));
    let (pa, pb) = (
        ca.parry_pose(&w.object_pose(a).expect("pa")),
        cb.parry_pose(&w.object_pose(b).expect("pb")),
    );
    let i = parry3d_f64::query::intersection_test(
        &pa,
        ca.parry_shape().as_ref(),
        &pb,
        cb.parry_shape().as_ref(),
    )
    .expect("supported")
    .intersecting;
    let d = parry3d_f64::query::distance(
        &pa,
        ca.parry_shape().as_ref(),
        &pb,
        cb.parry_shape().as_ref(),
    )
    .expect("supported")
    .distance;
    (i, d)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, .. ProptestConfig::default() })]

    /// `intersects` (broad phase + fast path + parry) equals parry's exact test; the
    /// distance, closest points and contact agree with it too.
    #[test]
    fn world_queries_agree_with_parry(sa in shape_strategy(), sb in shape_strategy(),
                                      pa in pose_strategy(), pb in pose_strategy()) {
        let mut w = CollisionWorld::new();
        let a = w.add_static("a", &sa, pa).expect("a");
        let b = w.add_movable("b", &sb, pb).expect("b");
        let (hit, d) = parry_pair(&w, a, b);
        prop_assert_eq!(w.intersects(a, b).expect("query"), hit);
        prop_assert!((w.distance(a, b).expect("distance") - d).abs() < 1e-9);
        match w.closest_points(a, b, 0.5).expect("closest") {
            ClosestPoints::Intersecting => prop_assert!(d <= 1e-9),
            ClosestPoints::WithinMargin(p, q) => {
                prop_assert!(d <= 0.5 + 1e-9);
                prop_assert!(((p - q).norm() - d).abs() < 1e-6, "{} vs {}", (p - q).norm(), d);
            }
            ClosestPoints::Disjoint => prop_assert!(d > 0.5 - 1e-9),
        }
        if let Some(c) = w.contact(a, b, 0.1).expect("contact") {
            prop_assert!(c.dist <= 0.1 + 1e-9);
            if hit { prop_assert!(c.dist <= 1e-6); }
        } else {
            prop_assert!(d > 0.1 - 1e-9);
        }
        // with a margin: within(margin) iff distance <= margin
        let margin = 0.05;
        let within = w.shape_within(w.collider(a).expect("ca"), &pa, margin,
            ObjectFilter { skip_static: true, ..Default::default() }).expect("within");
        prop_assert_eq!(within, d <= margin);
    }
}

#[test]
fn cylinders_and_capsules_run_along_local_z() {
    let mut w = CollisionWorld::new();
    let cyl = w
        .add_static(
            "cyl",
            &Shape::Cylinder {
                half_length: 0.5,
                radius: 0.05,
            },
            Pose::identity(),
        )
        .expect("cyl");
    let cap = w
        .add_static(
            "cap",
            &Shape::Capsule {
                half_length: 0.5,
                radius: 0.05,
            },
            Pose::translation(3.0, 0.0, 0.0),
        )
        .expect("cap");
    let s = w
        .add_movable(
            "probe",
            &Shape::Sphere { radius: 0.01 },
            Pose::translation(0.0, 0.0, 0.45),
        )
        .expect("probe");
    assert!(w.intersects(cyl, s).expect("q"));
    w.set_object_pose(s, Pose::translation(0.0, 0.45, 0.0))
        .expect("move");
    assert!(!w.intersects(cyl, s).expect("q"));
    w.set_object_pose(s, Pose::translation(3.0, 0.0, -0.53))
        .expect("move");
    assert!(w.intersects(cap, s).expect("q"));
    w.set_object_pose(s, Pose::translation(3.0, 0.0, -0.57))
        .expect("move");
    assert!(!w.intersects(cap, s).expect("q"));
}

#[test]
fn moving_an_obstacle_updates_every_query() {
    let robot = common::chain6_robot();
    let mut w = CollisionWorld::new();
    let id = w
        .add_robot("arm", robot, Pose::identity(), &[0.0; 6])
        .expect("robot");
    let wall = w
        .add_static(
            "wall",
            &Shape::Box {
                half_extents: Vector3::new(0.05, 0.5, 0.5),
            },
            Pose::translation(1.0, 0.0, 0.5),
        )
        .expect("wall");
    let cube = Shape::Box {
        half_extents: Vector3::new(0.05, 0.05, 0.05),
    };
    let b = w
        .add_movable("cube", &cube, Pose::translation(0.5, 0.5, 0.05))
        .expect("cube");
    let q = [0.0; 6]; // the arm stands straight up along z
    assert!(!w.intersects(wall, b).expect("q"));
    assert!(
        w.checker(id)
            .expect("checker")
            .first_collision(&q)
            .expect("check")
            .is_none()
    );
    let d0 = w.distance(wall, b).expect("d");
    // into the arm
    w.set_object_pose(b, Pose::translation(0.0, 0.0, 0.6))
        .expect("move");
    let c = w.checker(id).expect("checker");
    assert!(c.collides(&q).expect("check"));
    assert!(c.collides_exact(&q).expect("check"));
    assert!((w.distance(wall, b).expect("d") - d0).abs() > 0.1);
    // into the wall
    w.set_object_pose(b, Pose::translation(0.97, 0.0, 0.5))
        .expect("move");
    assert!(w.intersects(wall, b).expect("q"));
    assert!(!w.checker(id).expect("checker").collides(&q).expect("check"));
    let mut hits = Vec::new();
    w.intersecting_objects(
        w.collider(b).expect("c"),
        &w.object_pose(b).expect("p"),
        ObjectFilter {
            ignore: &[b],
            ..Default::default()
        },
        &mut hits,
    )
    .expect("hits");
    assert_eq!(hits, vec![wall]);
}

#[test]
fn attach_and_detach_keep_the_world_pose_continuous() {
    let robot = common::chain6_robot();
    let mut w = CollisionWorld::new();
    let q1 = [0.3, 0.8, -0.5, 0.2, 0.4, -0.1];
    let id = w
        .add_robot("arm", robot, Pose::translation(0.1, -0.2, 0.0), &q1)
        .expect("robot");
    let hand = w.link_pose(id, "hand").expect("hand");
    let start = hand * Pose::translation(0.0, 0.0, 0.1);
    let cube = Shape::Box {
        half_extents: Vector3::new(0.03, 0.03, 0.03),
    };
    let b = w.add_movable("cube", &cube, start).expect("cube");
    let grasp = w.attach_here(b, id, "hand", &[]).expect("attach");
    let close = |x: &Pose, y: &Pose| {
        (x.translation.vector - y.translation.vector).norm() < 1e-12
            && x.rotation.angle_to(&y.rotation) < 1e-12
    };
    assert!(
        close(&w.object_pose(b).expect("p"), &start),
        "attach must not move it"
    );
    assert!(matches!(
        w.set_object_pose(b, Pose::identity()),
        Err(Error::WrongObjectState { .. })
    ));
    let q2 = [-0.4, 0.2, 0.9, -0.3, 0.1, 0.6];
    w.set_robot_configuration(id, &q2).expect("move");
    let carried = w.object_pose(b).expect("p");
    let expect = w.link_pose(id, "hand").expect("hand") * grasp;
    assert!(close(&carried, &expect), "carried with the hand");
    assert!((carried.translation.vector - start.translation.vector).norm() > 0.05);
    let dropped = w.detach(b).expect("detach");
    assert!(close(&dropped, &carried) && close(&w.object_pose(b).expect("p"), &carried));
    w.set_robot_configuration(id, &q1).expect("move");
    assert!(
        close(&w.object_pose(b).expect("p"), &carried),
        "detached: stays put"
    );
    assert!(matches!(w.detach(b), Err(Error::WrongObjectState { .. })));
}

#[test]
fn a_carried_object_collides_with_the_world_but_not_its_hand() {
    let robot = common::chain6_robot();
    let mut w = CollisionWorld::new();
    let q = [0.0; 6];
    let id = w
        .add_robot("arm", robot, Pose::identity(), &q)
        .expect("robot");
    let hand = w.link_pose(id, "hand").expect("hand");
    // a long bar through the hand, sticking out 0.3 m to the side
    let bar = Shape::Box {
        half_extents: Vector3::new(0.3, 0.02, 0.02),
    };
    let b = w
        .add_movable("bar", &bar, hand * Pose::translation(0.0, 0.0, 0.03))
        .expect("bar");
    w.attach_here(b, id, "hand", &[]).expect("attach");
    let c = w.checker(id).expect("checker");
    assert!(
        c.first_collision(&q).expect("check").is_none(),
        "{:?}",
        c.first_collision(&q)
    );
    // a post next to the hand: only the bar reaches it
    let hz = hand.translation.z;
    w.add_static(
        "post",
        &Shape::Cylinder {
            half_length: 0.3,
            radius: 0.02,
        },
        Pose::translation(0.25, 0.0, hz),
    )
    .expect("post");
    let c = w.checker(id).expect("checker");
    match c.first_collision(&q).expect("check") {
        Some(geom_gjk::CollisionPair::Environment(geom_gjk::PartSource::Object(o), _)) => {
            assert_eq!(o, b)
        }
        other => panic!("expected the bar to hit the post, got {other:?}"),
    }
    w.detach(b).expect("detach");
    let c = w.checker(id).expect("checker");
    assert!(
        c.first_collision(&q)
            .expect("check")
            .is_none_or(|p| !matches!(
                p,
                geom_gjk::CollisionPair::Environment(geom_gjk::PartSource::Object(_), _)
            ))
    );
}

#[test]
fn degenerate_input_is_a_typed_error() {
    let mut w = CollisionWorld::new();
    let nan = Pose::translation(f64::NAN, 0.0, 0.0);
    let ball = Shape::Sphere { radius: 0.1 };
    assert!(matches!(
        w.add_static("a", &ball, nan),
        Err(Error::NonFinitePose { .. })
    ));
    assert!(matches!(
        w.add_static("a", &Shape::Sphere { radius: 0.0 }, Pose::identity()),
        Err(Error::InvalidShape { .. })
    ));
    assert!(matches!(
        w.add_static(
            "a",
            &Shape::Box {
                half_extents: Vector3::new(0.1, -0.1, 0.1)
            },
            Pose::identity()
        ),
        Err(Error::InvalidShape { .. })
    ));
    let a = w.add_static("a", &ball, Pose::identity()).expect("a");
    assert!(matches!(
        w.add_static("a", &ball, Pose::identity()),
        Err(Error::DuplicateName { .. })
    ));
    assert!(matches!(
        w.set_object_pose(a, Pose::identity()),
        Err(Error::WrongObjectState { .. })
    ));
    let m = w
        .add_movable("m", &ball, Pose::translation(1.0, 0.0, 0.0))
        .expect("m");
    assert!(matches!(
        w.set_object_pose(m, nan),
        Err(Error::NonFinitePose { .. })
    ));
    assert!(matches!(
        w.object_id("nope"),
        Err(Error::UnknownObject { .. })
    ));
    assert!(matches!(
        w.closest_points(a, m, f64::NAN),
        Err(Error::BadParameter { .. })
    ));
    let id = w
        .add_robot("arm", common::chain6_robot(), Pose::identity(), &[0.0; 6])
        .expect("robot");
    assert!(matches!(
        w.attach(m, id, "no_such_link", Pose::identity(), &[]),
        Err(Error::UnknownLink { .. })
    ));
    assert!(matches!(
        w.attach(m, id, "hand", Pose::identity(), &["l9"]),
        Err(Error::UnknownLink { .. })
    ));
    assert!(matches!(
        w.attach(m, id, "hand", nan, &[]),
        Err(Error::NonFinitePose { .. })
    ));
    assert!(matches!(
        w.link_pose(id, "l9"),
        Err(Error::UnknownLink { .. })
    ));
    assert!(matches!(
        w.set_robot_configuration(id, &[0.0; 5]),
        Err(Error::Model(_))
    ));
    assert!(matches!(
        w.set_robot_configuration(id, &[f64::NAN; 6]),
        Err(Error::Model(_))
    ));
    assert!(matches!(
        w.add_robot("arm2", common::chain6_robot(), nan, &[0.0; 6]),
        Err(Error::NonFinitePose { .. })
    ));
    let opts = geom_gjk::CheckerOptions::default().with_padding(-1.0);
    assert!(matches!(
        geom_gjk::ArmChecker::new(&w, id, opts),
        Err(Error::BadParameter { .. })
    ));
    let opts = geom_gjk::CheckerOptions::default().with_resolution(0.0);
    assert!(matches!(
        geom_gjk::ArmChecker::new(&w, id, opts),
        Err(Error::BadParameter { .. })
    ));

    // geometry errors
    let arm = common::Chain6::default();
    let mut g = common::chain6_geometry(&arm);
    g.allowed.allow("l1", "ghost");
    assert!(matches!(
        geom_gjk::RobotCollider::from_kinematics(arm.clone(), &g),
        Err(Error::UnknownLink { .. })
    ));
    let mut g = common::chain6_geometry(&arm);
    g.link_names[3] = "renamed".into();
    assert!(matches!(
        geom_gjk::RobotCollider::from_kinematics(arm.clone(), &g),
        Err(Error::GeometryMismatch(_))
    ));
    let mut g = common::chain6_geometry(&arm);
    g.shapes[2].shape = Shape::Capsule {
        half_length: 0.1,
        radius: 0.0,
    };
    assert!(matches!(
        geom_gjk::RobotCollider::from_kinematics(arm.clone(), &g),
        Err(Error::InvalidShape { .. })
    ));
    let mut g = common::chain6_geometry(&arm);
    g.shapes[2].origin = nan;
    assert!(matches!(
        geom_gjk::RobotCollider::from_kinematics(arm.clone(), &g),
        Err(Error::NonFinitePose { .. })
    ));
    let mut g = common::chain6_geometry(&arm);
    g.shapes[2].link = 99;
    assert!(matches!(
        geom_gjk::RobotCollider::from_kinematics(arm, &g),
        Err(Error::GeometryMismatch(_))
    ));
}

/// A 10 cm wide strip along y, its swept box 5 cm high.
fn strip() -> SweptBox {
    SweptBox::new(
        &Point3::new(0.0, -0.25, 0.01),
        &Point3::new(0.0, 0.25, 0.01),
        0.1,
        0.05,
    )
    .expect("swept box")
}

#[test]
fn task_rules_decide_place_tool_and_swept_box() {
    let rules = TaskRules::new([0.0, 0.0], [0.3, 0.45], 0.01, vec![strip()]).expect("rules");
    let mut w = CollisionWorld::new();
    let cube = Shape::Box {
        half_extents: Vector3::new(0.025, 0.025, 0.025),
    };
    let on = |x: f64, y: f64| Pose::translation(x, y, 0.01 + 0.025);
    let a = w.add_movable("A0", &cube, on(0.0, 0.0)).expect("a");
    let b = w.add_movable("A1", &cube, on(0.2, 0.2)).expect("b");
    // place: inside, clear of the others
    assert!(rules.place_ok(&w, a, &on(0.2, -0.2), 0.01).expect("place"));
    // overhanging the surface edge (x = 0.3)
    assert!(!rules.place_ok(&w, a, &on(0.29, -0.2), 0.01).expect("place"));
    // a rotated cube whose corner pokes over the edge
    let turned = on(0.27, -0.2) * Pose::rotation(Vector3::z() * 0.785);
    assert!(!rules.place_ok(&w, a, &turned, 0.0).expect("place"));
    // onto the other cube, or within the gap
    assert!(!rules.place_ok(&w, a, &on(0.21, 0.2), 0.0).expect("place"));
    assert!(
        !rules
            .place_ok(&w, a, &on(0.2 + 0.055, 0.2), 0.01)
            .expect("place")
    );
    assert!(
        rules
            .place_ok(&w, a, &on(0.2 + 0.065, 0.2), 0.01)
            .expect("place")
    );
    // swept box: cube a lies on the strip
    assert!(!rules.strip_clear(&w, 0, &[]).expect("strip"));
    assert!(rules.strip_clear(&w, 0, &[a]).expect("strip"));
    w.set_object_pose(a, on(0.08, 0.0)).expect("move"); // 0.055 .. 0.105: beyond 0.05
    assert!(rules.strip_clear(&w, 0, &[]).expect("strip"));
    w.set_object_pose(a, on(0.07, 0.0)).expect("move"); // 0.045 .. 0.095: overlaps
    assert!(!rules.strip_clear(&w, 0, &[]).expect("strip"));
    // floating 6 cm above the surface: above the 5 cm box
    w.set_object_pose(a, Pose::translation(0.0, 0.0, 0.01 + 0.06 + 0.025))
        .expect("move");
    assert!(rules.strip_clear(&w, 0, &[]).expect("strip"));
    assert!(rules.strip_clear(&w, 7, &[]).is_err());

    // tool: the chain's hand box at a pose
    let robot = common::chain6_robot();
    let tool = ToolModel::from_robot(&robot, "hand", &[0.0; 6]).expect("tool");
    assert_eq!(
        tool.len(),
        2,
        "hand box and the l6 capsule are rigid with the hand"
    );
    let over_b = Pose::translation(0.2, 0.2, 0.01 + 0.06);
    assert!(!rules.tool_ok(&w, &tool, &over_b, &[]).expect("tool"));
    assert!(rules.tool_ok(&w, &tool, &over_b, &[b]).expect("tool"));
    assert!(
        rules
            .tool_ok(&w, &tool, &Pose::translation(-0.2, -0.2, 0.3), &[])
            .expect("tool")
    );
    assert!(matches!(
        ToolModel::from_robot(&robot, "nope", &[0.0; 6]),
        Err(Error::UnknownLink { .. })
    ));
}
