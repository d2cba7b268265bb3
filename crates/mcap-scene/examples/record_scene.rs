//! Writes a small scene to the path given as the first argument: a box table, a capsule
//! arm link swinging for 2 s at 50 Hz (transforms), a sine on `/signal` and a 10 x 10
//! grid on `/grid`; an obstacle (a cylinder and a convex wedge) stands on the table
//! until it is deleted at 1.5 s. Open the file in Foxglove with File > Open local file.
//!
//! `cargo run -p mcap-scene --example record_scene -- OUT.mcap [zstd|lz4|none]`

use mcap_scene::{Compression, Entity, GridMsg, Pose, Primitive, Recorder, Shape, Transform};
use std::path::PathBuf;
use tamp_core::nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let usage = "usage: record_scene <out.mcap> [zstd|lz4|none]";
    let path: PathBuf = std::env::args_os().nth(1).ok_or(usage)?.into();
    let compression = match std::env::args().nth(2).as_deref() {
        None | Some("zstd") => Compression::Zstd,
        Some("lz4") => Compression::Lz4,
        Some("none") => Compression::None,
        Some(other) => return Err(format!("unknown compression '{other}'; {usage}").into()),
    };
    let file = std::io::BufWriter::new(std::fs::File::create(&path)?);
    let mut rec = Recorder::with_compression(file, compression)?;

    let table = Entity {
        id: "table".into(),
        frame_id: "world".into(),
        primitives: vec![Primitive {
            pose: Pose::from_parts(
                Translation3::new(0.0, 0.0, 0.35),
                UnitQuaternion::identity(),
            ),
            shape: Shape::Box {
                half_extents: Vector3::new(0.6, 0.4, 0.35),
            },
            color: [0.55, 0.4, 0.25, 1.0],
        }],
    };
    // The link: a capsule along its frame's z axis, its lower end at the joint.
    let link = Entity {
        id: "arm/link1".into(),
        frame_id: "arm/link1".into(),
        primitives: vec![Primitive {
            pose: Pose::from_parts(Translation3::new(0.0, 0.0, 0.2), UnitQuaternion::identity()),
            shape: Shape::Capsule {
                half_length: 0.15,
                radius: 0.05,
            },
            color: [1.0, 0.5, 0.1, 1.0],
        }],
    };
    let obstacle = Entity {
        id: "obstacle".into(),
        frame_id: "world".into(),
        primitives: vec![
            Primitive {
                pose: Pose::from_parts(
                    Translation3::new(0.35, 0.2, 0.76),
                    UnitQuaternion::identity(),
                ),
                shape: Shape::Cylinder {
                    half_length: 0.06,
                    radius: 0.04,
                },
                color: [0.2, 0.4, 1.0, 1.0],
            },
            Primitive {
                pose: Pose::from_parts(
                    Translation3::new(-0.35, 0.2, 0.7),
                    UnitQuaternion::identity(),
                ),
                shape: Shape::Convex {
                    points: vec![
                        Point3::new(-0.05, -0.05, 0.0),
                        Point3::new(0.05, -0.05, 0.0),
                        Point3::new(-0.05, 0.05, 0.0),
                        Point3::new(0.05, 0.05, 0.0),
                        Point3::new(-0.05, -0.05, 0.1),
                        Point3::new(-0.05, 0.05, 0.1),
                    ],
                },
                color: [0.2, 0.8, 0.3, 1.0],
            },
        ],
    };
    rec.scene("/scene", 0.0, &[table, obstacle])?;
    rec.scene("/robots", 0.0, &[link])?;

    let rate = 50.0;
    let steps = (2.0 * rate) as usize;
    let base = Pose::from_parts(Translation3::new(0.0, 0.0, 0.7), UnitQuaternion::identity());
    let (columns, rows) = (10, 10);
    let mut values = vec![0.0f32; columns * rows];
    for k in 0..=steps {
        let t = k as f64 / rate;
        let swing = 0.8 * (std::f64::consts::PI * t).sin();
        let joint = Pose::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), swing),
        );
        rec.transforms(
            t,
            &[
                Transform {
                    parent: "world",
                    child: "arm/base",
                    pose: base,
                },
                Transform {
                    parent: "arm/base",
                    child: "arm/link1",
                    pose: joint,
                },
            ],
        )?;
        rec.scalars(
            "/signal",
            t,
            &[
                ("value", (2.0 * std::f64::consts::PI * t).sin()),
                ("swing", swing),
            ],
        )?;
        if k == 75 {
            rec.delete_entities("/scene", t, &["obstacle"])?;
        }
        if k % 10 == 0 {
            // A wave across the grid, moving with time.
            for (i, v) in values.iter_mut().enumerate() {
                let (c, r) = ((i % columns) as f64, (i / columns) as f64);
                *v = (0.5 + 0.5 * (c * 0.6 + r * 0.3 - 3.0 * t).sin()) as f32;
            }
            rec.grid(
                "/grid",
                t,
                &GridMsg {
                    frame_id: "world",
                    pose: Pose::from_parts(
                        Translation3::new(-0.25, -0.25, 0.701),
                        UnitQuaternion::identity(),
                    ),
                    columns,
                    rows,
                    cell_size: [0.05, 0.05],
                    values: &values,
                },
            )?;
        }
    }
    let n = rec.message_count();
    rec.finish()?;
    println!("wrote {n} messages to {}", path.display());
    Ok(())
}
