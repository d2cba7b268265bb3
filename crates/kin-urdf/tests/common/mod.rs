//! Helpers shared by the integration tests.
#![allow(dead_code)]

use kin_urdf::RobotModel;
use rand::RngExt;
use std::path::PathBuf;
use tamp_core::Kinematics;

/// The test fixtures folder of this crate.
pub fn fixtures() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// The 6-dof reference arm (always present).
pub fn wiper_arm() -> RobotModel {
    RobotModel::from_urdf_file(fixtures().join("wiper_arm6.urdf")).expect("wiper_arm6 loads")
}

/// The crate's copy of the project's URDF of `robot` ("panda" or "indy7"), with its
/// sidecar files: `tests/fixtures/robots/{robot}/` (copied from `assets/robots/` so
/// that the packaged crate tests on its own).
pub fn asset_urdf(robot: &str) -> PathBuf {
    let p = fixtures().join(format!("robots/{robot}/{robot}.urdf"));
    assert!(p.is_file(), "fixture {} is missing", p.display());
    p
}

/// Loads a fixture robot.
pub fn asset_model(robot: &str) -> RobotModel {
    RobotModel::from_urdf_file(asset_urdf(robot)).expect("fixture URDF loads")
}

/// A uniformly random configuration within the limits.
pub fn random_q<K: Kinematics + ?Sized>(model: &K, rng: &mut impl rand::Rng) -> Vec<f64> {
    model
        .joint_limits()
        .iter()
        .map(|l| {
            let (lo, hi) = (l.lower.max(-3.2), l.upper.min(3.2));
            if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            }
        })
        .collect()
}

/// A random vector with entries in [-1, 1].
pub fn random_vec(n: usize, rng: &mut impl rand::Rng) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}
pub mod mesh;
