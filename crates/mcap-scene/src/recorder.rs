//! The [`Recorder`]: validated input in, JSON messages on lazily created channels out.

use crate::error::{Error, Result};
use crate::json::{self, Time};
use crate::types::{Entity, GridMsg, Primitive, Transform};
use crate::{base64, hull, schema};
use mcap::records::MessageHeader;
use nalgebra::{Translation3, Vector3};
use std::collections::{BTreeMap, HashMap};
use std::io::{Seek, Write};
use std::path::Path;
use tamp_core::{Pose, Shape};

/// The topic of the transforms.
pub const TF_TOPIC: &str = "/tf";

/// Chunk compression of the recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Compression {
    /// Zstandard (the default; every MCAP reader supports it).
    #[default]
    Zstd,
    /// LZ4 frames.
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// The message kind of a channel, i.e. its schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Kind {
    Transforms,
    Scene,
    Grid,
    Scalars,
}

impl Kind {
    fn schema_name(self) -> &'static str {
        match self {
            Kind::Transforms => schema::FRAME_TRANSFORMS,
            Kind::Scene => schema::SCENE_UPDATE,
            Kind::Grid => schema::GRID,
            Kind::Scalars => schema::SCALARS,
        }
    }
}

#[derive(Debug)]
struct ChannelState {
    id: u16,
    kind: Kind,
    sequence: u32,
    /// Field names of a scalar channel (its schema lists them).
    names: Vec<String>,
}

/// Writes a Foxglove-readable MCAP recording: JSON messages with JSON-Schema schemas,
/// chunked and indexed (summary section written by [`Recorder::finish`]), so readers
/// can seek.
///
/// Times `t` are seconds from the start of the recording (>= 0); log and publish times
/// are `t` in nanoseconds, and every message's own time stamp is the same instant.
/// Each topic gets one channel of one schema, created on its first message.
///
/// Dropping a recorder without [`finish`](Recorder::finish) still writes the summary
/// (mcap's writer does so on drop) but swallows any error: call `finish`.
pub struct Recorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    schema_ids: HashMap<Kind, u16>,
    channels: HashMap<String, ChannelState>,
    buf: Vec<u8>,
    bytes: Vec<u8>,
    text: String,
    messages: u64,
}

impl Recorder<std::io::BufWriter<std::fs::File>> {
    /// Creates (or truncates) the file at `path` and records into it (zstd chunks).
    pub fn create(path: &Path) -> Result<Self> {
        let file = std::fs::File::create(path)?;
        Self::new(std::io::BufWriter::new(file))
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// Records into `w` with zstd-compressed chunks.
    pub fn new(w: W) -> Result<Self> {
        Self::with_compression(w, Compression::default())
    }

    /// Records into `w` with the given chunk compression. Compression runs on the
    /// calling thread (no worker threads).
    pub fn with_compression(w: W, compression: Compression) -> Result<Self> {
        let c = match compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .compression(c)
            .compression_threads(0)
            .profile("")
            .create(w)?;
        Ok(Recorder {
            writer,
            schema_ids: HashMap::new(),
            channels: HashMap::new(),
            buf: Vec::new(),
            bytes: Vec::new(),
            text: String::new(),
            messages: 0,
        })
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.messages
    }

    /// `foxglove.FrameTransforms` on topic [`TF_TOPIC`] (`"/tf"`): each child frame's pose
    /// in its parent.
    pub fn transforms(&mut self, t: f64, tfs: &[Transform<'_>]) -> Result<()> {
        let (ns, stamp) = stamp(t)?;
        for tf in tfs {
            if tf.parent.is_empty() || tf.child.is_empty() {
                return Err(Error::InvalidName {
                    what: format!(
                        "transform '{}' -> '{}': empty frame id",
                        tf.parent, tf.child
                    ),
                });
            }
            if tf.parent == tf.child {
                return Err(Error::InvalidName {
                    what: format!("transform of frame '{}' to itself", tf.child),
                });
            }
            check_pose(&tf.pose, || format!("pose of frame '{}'", tf.child))?;
        }
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &json::FrameTransforms { stamp, tfs })?;
        self.emit(TF_TOPIC, Kind::Transforms, &[], ns)
    }

    /// `foxglove.SceneUpdate` on `topic` (e.g. `"/scene"`, `"/robots"`): the entities are
    /// added, or replace the earlier ones of the same id on this topic.
    pub fn scene(&mut self, topic: &str, t: f64, entities: &[Entity]) -> Result<()> {
        check_topic(topic)?;
        let (ns, stamp) = stamp(t)?;
        let mut out = Vec::with_capacity(entities.len());
        for e in entities {
            out.push(entity_json(e, stamp)?);
        }
        let msg = json::SceneUpdate {
            deletions: Vec::new(),
            entities: out,
        };
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &msg)?;
        self.emit(topic, Kind::Scene, &[], ns)
    }

