//! JSON-Schema descriptions of the messages written, following Foxglove's published
//! message definitions (names, types and enum values), limited to the fields this crate
//! fills.

use serde_json::{Value, json};

/// Schema name of the transform messages.
pub const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
/// Schema name of the scene messages.
pub const SCENE_UPDATE: &str = "foxglove.SceneUpdate";
/// Schema name of the grid messages.
pub const GRID: &str = "foxglove.Grid";
/// Schema name of the scalar messages (this crate's own).
pub const SCALARS: &str = "mcap_scene.Scalars";
/// Schema encoding of every schema.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";

fn time(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "time",
        "description": description,
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        }
    })
}

fn duration(description: &str) -> Value {
    json!({
        "type": "object",
        "title": "duration",
        "description": description,
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        }
    })
}

fn numbers(title: &str, description: &str, names: &[&str]) -> Value {
    let props: serde_json::Map<String, Value> = names
        .iter()
        .map(|n| ((*n).to_owned(), json!({"type": "number"})))
        .collect();
    json!({"title": title, "description": description, "type": "object", "properties": props})
}

fn vector3(description: &str) -> Value {
    numbers("foxglove.Vector3", description, &["x", "y", "z"])
}

fn quaternion(description: &str) -> Value {
    numbers("foxglove.Quaternion", description, &["x", "y", "z", "w"])
}

fn point3(description: &str) -> Value {
    numbers("foxglove.Point3", description, &["x", "y", "z"])
}

fn color(description: &str) -> Value {
    numbers("foxglove.Color", description, &["r", "g", "b", "a"])
}

fn pose(description: &str) -> Value {
    json!({
        "title": "foxglove.Pose",
        "description": description,
        "type": "object",
        "properties": {
            "position": vector3("Point denoting position in 3D space"),
            "orientation": quaternion("Quaternion denoting orientation in 3D space")
        }
    })
}

fn array(items: Value, description: &str) -> Value {
    json!({"type": "array", "items": items, "description": description})
}

fn to_bytes(v: &Value) -> Vec<u8> {
    // Serialising a `Value` cannot fail (string keys only).
    serde_json::to_vec(v).unwrap_or_default()
}

/// `foxglove.FrameTransforms`: `{"transforms": [FrameTransform]}`.
pub fn frame_transforms() -> Vec<u8> {
    to_bytes(&json!({
        "title": FRAME_TRANSFORMS,
        "description": "An array of FrameTransform messages",
        "type": "object",
        "properties": {
            "transforms": array(json!({
                "title": "foxglove.FrameTransform",
                "description": "A transform between two reference frames in 3D space",
                "type": "object",
                "properties": {
                    "timestamp": time("Timestamp of transform"),
                    "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
                    "child_frame_id": {"type": "string", "description": "Name of the child frame"},
                    "translation": vector3("Translation component of the transform"),
                    "rotation": quaternion("Rotation component of the transform")
                }
            }), "Array of transforms")
        }
    }))
}

fn primitive(title: &str, description: &str, extra: &[(&str, Value)]) -> Value {
    let mut props = serde_json::Map::new();
    props.insert(
        "pose".into(),
        pose("Pose of the primitive in the entity frame"),
    );
    for (k, v) in extra {
        props.insert((*k).to_owned(), v.clone());
    }
    props.insert("color".into(), color("Colour of the primitive"));
    json!({"title": title, "description": description, "type": "object", "properties": props})
}

