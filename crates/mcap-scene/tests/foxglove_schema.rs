//! Schema completeness: every Foxglove message the recorder writes has every field that
//! Foxglove's official JSON schemas require, and the schemas a recording declares
//! require the same fields.
//!
//! `OFFICIAL_REQUIRED` is written by hand from the official schemas,
//! `schemas/jsonschema/{FrameTransforms,SceneUpdate,Grid}.json` of
//! <https://github.com/foxglove/foxglove-sdk> at commit
//! `ca8a1ced73b2737d03e2e3f282b57359a1a4cb72` (2026-08-17): for each object type (by
//! its `title`) the `required` list there. In those schemas every field of an object is
//! required, except in `time` and `duration`, which list none. (The `foxglove` crate
//! 0.30 ships protobuf descriptors, not these JSON schemas, so it is not used here.)
//!
//! The messages are then checked by a small JSON-Schema walk: `type`, `required`,
//! `properties` (no undeclared field), `items`, `oneOf` constants and `minimum` /
//! `maximum`, against the declared schema, and every object typed by an official title
//! against the official required list.

use mcap_scene::{Compression, Entity, GridMsg, Pose, Primitive, Recorder, Shape, Transform};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::io::Cursor;
use tamp_core::nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

/// The official `required` lists, by object title (see the module docs for the source).
const OFFICIAL_REQUIRED: &[(&str, &[&str])] = &[
    ("foxglove.FrameTransforms", &["transforms"]),
    (
        "foxglove.FrameTransform",
        &[
            "timestamp",
            "parent_frame_id",
            "child_frame_id",
            "translation",
            "rotation",
        ],
    ),
    ("foxglove.SceneUpdate", &["deletions", "entities"]),
    ("foxglove.SceneEntityDeletion", &["timestamp", "type", "id"]),
    (
        "foxglove.SceneEntity",
        &[
            "timestamp",
            "frame_id",
            "id",
            "lifetime",
            "frame_locked",
            "metadata",
            "arrows",
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
            "models",
        ],
    ),
    ("foxglove.KeyValuePair", &["key", "value"]),
    (
        "foxglove.ArrowPrimitive",
        &[
            "pose",
            "shaft_length",
            "shaft_diameter",
            "head_length",
            "head_diameter",
            "color",
        ],
    ),
    ("foxglove.CubePrimitive", &["pose", "size", "color"]),
    ("foxglove.SpherePrimitive", &["pose", "size", "color"]),
    (
        "foxglove.CylinderPrimitive",
        &["pose", "size", "bottom_scale", "top_scale", "color"],
    ),
    (
        "foxglove.LinePrimitive",
        &[
            "type",
            "pose",
            "thickness",
            "scale_invariant",
            "points",
            "color",
            "colors",
            "indices",
        ],
    ),
    (
        "foxglove.TriangleListPrimitive",
        &["pose", "points", "color", "colors", "indices"],
    ),
    (
        "foxglove.TextPrimitive",
        &[
            "pose",
            "billboard",
            "font_size",
            "scale_invariant",
            "color",
            "text",
        ],
    ),
    (
        "foxglove.ModelPrimitive",
        &[
            "pose",
            "scale",
            "color",
            "override_color",
            "url",
            "media_type",
            "data",
        ],
    ),
    ("foxglove.Pose", &["position", "orientation"]),
    ("foxglove.Vector3", &["x", "y", "z"]),
    ("foxglove.Point3", &["x", "y", "z"]),
    ("foxglove.Quaternion", &["x", "y", "z", "w"]),
    ("foxglove.Color", &["r", "g", "b", "a"]),
    (
        "foxglove.Grid",
        &[
            "timestamp",
            "frame_id",
            "pose",
            "column_count",
            "cell_size",
            "row_stride",
            "cell_stride",
            "fields",
            "data",
        ],
    ),
    ("foxglove.Vector2", &["x", "y"]),
    ("foxglove.PackedElementField", &["name", "offset", "type"]),
    ("time", &[]),
    ("duration", &[]),
];

fn official(title: &str) -> Option<&'static [&'static str]> {
    OFFICIAL_REQUIRED
        .iter()
        .find(|(t, _)| *t == title)
        .map(|(_, r)| *r)
}

fn pose(x: f64, y: f64, z: f64) -> Pose {
    Pose::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
}

