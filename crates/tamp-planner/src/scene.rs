//! The test-bed scene: the table, the whiteboard (the working surface), the target region
//! cut into strips, both arms' bases and home configurations, and the obstacle generator's
//! parameters, all in one readable TOML file (`assets/scenes/testbed.toml`).
//!
//! [`Scene::from_file`] and [`Scene::from_toml_str`] parse the file with serde and then
//! validate every number: sizes must be finite and positive, poses finite, at least one
//! strip, the region inside the surface's top face, robot roles known (`wiper` or
//! `gripper`), obstacle counts naming defined types. A rejected file names the offending
//! key, e.g. `region.size[1]` or `robot[1].role`.
//!
//! ```
//! use tamp_planner::scene::Scene;
//! let text = r#"
//! [world]
//! gravity = [0.0, 0.0, -9.81]
//! [table]
//! size = [1.2, 0.8, 0.05]
//! center = [0.0, 0.0, -0.025]
//! [surface]
//! size = [0.6, 0.9, 0.01]
//! center = [0.0, 0.0, 0.005]
//! [region]
//! center = [0.0, 0.0]
//! size = [0.30, 0.50]
//! yaw = 0.0
//! strips = 3
//! [[robot]]
//! name = "indy7"
//! role = "wiper"
//! urdf = "robots/indy7/indy7.urdf"
//! tool_link = "wiper_pad"
//! base_xyz = [-0.5, 0.0, 0.0]
//! base_rpy = [0.0, 0.0, 0.0]
//! home = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
//! [obstacles]
//! count = { A = 2, B = 1 }
//! min_gap = 0.01
//! [obstacles.types.A]
//! size = [0.05, 0.05, 0.05]
//! mass = 0.1
//! [obstacles.types.B]
//! size = [0.10, 0.05, 0.05]
//! mass = 0.2
//! "#;
//! let scene = Scene::from_toml_str(text).unwrap();
//! assert!((scene.surface_height() - 0.01).abs() < 1e-12);
//! let strips = scene.strips();
//! assert_eq!(strips.len(), 3);
//! assert!((strips[0].width - 0.1).abs() < 1e-12);
//! assert!((strips[0].length() - 0.5).abs() < 1e-12);
//!
//! let bad = text.replace("size = [0.30, 0.50]", "size = [0.30, -0.50]");
//! let err = Scene::from_toml_str(&bad).unwrap_err();
//! assert!(err.to_string().contains("region.size[1]"), "{err}");
//! ```

use crate::Strip;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tamp_core::Pose;

/// A fixed-size list of numbers that refuses a list of another length (serde's arrays
/// read the first `N` entries and leave the rest unread).
pub(crate) fn exact<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<[f64; N], D::Error> {
    let v = Vec::<f64>::deserialize(d)?;
    let n = v.len();
    v.try_into().map_err(|_| {
        serde::de::Error::invalid_length(n, &format!("a list of {N} numbers").as_str())
    })
}

/// [`exact`] for an optional list.
pub(crate) fn exact_opt<'de, D: serde::Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    let v = Option::<Vec<f64>>::deserialize(d)?;
    v.map(|v| {
        let n = v.len();
        v.try_into().map_err(|_| {
            serde::de::Error::invalid_length(n, &format!("a list of {N} numbers").as_str())
        })
    })
    .transpose()
}

