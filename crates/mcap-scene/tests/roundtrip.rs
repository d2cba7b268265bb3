//! Round trip: a recording with every message kind, read back with the mcap crate and
//! checked field by field against the input and against the schemas it declares.

use mcap_scene::{
    Compression, Entity, GridMsg, Pose, Primitive, Recorder, Shape, TF_TOPIC, Transform,
};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Cursor;
use tamp_core::nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

fn pose(x: f64, y: f64, z: f64, rot: UnitQuaternion<f64>) -> Pose {
    Pose::from_parts(Translation3::new(x, y, z), rot)
}

/// Base64 decoding (independent of the crate's encoder), standard alphabet, padded.
fn b64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => u32::from(c - b'A'),
            b'a'..=b'z' => u32::from(c - b'a') + 26,
            b'0'..=b'9' => u32::from(c - b'0') + 52,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {c}"),
        }
    };
    assert_eq!(s.len() % 4, 0, "padded base64");
    let mut out = Vec::new();
    for q in s.as_bytes().chunks(4) {
        let pad = q.iter().filter(|c| **c == b'=').count();
        let v = q
            .iter()
            .take(4 - pad)
            .fold(0u32, |acc, c| (acc << 6) | val(*c))
            << (6 * pad);
        let bytes = [(v >> 16) as u8, (v >> 8) as u8, v as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

struct Read {
    topic: String,
    schema: String,
    schema_encoding: String,
    message_encoding: String,
    sequence: u32,
    log_time: u64,
    publish_time: u64,
    json: Value,
}

fn read_all(bytes: &[u8]) -> Vec<Read> {
    mcap::MessageStream::new(bytes)
        .unwrap()
        .map(|m| {
            let m = m.unwrap();
            let schema = m
                .channel
                .schema
                .as_ref()
                .expect("every channel has a schema");
            Read {
                topic: m.channel.topic.clone(),
                schema: schema.name.clone(),
                schema_encoding: schema.encoding.clone(),
                message_encoding: m.channel.message_encoding.clone(),
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
                json: serde_json::from_slice(&m.data).unwrap(),
            }
        })
        .collect()
}

fn close(v: &Value, want: f64) -> bool {
    (v.as_f64().expect("a number") - want).abs() < 1e-12
}

fn xyz(v: &Value) -> [f64; 3] {
    ["x", "y", "z"].map(|k| v[k].as_f64().expect("number"))
}

/// Every key of `msg` is declared in `schema` (recursively through objects and arrays),
/// and its JSON type agrees with the declared one.
fn conforms(msg: &Value, schema: &Value, path: &str) {
    match msg {
        Value::Object(map) => {
            assert_eq!(schema["type"], "object", "{path}: schema is not an object");
            let props = schema["properties"].as_object().expect("properties");
            for (k, v) in map {
                let sub = props
                    .get(k)
                    .unwrap_or_else(|| panic!("{path}.{k} is not in the schema"));
                conforms(v, sub, &format!("{path}.{k}"));
            }
        }
        Value::Array(items) => {
            assert_eq!(schema["type"], "array", "{path}");
            for (i, v) in items.iter().enumerate() {
                conforms(v, &schema["items"], &format!("{path}[{i}]"));
            }
        }
        Value::String(_) => assert_eq!(schema["type"], "string", "{path}"),
        Value::Bool(_) => assert_eq!(schema["type"], "boolean", "{path}"),
        Value::Number(n) => {
            if let Some(options) = schema["oneOf"].as_array() {
                assert!(
                    options.iter().any(|o| o["const"] == *msg),
                    "{path}: enum value {n} not declared"
                );
            } else if schema["type"] == "integer" {
                assert!(n.is_u64() || n.is_i64(), "{path}: {n} is not an integer");
            } else {
                assert_eq!(schema["type"], "number", "{path}");
            }
        }
        Value::Null => panic!("{path}: null"),
    }
}

fn capsule_entity() -> Entity {
    Entity {
        id: "indy7/link3".into(),
        frame_id: "indy7/link3".into(),
        primitives: vec![Primitive {
            // Rotated a quarter turn about x: the capsule's z axis points along -y.
            pose: pose(
                0.1,
                0.2,
                0.3,
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
            ),
            shape: Shape::Capsule {
                half_length: 0.15,
                radius: 0.05,
            },
            color: [1.0, 0.5, 0.0, 1.0],
        }],
    }
}

fn scene_entities() -> Vec<Entity> {
    let id = UnitQuaternion::identity();
    vec![
        Entity {
            id: "table".into(),
            frame_id: "world".into(),
            primitives: vec![Primitive {
                pose: pose(0.5, 0.0, 0.35, id),
                shape: Shape::Box {
                    half_extents: Vector3::new(0.6, 0.4, 0.35),
                },
                color: [0.5, 0.4, 0.3, 1.0],
            }],
        },
        Entity {
            id: "obstacle_a".into(),
            frame_id: "obstacle_a".into(),
            primitives: vec![
                Primitive {
                    pose: pose(0.0, 0.0, 0.05, id),
                    shape: Shape::Cylinder {
                        half_length: 0.05,
                        radius: 0.03,
                    },
                    color: [0.0, 0.0, 1.0, 0.8],
                },
                Primitive {
                    pose: pose(0.0, 0.0, 0.12, id),
                    shape: Shape::Sphere { radius: 0.02 },
                    color: [0.0, 1.0, 0.0, 1.0],
                },
                Primitive {
                    pose: Pose::identity(),
                    shape: Shape::Convex {
                        points: vec![
                            Point3::new(0.0, 0.0, 0.0),
                            Point3::new(0.1, 0.0, 0.0),
                            Point3::new(0.0, 0.1, 0.0),
                            Point3::new(0.0, 0.0, 0.1),
                        ],
                    },
                    color: [1.0, 1.0, 1.0, 0.5],
                },
            ],
        },
    ]
}

const COLUMNS: usize = 7;
const ROWS: usize = 3;

fn grid_values() -> Vec<f32> {
    (0..COLUMNS * ROWS)
        .map(|i| i as f32 * 0.125 - 1.0 + f32::EPSILON * i as f32)
        .collect()
}

/// Writes the reference recording: 1 scene update on /scene, 1 on /robots, 5 transform
/// messages (t = 0, 0.02, .., 0.08), 5 scalars, 2 grids and 1 deletion on /scene.
fn write_recording(compression: Compression) -> Vec<u8> {
    let mut rec = Recorder::with_compression(Cursor::new(Vec::new()), compression).unwrap();
    rec.scene("/scene", 0.0, &scene_entities()).unwrap();
    rec.scene("/robots", 0.0, &[capsule_entity()]).unwrap();
    let rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3);
    for k in 0..5 {
        let t = f64::from(k) * 0.02;
        rec.transforms(
            t,
            &[
                Transform {
                    parent: "world",
                    child: "indy7/base",
                    pose: pose(1.0, -0.5, 0.0, UnitQuaternion::identity()),
                },
                Transform {
                    parent: "indy7/base",
                    child: "indy7/link3",
                    pose: pose(0.1 * f64::from(k), 0.2, 0.3, rot),
                },
            ],
        )
        .unwrap();
        rec.scalars(
            "/force",
            t,
            &[("normal", 10.0 + f64::from(k)), ("target", 10.0)],
        )
        .unwrap();
    }
    let values = grid_values();
    let g = GridMsg {
        frame_id: "world",
        pose: pose(0.2, -0.3, 0.7, UnitQuaternion::identity()),
        columns: COLUMNS,
        rows: ROWS,
        cell_size: [0.01, 0.02],
        values: &values,
    };
    rec.grid("/powder", 0.0, &g).unwrap();
    rec.grid("/powder", 1.5, &g).unwrap();
    rec.delete_entities("/scene", 2.25, &["obstacle_a"])
        .unwrap();
    assert_eq!(rec.message_count(), 15);
    rec.finish().unwrap().into_inner()
}

#[test]
fn every_message_kind_round_trips() {
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        let bytes = write_recording(compression);
        let msgs = read_all(&bytes);
        assert_eq!(msgs.len(), 15, "{compression:?}");

        // Schema names, encodings and counts per topic.
        let mut per_topic: BTreeMap<&str, (usize, &str)> = BTreeMap::new();
        for m in &msgs {
            assert_eq!(m.schema_encoding, "jsonschema");
            assert_eq!(m.message_encoding, "json");
            assert_eq!(m.log_time, m.publish_time);
            let e = per_topic.entry(&m.topic).or_insert((0, &m.schema));
            assert_eq!(e.1, m.schema, "{} changes schema", m.topic);
            e.0 += 1;
        }
        let want: BTreeMap<&str, (usize, &str)> = [
            ("/scene", (2, "foxglove.SceneUpdate")),
            ("/robots", (1, "foxglove.SceneUpdate")),
            (TF_TOPIC, (5, "foxglove.FrameTransforms")),
            ("/force", (5, "mcap_scene.Scalars")),
            ("/powder", (2, "foxglove.Grid")),
        ]
        .into();
        assert_eq!(per_topic, want);

        // Times: log time in ns, every message's own stamps the same instant, and
        // per-channel sequence numbers 0, 1, 2, ...
        let stamp_ns =
            |v: &Value| v["sec"].as_u64().unwrap() * 1_000_000_000 + v["nsec"].as_u64().unwrap();
        let mut seq: BTreeMap<&str, u32> = BTreeMap::new();
        for m in &msgs {
            let s = seq.entry(&m.topic).or_insert(0);
            assert_eq!(m.sequence, *s, "{}", m.topic);
            *s += 1;
            match m.schema.as_str() {
                "foxglove.FrameTransforms" => {
                    for tf in m.json["transforms"].as_array().unwrap() {
                        assert_eq!(stamp_ns(&tf["timestamp"]), m.log_time);
                    }
                }
                "foxglove.SceneUpdate" => {
                    for e in m.json["entities"].as_array().unwrap() {
                        assert_eq!(stamp_ns(&e["timestamp"]), m.log_time);
                    }
                    for d in m.json["deletions"].as_array().unwrap() {
                        assert_eq!(stamp_ns(&d["timestamp"]), m.log_time);
                    }
                }
                _ => assert_eq!(stamp_ns(&m.json["timestamp"]), m.log_time),
            }
        }
        let tf_times: Vec<u64> = msgs
            .iter()
            .filter(|m| m.topic == TF_TOPIC)
            .map(|m| m.log_time)
            .collect();
        assert_eq!(
            tf_times,
            [0, 20_000_000, 40_000_000, 60_000_000, 80_000_000]
        );
        let deletion = msgs.iter().find(|m| m.log_time == 2_250_000_000).unwrap();
        assert_eq!(deletion.json["deletions"][0]["timestamp"]["sec"], 2);
        assert_eq!(
            deletion.json["deletions"][0]["timestamp"]["nsec"],
            250_000_000
        );
        assert_eq!(deletion.json["deletions"][0]["type"], 0);
        assert_eq!(deletion.json["deletions"][0]["id"], "obstacle_a");
    }
}

