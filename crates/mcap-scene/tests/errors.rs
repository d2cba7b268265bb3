//! Bad input: each case is a typed error, never a panic, and nothing is written.

use mcap_scene::{
    Entity, Error, GridMsg, MAX_HULL_POINTS, Pose, Primitive, Recorder, Shape, Transform,
};
use std::io::Cursor;
use tamp_core::nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

type Rec = Recorder<Cursor<Vec<u8>>>;

fn rec() -> Rec {
    Recorder::new(Cursor::new(Vec::new())).unwrap()
}

fn tf<'a>(parent: &'a str, child: &'a str, pose: Pose) -> Transform<'a> {
    Transform {
        parent,
        child,
        pose,
    }
}

fn nan_pose() -> Pose {
    Pose::from_parts(
        Translation3::new(0.0, f64::NAN, 0.0),
        UnitQuaternion::identity(),
    )
}

fn entity(shape: Shape) -> Entity {
    Entity {
        id: "e".into(),
        frame_id: "world".into(),
        primitives: vec![Primitive {
            pose: Pose::identity(),
            shape,
            color: [0.5, 0.5, 0.5, 1.0],
        }],
    }
}

fn grid<'a>(values: &'a [f32], columns: usize, rows: usize) -> GridMsg<'a> {
    GridMsg {
        frame_id: "world",
        pose: Pose::identity(),
        columns,
        rows,
        cell_size: [0.1, 0.1],
        values,
    }
}

/// Finishes `r` and checks that the recording holds exactly `n` messages.
fn holds(r: Rec, n: usize) {
    let bytes = r.finish().unwrap().into_inner();
    assert_eq!(mcap::MessageStream::new(&bytes).unwrap().count(), n);
}

#[test]
fn non_finite_poses_and_values() {
    let mut r = rec();
    let e = r
        .transforms(0.0, &[tf("world", "a", nan_pose())])
        .unwrap_err();
    assert!(
        matches!(&e, Error::NonFinite { what } if what.contains("'a'")),
        "{e}"
    );
    let inf_rot = Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::new_unchecked(Quaternion::new(f64::INFINITY, 0.0, 0.0, 0.0)),
    );
    assert!(matches!(
        r.transforms(0.0, &[tf("world", "a", inf_rot)]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        r.scalars("/f", 0.0, &[("v", f64::NAN)]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        r.scalars("/f", 0.0, &[("v", 1.0), ("w", f64::NEG_INFINITY)]),
        Err(Error::NonFinite { .. })
    ));
    let mut prim = entity(Shape::Sphere { radius: 0.1 });
    prim.primitives[0].pose = nan_pose();
    assert!(matches!(
        r.scene("/s", 0.0, &[prim]),
        Err(Error::NonFinite { .. })
    ));
    let mut g = grid(&[0.0; 4], 2, 2);
    g.pose = nan_pose();
    assert!(matches!(
        r.grid("/g", 0.0, &g),
        Err(Error::NonFinite { .. })
    ));
    let vals = [0.0, f32::NAN, 0.0, 0.0];
    assert!(matches!(
        r.grid("/g", 0.0, &grid(&vals, 2, 2)),
        Err(Error::NonFinite { .. })
    ));
    holds(r, 0);
}

#[test]
fn empty_topics() {
    let mut r = rec();
    let e = entity(Shape::Sphere { radius: 0.1 });
    assert!(matches!(r.scene("", 0.0, &[e]), Err(Error::EmptyTopic)));
    assert!(matches!(
        r.delete_entities("", 0.0, &["e"]),
        Err(Error::EmptyTopic)
    ));
    assert!(matches!(
        r.scalars("", 0.0, &[("v", 1.0)]),
        Err(Error::EmptyTopic)
    ));
    assert!(matches!(
        r.grid("", 0.0, &grid(&[0.0; 4], 2, 2)),
        Err(Error::EmptyTopic)
    ));
    holds(r, 0);
}

#[test]
fn grid_sizes() {
    let mut r = rec();
    // values.len() != columns * rows, both ways.
    let e = r.grid("/g", 0.0, &grid(&[0.0; 5], 2, 3)).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidGrid { what, .. } if what.contains("5 values")),
        "{e}"
    );
    assert!(matches!(
        r.grid("/g", 0.0, &grid(&[0.0; 7], 2, 3)),
        Err(Error::InvalidGrid { .. })
    ));
    assert!(matches!(
        r.grid("/g", 0.0, &grid(&[], 0, 3)),
        Err(Error::InvalidGrid { .. })
    ));
    assert!(matches!(
        r.grid("/g", 0.0, &grid(&[0.0; 4], usize::MAX, 2)),
        Err(Error::InvalidGrid { .. })
    ));
    let mut g = grid(&[0.0; 4], 2, 2);
    g.cell_size = [0.1, 0.0];
    assert!(matches!(
        r.grid("/g", 0.0, &g),
        Err(Error::InvalidGrid { .. })
    ));
    g.cell_size = [f64::NAN, 0.1];
    assert!(matches!(
        r.grid("/g", 0.0, &g),
        Err(Error::InvalidGrid { .. })
    ));
    g.cell_size = [0.1, 0.1];
    g.frame_id = "";
    assert!(matches!(
        r.grid("/g", 0.0, &g),
        Err(Error::InvalidGrid { .. })
    ));
    // The right size passes.
    r.grid("/g", 0.0, &grid(&[0.0; 6], 2, 3)).unwrap();
    holds(r, 1);
}

