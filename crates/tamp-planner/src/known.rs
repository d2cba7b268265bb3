//! Obstacles at known poses: the scene's `[[obstacles.placed]]` entries and a
//! detections file (JSON) as a perception module hands them over.
//!
//! An entry names the obstacle, its box (a type of `[obstacles.types]`, or `size` and
//! `mass`) and its pose on the surface: `xy` (world x, y of the box's centre) and either
//! `yaw` (resting flat) or `rpy` (roll and pitch multiples of 90 deg: lying on a side
//! face). A box on its side is the same box as a flat one with its sides permuted, and
//! is kept that way ([`PlacedObstacle::spec`]). A detection may also give the centre's
//! height `z` (checked against the surface, within [`REST_TOLERANCE`]) and a 6 x 6 pose
//! covariance (x, y, z, roll, pitch, yaw).
//!
//! Checked like the rest of the scene: names unique, the type known, sizes and masses
//! positive, the footprint on the surface's top face, no two footprints overlapping.
//!
//! ```
//! use tamp_planner::known::Detections;
//! let json = r#"{ "obstacles": [
//!   { "name": "cup", "size": [0.06, 0.06, 0.1], "mass": 0.2, "xy": [0.05, -0.1], "yaw": 0.0 },
//!   { "name": "brick", "type": "B", "xy": [-0.05, 0.1], "rpy": [1.5707963267948966, 0.0, 0.3] }
//! ] }"#;
//! let d = Detections::from_json_str(json).unwrap();
//! assert_eq!(d.obstacles.len(), 2);
//! ```

use crate::from_scene::{footprint, separated};
use crate::scene::{Scene, SceneError, SceneResult, exact, exact_opt};
use crate::spec::ObstacleSpec;
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::path::Path;
use tamp_core::Pose;

/// How far a detection's `z` may be from the height at which the box rests on the
/// surface (m).
pub const REST_TOLERANCE: f64 = 0.01;

/// One obstacle at a known pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlacedObstacle {
    /// Its name (unique in the job).
    pub name: String,
    /// A type of the scene's `[obstacles.types]`; or give `size` and `mass`.
    #[serde(default, rename = "type", skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// Full side lengths (m), when no type is named.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[serde(deserialize_with = "exact_opt")]
    pub size: Option<[f64; 3]>,
    /// Mass (kg), when no type is named.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// World x, y of the box's centre.
    #[serde(deserialize_with = "exact")]
    pub xy: [f64; 2],
    /// Rotation about the surface normal (rad), for a box resting flat.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub yaw: Option<f64>,
    /// Roll, pitch, yaw (rad, applied x then y then z): roll and pitch multiples of
    /// 90 deg, for a box lying on a side face.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[serde(deserialize_with = "exact_opt")]
    pub rpy: Option<[f64; 3]>,
    /// World z of the centre as perceived (checked: the box rests on the surface).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z: Option<f64>,
    /// Pose covariance (x, y, z, roll, pitch, yaw; m and rad), row by row.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<Vec<Vec<f64>>>,
}

/// A detections file: every obstacle on the surface as perception saw it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Detections {
    /// The obstacles.
    pub obstacles: Vec<PlacedObstacle>,
}