#[test]
fn transform_fields_are_the_input_pose() {
    let msgs = read_all(&write_recording(Compression::Zstd));
    let tfs: Vec<&Read> = msgs.iter().filter(|m| m.topic == TF_TOPIC).collect();
    let last = tfs[4].json["transforms"].as_array().unwrap();
    assert_eq!(last.len(), 2);
    assert_eq!(last[0]["parent_frame_id"], "world");
    assert_eq!(last[0]["child_frame_id"], "indy7/base");
    let tf = &last[1];
    assert_eq!(tf["parent_frame_id"], "indy7/base");
    assert_eq!(tf["child_frame_id"], "indy7/link3");
    let t = xyz(&tf["translation"]);
    assert!(
        (t[0] - 0.4).abs() < 1e-12 && t[1] == 0.2 && t[2] == 0.3,
        "{t:?}"
    );
    let q = &tf["rotation"];
    assert!(close(&q["x"], 0.0) && close(&q["y"], 0.0));
    assert!(
        close(&q["z"], 0.15f64.sin()) && close(&q["w"], 0.15f64.cos()),
        "{q}"
    );
}

#[test]
fn shapes_become_foxglove_primitives() {
    let msgs = read_all(&write_recording(Compression::None));
    let robots = msgs.iter().find(|m| m.topic == "/robots").unwrap();
    let e = &robots.json["entities"][0];
    assert_eq!(e["id"], "indy7/link3");
    assert_eq!(e["frame_id"], "indy7/link3");
    assert_eq!(e["frame_locked"], true);
    assert_eq!(e["lifetime"]["sec"], 0);
    // The capsule: one cylinder at the primitive's pose, two end spheres.
    let cyl = e["cylinders"].as_array().unwrap();
    let sph = e["spheres"].as_array().unwrap();
    assert_eq!((cyl.len(), sph.len()), (1, 2));
    assert!(e["cubes"].as_array().unwrap().is_empty());
    let c = &cyl[0];
    let p = xyz(&c["pose"]["position"]);
    assert!((p[0] - 0.1).abs() < 1e-12 && (p[1] - 0.2).abs() < 1e-12 && (p[2] - 0.3).abs() < 1e-12);
    let s = xyz(&c["size"]);
    assert!((s[0] - 0.1).abs() < 1e-12 && (s[1] - 0.1).abs() < 1e-12 && (s[2] - 0.3).abs() < 1e-12);
    assert_eq!(c["bottom_scale"], 1.0);
    assert_eq!(c["top_scale"], 1.0);
    let q = &c["pose"]["orientation"];
    let h = std::f64::consts::FRAC_PI_4;
    assert!(close(&q["x"], h.sin()) && close(&q["w"], h.cos()));
    // The quarter turn about x sends the capsule's +z to -y: ends at y = 0.2 -+ 0.15.
    let mut ends: Vec<[f64; 3]> = sph.iter().map(|s| xyz(&s["pose"]["position"])).collect();
    ends.sort_by(|a, b| a[1].total_cmp(&b[1]));
    for (end, y) in ends.iter().zip([0.05, 0.35]) {
        assert!((end[0] - 0.1).abs() < 1e-12, "{end:?}");
        assert!((end[1] - y).abs() < 1e-12, "{end:?}");
        assert!((end[2] - 0.3).abs() < 1e-12, "{end:?}");
    }
    for s in sph {
        assert!(xyz(&s["size"]).iter().all(|d| (d - 0.1).abs() < 1e-12));
        assert_eq!(s["color"]["g"], 0.5);
    }

    let scene = msgs.iter().find(|m| m.topic == "/scene").unwrap();
    let ents = scene.json["entities"].as_array().unwrap();
    assert_eq!(ents.len(), 2);
    let table = &ents[0]["cubes"][0];
    let s = xyz(&table["size"]);
    assert!((s[0] - 1.2).abs() < 1e-12 && (s[1] - 0.8).abs() < 1e-12 && (s[2] - 0.7).abs() < 1e-12);
    assert_eq!(table["color"]["a"], 1.0);
    let ob = &ents[1];
    assert_eq!(ob["cylinders"].as_array().unwrap().len(), 1);
    let cs = xyz(&ob["cylinders"][0]["size"]);
    assert!((cs[0] - 0.06).abs() < 1e-12 && (cs[2] - 0.1).abs() < 1e-12);
    assert_eq!(ob["spheres"].as_array().unwrap().len(), 1);
    assert!((xyz(&ob["spheres"][0]["size"])[0] - 0.04).abs() < 1e-12);
    // The tetrahedron: 4 hull faces, 12 vertices, each one of the input points.
    let tri = ob["triangles"][0]["points"].as_array().unwrap();
    assert_eq!(tri.len(), 12);
    for v in tri {
        let p = xyz(v);
        assert!(p.iter().all(|c| *c == 0.0 || *c == 0.1), "{p:?}");
    }
}