    /// `foxglove.SceneUpdate` on `topic` deleting the entities with these ids (published
    /// before `t`).
    pub fn delete_entities(&mut self, topic: &str, t: f64, ids: &[&str]) -> Result<()> {
        check_topic(topic)?;
        let (ns, stamp) = stamp(t)?;
        if ids.iter().any(|id| id.is_empty()) {
            return Err(Error::InvalidName {
                what: "empty entity id to delete".into(),
            });
        }
        let msg = json::SceneUpdate {
            deletions: ids
                .iter()
                .map(|id| json::SceneEntityDeletion {
                    timestamp: stamp,
                    kind: 0,
                    id,
                })
                .collect(),
            entities: Vec::new(),
        };
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &msg)?;
        self.emit(topic, Kind::Scene, &[], ns)
    }

    /// One JSON object `{"timestamp": {sec, nsec}, name: value, ...}` on `topic`,
    /// plottable in Foxglove's Plot panel as `/topic.name`.
    ///
    /// The topic's schema lists the names of its first message; later messages on the
    /// topic must give the same names in the same order.
    pub fn scalars(&mut self, topic: &str, t: f64, values: &[(&str, f64)]) -> Result<()> {
        check_topic(topic)?;
        let (ns, stamp) = stamp(t)?;
        for (i, (name, value)) in values.iter().enumerate() {
            if name.is_empty() || *name == "timestamp" {
                return Err(Error::InvalidName {
                    what: format!("scalar name '{name}' on '{topic}' (empty or reserved)"),
                });
            }
            if values[..i].iter().any(|(n, _)| n == name) {
                return Err(Error::InvalidName {
                    what: format!("scalar name '{name}' twice on '{topic}'"),
                });
            }
            if !value.is_finite() {
                return Err(Error::NonFinite {
                    what: format!("scalar '{topic}.{name}'"),
                });
            }
        }
        if let Some(ch) = self.channels.get(topic)
            && ch.kind == Kind::Scalars
            && !(ch.names.len() == values.len()
                && ch.names.iter().zip(values).all(|(a, (b, _))| a == b))
        {
            return Err(Error::ScalarNamesChanged {
                topic: topic.to_owned(),
                expected: ch.names.clone(),
            });
        }
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &json::Scalars { stamp, values })?;
        // The names are only collected when the channel is created.
        let names: Vec<&str> = if self.channels.contains_key(topic) {
            Vec::new()
        } else {
            values.iter().map(|(n, _)| *n).collect()
        };
        self.emit(topic, Kind::Scalars, &names, ns)
    }

    /// `foxglove.Grid` on `topic`: a single-float32-field (`"value"`) row-major grid.
    pub fn grid(&mut self, topic: &str, t: f64, grid: &GridMsg<'_>) -> Result<()> {
        check_topic(topic)?;
        let (ns, stamp) = stamp(t)?;
        let bad = |what: String| Error::InvalidGrid {
            topic: topic.to_owned(),
            what,
        };
        if grid.frame_id.is_empty() {
            return Err(bad("empty frame id".into()));
        }
        if grid.columns == 0 || grid.rows == 0 {
            return Err(bad(format!("{} x {} cells", grid.columns, grid.rows)));
        }
        let cells = grid
            .columns
            .checked_mul(grid.rows)
            .ok_or_else(|| bad("columns * rows overflows".into()))?;
        if grid.values.len() != cells {
            return Err(bad(format!(
                "{} values for {} x {} = {cells} cells",
                grid.values.len(),
                grid.columns,
                grid.rows
            )));
        }
        let columns = u32::try_from(grid.columns)
            .ok()
            .filter(|c| c.checked_mul(json::CELL_STRIDE).is_some())
            .ok_or_else(|| bad(format!("{} columns exceed the row stride", grid.columns)))?;
        if !grid.cell_size.iter().all(|c| c.is_finite() && *c > 0.0) {
            return Err(bad(format!(
                "cell size {:?} must be finite and > 0",
                grid.cell_size
            )));
        }
        check_pose(&grid.pose, || format!("grid pose on '{topic}'"))?;
        if let Some(i) = grid.values.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: format!("grid value {i} on '{topic}'"),
            });
        }
        self.bytes.clear();
        self.bytes.reserve(cells * 4);
        for v in grid.values {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        self.text.clear();
        base64::encode_into(&self.bytes, &mut self.text);
        self.buf.clear();
        serde_json::to_writer(
            &mut self.buf,
            &json::Grid::new(stamp, grid, columns, &self.text),
        )?;
        self.emit(topic, Kind::Grid, &[], ns)
    }

    /// Writes the summary (schemas, channels, statistics, chunk and message indexes),
    /// flushes, and returns the inner writer.
    pub fn finish(mut self) -> Result<W> {
        self.writer.finish()?;
        let mut w = self.writer.into_inner();
        w.flush()?;
        Ok(w)
    }

    /// Writes `self.buf` as one message on `topic`, creating the channel (and its
    /// schema) on first use.
    fn emit(&mut self, topic: &str, kind: Kind, names: &[&str], ns: u64) -> Result<()> {
        let (id, sequence) = match self.channels.get_mut(topic) {
            Some(ch) if ch.kind != kind => {
                return Err(Error::TopicKindConflict {
                    topic: topic.to_owned(),
                    existing: ch.kind.schema_name(),
                    requested: kind.schema_name(),
                });
            }
            Some(ch) => {
                ch.sequence = ch.sequence.wrapping_add(1);
                (ch.id, ch.sequence)
            }
            None => {
                let schema_id = self.schema_id(kind, names)?;
                let id = self.writer.add_channel(
                    schema_id,
                    topic,
                    schema::MESSAGE_ENCODING,
                    &BTreeMap::new(),
                )?;
                self.channels.insert(
                    topic.to_owned(),
                    ChannelState {
                        id,
                        kind,
                        sequence: 0,
                        names: names.iter().map(|n| (*n).to_owned()).collect(),
                    },
                );
                (id, 0)
            }
        };
        self.writer.write_to_known_channel(
            &MessageHeader {
                channel_id: id,
                sequence,
                log_time: ns,
                publish_time: ns,
            },
            &self.buf,
        )?;
        self.messages += 1;
        Ok(())
    }

    fn schema_id(&mut self, kind: Kind, names: &[&str]) -> Result<u16> {
        if kind == Kind::Scalars {
            // One schema per distinct name list (the writer reuses identical ones).
            let data = schema::scalars(names);
            return Ok(self
                .writer
                .add_schema(schema::SCALARS, schema::SCHEMA_ENCODING, &data)?);
        }
        if let Some(id) = self.schema_ids.get(&kind) {
            return Ok(*id);
        }
        let data = match kind {
            Kind::Transforms => schema::frame_transforms(),
            Kind::Scene => schema::scene_update(),
            Kind::Grid => schema::grid(),
            Kind::Scalars => unreachable!("handled above"),
        };
        let id = self
            .writer
            .add_schema(kind.schema_name(), schema::SCHEMA_ENCODING, &data)?;
        self.schema_ids.insert(kind, id);
        Ok(id)
    }
}