/// `foxglove.SceneUpdate` with entities of cubes, spheres, cylinders and triangle lists,
/// and deletions by id.
pub fn scene_update() -> Vec<u8> {
    let cube = primitive(
        "foxglove.CubePrimitive",
        "A primitive representing a cube or rectangular prism",
        &[("size", vector3("Size of the cube along each axis"))],
    );
    let sphere = primitive(
        "foxglove.SpherePrimitive",
        "A primitive representing a sphere or ellipsoid",
        &[(
            "size",
            vector3("Size (diameter) of the sphere along each axis"),
        )],
    );
    let cylinder = primitive(
        "foxglove.CylinderPrimitive",
        "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        &[
            ("size", vector3("Size of the cylinder's bounding box")),
            ("bottom_scale", json!({"type": "number"})),
            ("top_scale", json!({"type": "number"})),
        ],
    );
    let triangles = primitive(
        "foxglove.TriangleListPrimitive",
        "A primitive representing a set of triangles or a surface tiled by triangles",
        &[(
            "points",
            array(
                point3("A point representing a position in 3D space"),
                "Vertices to use for triangles, interpreted as a list of triples (0-1-2, 3-4-5, ...)",
            ),
        )],
    );
    to_bytes(&json!({
        "title": SCENE_UPDATE,
        "description": "An update to the entities displayed in a 3D scene",
        "type": "object",
        "properties": {
            "deletions": array(json!({
                "title": "foxglove.SceneEntityDeletion",
                "description": "Command to remove previously published entities",
                "type": "object",
                "properties": {
                    "timestamp": time("Timestamp of the deletion. Only matching entities earlier than this timestamp will be deleted."),
                    "type": {
                        "title": "foxglove.SceneEntityDeletionType",
                        "description": "Type of deletion action to perform",
                        "oneOf": [
                            {"title": "MATCHING_ID", "const": 0},
                            {"title": "ALL", "const": 1}
                        ]
                    },
                    "id": {"type": "string", "description": "Identifier which must match if `type` is `MATCHING_ID`."}
                }
            }), "Scene entities to delete"),
            "entities": array(json!({
                "title": "foxglove.SceneEntity",
                "description": "A visual element in a 3D scene",
                "type": "object",
                "properties": {
                    "timestamp": time("Timestamp of the entity"),
                    "frame_id": {"type": "string", "description": "Frame of reference"},
                    "id": {"type": "string", "description": "Identifier for the entity"},
                    "lifetime": duration("Zero: the entity stays until it is replaced or deleted"),
                    "frame_locked": {"type": "boolean", "description": "Whether the entity follows `frame_id` as it moves"},
                    "cubes": array(cube, "Cube primitives"),
                    "spheres": array(sphere, "Sphere primitives"),
                    "cylinders": array(cylinder, "Cylinder primitives"),
                    "triangles": array(triangles, "Triangle list primitives")
                }
            }), "Scene entities to add or replace")
        }
    }))
}

/// `foxglove.Grid`.
pub fn grid() -> Vec<u8> {
    to_bytes(&json!({
        "title": GRID,
        "description": "A 2D grid of data",
        "type": "object",
        "properties": {
            "timestamp": time("Timestamp of grid"),
            "frame_id": {"type": "string", "description": "Frame of reference"},
            "pose": pose("Origin of grid's corner relative to frame of reference; grid is positioned in the x-y plane relative to this origin"),
            "column_count": {"type": "integer", "minimum": 0, "description": "Number of grid columns"},
            "cell_size": numbers("foxglove.Vector2", "Size of single grid cell along x and y axes, relative to `pose`", &["x", "y"]),
            "row_stride": {"type": "integer", "minimum": 0, "description": "Number of bytes between rows in `data`"},
            "cell_stride": {"type": "integer", "minimum": 0, "description": "Number of bytes between cells within a row in `data`"},
            "fields": array(json!({
                "title": "foxglove.PackedElementField",
                "description": "A field present within each element in a byte array of packed elements.",
                "type": "object",
                "properties": {
                    "name": {"type": "string", "description": "Name of the field"},
                    "offset": {"type": "integer", "minimum": 0, "description": "Byte offset from start of data buffer"},
                    "type": {
                        "title": "foxglove.NumericType",
                        "description": "Type of data in the field. Integers are stored using little-endian byte order.",
                        "oneOf": [
                            {"title": "UNKNOWN", "const": 0},
                            {"title": "UINT8", "const": 1},
                            {"title": "INT8", "const": 2},
                            {"title": "UINT16", "const": 3},
                            {"title": "INT16", "const": 4},
                            {"title": "UINT32", "const": 5},
                            {"title": "INT32", "const": 6},
                            {"title": "FLOAT32", "const": 7},
                            {"title": "FLOAT64", "const": 8}
                        ]
                    }
                }
            }), "Fields in `data`"),
            "data": {"type": "string", "contentEncoding": "base64", "description": "Grid cell data, interpreted using `fields`, in row-major (y-major) order"}
        }
    }))
}

/// The scalar channel of one topic: a time stamp and one number per name.
pub fn scalars(names: &[&str]) -> Vec<u8> {
    let mut props = serde_json::Map::new();
    props.insert("timestamp".into(), time("Time of the sample"));
    for n in names {
        props.insert((*n).to_owned(), json!({"type": "number"}));
    }
    to_bytes(&json!({
        "title": SCALARS,
        "description": "Named scalar samples at one time (plottable as /topic.name)",
        "type": "object",
        "properties": props
    }))
}