#[test]
fn grid_cells_decode_to_the_input() {
    let msgs = read_all(&write_recording(Compression::Zstd));
    let grids: Vec<&Read> = msgs.iter().filter(|m| m.topic == "/powder").collect();
    assert_eq!(grids.len(), 2);
    assert_eq!(grids[1].log_time, 1_500_000_000);
    let g = &grids[1].json;
    assert_eq!(g["frame_id"], "world");
    assert_eq!(g["column_count"], COLUMNS as u64);
    assert_eq!(g["cell_stride"], 4);
    assert_eq!(g["row_stride"], 4 * COLUMNS as u64);
    assert_eq!(g["fields"].as_array().unwrap().len(), 1);
    assert_eq!(g["fields"][0]["name"], "value");
    assert_eq!(g["fields"][0]["offset"], 0);
    assert_eq!(g["fields"][0]["type"], 7); // FLOAT32
    assert!(close(&g["cell_size"]["x"], 0.01) && close(&g["cell_size"]["y"], 0.02));
    assert_eq!(xyz(&g["pose"]["position"]), [0.2, -0.3, 0.7]);
    let data = b64_decode(g["data"].as_str().unwrap());
    assert_eq!(data.len(), COLUMNS * ROWS * 4);
    let cells: Vec<f32> = data
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(cells, grid_values(), "bit-exact floats");
}

