//! Building a [`TaskSpec`] from a test-bed [`Scene`], with obstacles placed at random on
//! the target region (the paper's trials).

use crate::scene::{RobotRole, Scene};
use crate::spec::{ArmSpec, ObstacleSpec, SurfaceSpec, TaskSpec};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector2, Vector3};
use rand::Rng;
use tamp_core::Pose;
use tamp_core::planning::uniform01;

/// Why a task could not be built from a scene.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneTaskError {
    /// The scene has no robot with this role.
    #[error("the scene has no robot with role `{0}`")]
    MissingRole(&'static str),
    /// The obstacle counts name a type the scene does not define.
    #[error("unknown obstacle type `{0}`")]
    UnknownType(String),
    /// Random placement found no free spot for an obstacle.
    #[error("could not place obstacle {0} on the region without overlap")]
    NoRoom(String),
    /// The scene's placed obstacles do not check out.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
}

impl TaskSpec {
    /// The job of `scene` with the given obstacles: the surface's top face, the region's
    /// strips, the wiper and gripper arms with their bases and homes, the default grasp
    /// rules, a 3 cm hover, the paper's 5 cm swept box and a 5 cm straight approach to
    /// every grasp (and retreat from every place).
    pub fn from_scene(scene: &Scene, obstacles: Vec<ObstacleSpec>) -> Result<Self, SceneTaskError> {
        let arm = |role: RobotRole, name: &'static str| {
            let r = scene
                .robot_with_role(role)
                .ok_or(SceneTaskError::MissingRole(name))?;
            Ok::<_, SceneTaskError>(ArmSpec {
                name: r.name.clone(),
                base: r.base_pose(),
                home: r.home.clone(),
            })
        };
        let s = &scene.surface;
        Ok(TaskSpec {
            surface: SurfaceSpec {
                center: Point3::new(s.center[0], s.center[1], s.top()),
                half_size: [s.size[0] / 2.0, s.size[1] / 2.0],
                yaw: 0.0,
            },
            strips: scene.strips(),
            obstacles,
            arms: [
                arm(RobotRole::Wiper, "wiper")?,
                arm(RobotRole::Gripper, "gripper")?,
            ],
            grasp: Default::default(),
            hover: 0.03,
            swept_height: scene.region.swept_height,
            approach: 0.05,
        })
    }
}

/// Corners of a `size`-footprint rotated by `yaw` about `c` (2-D).
pub(crate) fn footprint(c: Vector2<f64>, size: &Vector3<f64>, yaw: f64) -> [Vector2<f64>; 4] {
    let (s, co) = yaw.sin_cos();
    let u = Vector2::new(co, s) * (size.x / 2.0);
    let v = Vector2::new(-s, co) * (size.y / 2.0);
    [c - u - v, c + u - v, c + u + v, c - u + v]
}

/// Whether two convex quadrilaterals are separated by at least `gap` (separating axes).
pub(crate) fn separated(a: &[Vector2<f64>; 4], b: &[Vector2<f64>; 4], gap: f64) -> bool {
    for poly in [a, b] {
        for i in 0..4 {
            let e = poly[(i + 1) % 4] - poly[i];
            let n = Vector2::new(-e.y, e.x).normalize();
            let (amin, amax) = a
                .iter()
                .map(|p| p.dot(&n))
                .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            let (bmin, bmax) = b
                .iter()
                .map(|p| p.dot(&n))
                .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)));
            if amax + gap <= bmin || bmax + gap <= amin {
                return true;
            }
        }
    }
    false
}

/// Obstacles of the scene's types, `counts` of each (e.g. `[("A", 2), ("B", 1)]`),
/// resting flat at uniformly random positions and yaws with their whole footprint on
/// the target region, no two closer than the scene's `min_gap`. Names are the type
/// followed by a number ("A1", "A2", "B1").
pub fn random_obstacles(
    scene: &Scene,
    counts: &[(&str, u32)],
    rng: &mut dyn Rng,
) -> Result<Vec<ObstacleSpec>, SceneTaskError> {
    random_around(scene, counts, Vec::new(), rng)
}

/// The obstacles of a job on `scene`: its placed ones ([`Scene::placed_obstacles`])
/// followed by `counts` of its types drawn at random as by [`random_obstacles`], clear
/// of the placed ones by the scene's `min_gap` and named so that no name repeats (the
/// type followed by the first free number). With nothing placed, the draw is
/// [`random_obstacles`]' for the same generator.
pub fn job_obstacles(
    scene: &Scene,
    counts: &[(&str, u32)],
    rng: &mut dyn Rng,
) -> Result<Vec<ObstacleSpec>, SceneTaskError> {
    random_around(scene, counts, scene.placed_obstacles()?, rng)
}

