//! Files kept beside a URDF for what the format has no field for.
//!
//! `allowed_collisions.toml`: the link pairs never checked for collision.
//! ```toml
//! robot = "panda"
//!
//! [[pair]]
//! a = "panda_link0"
//! b = "panda_link1"
//! reason = "adjacent"   # adjacent | always | never | default
//! ```
//!
//! `extras.toml`: rotor armature (kg m^2 reflected), acceleration limits and the home
//! configuration, each table keyed by joint name.
//! ```toml
//! [armature]
//! panda_joint1 = 0.2
//! [acceleration]
//! panda_joint1 = 15.0
//! [home]
//! panda_joint1 = 0.0
//! ```

use crate::{Error, LoadOptions, LoadReport, Result, RobotModel};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tamp_core::{AllowedCollisions, Kinematics, RobotGeometry};

/// Why a pair of links is never checked (the categories of MoveIt's setup assistant).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Reason {
    /// The links are connected by a joint.
    Adjacent,
    /// The links are in contact in every configuration.
    Always,
    /// The links can never touch.
    Never,
    /// The links touch in the default (home) configuration.
    Default,
}

/// One `[[pair]]` entry of `allowed_collisions.toml`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AllowedPair {
    /// One link.
    pub a: String,
    /// The other link.
    pub b: String,
    /// Why the pair is not checked.
    pub reason: Reason,
}

#[derive(Debug, Serialize, Deserialize)]
struct AllowedFile {
    robot: String,
    #[serde(default)]
    pair: Vec<AllowedPair>,
}

fn sidecar_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Sidecar {
        path: path.to_owned(),
        message: message.into(),
    }
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

/// Reads `allowed_collisions.toml` with each pair's reason, and the robot name.
pub fn read_allowed_pairs(path: impl AsRef<Path>) -> Result<(String, Vec<AllowedPair>)> {
    let path = path.as_ref();
    let f: AllowedFile =
        toml::from_str(&read_text(path)?).map_err(|e| sidecar_err(path, e.to_string()))?;
    Ok((f.robot, f.pair))
}

/// Reads `allowed_collisions.toml` into the set of allowed pairs.
pub fn read_allowed_collisions(path: impl AsRef<Path>) -> Result<AllowedCollisions> {
    let (_, pairs) = read_allowed_pairs(path)?;
    let mut acm = AllowedCollisions::default();
    for p in &pairs {
        acm.allow(&p.a, &p.b);
    }
    Ok(acm)
}

/// Writes `allowed_collisions.toml` for `robot_name`: every pair of `allowed`, each with
/// the reason `reasons(a, b)` gives.
pub fn write_allowed_collisions(
    path: impl AsRef<Path>,
    robot_name: &str,
    allowed: &AllowedCollisions,
    reasons: impl Fn(&str, &str) -> Reason,
) -> Result<()> {
    let path = path.as_ref();
    let file = AllowedFile {
        robot: robot_name.to_owned(),
        pair: allowed
            .pairs()
            .map(|(a, b)| AllowedPair {
                a: a.to_owned(),
                b: b.to_owned(),
                reason: reasons(a, b),
            })
            .collect(),
    };
    let text = toml::to_string(&file).map_err(|e| sidecar_err(path, e.to_string()))?;
    let header =
        "# Link pairs never checked for collision (reason: adjacent | always | never | default).\n";
    std::fs::write(path, format!("{header}{text}")).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })
}

/// The contents of `extras.toml`: per-joint values the URDF format cannot hold. An
/// unknown table (a misspelt `[armatures]`) is an error, not silently ignored.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extras {
    /// The robot the file is for (informative).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// Rotor armature (reflected rotor inertia, kg m^2 or kg), by joint name.
    #[serde(default)]
    pub armature: BTreeMap<String, f64>,
    /// Acceleration limits (rad/s^2 or m/s^2), by joint name.
    #[serde(default)]
    pub acceleration: BTreeMap<String, f64>,
    /// Home configuration, by joint name.
    #[serde(default)]
    pub home: BTreeMap<String, f64>,
}

