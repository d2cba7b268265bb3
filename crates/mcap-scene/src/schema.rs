//! JSON-Schema descriptions of the messages written, following Foxglove's published
//! message definitions (`schemas/jsonschema/` of foxglove/foxglove-sdk): the same titles,
//! field names, types, enum values and `required` lists (every field of an object, as
//! there; `time` and `duration` list none). Descriptions are shortened. The messages
//! carry every required field: the kinds of primitive this crate never draws are empty
//! arrays.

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

/// An object schema whose every property is required, as in Foxglove's own schemas.
fn object(title: &str, description: &str, props: Vec<(&str, Value)>) -> Value {
    let required: Vec<Value> = props.iter().map(|(k, _)| json!(k)).collect();
    let props: serde_json::Map<String, Value> =
        props.into_iter().map(|(k, v)| (k.to_owned(), v)).collect();
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": required
    })
}

fn numbers(title: &str, description: &str, names: &[&str]) -> Value {
    let props = names
        .iter()
        .map(|n| (*n, json!({"type": "number"})))
        .collect();
    object(title, description, props)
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
    object(
        "foxglove.Pose",
        description,
        vec![
            ("position", vector3("Point denoting position in 3D space")),
            (
                "orientation",
                quaternion("Quaternion denoting orientation in 3D space"),
            ),
        ],
    )
}

fn array(items: Value, description: &str) -> Value {
    json!({"type": "array", "items": items, "description": description})
}

fn typed(kind: &str, description: &str) -> Value {
    json!({"type": kind, "description": description})
}

/// An enum as Foxglove's schemas write one: integer constants with names.
fn one_of(title: &str, description: &str, values: &[&str]) -> Value {
    let options: Vec<Value> = values
        .iter()
        .enumerate()
        .map(|(k, name)| json!({"title": name, "const": k}))
        .collect();
    json!({"title": title, "description": description, "oneOf": options})
}

fn to_bytes(v: &Value) -> Vec<u8> {
    // Serialising a `Value` cannot fail (string keys only).
    serde_json::to_vec(v).unwrap_or_default()
}

/// `foxglove.FrameTransforms`: `{"transforms": [FrameTransform]}`.
pub fn frame_transforms() -> Vec<u8> {
    let transform = object(
        "foxglove.FrameTransform",
        "A transform between two reference frames in 3D space",
        vec![
            ("timestamp", time("Timestamp of transform")),
            (
                "parent_frame_id",
                typed("string", "Name of the parent frame"),
            ),
            ("child_frame_id", typed("string", "Name of the child frame")),
            (
                "translation",
                vector3("Translation component of the transform"),
            ),
            (
                "rotation",
                quaternion("Rotation component of the transform"),
            ),
        ],
    );
    to_bytes(&object(
        FRAME_TRANSFORMS,
        "An array of FrameTransform messages",
        vec![("transforms", array(transform, "Array of transforms"))],
    ))
}

/// A primitive: `pose`, the shape's own fields, `color`.
fn primitive(title: &str, description: &str, extra: Vec<(&str, Value)>) -> Value {
    let mut props = vec![("pose", pose("Pose of the primitive in the entity frame"))];
    props.extend(extra);
    props.push(("color", color("Colour of the primitive")));
    object(title, description, props)
}

fn indices() -> Value {
    array(
        json!({"type": "integer", "minimum": 0}),
        "Indices into `points` and `colors`; empty: the points in order",
    )
}