/// Why a scene file was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {message}")]
    Io {
        /// The path that was asked for.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The text is not valid TOML or does not match the schema (missing key, wrong
    /// type); the message names the key and the line.
    #[error("scene does not parse: {0}")]
    Parse(String),
    /// A value is out of its allowed range.
    #[error("scene key `{key}`: {reason}")]
    Invalid {
        /// The offending key, e.g. `region.size[1]`.
        key: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// The narrowest strip a scene may cut its region into (m).
pub const MIN_STRIP_WIDTH: f64 = 0.005;

/// `Result` with [`SceneError`].
pub type SceneResult<T> = std::result::Result<T, SceneError>;

/// Global physical settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Gravity in world axes (m/s^2).
    #[serde(default = "default_gravity")]
    #[serde(deserialize_with = "exact")]
    pub gravity: [f64; 3],
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

impl Default for WorldSpec {
    fn default() -> Self {
        Self {
            gravity: default_gravity(),
        }
    }
}

/// An axis-aligned box: full side lengths and centre, world frame (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Full side lengths along x, y, z.
    #[serde(deserialize_with = "exact")]
    pub size: [f64; 3],
    /// Centre.
    #[serde(deserialize_with = "exact")]
    pub center: [f64; 3],
}

impl BoxSpec {
    /// Half the side lengths.
    pub fn half_extents(&self) -> Vector3<f64> {
        Vector3::from(self.size) / 2.0
    }
    /// The pose of the box centre (no rotation).
    pub fn pose(&self) -> Pose {
        Pose::translation(self.center[0], self.center[1], self.center[2])
    }
    /// Height of the top face.
    pub fn top(&self) -> f64 {
        self.center[2] + self.size[2] / 2.0
    }
    /// Whether the point `(x, y)` lies over the top face, at least `inset` inside its
    /// edges.
    pub fn contains_xy(&self, x: f64, y: f64, inset: f64) -> bool {
        (x - self.center[0]).abs() <= self.size[0] / 2.0 - inset
            && (y - self.center[1]).abs() <= self.size[1] / 2.0 - inset
    }
}

/// The target region on the surface: a rectangle cut into equal straight strips.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Centre (x, y) on the surface.
    #[serde(deserialize_with = "exact")]
    pub center: [f64; 2],
    /// Side lengths: `[across the strips, along the strips]` (m).
    #[serde(deserialize_with = "exact")]
    pub size: [f64; 2],
    /// Rotation about the surface normal (rad); at 0 the strips run along world y.
    #[serde(default)]
    pub yaw: f64,
    /// Number of equal strips (>= 1).
    pub strips: u32,
    /// Height of the swept box above each strip (m; the paper's 5 cm): an obstacle
    /// that reaches into it blocks the strip.
    #[serde(default = "default_swept_height")]
    pub swept_height: f64,
}

fn default_swept_height() -> f64 {
    0.05
}

/// What an arm does in the job.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotRole {
    /// Carries the wiper and wipes the strips.
    Wiper,
    /// Carries the gripper and moves the obstacles.
    Gripper,
}

impl RobotRole {
    fn parse(s: &str) -> Option<Self> {
        match s {
            "wiper" => Some(Self::Wiper),
            "gripper" => Some(Self::Gripper),
            _ => None,
        }
    }
}

/// One arm of the test bed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotSpec {
    /// Name (unique in the scene).
    pub name: String,
    /// Its role.
    pub role: RobotRole,
    /// URDF path, relative to the assets folder.
    pub urdf: PathBuf,
    /// Name of the tool frame (link) the task planner places.
    pub tool_link: String,
    /// Base position in the world (m).
    #[serde(deserialize_with = "exact")]
    pub base_xyz: [f64; 3],
    /// Base orientation, URDF roll-pitch-yaw (`Rz(yaw) Ry(pitch) Rx(roll)`, rad).
    #[serde(deserialize_with = "exact")]
    pub base_rpy: [f64; 3],
    /// Home configuration (the movable joints, in the model's order).
    pub home: Vec<f64>,
    /// Joints held fixed at the given positions (e.g. the Panda's fingers).
    pub locked_joints: BTreeMap<String, f64>,
    /// The wiping tool on its flange (the wiper's role needs it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wiper: Option<WiperTool>,
    /// The gripper on its flange (the gripper's role needs it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gripper: Option<GripperTool>,
}

/// The wiping tool on a wiper arm's flange: a compliant pad behind an F/T sensor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WiperTool {
    /// The pad's link: its collision primitives may touch the surface, so they keep
    /// their size where the other links' safety margins are taken off.
    pub pad_link: String,
    /// The pad's contact face (m): across the strip (the tool's x) and along it (y).
    #[serde(deserialize_with = "exact")]
    pub pad_size: [f64; 2],
    /// Normal stiffness of the pad against the surface (N/m): the simulated sponge's,
    /// and the one the force controller is designed for.
    pub stiffness: f64,
}