#[test]
fn scalars_are_plain_numbers_beside_the_timestamp() {
    let msgs = read_all(&write_recording(Compression::Zstd));
    let force: Vec<&Read> = msgs.iter().filter(|m| m.topic == "/force").collect();
    for (k, m) in force.iter().enumerate() {
        let obj = m.json.as_object().unwrap();
        assert_eq!(obj.len(), 3);
        assert_eq!(m.json["normal"], 10.0 + k as f64);
        assert_eq!(m.json["target"], 10.0);
        assert_eq!(m.log_time, k as u64 * 20_000_000);
    }
}

#[test]
fn messages_conform_to_their_schemas_and_summary_is_complete() {
    let bytes = write_recording(Compression::Zstd);
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let stats = summary.stats.as_ref().expect("statistics");
    assert_eq!(stats.message_count, 15);
    assert_eq!(stats.channel_count, 5);
    assert_eq!(stats.schema_count, 4);
    assert_eq!(stats.message_start_time, 0);
    assert_eq!(stats.message_end_time, 2_250_000_000);
    assert!(!summary.chunk_indexes.is_empty(), "chunk index for seeking");
    assert_eq!(summary.channels.len(), 5);

    let mut schemas: BTreeMap<String, Value> = BTreeMap::new();
    for s in summary.schemas.values() {
        assert_eq!(s.encoding, "jsonschema");
        let v: Value = serde_json::from_slice(&s.data).unwrap();
        assert_eq!(v["title"], s.name.as_str(), "schema title is its name");
        assert_eq!(v["type"], "object");
        schemas.insert(s.name.clone(), v);
    }
    assert_eq!(
        schemas.keys().map(String::as_str).collect::<Vec<_>>(),
        [
            "foxglove.FrameTransforms",
            "foxglove.Grid",
            "foxglove.SceneUpdate",
            "mcap_scene.Scalars"
        ]
    );
    for m in read_all(&bytes) {
        conforms(&m.json, &schemas[&m.schema], &m.topic);
    }
}

#[test]
fn create_writes_a_readable_file() {
    let dir = std::env::temp_dir().join(format!("mcap-scene-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("t.mcap");
    let mut rec = Recorder::create(&path).unwrap();
    rec.scalars("/x", 0.5, &[("v", 1.0)]).unwrap();
    rec.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let msgs = read_all(&bytes);
    assert_eq!(msgs.len(), 1);
    assert_eq!(msgs[0].log_time, 500_000_000);
    std::fs::remove_dir_all(&dir).unwrap();

    let missing = dir.join("no/such/dir/t.mcap");
    assert!(matches!(
        Recorder::create(&missing),
        Err(mcap_scene::Error::Io(_))
    ));
}
