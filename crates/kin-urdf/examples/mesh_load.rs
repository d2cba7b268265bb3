//! Loads a URDF with its collision meshes and prints the load report and the time it
//! took; without arguments, a generated one-link URDF with a 10,000-triangle sphere STL.
//!
//! `cargo run --release -p kin-urdf --example mesh_load -- [robot.urdf [package_root ...]]`
//!
//! Package roots given here are searched before `ROS_PACKAGE_PATH`. `--decompose`
//! anywhere asks for convex decompositions instead of hulls.

use kin_urdf::{LoadOptions, MeshMode, RobotModel};
use std::time::Instant;

/// A UV sphere of radius `r` as binary STL bytes: `rings` x `segments` quads.
fn sphere_stl(r: f32, rings: u32, segments: u32) -> (Vec<u8>, usize) {
    let p = |i: u32, j: u32| {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        let ph = 2.0 * std::f32::consts::PI * j as f32 / segments as f32;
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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let decompose = args.iter().any(|a| a == "--decompose");
    args.retain(|a| a != "--decompose");
    let mut opts = LoadOptions::new();
    if decompose {
        opts = opts.with_mesh_mode(MeshMode::Decompose(Default::default()));
    }
    let urdf = if let Some(path) = args.first() {
        for root in &args[1..] {
            opts = opts.with_package_root(root);
        }
        std::path::PathBuf::from(path)
    } else {
        let dir = std::env::temp_dir().join(format!("kin-urdf-mesh-load-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let (stl, n) = sphere_stl(0.1, 71, 71);
        std::fs::write(dir.join("sphere.stl"), stl)?;
        let xml = "<robot name=\"ball\"><link name=\"ball\"><collision><geometry>\
                   <mesh filename=\"sphere.stl\"/></geometry></collision></link></robot>";
        std::fs::write(dir.join("ball.urdf"), xml)?;
        println!("generated sphere.stl with {n} triangles");
        dir.join("ball.urdf")
    };
    let mut best = f64::INFINITY;
    let mut report = None;
    for _ in 0..5 {
        let t0 = Instant::now();
        let (_, r) = RobotModel::from_urdf_file_with(&urdf, &opts)?;
        best = best.min(t0.elapsed().as_secs_f64());
        report = Some(r);
    }
    if let Some(r) = report {
        print!("{r}");
        // Of which reading the files (the rest is the hull and the URDF).
        let mut read = 0.0;
        for w in &r.warnings {
            if let kin_urdf::WarningKind::MeshHull { file, .. } = &w.kind {
                let t0 = Instant::now();
                let m = kin_urdf::mesh::read_mesh(file)?;
                read += t0.elapsed().as_secs_f64();
                let pts: Vec<parry3d_f64::math::Vector3> = m
                    .vertices
                    .iter()
                    .map(|p| parry3d_f64::math::Vector3::new(p.x, p.y, p.z))
                    .collect();
                let t0 = Instant::now();
                let _ = parry3d_f64::transformation::try_convex_hull(&pts);
                println!(
                    "parry hull alone: {:.2} ms",
                    t0.elapsed().as_secs_f64() * 1e3
                );
            }
        }
        println!("reading the mesh files alone: {:.2} ms", read * 1e3);
    }
    println!(
        "{}: load with meshes, best of 5: {:.2} ms",
        urdf.display(),
        best * 1e3
    );
    Ok(())
}