/// The gripper on a gripper arm's flange.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperTool {
    /// The links a held object may touch (the hand and its fingers).
    pub touch_links: Vec<String>,
}

impl RobotSpec {
    /// The base pose in the world.
    pub fn base_pose(&self) -> Pose {
        let [x, y, z] = self.base_xyz;
        let [r, p, yw] = self.base_rpy;
        Pose::from_parts(
            Translation3::new(x, y, z),
            UnitQuaternion::from_euler_angles(r, p, yw),
        )
    }
    /// The URDF path resolved against `assets_dir`.
    pub fn urdf_path(&self, assets_dir: &Path) -> PathBuf {
        assets_dir.join(&self.urdf)
    }
}

/// One kind of obstacle box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleType {
    /// Full side lengths (m).
    #[serde(deserialize_with = "exact")]
    pub size: [f64; 3],
    /// Mass (kg).
    pub mass: f64,
}

/// The obstacles: at known poses, and drawn at random (the paper's trials).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleConfig {
    /// How many obstacles of each type to draw at random on the region (around the
    /// placed ones).
    #[serde(default)]
    pub count: BTreeMap<String, u32>,
    /// Obstacles at known poses (`[[obstacles.placed]]`, see [`crate::known`]).
    #[serde(default)]
    pub placed: Vec<crate::known::PlacedObstacle>,
    /// Least gap between two obstacles when generated (m).
    #[serde(default)]
    pub min_gap: f64,
    /// The types by name.
    pub types: BTreeMap<String, ObstacleType>,
}

/// The whole test bed, validated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Global settings.
    pub world: WorldSpec,
    /// The table (top face at z = 0 in the test bed).
    pub table: BoxSpec,
    /// The whiteboard on the table: its top face is the working surface.
    pub surface: BoxSpec,
    /// The target region on the surface.
    pub region: RegionSpec,
    /// The arms.
    pub robots: Vec<RobotSpec>,
    /// The obstacles.
    pub obstacles: ObstacleConfig,
    /// The file it was read from, when read from a file.
    #[serde(skip)]
    pub source: Option<PathBuf>,
}

// The raw file layout, parsed before validation.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    #[serde(default)]
    world: WorldSpec,
    table: BoxSpec,
    surface: BoxSpec,
    region: RegionSpec,
    #[serde(default)]
    robot: Vec<RawRobot>,
    obstacles: ObstacleConfig,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRobot {
    name: String,
    role: String,
    urdf: PathBuf,
    tool_link: String,
    #[serde(deserialize_with = "exact")]
    base_xyz: [f64; 3],
    #[serde(default)]
    #[serde(deserialize_with = "exact")]
    base_rpy: [f64; 3],
    home: Vec<f64>,
    #[serde(default)]
    locked_joints: BTreeMap<String, f64>,
    #[serde(default)]
    wiper: Option<WiperTool>,
    #[serde(default)]
    gripper: Option<GripperTool>,
}

fn invalid(key: impl Into<String>, reason: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        key: key.into(),
        reason: reason.into(),
    }
}

fn finite(key: &str, v: &[f64]) -> SceneResult<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(invalid(format!("{key}[{i}]"), "must be a finite number")),
        None => Ok(()),
    }
}

fn positive(key: &str, v: &[f64]) -> SceneResult<()> {
    finite(key, v)?;
    match v.iter().position(|x| *x <= 0.0) {
        Some(i) => Err(invalid(
            format!("{key}[{i}]"),
            format!("must be positive, got {}", v[i]),
        )),
        None => Ok(()),
    }
}

/// The text of the file at `path`, or the error naming it.
pub(crate) fn read_text(path: &Path) -> SceneResult<String> {
    std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        path: path.to_owned(),
        message: e.to_string(),
    })
}