/// `foxglove.SceneEntity`, every field of the official schema.
fn scene_entity() -> Value {
    let size = |d: &str| ("size", vector3(d));
    let cube = primitive(
        "foxglove.CubePrimitive",
        "A primitive representing a cube or rectangular prism",
        vec![size("Size of the cube along each axis")],
    );
    let sphere = primitive(
        "foxglove.SpherePrimitive",
        "A primitive representing a sphere or ellipsoid",
        vec![size("Size (diameter) of the sphere along each axis")],
    );
    let cylinder = primitive(
        "foxglove.CylinderPrimitive",
        "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
        vec![
            size("Size of the cylinder's bounding box"),
            (
                "bottom_scale",
                typed("number", "Bottom face diameter / box"),
            ),
            ("top_scale", typed("number", "Top face diameter / box")),
        ],
    );
    let colors = || ("colors", array(color("Colour"), "Per-point colours"));
    let points = |d: &str| ("points", array(point3("A point in 3D space"), d));
    let triangles = primitive(
        "foxglove.TriangleListPrimitive",
        "A primitive representing a set of triangles or a surface tiled by triangles",
        vec![
            points("Vertices, taken as triples (0-1-2, 3-4-5, ...)"),
            colors(),
            ("indices", indices()),
        ],
    );
    let arrow = primitive(
        "foxglove.ArrowPrimitive",
        "A primitive representing an arrow",
        vec![
            ("shaft_length", typed("number", "Length of the arrow shaft")),
            (
                "shaft_diameter",
                typed("number", "Diameter of the arrow shaft"),
            ),
            ("head_length", typed("number", "Length of the arrow head")),
            (
                "head_diameter",
                typed("number", "Diameter of the arrow head"),
            ),
        ],
    );
    let line = object(
        "foxglove.LinePrimitive",
        "A primitive representing a series of points connected by lines",
        vec![
            (
                "type",
                one_of(
                    "foxglove.LineType",
                    "Drawing primitive to use for lines",
                    &["LINE_STRIP", "LINE_LOOP", "LINE_LIST"],
                ),
            ),
            ("pose", pose("Origin of the lines in the entity frame")),
            ("thickness", typed("number", "Line thickness")),
            (
                "scale_invariant",
                typed("boolean", "Thickness in screen pixels (true) or metres"),
            ),
            points("Points along the line"),
            ("color", color("Colour of the whole line")),
            colors(),
            ("indices", indices()),
        ],
    );
    let text = primitive(
        "foxglove.TextPrimitive",
        "A primitive representing a text label",
        vec![
            ("billboard", typed("boolean", "Always face the camera")),
            ("font_size", typed("number", "Font size")),
            (
                "scale_invariant",
                typed("boolean", "Font size in screen pixels (true) or metres"),
            ),
            ("text", typed("string", "Text")),
        ],
    );
    let model = primitive(
        "foxglove.ModelPrimitive",
        "A primitive representing a 3D model file",
        vec![
            ("scale", vector3("Scale factor along each axis")),
            (
                "override_color",
                typed("boolean", "Use `color` instead of the model's materials"),
            ),
            ("url", typed("string", "URL of the model file")),
            ("media_type", typed("string", "Media type of `data`")),
            (
                "data",
                json!({"type": "string", "contentEncoding": "base64", "description": "Embedded model"}),
            ),
        ],
    );
    let key_value = object(
        "foxglove.KeyValuePair",
        "A key with its associated value",
        vec![
            ("key", typed("string", "Key")),
            ("value", typed("string", "Value")),
        ],
    );
    object(
        "foxglove.SceneEntity",
        "A visual element in a 3D scene",
        vec![
            ("timestamp", time("Timestamp of the entity")),
            ("frame_id", typed("string", "Frame of reference")),
            ("id", typed("string", "Identifier for the entity")),
            (
                "lifetime",
                duration("Zero: the entity stays until it is replaced or deleted"),
            ),
            (
                "frame_locked",
                typed(
                    "boolean",
                    "Whether the entity follows `frame_id` as it moves",
                ),
            ),
            ("metadata", array(key_value, "User metadata (unique keys)")),
            ("arrows", array(arrow, "Arrow primitives")),
            ("cubes", array(cube, "Cube primitives")),
            ("spheres", array(sphere, "Sphere primitives")),
            ("cylinders", array(cylinder, "Cylinder primitives")),
            ("lines", array(line, "Line primitives")),
            ("triangles", array(triangles, "Triangle list primitives")),
            ("texts", array(text, "Text primitives")),
            ("models", array(model, "Model primitives")),
        ],
    )
}

/// `foxglove.SceneUpdate`: entities to add or replace, and deletions by id, with every
/// field of Foxglove's official schema.
pub fn scene_update() -> Vec<u8> {
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        "Command to remove previously published entities",
        vec![
            (
                "timestamp",
                time("Only matching entities earlier than this are deleted"),
            ),
            (
                "type",
                one_of(
                    "foxglove.SceneEntityDeletionType",
                    "Type of deletion action to perform",
                    &["MATCHING_ID", "ALL"],
                ),
            ),
            (
                "id",
                typed(
                    "string",
                    "Identifier which must match if `type` is `MATCHING_ID`",
                ),
            ),
        ],
    );
    to_bytes(&object(
        SCENE_UPDATE,
        "An update to the entities displayed in a 3D scene",
        vec![
            ("deletions", array(deletion, "Scene entities to delete")),
            (
                "entities",
                array(scene_entity(), "Scene entities to add or replace"),
            ),
        ],
    ))
}

/// `foxglove.Grid`.
pub fn grid() -> Vec<u8> {
    let field = object(
        "foxglove.PackedElementField",
        "A field present within each element in a byte array of packed elements",
        vec![
            ("name", typed("string", "Name of the field")),
            (
                "offset",
                json!({"type": "integer", "minimum": 0, "description": "Byte offset from start of data buffer"}),
            ),
            (
                "type",
                one_of(
                    "foxglove.NumericType",
                    "Type of data in the field (little-endian)",
                    &[
                        "UNKNOWN", "UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32",
                        "FLOAT32", "FLOAT64",
                    ],
                ),
            ),
        ],
    );
    let count = |d: &str| json!({"type": "integer", "minimum": 0, "description": d});
    to_bytes(&object(
        GRID,
        "A 2D grid of data",
        vec![
            ("timestamp", time("Timestamp of grid")),
            ("frame_id", typed("string", "Frame of reference")),
            (
                "pose",
                pose("Origin of the grid's corner; the grid lies in this pose's x-y plane"),
            ),
            ("column_count", count("Number of grid columns")),
            (
                "cell_size",
                numbers(
                    "foxglove.Vector2",
                    "Size of single grid cell along x and y axes, relative to `pose`",
                    &["x", "y"],
                ),
            ),
            (
                "row_stride",
                count("Number of bytes between rows in `data`"),
            ),
            (
                "cell_stride",
                count("Number of bytes between cells within a row in `data`"),
            ),
            ("fields", array(field, "Fields in `data`")),
            (
                "data",
                json!({"type": "string", "contentEncoding": "base64", "description": "Grid cell data, interpreted using `fields`, in row-major (y-major) order"}),
            ),
        ],
    ))
}

/// The scalar channel of one topic: a time stamp and one number per name.
pub fn scalars(names: &[&str]) -> Vec<u8> {
    let mut props = serde_json::Map::new();
    props.insert("timestamp".into(), time("Time of the sample"));
    for n in names {
        props.insert((*n).to_owned(), json!({"type": "number"}));
    }
    let required: Vec<Value> = props.keys().map(|k| json!(k)).collect();
    to_bytes(&json!({
        "title": SCALARS,
        "description": "Named scalar samples at one time (plottable as /topic.name)",
        "type": "object",
        "properties": props,
        "required": required
    }))
}