/// Nanoseconds and the Foxglove time of `t` seconds.
fn stamp(t: f64) -> Result<(u64, Time)> {
    const LIMIT: f64 = 4_294_967_296.0; // 2^32 s
    if !(0.0..LIMIT).contains(&t) {
        return Err(Error::InvalidTime { t });
    }
    // t < 2^32 s, so t * 1e9 < 4.3e18 < u64::MAX.
    let ns = (t * 1e9).round() as u64;
    let sec = u32::try_from(ns / 1_000_000_000).map_err(|_| Error::InvalidTime { t })?;
    let nsec = (ns % 1_000_000_000) as u32;
    Ok((ns, Time { sec, nsec }))
}

fn check_topic(topic: &str) -> Result<()> {
    if topic.is_empty() {
        Err(Error::EmptyTopic)
    } else {
        Ok(())
    }
}

fn check_pose(p: &Pose, what: impl FnOnce() -> String) -> Result<()> {
    let t = &p.translation.vector;
    let q = p.rotation.quaternion();
    if t.iter().chain(q.coords.iter()).all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite { what: what() })
    }
}

fn entity_json(e: &Entity, stamp: Time) -> Result<json::SceneEntity<'_>> {
    if e.id.is_empty() {
        return Err(Error::InvalidName {
            what: format!("empty entity id (frame '{}')", e.frame_id),
        });
    }
    if e.frame_id.is_empty() {
        return Err(Error::InvalidName {
            what: format!("entity '{}': empty frame id", e.id),
        });
    }
    let mut out = json::SceneEntity {
        timestamp: stamp,
        frame_id: &e.frame_id,
        id: &e.id,
        lifetime: Time { sec: 0, nsec: 0 },
        frame_locked: true,
        metadata: json::NoItems,
        arrows: json::NoItems,
        cubes: Vec::new(),
        spheres: Vec::new(),
        cylinders: Vec::new(),
        lines: json::NoItems,
        triangles: Vec::new(),
        texts: json::NoItems,
        models: json::NoItems,
    };
    for (k, p) in e.primitives.iter().enumerate() {
        add_primitive(&mut out, e, k, p)?;
    }
    Ok(out)
}