impl Scene {
    /// Reads and validates a scene file.
    pub fn from_file(path: impl AsRef<Path>) -> SceneResult<Self> {
        let path = path.as_ref();
        let text = read_text(path)?;
        let mut scene = Self::from_toml_str(&text)?;
        scene.source = Some(path.to_owned());
        Ok(scene)
    }

    /// Parses and validates scene text.
    pub fn from_toml_str(text: &str) -> SceneResult<Self> {
        let raw: RawScene = toml::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))?;
        let mut robots = Vec::with_capacity(raw.robot.len());
        for (i, r) in raw.robot.into_iter().enumerate() {
            let role = RobotRole::parse(&r.role).ok_or_else(|| {
                invalid(
                    format!("robot[{i}].role"),
                    format!("unknown role `{}` (expected `wiper` or `gripper`)", r.role),
                )
            })?;
            robots.push(RobotSpec {
                name: r.name,
                role,
                urdf: r.urdf,
                tool_link: r.tool_link,
                base_xyz: r.base_xyz,
                base_rpy: r.base_rpy,
                home: r.home,
                locked_joints: r.locked_joints,
                wiper: r.wiper,
                gripper: r.gripper,
            });
        }
        let scene = Scene {
            world: raw.world,
            table: raw.table,
            surface: raw.surface,
            region: raw.region,
            robots,
            obstacles: raw.obstacles,
            source: None,
        };
        scene.validate()?;
        Ok(scene)
    }

    /// Checks every value; the error names the first offending key.
    pub fn validate(&self) -> SceneResult<()> {
        finite("world.gravity", &self.world.gravity)?;
        for (name, b) in [("table", &self.table), ("surface", &self.surface)] {
            positive(&format!("{name}.size"), &b.size)?;
            finite(&format!("{name}.center"), &b.center)?;
        }
        let r = &self.region;
        finite("region.center", &r.center)?;
        positive("region.size", &r.size)?;
        finite("region.yaw", &[r.yaw]).map_err(|_| invalid("region.yaw", "must be finite"))?;
        positive("region.swept_height", &[r.swept_height])?;
        if r.strips == 0 {
            return Err(invalid("region.strips", "must be at least 1"));
        }
        let width = r.size[0] / f64::from(r.strips);
        if width < MIN_STRIP_WIDTH {
            return Err(invalid(
                "region.strips",
                format!(
                    "{} strips of {width:.2e} m: a strip must be at least {MIN_STRIP_WIDTH} m wide",
                    r.strips
                ),
            ));
        }
        for (k, c) in self.region_corners().iter().enumerate() {
            if !self.surface.contains_xy(c.x, c.y, -1e-9) {
                return Err(invalid(
                    "region",
                    format!(
                        "corner {k} at ({:.3}, {:.3}) lies outside the surface's top face",
                        c.x, c.y
                    ),
                ));
            }
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, rb) in self.robots.iter().enumerate() {
            if rb.name.is_empty() {
                return Err(invalid(format!("robot[{i}].name"), "must not be empty"));
            }
            if !names.insert(rb.name.as_str()) {
                return Err(invalid(
                    format!("robot[{i}].name"),
                    format!("duplicate robot name `{}`", rb.name),
                ));
            }
            if rb.tool_link.is_empty() {
                return Err(invalid(
                    format!("robot[{i}].tool_link"),
                    "must not be empty",
                ));
            }
            finite(&format!("robot[{i}].base_xyz"), &rb.base_xyz)?;
            finite(&format!("robot[{i}].base_rpy"), &rb.base_rpy)?;
            if rb.home.is_empty() {
                return Err(invalid(format!("robot[{i}].home"), "must not be empty"));
            }
            finite(&format!("robot[{i}].home"), &rb.home)?;
            for (j, v) in &rb.locked_joints {
                if !v.is_finite() {
                    return Err(invalid(
                        format!("robot[{i}].locked_joints.{j}"),
                        "must be a finite number",
                    ));
                }
            }
            if let Some(w) = &rb.wiper {
                if w.pad_link.is_empty() {
                    return Err(invalid(
                        format!("robot[{i}].wiper.pad_link"),
                        "must not be empty",
                    ));
                }
                positive(&format!("robot[{i}].wiper.pad_size"), &w.pad_size)?;
                positive(&format!("robot[{i}].wiper.stiffness"), &[w.stiffness])?;
                // the pad's width runs across the strip: a wider strip is never covered
                if width > w.pad_size[0] + 1e-9 {
                    return Err(invalid(
                        "region.strips",
                        format!(
                            "strips {width:.3} m wide are wider than robot[{i}]'s pad ({:.3} m across): a wipe cannot cover them; use more strips",
                            w.pad_size[0]
                        ),
                    ));
                }
            }
            if let Some(g) = &rb.gripper
                && g.touch_links.iter().any(String::is_empty)
            {
                return Err(invalid(
                    format!("robot[{i}].gripper.touch_links"),
                    "must not name an empty link",
                ));
            }
        }
        let o = &self.obstacles;
        if !o.min_gap.is_finite() || o.min_gap < 0.0 {
            return Err(invalid(
                "obstacles.min_gap",
                format!("must be finite and >= 0, got {}", o.min_gap),
            ));
        }
        for (name, t) in &o.types {
            positive(&format!("obstacles.types.{name}.size"), &t.size)?;
            positive(&format!("obstacles.types.{name}.mass"), &[t.mass])
                .map_err(|_| invalid(format!("obstacles.types.{name}.mass"), "must be positive"))?;
        }
        for name in o.count.keys() {
            if !o.types.contains_key(name) {
                return Err(invalid(
                    format!("obstacles.count.{name}"),
                    format!("no obstacle type `{name}` under [obstacles.types]"),
                ));
            }
        }
        crate::known::validate(self)
    }

    /// Height of the working surface (top face of `surface`).
    pub fn surface_height(&self) -> f64 {
        self.surface.top()
    }

    /// Unit vectors of the region on the surface: `(across, along)` the strips.
    pub fn region_axes(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (s, c) = self.region.yaw.sin_cos();
        (Vector3::new(c, s, 0.0), Vector3::new(-s, c, 0.0))
    }

    /// The region's four corners on the surface, counter-clockwise from
    /// (-across, -along).
    pub fn region_corners(&self) -> [Point3<f64>; 4] {
        let (u, v) = self.region_axes();
        let c = Point3::new(
            self.region.center[0],
            self.region.center[1],
            self.surface_height(),
        );
        let h = Vector2::from(self.region.size) / 2.0;
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(a, b)| c + u * (a * h.x) + v * (b * h.y))
    }

    /// The strips, in order across the region; each runs along the region from its
    /// `-along` edge to its `+along` edge, on the surface.
    pub fn strips(&self) -> Vec<Strip> {
        let (u, v) = self.region_axes();
        let n = self.region.strips.max(1);
        let width = self.region.size[0] / f64::from(n);
        let half_len = self.region.size[1] / 2.0;
        let c = Point3::new(
            self.region.center[0],
            self.region.center[1],
            self.surface_height(),
        );
        (0..n)
            .map(|k| {
                let off = -self.region.size[0] / 2.0 + (f64::from(k) + 0.5) * width;
                let mid = c + u * off;
                Strip {
                    start: mid - v * half_len,
                    end: mid + v * half_len,
                    width,
                }
            })
            .collect()
    }

    /// The robot with the given role (the first, if several).
    pub fn robot_with_role(&self, role: RobotRole) -> Option<&RobotSpec> {
        self.robots.iter().find(|r| r.role == role)
    }

    /// The robot called `name`.
    pub fn robot(&self, name: &str) -> Option<&RobotSpec> {
        self.robots.iter().find(|r| r.name == name)
    }

    /// The assets folder the URDF paths are relative to: the parent of the folder
    /// holding the scene file (`assets/scenes/testbed.toml` -> `assets/`).
    pub fn assets_dir(&self) -> Option<PathBuf> {
        self.source
            .as_ref()
            .and_then(|p| p.parent())
            .and_then(|p| p.parent())
            .map(Path::to_path_buf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TESTBED: &str = r#"
[world]
gravity = [0.0, 0.0, -9.81]
[table]
size = [1.6, 1.0, 0.05]
center = [0.0, 0.0, -0.025]
[surface]
size = [0.6, 0.9, 0.01]
center = [0.0, 0.0, 0.005]
[region]
center = [0.0, 0.0]
size = [0.30, 0.50]
yaw = 0.0
strips = 3
[[robot]]
name = "indy7"
role = "wiper"
urdf = "robots/indy7/indy7.urdf"
tool_link = "wiper_pad"
base_xyz = [-0.6, 0.0, 0.0]
base_rpy = [0.0, 0.0, 0.0]
home = [0.0, 0.0, -1.57, 0.0, -1.57, 0.0]
[[robot]]
name = "panda"
role = "gripper"
urdf = "robots/panda/panda.urdf"
tool_link = "panda_hand_tcp"
base_xyz = [0.6, 0.0, 0.0]
base_rpy = [0.0, 0.0, 3.141592653589793]
home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
locked_joints = { panda_finger_joint1 = 0.04, panda_finger_joint2 = 0.04 }
[obstacles]
count = { A = 2, B = 1 }
min_gap = 0.01
[obstacles.types.A]
size = [0.05, 0.05, 0.05]
mass = 0.1
[obstacles.types.B]
size = [0.10, 0.05, 0.05]
mass = 0.2
"#;

    fn err_key(text: &str) -> String {
        match Scene::from_toml_str(text) {
            Err(SceneError::Invalid { key, .. }) => key,
            other => panic!("expected an invalid-key error, got {other:?}"),
        }
    }

    #[test]
    fn testbed_parses_with_its_helpers() {
        let s = Scene::from_toml_str(TESTBED).expect("testbed parses");
        assert_eq!(s.robots.len(), 2);
        assert_eq!(s.robots[1].locked_joints.len(), 2);
        assert_eq!(
            s.robot_with_role(RobotRole::Gripper).expect("gripper").name,
            "panda"
        );
        assert!((s.surface_height() - 0.01).abs() < 1e-12);
        let corners = s.region_corners();
        assert!((corners[0] - Point3::new(-0.15, -0.25, 0.01)).norm() < 1e-12);
        assert!((corners[2] - Point3::new(0.15, 0.25, 0.01)).norm() < 1e-12);
        let strips = s.strips();
        assert_eq!(strips.len(), 3);
        // strips tile the region across, each runs its full length along
        let total: f64 = strips.iter().map(|s| s.width).sum();
        assert!((total - 0.30).abs() < 1e-12);
        assert!((strips[0].start - Point3::new(-0.10, -0.25, 0.01)).norm() < 1e-12);
        assert!((strips[2].end - Point3::new(0.10, 0.25, 0.01)).norm() < 1e-12);
        assert!((strips[1].yaw() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let base = s.robots[1].base_pose();
        let x = base.rotation * Vector3::x();
        assert!((x + Vector3::x()).norm() < 1e-12, "yaw pi turns x to -x");
    }

    #[test]
    fn yawed_region_strips_follow_the_yaw() {
        let t = TESTBED.replace("yaw = 0.0", "yaw = 1.5707963267948966");
        let s = Scene::from_toml_str(&t).expect("parses");
        let st = s.strips();
        assert!((st[0].direction() + Vector3::x()).norm() < 1e-9);
        assert!((st[0].start.y - (-0.10)).abs() < 1e-9);
    }

    #[test]
    fn bad_values_name_their_key() {
        assert_eq!(
            err_key(&TESTBED.replace("size = [0.30, 0.50]", "size = [0.30, 0.0]")),
            "region.size[1]"
        );
        assert_eq!(
            err_key(&TESTBED.replace("strips = 3", "strips = 0")),
            "region.strips"
        );
        assert_eq!(
            err_key(&TESTBED.replace("size = [0.30, 0.50]", "size = [0.30, 1.50]")),
            "region"
        );
        assert_eq!(
            err_key(&TESTBED.replace("role = \"wiper\"", "role = \"painter\"")),
            "robot[0].role"
        );
        assert_eq!(
            err_key(&TESTBED.replace("size = [0.6, 0.9, 0.01]", "size = [0.6, -0.9, 0.01]")),
            "surface.size[1]"
        );
        assert_eq!(
            err_key(&TESTBED.replace("base_xyz = [0.6, 0.0, 0.0]", "base_xyz = [0.6, nan, 0.0]")),
            "robot[1].base_xyz[1]"
        );
        assert_eq!(
            err_key(&TESTBED.replace("count = { A = 2, B = 1 }", "count = { A = 2, C = 1 }")),
            "obstacles.count.C"
        );
        assert_eq!(
            err_key(&TESTBED.replace("mass = 0.2", "mass = -0.2")),
            "obstacles.types.B.mass"
        );
        assert_eq!(
            err_key(&TESTBED.replace("name = \"panda\"", "name = \"indy7\"")),
            "robot[1].name"
        );
        assert_eq!(
            err_key(&TESTBED.replace("min_gap = 0.01", "min_gap = -0.01")),
            "obstacles.min_gap"
        );
    }

    #[test]
    fn schema_errors_name_the_key() {
        let t = TESTBED.replace("strips = 3", "strips = 3\ncolour = \"red\"");
        match Scene::from_toml_str(&t) {
            Err(SceneError::Parse(m)) => assert!(m.contains("colour"), "{m}"),
            other => panic!("{other:?}"),
        }
        let t = TESTBED.replace("tool_link = \"wiper_pad\"\n", "");
        match Scene::from_toml_str(&t) {
            Err(SceneError::Parse(m)) => assert!(m.contains("tool_link"), "{m}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn lists_of_the_wrong_length_are_refused_naming_the_key() {
        for (from, to, key) in [
            (
                "size = [1.6, 1.0, 0.05]",
                "size = [1.6, 1.0, 0.05, 99.0]",
                "size",
            ),
            ("size = [0.30, 0.50]", "size = [0.30]", "size"),
            (
                "gravity = [0.0, 0.0, -9.81]",
                "gravity = [0.0, 0.0, -9.81, 1.0]",
                "gravity",
            ),
        ] {
            assert!(TESTBED.contains(from), "{from}");
            match Scene::from_toml_str(&TESTBED.replacen(from, to, 1)) {
                Err(SceneError::Parse(m)) => {
                    assert!(m.contains(key) && m.contains("numbers"), "{to}: {m}")
                }
                other => panic!("{to}: {other:?}"),
            }
        }
    }

    #[test]
    fn strips_wider_than_the_pad_or_absurdly_many_are_refused() {
        let pad = "tool_link = \"wiper_pad\"\n";
        let with_pad = TESTBED.replacen(
            pad,
            &format!("{pad}wiper = {{ pad_link = \"wiper_sponge\", pad_size = [0.14, 0.05], stiffness = 5000.0 }}\n"),
            1,
        );
        Scene::from_toml_str(&with_pad).expect("3 strips of 10 cm under a 14 cm pad");
        match Scene::from_toml_str(&with_pad.replace("strips = 3", "strips = 2")) {
            Err(SceneError::Invalid { key, reason }) => {
                assert_eq!(key, "region.strips");
                assert!(
                    reason.contains("wider than") && reason.contains("0.150"),
                    "{reason}"
                );
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            err_key(&TESTBED.replace("strips = 3", "strips = 1000000")),
            "region.strips"
        );
    }

    #[test]
    fn missing_file_is_an_io_error() {
        assert!(matches!(
            Scene::from_file("/nonexistent/scene.toml"),
            Err(SceneError::Io { .. })
        ));
    }
}
