//! The JSON shapes of the messages (Foxglove's field names and conventions: time as
//! `{sec, nsec}`, poses as `{position, orientation}`, colours `{r, g, b, a}`, enums as
//! integers, bytes as base64 strings).

use crate::{GridMsg, Transform};
use serde::Serialize;
use serde::ser::{SerializeMap, SerializeSeq, SerializeStruct, Serializer};
use tamp_core::Pose;

/// A Foxglove time (or duration) value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub(crate) struct Time {
    pub sec: u32,
    pub nsec: u32,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Vec3 {
    pub x: f64,
    pub y: f64,
    pub z: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Vec2 {
    pub x: f64,
    pub y: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Quat {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub w: f64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct PoseJson {
    pub position: Vec3,
    pub orientation: Quat,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub(crate) struct Color {
    pub r: f64,
    pub g: f64,
    pub b: f64,
    pub a: f64,
}

impl From<[f64; 4]> for Color {
    fn from(c: [f64; 4]) -> Self {
        Color {
            r: c[0],
            g: c[1],
            b: c[2],
            a: c[3],
        }
    }
}

pub(crate) fn translation(p: &Pose) -> Vec3 {
    let t = &p.translation.vector;
    Vec3 {
        x: t.x,
        y: t.y,
        z: t.z,
    }
}

pub(crate) fn rotation(p: &Pose) -> Quat {
    let q = p.rotation.quaternion();
    Quat {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

pub(crate) fn pose(p: &Pose) -> PoseJson {
    PoseJson {
        position: translation(p),
        orientation: rotation(p),
    }
}

#[derive(Serialize)]
struct FrameTransform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Vec3,
    rotation: Quat,
}

/// `foxglove.FrameTransforms`, serialised straight from the caller's slice.
pub(crate) struct FrameTransforms<'a, 'b> {
    pub stamp: Time,
    pub tfs: &'b [Transform<'a>],
}

struct TransformSeq<'a, 'b>(&'b FrameTransforms<'a, 'b>);

impl Serialize for TransformSeq<'_, '_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let stamp = self.0.stamp;
        s.collect_seq(self.0.tfs.iter().map(|t| FrameTransform {
            timestamp: stamp,
            parent_frame_id: t.parent,
            child_frame_id: t.child,
            translation: translation(&t.pose),
            rotation: rotation(&t.pose),
        }))
    }
}

impl Serialize for FrameTransforms<'_, '_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("FrameTransforms", 1)?;
        st.serialize_field("transforms", &TransformSeq(self))?;
        st.end()
    }
}

#[derive(Serialize)]
pub(crate) struct Cube {
    pub pose: PoseJson,
    pub size: Vec3,
    pub color: Color,
}

#[derive(Serialize)]
pub(crate) struct Sphere {
    pub pose: PoseJson,
    pub size: Vec3,
    pub color: Color,
}

#[derive(Serialize)]
pub(crate) struct Cylinder {
    pub pose: PoseJson,
    pub size: Vec3,
    pub bottom_scale: f64,
    pub top_scale: f64,
    pub color: Color,
}

/// `foxglove.TriangleListPrimitive`. `colors` and `indices` are written empty (the
/// official schema requires both): one colour for the whole list, the points taken in
/// order as triples.
#[derive(Serialize)]
pub(crate) struct Triangles {
    pub pose: PoseJson,
    pub points: Vec<Vec3>,
    pub color: Color,
    pub colors: NoItems,
    pub indices: NoItems,
}

/// An always-empty array (`[]`): a field the official schema requires that this crate
/// never fills.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct NoItems;

impl Serialize for NoItems {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_seq(Some(0))?.end()
    }
}

/// `foxglove.SceneEntity` with every field of the official schema; the kinds of
/// primitive this crate never draws (arrows, lines, texts, models) and the metadata are
/// empty arrays.
#[derive(Serialize)]
pub(crate) struct SceneEntity<'a> {
    pub timestamp: Time,
    pub frame_id: &'a str,
    pub id: &'a str,
    pub lifetime: Time,
    pub frame_locked: bool,
    pub metadata: NoItems,
    pub arrows: NoItems,
    pub cubes: Vec<Cube>,
    pub spheres: Vec<Sphere>,
    pub cylinders: Vec<Cylinder>,
    pub lines: NoItems,
    pub triangles: Vec<Triangles>,
    pub texts: NoItems,
    pub models: NoItems,
}

#[derive(Serialize)]
pub(crate) struct SceneEntityDeletion<'a> {
    pub timestamp: Time,
    /// 0 = MATCHING_ID, 1 = ALL.
    #[serde(rename = "type")]
    pub kind: u8,
    pub id: &'a str,
}

#[derive(Serialize)]
pub(crate) struct SceneUpdate<'a> {
    pub deletions: Vec<SceneEntityDeletion<'a>>,
    pub entities: Vec<SceneEntity<'a>>,
}

#[derive(Serialize)]
struct PackedElementField {
    name: &'static str,
    offset: u32,
    /// foxglove.NumericType: 7 = FLOAT32.
    #[serde(rename = "type")]
    kind: u8,
}

/// `foxglove.Grid` with one FLOAT32 field "value"; `data` is the base64 text.
#[derive(Serialize)]
pub(crate) struct Grid<'a> {
    timestamp: Time,
    frame_id: &'a str,
    pose: PoseJson,
    column_count: u32,
    cell_size: Vec2,
    row_stride: u32,
    cell_stride: u32,
    fields: [PackedElementField; 1],
    data: &'a str,
}

/// Bytes per cell: one little-endian f32.
pub(crate) const CELL_STRIDE: u32 = 4;
/// foxglove.NumericType FLOAT32.
pub(crate) const FLOAT32: u8 = 7;

impl<'a> Grid<'a> {
    /// The message for a validated grid (`columns * 4` fits in u32) and its base64 data.
    pub(crate) fn new(stamp: Time, g: &GridMsg<'a>, columns: u32, data: &'a str) -> Self {
        Grid {
            timestamp: stamp,
            frame_id: g.frame_id,
            pose: pose(&g.pose),
            column_count: columns,
            cell_size: Vec2 {
                x: g.cell_size[0],
                y: g.cell_size[1],
            },
            row_stride: columns * CELL_STRIDE,
            cell_stride: CELL_STRIDE,
            fields: [PackedElementField {
                name: "value",
                offset: 0,
                kind: FLOAT32,
            }],
            data,
        }
    }
}

/// `{"timestamp": {sec, nsec}, name: value, ...}`.
pub(crate) struct Scalars<'a, 'b> {
    pub stamp: Time,
    pub values: &'b [(&'a str, f64)],
}

impl Serialize for Scalars<'_, '_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.values.len() + 1))?;
        m.serialize_entry("timestamp", &self.stamp)?;
        for (name, value) in self.values {
            m.serialize_entry(name, value)?;
        }
        m.end()
    }
}