/// A recording with every kind of message and every shape: boxes, spheres, cylinders,
/// capsules and convex hulls, a deletion, transforms, scalars and a grid.
fn recording() -> Vec<u8> {
    let prim = |shape: Shape| Primitive {
        pose: pose(0.0, 0.0, 0.1),
        shape,
        color: [0.2, 0.4, 0.6, 1.0],
    };
    let entity = Entity {
        id: "all_shapes".into(),
        frame_id: "world".into(),
        primitives: vec![
            prim(Shape::Box {
                half_extents: Vector3::new(0.1, 0.2, 0.3),
            }),
            prim(Shape::Sphere { radius: 0.1 }),
            prim(Shape::Cylinder {
                half_length: 0.1,
                radius: 0.05,
            }),
            prim(Shape::Capsule {
                half_length: 0.1,
                radius: 0.05,
            }),
            prim(Shape::Convex {
                points: vec![
                    Point3::new(0.0, 0.0, 0.0),
                    Point3::new(0.1, 0.0, 0.0),
                    Point3::new(0.0, 0.1, 0.0),
                    Point3::new(0.0, 0.0, 0.1),
                ],
            }),
        ],
    };
    let empty = Entity {
        id: "empty".into(),
        frame_id: "world".into(),
        primitives: Vec::new(),
    };
    let mut rec = Recorder::with_compression(Cursor::new(Vec::new()), Compression::None).unwrap();
    rec.scene("/scene", 0.0, &[entity, empty]).unwrap();
    rec.transforms(
        0.0,
        &[Transform {
            parent: "world",
            child: "link",
            pose: pose(0.1, 0.2, 0.3),
        }],
    )
    .unwrap();
    rec.scalars("/force", 0.0, &[("normal", 10.0)]).unwrap();
    let values = [0.25f32; 6];
    rec.grid(
        "/powder",
        0.0,
        &GridMsg {
            frame_id: "world",
            pose: Pose::identity(),
            columns: 3,
            rows: 2,
            cell_size: [0.01, 0.01],
            values: &values,
        },
    )
    .unwrap();
    rec.delete_entities("/scene", 1.0, &["empty"]).unwrap();
    rec.finish().unwrap().into_inner()
}

/// (schema name, schema, message) for every message of a recording.
fn messages(bytes: &[u8]) -> Vec<(String, Value, Value)> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m.channel.schema.as_ref().expect("a schema");
            assert_eq!(schema.encoding, "jsonschema");
            (
                schema.name.clone(),
                serde_json::from_slice(&schema.data).unwrap(),
                serde_json::from_slice(&m.data).unwrap(),
            )
        })
        .collect()
}

fn strings(v: &Value) -> BTreeSet<&str> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default()
}

/// Every object schema under `s`, by title, with its `required` list.
fn object_schemas<'a>(s: &'a Value, out: &mut BTreeMap<String, BTreeSet<&'a str>>) {
    if s["type"] == "object" {
        let title = s["title"]
            .as_str()
            .expect("every object schema has a title");
        let required = strings(&s["required"]);
        if let Some(seen) = out.insert(title.to_owned(), required.clone()) {
            assert_eq!(seen, required, "{title} is declared twice, differently");
        }
        for p in s["properties"].as_object().expect("properties").values() {
            object_schemas(p, out);
        }
    } else if s["type"] == "array" {
        object_schemas(&s["items"], out);
    }
}

/// The errors of `v` against schema `s` (see the module docs for what is checked).
fn validate(v: &Value, s: &Value, path: &str, errors: &mut Vec<String>) {
    if let Some(options) = s["oneOf"].as_array() {
        if !options.iter().any(|o| o.get("const") == Some(v)) {
            errors.push(format!("{path}: {v} is none of {}", s["oneOf"]));
        }
        return;
    }
    let kind = s["type"].as_str().unwrap_or("(none)");
    match (kind, v) {
        ("object", Value::Object(m)) => {
            let title = s["title"].as_str().unwrap_or("");
            for r in strings(&s["required"]) {
                if !m.contains_key(r) {
                    errors.push(format!("{path}: {title} lacks required field '{r}'"));
                }
            }
            match official(title) {
                Some(required) => {
                    for r in required {
                        if !m.contains_key(*r) {
                            errors.push(format!(
                                "{path}: {title} lacks '{r}', required by the official schema"
                            ));
                        }
                    }
                }
                None if title.starts_with("foxglove.") => {
                    errors.push(format!("{path}: {title} is not in OFFICIAL_REQUIRED"));
                }
                None => {}
            }
            for (k, x) in m {
                match s["properties"].get(k) {
                    Some(p) => validate(x, p, &format!("{path}.{k}"), errors),
                    None => errors.push(format!("{path}: '{k}' is not declared by {title}")),
                }
            }
        }
        ("array", Value::Array(items)) => {
            for (i, x) in items.iter().enumerate() {
                validate(x, &s["items"], &format!("{path}[{i}]"), errors);
            }
        }
        ("string", Value::String(_)) | ("boolean", Value::Bool(_)) => {}
        ("integer" | "number", Value::Number(n)) => {
            if kind == "integer" && !(n.is_u64() || n.is_i64()) {
                errors.push(format!("{path}: {n} is not an integer"));
            }
            let x = n.as_f64().unwrap_or(f64::NAN);
            if s["minimum"].as_f64().is_some_and(|lo| x < lo)
                || s["maximum"].as_f64().is_some_and(|hi| x > hi)
            {
                errors.push(format!("{path}: {n} out of bounds"));
            }
        }
        _ => errors.push(format!("{path}: {v} is not of type {kind}")),
    }
}

