//! Sizes a long recording: `--frames` transforms per message (default 30) at 50 Hz for
//! `--seconds` (default 1000 s, i.e. 10 trials of 100 s) plus one scalar message per
//! tick, written to memory with each compression; prints time and bytes.
//!
//! `cargo run --release -p mcap-scene --example throughput [-- FRAMES SECONDS]`

use mcap_scene::{Compression, Pose, Recorder, Transform};
use std::io::Cursor;
use std::time::Instant;
use tamp_core::nalgebra::{Translation3, UnitQuaternion, Vector3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let frames: usize = args.next().map(|a| a.parse()).transpose()?.unwrap_or(30);
    let seconds: f64 = args
        .next()
        .map(|a| a.parse())
        .transpose()?
        .unwrap_or(1000.0);
    let names: Vec<String> = (0..frames).map(|i| format!("robot/link{i}")).collect();
    let ticks = (seconds * 50.0) as usize;
    for compression in [Compression::Zstd, Compression::Lz4, Compression::None] {
        let start = Instant::now();
        let mut rec = Recorder::with_compression(Cursor::new(Vec::new()), compression)?;
        let mut tfs: Vec<Transform<'_>> = names
            .iter()
            .map(|n| Transform {
                parent: "world",
                child: n,
                pose: Pose::identity(),
            })
            .collect();
        for k in 0..ticks {
            let t = k as f64 / 50.0;
            for (i, tf) in tfs.iter_mut().enumerate() {
                let a = t + i as f64 * 0.1;
                tf.pose = Pose::from_parts(
                    Translation3::new(a.cos(), a.sin(), 0.01 * i as f64),
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a),
                );
            }
            rec.transforms(t, &tfs)?;
            rec.scalars("/force", t, &[("normal", 10.0 + t.sin()), ("target", 10.0)])?;
        }
        let n = rec.message_count();
        let bytes = rec.finish()?.into_inner().len();
        let s = start.elapsed().as_secs_f64();
        println!(
            "{compression:?}: {n} messages ({frames} frames/tf message, {seconds} s at 50 Hz) in {s:.2} s \
             ({:.0} messages/s), {:.1} MB ({:.0} bytes/tick)",
            n as f64 / s,
            bytes as f64 / 1e6,
            bytes as f64 / ticks as f64
        );
    }
    Ok(())
}