impl Detections {
    /// Reads a detections file.
    pub fn from_file(path: impl AsRef<Path>) -> SceneResult<Self> {
        let path = path.as_ref();
        let text = crate::scene::read_text(path)?;
        Self::from_json_str(&text).map_err(|e| match e {
            SceneError::Parse(m) => SceneError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Parses detections (JSON); the values are checked against a scene by
    /// [`Scene::with_detections`].
    pub fn from_json_str(text: &str) -> SceneResult<Self> {
        serde_json::from_str(text).map_err(|e| SceneError::Parse(e.to_string()))
    }
}

/// The largest standard deviation of a position in the plane among `placed` (m; 0 when
/// none gives a covariance).
fn max_xy_sigma(placed: &[PlacedObstacle]) -> f64 {
    placed
        .iter()
        .filter_map(|o| o.covariance.as_ref())
        .filter(|c| c.len() >= 2 && c[0].len() >= 2 && c[1].len() >= 2)
        .map(|c| c[0][0].max(c[1][1]).max(0.0).sqrt())
        .fold(0.0, f64::max)
}

impl Scene {
    /// This scene with its obstacles replaced by `detections` (perception sees every
    /// obstacle there is: nothing is drawn at random), checked.
    pub fn with_detections(&self, detections: Detections) -> SceneResult<Scene> {
        let mut s = self.clone();
        s.obstacles.count.clear();
        s.obstacles.placed = detections.obstacles;
        s.validate()?;
        Ok(s)
    }

    /// The largest standard deviation of a placed obstacle's position in the plane, from
    /// the covariances given (m; 0 when none is): what a planning margin should cover.
    pub fn placed_xy_sigma(&self) -> f64 {
        max_xy_sigma(&self.obstacles.placed)
    }

    /// The obstacles at known poses, resting on the surface.
    pub fn placed_obstacles(&self) -> SceneResult<Vec<ObstacleSpec>> {
        self.obstacles
            .placed
            .iter()
            .enumerate()
            .map(|(i, p)| p.spec(self, &format!("obstacles.placed[{i}]")))
            .collect()
    }
}

fn invalid(key: String, reason: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        key,
        reason: reason.into(),
    }
}

/// The signed permutation nearest `r`, when `r` is one within 1e-6.
fn face_rotation(r: &Rotation3<f64>) -> Option<Matrix3<f64>> {
    let m = r.matrix().map(f64::round);
    ((m - r.matrix()).abs().max() < 1e-6).then_some(m)
}

impl PlacedObstacle {
    /// The obstacle as the planner takes it: a box resting on the scene's surface (one
    /// lying on its side becomes the same box flat, its sides permuted). `key` names
    /// the entry in errors.
    pub fn spec(&self, scene: &Scene, key: &str) -> SceneResult<ObstacleSpec> {
        if self.name.is_empty() {
            return Err(invalid(format!("{key}.name"), "must not be empty"));
        }
        let (size, mass) = match (&self.kind, self.size, self.mass) {
            (Some(t), None, None) => {
                let ty = scene.obstacles.types.get(t).ok_or_else(|| {
                    invalid(
                        format!("{key}.type"),
                        format!("no obstacle type `{t}` under [obstacles.types]"),
                    )
                })?;
                (ty.size, ty.mass)
            }
            (None, Some(s), Some(m)) => (s, m),
            _ => {
                return Err(invalid(
                    key.to_owned(),
                    "give either `type` or both `size` and `mass`",
                ));
            }
        };
        let positive =
            |k: &str, v: &[f64]| match v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                Some(i) => Err(invalid(
                    format!("{key}.{k}[{i}]"),
                    format!("must be finite and positive, got {}", v[i]),
                )),
                None => Ok(()),
            };
        positive("size", &size)?;
        positive("mass", &[mass])?;
        let finite = |k: &str, v: &[f64]| match v.iter().position(|x| !x.is_finite()) {
            Some(i) => Err(invalid(
                format!("{key}.{k}[{i}]"),
                "must be a finite number",
            )),
            None => Ok(()),
        };
        finite("xy", &self.xy)?;
        let (yaw, tilt) = match (self.yaw, self.rpy) {
            (Some(y), None) => {
                finite("yaw", &[y])?;
                (y, Matrix3::identity())
            }
            (None, Some([r, p, y])) => {
                finite("rpy", &[r, p, y])?;
                let tilt = Rotation3::from_euler_angles(r, p, 0.0);
                let m = face_rotation(&tilt).ok_or_else(|| {
                    invalid(
                        format!("{key}.rpy"),
                        "roll and pitch must be multiples of 90 deg (the box rests on a face)",
                    )
                })?;
                (y, m)
            }
            (None, None) => (0.0, Matrix3::identity()),
            (Some(_), Some(_)) => {
                return Err(invalid(key.to_owned(), "give `yaw` or `rpy`, not both"));
            }
        };
        // the box's extents along the axes of its yaw frame
        let s = Vector3::from(size);
        let size = tilt.abs() * s;
        let top = scene.surface_height();
        let z = top + size.z / 2.0;
        if let Some(zp) = self.z {
            finite("z", &[zp])?;
            if (zp - z).abs() > REST_TOLERANCE {
                return Err(invalid(
                    format!("{key}.z"),
                    format!(
                        "{zp:.4} m does not rest on the surface: a box {:.3} m high rests at {z:.4} m",
                        size.z
                    ),
                ));
            }
        }
        if let Some(c) = &self.covariance {
            let ok = c.len() == 6
                && c.iter()
                    .all(|r| r.len() == 6 && r.iter().all(|x| x.is_finite()))
                && (0..6).all(|i| c[i][i] >= 0.0);
            if !ok {
                return Err(invalid(
                    format!("{key}.covariance"),
                    "must be 6 rows of 6 finite numbers with a non-negative diagonal",
                ));
            }
        }
        Ok(ObstacleSpec {
            name: self.name.clone(),
            size,
            mass,
            initial: Pose::from_parts(
                Translation3::new(self.xy[0], self.xy[1], z),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            ),
        })
    }
}

/// The footprint of a resting obstacle.
pub(crate) fn footprint_of(o: &ObstacleSpec) -> [Vector2<f64>; 4] {
    let t = o.initial.translation.vector;
    let x = o.initial.rotation * Vector3::x();
    footprint(Vector2::new(t.x, t.y), &o.size, x.y.atan2(x.x))
}

/// Checks the scene's placed obstacles: each one valid, wholly on the surface's top
/// face, no name twice, no two overlapping.
pub(crate) fn validate(scene: &Scene) -> SceneResult<()> {
    let specs = scene.placed_obstacles()?;
    let s = &scene.surface;
    for (i, o) in specs.iter().enumerate() {
        let key = format!("obstacles.placed[{i}]");
        if let Some(j) = specs[..i].iter().position(|p| p.name == o.name) {
            return Err(invalid(
                format!("{key}.name"),
                format!("`{}` is also obstacles.placed[{j}]'s name", o.name),
            ));
        }
        if let Some(c) = footprint_of(o)
            .iter()
            .find(|c| !s.contains_xy(c.x, c.y, -1e-9))
        {
            return Err(invalid(
                key,
                format!(
                    "`{}` reaches off the surface's top face (a corner at ({:.3}, {:.3}))",
                    o.name, c.x, c.y
                ),
            ));
        }
        let fp = footprint_of(o);
        if let Some(j) = specs[..i]
            .iter()
            .position(|p| !separated(&footprint_of(p), &fp, 0.0))
        {
            return Err(invalid(
                key,
                format!("`{}` overlaps `{}`", o.name, specs[j].name),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene::from_toml_str(include_str!("../../../assets/scenes/testbed.toml"))
            .expect("the bundled test bed parses")
    }

    fn placed(name: &str, xy: [f64; 2]) -> PlacedObstacle {
        PlacedObstacle {
            name: name.into(),
            kind: Some("A".into()),
            size: None,
            mass: None,
            xy,
            yaw: Some(0.0),
            rpy: None,
            z: None,
            covariance: None,
        }
    }

    fn key_of(r: SceneResult<Scene>) -> String {
        match r {
            Err(SceneError::Invalid { key, reason }) => format!("{key}: {reason}"),
            other => panic!("expected an invalid entry, got {other:?}"),
        }
    }

    #[test]
    fn a_box_on_its_side_is_the_same_box_flat() {
        let s = scene();
        let mut p = placed("B", [0.0, 0.0]);
        p.kind = Some("B".into()); // 0.10 x 0.05 x 0.05
        p.yaw = None;
        p.rpy = Some([0.0, std::f64::consts::FRAC_PI_2, 0.4]);
        let o = p.spec(&s, "x").expect("a box on a face");
        // pitched 90 deg: its 10 cm side stands up
        assert!(
            (o.size - Vector3::new(0.05, 0.05, 0.10)).norm() < 1e-12,
            "{}",
            o.size
        );
        assert!((o.initial.translation.z - (s.surface_height() + 0.05)).abs() < 1e-12);
        assert!((o.initial.rotation.euler_angles().2 - 0.4).abs() < 1e-12);
        p.rpy = Some([0.3, 0.0, 0.0]);
        let e = p.spec(&s, "x").unwrap_err();
        assert!(e.to_string().contains("90 deg"), "{e}");
    }

    #[test]
    fn detections_replace_the_scenes_obstacles_and_are_checked() {
        let s = scene();
        let d = Detections {
            obstacles: vec![placed("A1", [0.0, 0.0]), placed("A2", [0.1, 0.0])],
        };
        let k = s.with_detections(d.clone()).expect("valid");
        assert!(k.obstacles.count.is_empty());
        assert_eq!(k.placed_xy_sigma(), 0.0);
        let mut c = d.clone();
        let mut cov = vec![vec![0.0; 6]; 6];
        (cov[0][0], cov[1][1]) = (4e-6, 9e-6);
        c.obstacles[1].covariance = Some(cov);
        let sigma = s.with_detections(c).expect("valid").placed_xy_sigma();
        assert!((sigma - 3e-3).abs() < 1e-12, "{sigma}");
        let specs = k.placed_obstacles().expect("specs");
        assert_eq!(specs.len(), 2);
        assert!((specs[1].initial.translation.x - 0.1).abs() < 1e-12);
        // overlapping, off the surface, unknown type, duplicate name, floating
        let mut bad = d.clone();
        bad.obstacles[1].xy = [0.03, 0.0];
        assert!(key_of(s.with_detections(bad)).contains("`A2` overlaps `A1`"));
        let mut bad = d.clone();
        bad.obstacles[1].xy = [0.29, 0.0];
        assert!(key_of(s.with_detections(bad)).contains("off the surface"));
        let mut bad = d.clone();
        bad.obstacles[0].kind = Some("Q".into());
        assert!(key_of(s.with_detections(bad)).starts_with("obstacles.placed[0].type"));
        let mut bad = d.clone();
        bad.obstacles[1].name = "A1".into();
        assert!(key_of(s.with_detections(bad)).starts_with("obstacles.placed[1].name"));
        let mut bad = d.clone();
        bad.obstacles[0].z = Some(0.2);
        assert!(key_of(s.with_detections(bad)).starts_with("obstacles.placed[0].z"));
        let mut bad = d;
        bad.obstacles[0].covariance = Some(vec![vec![0.0; 6]; 5]);
        assert!(key_of(s.with_detections(bad)).contains("covariance"));
    }

    #[test]
    fn placed_entries_in_the_scene_file_are_read_and_checked() {
        let text = include_str!("../../../assets/scenes/testbed.toml");
        let with = text.replace(
            "[obstacles.types.A]",
            "[[obstacles.placed]]\nname = \"cup\"\nsize = [0.06, 0.06, 0.10]\nmass = 0.3\nxy = [0.05, 0.1]\nyaw = 0.2\n\n[obstacles.types.A]",
        );
        let s = Scene::from_toml_str(&with).expect("parses");
        let p = s.placed_obstacles().expect("specs");
        assert_eq!(p[0].name, "cup");
        assert!((p[0].mass - 0.3).abs() < 1e-12);
        let both = with.replace("mass = 0.3\n", "mass = 0.3\ntype = \"A\"\n");
        let e = Scene::from_toml_str(&both).unwrap_err();
        assert!(e.to_string().contains("either `type`"), "{e}");
        let json = r#"{"obstacles": [{"name": "a", "type": "A", "xy": [0, 0], "colour": 1}]}"#;
        assert!(matches!(
            Detections::from_json_str(json),
            Err(SceneError::Parse(m)) if m.contains("colour")
        ));
    }
}