impl Extras {
    /// Checks that every number is finite, armature non-negative, accelerations positive.
    fn validate(&self, path: &Path) -> Result<()> {
        for (table, map) in [
            ("armature", &self.armature),
            ("acceleration", &self.acceleration),
            ("home", &self.home),
        ] {
            for (k, &v) in map {
                let ok = v.is_finite()
                    && match table {
                        "armature" => v >= 0.0,
                        "acceleration" => v > 0.0,
                        _ => true,
                    };
                if !ok {
                    return Err(sidecar_err(
                        path,
                        format!("[{table}] {k} = {v} is not allowed"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The armature vector in `model`'s joint order (0 for joints not listed; names the
    /// model does not have are ignored, so a reduced model can use the same file).
    pub fn armature_for<K: Kinematics + ?Sized>(&self, model: &K) -> Vec<f64> {
        model
            .joint_names()
            .iter()
            .map(|n| self.armature.get(n).copied().unwrap_or(0.0))
            .collect()
    }

    /// The home configuration in `model`'s joint order: listed values, 0 clamped into
    /// the limits for joints not listed. Names the model does not have are ignored.
    pub fn home_for<K: Kinematics + ?Sized>(&self, model: &K) -> Vec<f64> {
        model
            .joint_names()
            .iter()
            .zip(model.joint_limits())
            .map(|(n, l)| {
                self.home
                    .get(n)
                    .copied()
                    .unwrap_or_else(|| 0.0f64.max(l.lower).min(l.upper))
            })
            .collect()
    }

    /// Names in any table that are not joints of `model`.
    pub fn unknown_joints<K: Kinematics + ?Sized>(&self, model: &K) -> Vec<String> {
        let names = model.joint_names();
        self.armature
            .keys()
            .chain(self.acceleration.keys())
            .chain(self.home.keys())
            .filter(|k| !names.contains(k))
            .cloned()
            .collect()
    }
}

/// Reads `extras.toml`.
pub fn read_extras(path: impl AsRef<Path>) -> Result<Extras> {
    let path = path.as_ref();
    let e: Extras =
        toml::from_str(&read_text(path)?).map_err(|e| sidecar_err(path, e.to_string()))?;
    e.validate(path)?;
    Ok(e)
}

/// A robot with everything kept beside its URDF.
#[derive(Debug, Clone)]
pub struct LoadedRobot {
    /// The model, with the armature and acceleration limits of `extras.toml` applied.
    pub model: RobotModel,
    /// Collision shapes with the allowed pairs of `allowed_collisions.toml`.
    pub geometry: RobotGeometry,
    /// What the loader approximated or skipped (meshes).
    pub report: LoadReport,
    /// The allowed pairs with their reasons (empty without the file).
    pub allowed_pairs: Vec<AllowedPair>,
    /// The contents of `extras.toml` (empty without the file).
    pub extras: Extras,
    /// The home configuration in the model's joint order (see [`Extras::home_for`]).
    pub home: Vec<f64>,
    /// The URDF file.
    pub urdf_path: PathBuf,
}

impl RobotModel {
    /// Loads a URDF and, when present in the same folder, `allowed_collisions.toml` and
    /// `extras.toml` (unknown link or joint names in them are errors).
    pub fn load(urdf_path: impl AsRef<Path>) -> Result<LoadedRobot> {
        Self::load_with(urdf_path, &LoadOptions::default())
    }

    /// [`RobotModel::load`] with explicit loader options (package path, mesh mode).
    pub fn load_with(urdf_path: impl AsRef<Path>, opts: &LoadOptions) -> Result<LoadedRobot> {
        let urdf_path = urdf_path.as_ref();
        let (mut model, report) = RobotModel::from_urdf_file_with(urdf_path, opts)?;
        let dir = urdf_path.parent().unwrap_or(Path::new("."));
        let extras_path = dir.join("extras.toml");
        let extras = if extras_path.is_file() {
            read_extras(&extras_path)?
        } else {
            Extras::default()
        };
        if let Some(name) = extras.unknown_joints(&model).into_iter().next() {
            return Err(sidecar_err(&extras_path, format!("unknown joint `{name}`")));
        }
        model = model.with_armature(&extras.armature_for(&model))?;
        let acc: Vec<(&str, f64)> = extras
            .acceleration
            .iter()
            .map(|(k, v)| (k.as_str(), *v))
            .collect();
        model = model.with_acceleration_limits(&acc)?;
        let home = extras.home_for(&model);
        for (i, (&h, l)) in home.iter().zip(model.joint_limits()).enumerate() {
            if !l.contains(h) {
                return Err(Error::OutOfRange {
                    what: format!("home of `{}`", model.joint_names()[i]),
                    value: h,
                    min: l.lower,
                    max: l.upper,
                });
            }
        }
        let mut geometry = model.geometry();
        let acm_path = dir.join("allowed_collisions.toml");
        let mut allowed_pairs = Vec::new();
        if acm_path.is_file() {
            let (_, pairs) = read_allowed_pairs(&acm_path)?;
            for p in &pairs {
                for l in [&p.a, &p.b] {
                    if model.link_index(l).is_none() {
                        return Err(sidecar_err(&acm_path, format!("unknown link `{l}`")));
                    }
                }
                geometry.allowed.allow(&p.a, &p.b);
            }
            allowed_pairs = pairs;
        }
        Ok(LoadedRobot {
            model,
            geometry,
            report,
            allowed_pairs,
            extras,
            home,
            urdf_path: urdf_path.to_owned(),
        })
    }
}