#[test]
fn bad_times() {
    let mut r = rec();
    for t in [-1e-9, -1.0, f64::NAN, f64::INFINITY, 4_294_967_296.0] {
        let e = r.scalars("/f", t, &[("v", 1.0)]).unwrap_err();
        assert!(matches!(e, Error::InvalidTime { .. }), "t = {t}: {e}");
        assert!(matches!(
            r.transforms(t, &[]),
            Err(Error::InvalidTime { .. })
        ));
    }
    holds(r, 0);
}

#[test]
fn bad_names() {
    let mut r = rec();
    let id = Pose::identity();
    for tfs in [[tf("", "a", id)], [tf("world", "", id)], [tf("a", "a", id)]] {
        assert!(matches!(
            r.transforms(0.0, &tfs),
            Err(Error::InvalidName { .. })
        ));
    }
    let mut e = entity(Shape::Sphere { radius: 0.1 });
    e.id.clear();
    assert!(matches!(
        r.scene("/s", 0.0, &[e]),
        Err(Error::InvalidName { .. })
    ));
    let mut e = entity(Shape::Sphere { radius: 0.1 });
    e.frame_id.clear();
    assert!(matches!(
        r.scene("/s", 0.0, &[e]),
        Err(Error::InvalidName { .. })
    ));
    assert!(matches!(
        r.delete_entities("/s", 0.0, &[""]),
        Err(Error::InvalidName { .. })
    ));
    for values in [
        &[("", 1.0)][..],
        &[("timestamp", 1.0)][..],
        &[("v", 1.0), ("v", 2.0)][..],
    ] {
        assert!(matches!(
            r.scalars("/f", 0.0, values),
            Err(Error::InvalidName { .. })
        ));
    }
    holds(r, 0);
}

#[test]
fn bad_shapes_and_colours() {
    let mut r = rec();
    for shape in [
        Shape::Sphere { radius: 0.0 },
        Shape::Sphere { radius: -0.1 },
        Shape::Box {
            half_extents: Vector3::new(0.1, f64::NAN, 0.1),
        },
        Shape::Cylinder {
            half_length: 0.0,
            radius: 0.1,
        },
        Shape::Capsule {
            half_length: -0.1,
            radius: 0.1,
        },
        Shape::Convex {
            points: vec![Point3::origin(); 3],
        },
        // Coplanar.
        Shape::Convex {
            points: (0..4)
                .map(|i| Point3::new(f64::from(i & 1), f64::from(i >> 1), 0.0))
                .collect(),
        },
        Shape::Convex {
            points: (0..=MAX_HULL_POINTS)
                .map(|i| {
                    let a = i as f64;
                    Point3::new(a.cos(), a.sin(), (a * 0.37).sin())
                })
                .collect(),
        },
    ] {
        let e = r.scene("/s", 0.0, &[entity(shape.clone())]).unwrap_err();
        assert!(matches!(e, Error::InvalidShape { .. }), "{shape:?}: {e}");
    }
    for c in [1.5, -0.1] {
        let mut e = entity(Shape::Sphere { radius: 0.1 });
        e.primitives[0].color[1] = c;
        assert!(matches!(
            r.scene("/s", 0.0, &[e]),
            Err(Error::InvalidColor { .. })
        ));
    }
    let mut e = entity(Shape::Sphere { radius: 0.1 });
    e.primitives[0].color[3] = f64::NAN;
    assert!(matches!(
        r.scene("/s", 0.0, &[e]),
        Err(Error::NonFinite { .. })
    ));
    // A capsule of zero core length is a sphere: allowed, drawn as two spheres.
    let ball = entity(Shape::Capsule {
        half_length: 0.0,
        radius: 0.1,
    });
    r.scene("/s", 0.0, &[ball]).unwrap();
    holds(r, 1);
}

#[test]
fn one_schema_per_topic() {
    let mut r = rec();
    r.scalars("/f", 0.0, &[("a", 1.0), ("b", 2.0)]).unwrap();
    let e = r.grid("/f", 0.1, &grid(&[0.0; 1], 1, 1)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::TopicKindConflict {
                existing: "mcap_scene.Scalars",
                requested: "foxglove.Grid",
                ..
            }
        ),
        "{e}"
    );
    assert!(matches!(
        r.scene("/tf", 0.0, &[])
            .and_then(|_| r.transforms(0.0, &[])),
        Err(Error::TopicKindConflict { .. })
    ));
    // Changed, reordered or missing names on a scalar topic.
    for values in [
        &[("a", 1.0)][..],
        &[("b", 1.0), ("a", 2.0)][..],
        &[("a", 1.0), ("c", 2.0)][..],
        &[("a", 1.0), ("b", 2.0), ("c", 3.0)][..],
    ] {
        let e = r.scalars("/f", 0.2, values).unwrap_err();
        assert!(
            matches!(&e, Error::ScalarNamesChanged { expected, .. } if expected == &["a", "b"])
        );
    }
    r.scalars("/f", 0.3, &[("a", 3.0), ("b", 4.0)]).unwrap();
    // "/f" (2) and the empty scene update on "/tf" (1).
    holds(r, 3);
}
