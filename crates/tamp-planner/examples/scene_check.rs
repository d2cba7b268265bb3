//! tamp-planner's scene file on its own: read and validate a scene TOML, print what the
//! planner derives from it (surface height, strips, robots' base poses), and place the
//! scene's obstacles at random on the region, as one trial does.
//!
//! `cargo run -p tamp-planner --example scene_check` checks `assets/scenes/testbed.toml`;
//! `cargo run -p tamp-planner --example scene_check -- my_scene.toml [SEED]` checks yours.
//! A rejected file prints the error naming the offending key and exits with status 1.

use rand::SeedableRng;
use tamp_planner::scene::Scene;
use tamp_planner::{TaskSpec, random_obstacles};

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let default = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenes/testbed.toml"
    );
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| default.to_owned());
    let seed: u64 = std::env::args().nth(2).map_or(Ok(0), |s| s.parse())?;
    let scene = Scene::from_file(&path)?;
    println!("scene {path}: valid");
    println!(
        "  surface: top face at z = {:.3} m, {:.2} x {:.2} m",
        scene.surface_height(),
        scene.surface.size[0],
        scene.surface.size[1]
    );
    let corners = scene.region_corners();
    println!(
        "  region: {:.2} x {:.2} m, corner 0 at ({:.3}, {:.3}), corner 2 at ({:.3}, {:.3})",
        scene.region.size[0],
        scene.region.size[1],
        corners[0].x,
        corners[0].y,
        corners[2].x,
        corners[2].y
    );
    for (k, s) in scene.strips().iter().enumerate() {
        println!(
            "  strip {k}: ({:.3}, {:.3}) -> ({:.3}, {:.3}), {:.3} m wide, {:.3} m long, heading {:.1} deg",
            s.start.x,
            s.start.y,
            s.end.x,
            s.end.y,
            s.width,
            s.length(),
            s.yaw().to_degrees()
        );
    }
    let assets = scene.assets_dir().unwrap_or_default();
    for r in &scene.robots {
        let base = r.base_pose();
        let x = base.rotation * nalgebra::Vector3::x();
        println!(
            "  robot {} ({:?}): {}, tool `{}`, base at ({:.2}, {:.2}, {:.2}) facing ({:.2}, {:.2}), {} home values, {} locked joints",
            r.name,
            r.role,
            r.urdf_path(&assets).display(),
            r.tool_link,
            base.translation.x,
            base.translation.y,
            base.translation.z,
            x.x,
            x.y,
            r.home.len(),
            r.locked_joints.len()
        );
    }
    let counts: Vec<(&str, u32)> = scene
        .obstacles
        .count
        .iter()
        .map(|(k, n)| (k.as_str(), *n))
        .collect();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let obstacles = random_obstacles(&scene, &counts, &mut rng)?;
    for o in &obstacles {
        let t = o.initial.translation.vector;
        println!(
            "  obstacle {} (seed {seed}): {:.2} x {:.2} x {:.2} m, {} kg, at ({:.3}, {:.3}, {:.3}), yaw {:.1} deg",
            o.name,
            o.size.x,
            o.size.y,
            o.size.z,
            o.mass,
            t.x,
            t.y,
            t.z,
            o.initial.rotation.euler_angles().2.to_degrees()
        );
    }
    // The task the planner gets: both roles must be present.
    let spec = TaskSpec::from_scene(&scene, obstacles)?;
    spec.validate()?;
    println!(
        "  task: {} strips, {} obstacles, hover {:.2} m, swept box {:.2} m high",
        spec.strips.len(),
        spec.obstacles.len(),
        spec.hover,
        spec.swept_height
    );
    Ok(())
}
