//! The library part of `cargo xtask`: what its commands share with programs outside the
//! workspace (the OMPL comparison in `crates/motion-rrt/bench/ompl_mbm` links it).
//!
//! [`mbm`] reads MotionBenchMaker problem files and builds each problem's world with the
//! benchmark's Panda:
//!
//! ```
//! use xtask::mbm::{ProblemFile, panda, world_for};
//! use geom_gjk::{ArmChecker, CheckerOptions};
//! use tamp_core::StateValidator;
//!
//! let file = ProblemFile::parse(r#"{"joints": [], "scene": "demo", "problems": [
//!     {"index": 1, "valid": true, "start": [0, -0.785, 0, -2.356, 0, 1.571, 0.785],
//!      "goals": [[0.3, -0.785, 0, -2.356, 0, 1.571, 0.785]],
//!      "box": [{"half_extents": [0.3, 0.3, 0.02], "position": [0.5, 0, -0.1],
//!               "orientation_quat_xyzw": [0, 0, 0, 1]}]}]}"#)?;
//! let (robot, _joint_names) = panda(&xtask::repo_root())?;
//! let p = &file.problems[0];
//! let (world, id) = world_for(p, &robot)?;
//! let checker = ArmChecker::new(&world, id, CheckerOptions::default())?;
//! assert!(checker.is_valid(&p.start));
//! # Ok::<(), anyhow::Error>(())
//! ```

pub mod mbm;

use std::path::PathBuf;

/// The repository root (the parent of this crate's folder).
pub fn repo_root() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().map(PathBuf::from).unwrap_or(manifest)
}