fn add_primitive(
    out: &mut json::SceneEntity<'_>,
    e: &Entity,
    k: usize,
    p: &Primitive,
) -> Result<()> {
    check_pose(&p.pose, || format!("entity '{}' primitive {k} pose", e.id))?;
    for c in p.color {
        if !c.is_finite() {
            return Err(Error::NonFinite {
                what: format!("entity '{}' primitive {k} colour", e.id),
            });
        }
        if !(0.0..=1.0).contains(&c) {
            return Err(Error::InvalidColor {
                entity: e.id.clone(),
                value: c,
            });
        }
    }
    let invalid = |reason: String| Error::InvalidShape {
        entity: e.id.clone(),
        reason: format!("primitive {k}: {reason}"),
    };
    if !p.shape.is_valid() {
        return Err(invalid(format!(
            "{:?} has a non-positive or non-finite size",
            p.shape
        )));
    }
    let color = json::Color::from(p.color);
    let size = |x: f64, y: f64, z: f64| json::Vec3 { x, y, z };
    let sphere = |pose: &Pose, r: f64| json::Sphere {
        pose: json::pose(pose),
        size: size(2.0 * r, 2.0 * r, 2.0 * r),
        color,
    };
    let cylinder = |pose: &Pose, r: f64, half: f64| json::Cylinder {
        pose: json::pose(pose),
        size: size(2.0 * r, 2.0 * r, 2.0 * half),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    };
    match &p.shape {
        Shape::Box { half_extents: h } => out.cubes.push(json::Cube {
            pose: json::pose(&p.pose),
            size: size(2.0 * h.x, 2.0 * h.y, 2.0 * h.z),
            color,
        }),
        Shape::Sphere { radius } => out.spheres.push(sphere(&p.pose, *radius)),
        Shape::Cylinder {
            half_length,
            radius,
        } => out.cylinders.push(cylinder(&p.pose, *radius, *half_length)),
        Shape::Capsule {
            half_length,
            radius,
        } => {
            if *half_length > 0.0 {
                out.cylinders.push(cylinder(&p.pose, *radius, *half_length));
            }
            for sign in [-1.0, 1.0] {
                let end = p.pose * Translation3::from(Vector3::z() * (sign * half_length));
                out.spheres.push(sphere(&end, *radius));
            }
        }
        Shape::Convex { points } => {
            let tris = hull::hull_triangles(points).map_err(|h| invalid(h.to_string()))?;
            let vertex = |m: usize| json::Vec3 {
                x: points[m].x,
                y: points[m].y,
                z: points[m].z,
            };
            out.triangles.push(json::Triangles {
                pose: json::pose(&p.pose),
                points: tris.iter().flat_map(|t| t.map(vertex)).collect(),
                color,
                colors: json::NoItems,
                indices: json::NoItems,
            });
        }
    }
    Ok(())
}