fn errors_of(schema: &Value, msg: &Value) -> Vec<String> {
    let mut errors = Vec::new();
    validate(msg, schema, "", &mut errors);
    errors
}

#[test]
fn declared_schemas_require_what_the_official_schemas_require() {
    let mut declared = BTreeMap::new();
    let msgs = messages(&recording());
    for (name, schema, _) in &msgs {
        assert_eq!(schema["title"], name.as_str());
        object_schemas(schema, &mut declared);
    }
    for (title, required) in OFFICIAL_REQUIRED {
        let got = declared
            .get(*title)
            .unwrap_or_else(|| panic!("{title} is not declared by any schema"));
        assert_eq!(
            got,
            &required.iter().copied().collect::<BTreeSet<_>>(),
            "required fields of {title}"
        );
    }
    for title in declared.keys().filter(|t| t.starts_with("foxglove.")) {
        assert!(
            official(title).is_some(),
            "{title} has no official list here"
        );
    }
    let names: BTreeSet<&str> = msgs.iter().map(|(n, _, _)| n.as_str()).collect();
    assert_eq!(
        names,
        BTreeSet::from([
            "foxglove.FrameTransforms",
            "foxglove.Grid",
            "foxglove.SceneUpdate",
            "mcap_scene.Scalars"
        ])
    );
}

#[test]
fn every_message_has_every_required_field() {
    let msgs = messages(&recording());
    assert_eq!(msgs.len(), 5);
    for (name, schema, msg) in &msgs {
        let errors = errors_of(schema, msg);
        assert!(errors.is_empty(), "{name}: {errors:#?}");
    }
    // Every primitive kind the recorder draws was written and checked.
    let scene = &msgs[0].2;
    let e = &scene["entities"][0];
    for (list, n) in [
        ("cubes", 1),
        ("spheres", 3),
        ("cylinders", 2),
        ("triangles", 1),
    ] {
        assert_eq!(e[list].as_array().map(Vec::len), Some(n), "{list}");
    }
    for list in ["metadata", "arrows", "lines", "texts", "models"] {
        assert_eq!(e[list], Value::Array(Vec::new()), "{list}");
    }
    assert_eq!(e["triangles"][0]["colors"], Value::Array(Vec::new()));
    assert_eq!(e["triangles"][0]["indices"], Value::Array(Vec::new()));
}

#[test]
fn the_check_catches_a_missing_field() {
    let msgs = messages(&recording());
    let (_, schema, scene) = &msgs[0];
    let mut broken = scene.clone();
    broken["entities"][0]
        .as_object_mut()
        .unwrap()
        .remove("metadata");
    broken["entities"][0]["triangles"][0]
        .as_object_mut()
        .unwrap()
        .remove("indices");
    let errors = errors_of(schema, &broken);
    assert!(
        errors
            .iter()
            .any(|e| e.contains("'metadata', required by the official schema")),
        "{errors:#?}"
    );
    assert!(
        errors
            .iter()
            .any(|e| e.contains("'indices', required by the official schema")),
        "{errors:#?}"
    );
    // A wrong enum value and an undeclared field are caught too.
    let mut broken = scene.clone();
    broken["deletions"] =
        serde_json::json!([{"timestamp": {"sec": 0, "nsec": 0}, "type": 2, "id": "x"}]);
    broken["extra"] = Value::Bool(true);
    assert_eq!(errors_of(schema, &broken).len(), 2);
}