fn random_around(
    scene: &Scene,
    counts: &[(&str, u32)],
    fixed: Vec<ObstacleSpec>,
    rng: &mut dyn Rng,
) -> Result<Vec<ObstacleSpec>, SceneTaskError> {
    let (ax, ay) = scene.region_axes();
    let rc = Vector2::from(scene.region.center);
    let half = Vector2::from(scene.region.size) / 2.0;
    let z = scene.surface_height();
    let mut prints: Vec<[Vector2<f64>; 4]> = fixed.iter().map(crate::known::footprint_of).collect();
    let mut out = fixed;
    for (kind, n) in counts {
        let t = scene
            .obstacles
            .types
            .get(*kind)
            .ok_or_else(|| SceneTaskError::UnknownType((*kind).to_owned()))?;
        let size = Vector3::from(t.size);
        let mut number = 0;
        for _ in 0..*n {
            let name = loop {
                number += 1;
                let name = format!("{kind}{number}");
                if !out.iter().any(|o| o.name == name) {
                    break name;
                }
            };
            let mut placed = false;
            for _ in 0..10_000 {
                let u = (2.0 * uniform01(rng) - 1.0) * half.x;
                let v = (2.0 * uniform01(rng) - 1.0) * half.y;
                let yaw = (2.0 * uniform01(rng) - 1.0) * std::f64::consts::PI;
                let c = rc + Vector2::new(ax.x, ax.y) * u + Vector2::new(ay.x, ay.y) * v;
                let fp = footprint(c, &size, yaw);
                let inside = fp.iter().all(|p| {
                    let d = p - rc;
                    d.dot(&Vector2::new(ax.x, ax.y)).abs() <= half.x
                        && d.dot(&Vector2::new(ay.x, ay.y)).abs() <= half.y
                });
                if !inside
                    || !prints
                        .iter()
                        .all(|q| separated(q, &fp, scene.obstacles.min_gap))
                {
                    continue;
                }
                prints.push(fp);
                out.push(ObstacleSpec {
                    name: name.clone(),
                    size,
                    mass: t.mass,
                    initial: Pose::from_parts(
                        Translation3::new(c.x, c.y, z + size.z / 2.0),
                        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
                    ),
                });
                placed = true;
                break;
            }
            if !placed {
                return Err(SceneTaskError::NoRoom(name));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn scene() -> Scene {
        let text = include_str!("../../../assets/scenes/testbed.toml");
        Scene::from_toml_str(text).expect("the bundled test bed parses")
    }

    #[test]
    fn random_obstacles_lie_on_the_region_without_overlap() {
        let scene = scene();
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for _ in 0..50 {
            let obs = random_obstacles(&scene, &[("A", 2), ("B", 1)], &mut rng).expect("room");
            assert_eq!(
                obs.iter().map(|o| o.name.as_str()).collect::<Vec<_>>(),
                ["A1", "A2", "B1"]
            );
            let prints: Vec<_> = obs
                .iter()
                .map(|o| {
                    let t = o.initial.translation.vector;
                    let yaw = o.initial.rotation.euler_angles().2;
                    assert!((t.z - scene.surface_height() - o.size.z / 2.0).abs() < 1e-12);
                    footprint(Vector2::new(t.x, t.y), &o.size, yaw)
                })
                .collect();
            for p in &prints {
                for c in p {
                    assert!(
                        c.x.abs() <= 0.15 + 1e-9 && c.y.abs() <= 0.25 + 1e-9,
                        "{c:?}"
                    );
                }
            }
            for i in 0..prints.len() {
                for j in 0..i {
                    assert!(separated(&prints[i], &prints[j], 0.01 - 1e-9));
                }
            }
        }
    }

    #[test]
    fn separation_test_detects_overlap_and_gap() {
        let s = Vector3::new(0.1, 0.05, 0.05);
        let a = footprint(Vector2::zeros(), &s, 0.0);
        assert!(!separated(
            &a,
            &footprint(Vector2::new(0.09, 0.0), &s, 0.0),
            0.0
        ));
        assert!(separated(
            &a,
            &footprint(Vector2::new(0.12, 0.0), &s, 0.0),
            0.01
        ));
        assert!(!separated(
            &a,
            &footprint(Vector2::new(0.105, 0.0), &s, 0.0),
            0.01
        ));
        assert!(!separated(
            &a,
            &footprint(Vector2::new(0.0, 0.0), &s, 1.0),
            0.0
        ));
    }

    #[test]
    fn the_test_bed_becomes_a_task() {
        let scene = scene();
        let spec = TaskSpec::from_scene(&scene, vec![]).expect("task");
        assert_eq!(spec.strips.len(), 3);
        assert!((spec.surface.height() - scene.surface_height()).abs() < 1e-12);
        assert_eq!(spec.arms[0].home.len(), 6);
        assert_eq!(spec.arms[1].home.len(), 7);
        spec.validate().expect("valid");
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        assert!(matches!(
            random_obstacles(&scene, &[("C", 1)], &mut rng),
            Err(SceneTaskError::UnknownType(_))
        ));
        assert!(matches!(
            random_obstacles(&scene, &[("B", 40)], &mut rng),
            Err(SceneTaskError::NoRoom(_))
        ));
    }
}
