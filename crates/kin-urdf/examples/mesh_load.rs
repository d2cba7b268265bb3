//! Loads a URDF with its collision meshes and prints the load report and the time it
//! took; without arguments, a generated URDF with two 10,000-triangle STL meshes: a
//! sphere (every vertex on the hull: the hull's worst case) and a bumpy sphere (about
//! a third of the vertices on the hull, like a scanned or CAD part).
//!
//! `cargo run --release -p kin-urdf --example mesh_load -- [robot.urdf [package_root ...]]`
//!
//! Package roots given here are searched before `ROS_PACKAGE_PATH`. `--decompose`
//! anywhere asks for convex decompositions instead of hulls.

use kin_urdf::{LoadOptions, MeshMode, RobotModel};
use std::time::Instant;

/// A UV sphere as binary STL bytes: `rings` x `segments` quads, the radius a function
/// of the polar and azimuth angles.
fn sphere_stl(radius: impl Fn(f32, f32) -> f32, rings: u32, segments: u32) -> (Vec<u8>, usize) {
    let p = |i: u32, j: u32| {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        let ph = 2.0 * std::f32::consts::PI * j as f32 / segments as f32;
        let r = radius(th, ph);
        [
            r * th.sin() * ph.cos(),
            r * th.sin() * ph.sin(),
            r * th.cos(),
        ]
    };
    let mut tris = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            if i > 0 {
                tris.push([a, c, d]);
            }
            if i + 1 < rings {
                tris.push([a, b, c]);
            }
        }
    }
    let mut out = vec![0u8; 80];
    out.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in &tris {
        out.extend_from_slice(&[0u8; 12]);
        for v in t {
            for x in v {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    (out, tris.len())
}

/// CPU time of this thread in seconds (Linux `/proc/thread-self/schedstat`), which
/// other jobs on a shared machine do not inflate; wall time elsewhere.
fn cpu_seconds(wall: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or_else(|| wall.elapsed().as_secs_f64(), |ns| ns * 1e-9)
}

/// Seconds per call of `f` (CPU time where available), mean over 20 calls: the
/// kernel updates a running thread's CPU time only every few milliseconds.
fn per_call<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let w = Instant::now();
    let t0 = cpu_seconds(w);
    let mut out = f();
    for _ in 1..20 {
        out = f();
    }
    ((cpu_seconds(w) - t0) / 20.0, out)
}

fn load(urdf: &std::path::Path, opts: &LoadOptions) -> Result<(), Box<dyn std::error::Error>> {
    let (best, loaded) = per_call(|| RobotModel::from_urdf_file_with(urdf, opts));
    let (_, report) = loaded?;
    print!("{report}");
    // Of which reading the files (the rest is the hull and the URDF).
    let (read, r) = per_call(|| -> Result<(), kin_urdf::Error> {
        for w in &report.warnings {
            if let kin_urdf::WarningKind::MeshHull { file, .. } = &w.kind {
                kin_urdf::mesh::read_mesh(file)?;
            }
        }
        Ok(())
    });
    r?;
    println!(
        "{}: load with meshes, CPU time per load: {:.2} ms, of which reading the mesh files {:.2} ms",
        urdf.display(),
        best * 1e3,
        read * 1e3
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let decompose = args.iter().any(|a| a == "--decompose");
    args.retain(|a| a != "--decompose");
    let mut opts = LoadOptions::new();
    if decompose {
        opts = opts.with_mesh_mode(MeshMode::Decompose(Default::default()));
    }
    if let Some(path) = args.first() {
        for root in &args[1..] {
            opts = opts.with_package_root(root);
        }
        return load(std::path::Path::new(path), &opts);
    }
    let dir = std::env::temp_dir().join(format!("kin-urdf-mesh-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let bumps = |th: f32, ph: f32| 0.1 * (1.0 + 0.1 * (6.0 * th).sin() * (5.0 * ph).cos());
    for (name, stl) in [
        ("sphere", sphere_stl(|_, _| 0.1, 71, 71)),
        ("bumpy", sphere_stl(bumps, 71, 71)),
    ] {
        std::fs::write(dir.join(format!("{name}.stl")), &stl.0)?;
        let xml = format!(
            "<robot name=\"{name}\"><link name=\"{name}\"><collision><geometry>\
             <mesh filename=\"{name}.stl\"/></geometry></collision></link></robot>"
        );
        let urdf = dir.join(format!("{name}.urdf"));
        std::fs::write(&urdf, xml)?;
        println!("generated {name}.stl: {} triangles", stl.1);
        load(&urdf, &opts)?;
    }
    Ok(())
}
