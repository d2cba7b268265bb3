//! MotionBenchMaker problems: the file format (`shared/bench/mbm/README.md`), the
//! benchmark's Panda as a collision model and each problem's world.
//!
//! Shared by `cargo xtask bench-mbm` and the OMPL comparison in
//! `crates/testbed/bench/ompl_mbm` (a staticlib outside the workspace that depends
//! on this library by path), so that both plan exactly the same problems.

use anyhow::{Context, Result, bail};

pub mod bench;
use geom_gjk::{ArmChecker, CollisionWorld, RobotCollider, RobotId};
use kin_urdf::RobotModel;
use nalgebra::{Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;
use tamp_core::{Kinematics, Pose, Shape};

/// Finger opening of the benchmark's Panda (m from the hand centre, each finger).
pub const FINGER_OPENING: f64 = 0.065;

/// One problem file: a scene with its problems.
#[derive(Deserialize, Debug, Clone)]
pub struct ProblemFile {
    /// Joint names, in the order of every configuration in the file.
    pub joints: Vec<String>,
    /// Scene name (`table_pick`, `table_under_pick`, `box`).
    pub scene: String,
    /// The problems.
    pub problems: Vec<MbmProblem>,
}

/// One problem: a start, a goal set and the obstacles.
#[derive(Deserialize, Debug, Clone)]
pub struct MbmProblem {
    /// Index in the benchmark (1-based; 0 when the file has none).
    #[serde(default)]
    pub index: usize,
    /// `false` when the start or goal collides in the reference model.
    pub valid: bool,
    /// Start configuration.
    pub start: Vec<f64>,
    /// Goal configurations: any one of them is a goal.
    pub goals: Vec<Vec<f64>>,
    /// Boxes.
    #[serde(rename = "box", default)]
    pub boxes: Vec<MbmBox>,
    /// Cylinders.
    #[serde(rename = "cylinder", default)]
    pub cylinders: Vec<MbmCylinder>,
    /// Spheres.
    #[serde(rename = "sphere", default)]
    pub spheres: Vec<MbmSphere>,
}

/// A box obstacle in the robot base frame.
#[derive(Deserialize, Debug, Clone)]
pub struct MbmBox {
    /// Half extents along the box's local axes (m).
    pub half_extents: [f64; 3],
    /// Centre (m).
    pub position: [f64; 3],
    /// Orientation as a quaternion `[x, y, z, w]`.
    pub orientation_quat_xyzw: [f64; 4],
}

/// A cylinder obstacle (axis along its local z, centred at `position`).
#[derive(Deserialize, Debug, Clone)]
pub struct MbmCylinder {
    /// Radius (m).
    pub radius: f64,
    /// Full length along the axis (m).
    pub length: f64,
    /// Centre (m).
    pub position: [f64; 3],
    /// Orientation as a quaternion `[x, y, z, w]`.
    pub orientation_quat_xyzw: [f64; 4],
}

/// A sphere obstacle.
#[derive(Deserialize, Debug, Clone)]
pub struct MbmSphere {
    /// Radius (m).
    pub radius: f64,
    /// Centre (m).
    pub position: [f64; 3],
}

impl ProblemFile {
    /// Parses a problem file's text.
    pub fn parse(text: &str) -> Result<Self> {
        Ok(serde_json::from_str(text)?)
    }

    /// Reads and parses `path`, and checks that its joints are `joint_names` (the
    /// model's, in order).
    pub fn load(path: &Path, joint_names: &[String]) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let file = Self::parse(&text).with_context(|| format!("parsing {}", path.display()))?;
        if file.joints != joint_names {
            bail!(
                "{}: joints {:?} differ from the model's {:?}",
                path.display(),
                file.joints,
                joint_names
            );
        }
        Ok(file)
    }
}

impl MbmProblem {
    /// The planner seed of this problem: `seed + index` (`seed + position` in the file
    /// when the file has no indices).
    pub fn seed(&self, seed: u64, position: usize) -> u64 {
        seed.wrapping_add(if self.index > 0 {
            self.index as u64
        } else {
            position as u64
        })
    }
}

fn pose(p: [f64; 3], q: [f64; 4]) -> Pose {
    let rot = UnitQuaternion::from_quaternion(Quaternion::new(q[3], q[0], q[1], q[2]));
    Pose::from_parts(Translation3::new(p[0], p[1], p[2]), rot)
}

/// The project's Panda (`<root>/assets/robots/panda/panda.urdf`) with its fingers fixed
/// at [`FINGER_OPENING`], as a collision model, and its joint names.
pub fn panda(root: &Path) -> Result<(Arc<RobotCollider>, Vec<String>)> {
    let urdf = root.join("assets/robots/panda/panda.urdf");
    let loaded = RobotModel::load(&urdf).with_context(|| format!("loading {}", urdf.display()))?;
    // Widen the finger travel so that the benchmark's opening is within limits.
    let text = std::fs::read_to_string(&urdf)?;
    let widened = text.replace(
        r#"<limit lower="0" upper="0.04""#,
        &format!(r#"<limit lower="0" upper="{FINGER_OPENING}""#),
    );
    if widened == text {
        bail!("finger limits not found in {}", urdf.display());
    }
    let model = RobotModel::from_urdf_str(&widened)?.with_locked_joints(&[
        ("panda_finger_joint1", FINGER_OPENING),
        ("panda_finger_joint2", FINGER_OPENING),
    ])?;
    let mut geometry = model.geometry();
    geometry.allowed = loaded.geometry.allowed.clone();
    let names = model.joint_names().to_vec();
    let collider = RobotCollider::from_kinematics(model, &geometry)?;
    Ok((Arc::new(collider), names))
}

/// The world of problem `p`: its boxes, cylinders and spheres as static objects and
/// `robot` at the origin, at the problem's start.
pub fn world_for(p: &MbmProblem, robot: &Arc<RobotCollider>) -> Result<(CollisionWorld, RobotId)> {
    let mut w = CollisionWorld::new();
    for (i, b) in p.boxes.iter().enumerate() {
        let shape = Shape::Box {
            half_extents: Vector3::from(b.half_extents),
        };
        w.add_static(
            &format!("box{i}"),
            &shape,
            pose(b.position, b.orientation_quat_xyzw),
        )?;
    }
    for (i, c) in p.cylinders.iter().enumerate() {
        let shape = Shape::Cylinder {
            half_length: 0.5 * c.length,
            radius: c.radius,
        };
        w.add_static(
            &format!("cyl{i}"),
            &shape,
            pose(c.position, c.orientation_quat_xyzw),
        )?;
    }
    for (i, s) in p.spheres.iter().enumerate() {
        let shape = Shape::Sphere { radius: s.radius };
        w.add_static(
            &format!("sph{i}"),
            &shape,
            pose(s.position, [0.0, 0.0, 0.0, 1.0]),
        )?;
    }
    let id = w.add_robot("panda", Arc::clone(robot), Pose::identity(), &p.start)?;
    Ok((w, id))
}

/// Independent re-check of a path with `checker` (built with no padding and a tenth of
/// the planning resolution): each segment interpolated here, by the same reach bound,
/// every state checked for limits and collision. Returns the number of segments with
/// an invalid state; a waypoint of the wrong length is an error.
pub fn fine_check(path: &[Vec<f64>], checker: &ArmChecker) -> Result<usize> {
    let reach = checker.joint_reach();
    let res = checker.options().resolution;
    let limits = checker.robot().kinematics().joint_limits().to_vec();
    if let Some(w) = path.iter().find(|w| w.len() != reach.len()) {
        bail!(
            "a waypoint has {} values, the robot {} joints",
            w.len(),
            reach.len()
        );
    }
    let mut bad = 0;
    let mut q = vec![0.0; reach.len()];
    for w in path.windows(2) {
        let travel: f64 = w[0]
            .iter()
            .zip(&w[1])
            .zip(reach)
            .map(|((a, b), r)| (b - a).abs() * r)
            .sum();
        let n = ((travel / res).ceil() as usize).max(1);
        for i in 0..=n {
            let t = i as f64 / n as f64;
            for k in 0..q.len() {
                q[k] = w[0][k] + t * (w[1][k] - w[0][k]);
            }
            let within = q.iter().zip(&limits).all(|(x, l)| l.contains(*x));
            if !within || checker.collides(&q)? {
                bad += 1;
                break;
            }
        }
    }
    Ok(bad)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geom_gjk::CheckerOptions;
    use tamp_core::StateValidator;

    const FILE: &str = r#"{"joints": ["a"], "scene": "s", "problems": [
        {"index": 3, "valid": true, "start": [0, 0, 0, 0, 0, 0, 0], "goals": [],
         "box": [{"half_extents": [0.1, 0.1, 0.1], "position": [2.0, 0, 0],
                  "orientation_quat_xyzw": [0, 0, 0, 1]}],
         "sphere": [{"radius": 0.05, "position": [0.3, 0.0, 0.35]}]}]}"#;

    #[test]
    fn files_parse_and_seeds_follow_the_index() {
        let f = ProblemFile::parse(FILE).expect("parse");
        assert_eq!(f.scene, "s");
        let p = &f.problems[0];
        assert_eq!(
            (p.boxes.len(), p.cylinders.len(), p.spheres.len()),
            (1, 0, 1)
        );
        assert_eq!(p.seed(10, 0), 13);
        let mut q = p.clone();
        q.index = 0;
        assert_eq!(q.seed(10, 5), 15);
        assert!(ProblemFile::parse("{}").is_err());
    }

    #[test]
    fn a_sphere_on_the_arm_is_a_collision_and_the_fine_check_sees_it() {
        let (robot, names) = panda(&crate::repo_root()).expect("panda");
        assert_eq!(names.len(), 7);
        let mut p = ProblemFile::parse(FILE).expect("parse").problems[0].clone();
        let home = vec![0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
        p.start = home.clone();
        p.spheres.clear();
        let (free, id) = world_for(&p, &robot).expect("world");
        let fine = ArmChecker::new(&free, id, CheckerOptions::default()).expect("checker");
        assert!(fine.is_valid(&home));
        // A path sweeping joint 1 by 0.4 rad, free in this world...
        let mut swept = home.clone();
        swept[0] += 0.4;
        let path = vec![home.clone(), swept];
        assert_eq!(fine_check(&path, &fine).expect("check"), 0);
        // ...and blocked by a sphere on the link-4 elbow of the home pose.
        let kin = robot.kinematics();
        let elbow = kin.link_index("panda_link4").expect("panda_link4");
        let c = kin.link_pose(&home, elbow).expect("fk").translation.vector;
        p.spheres.push(MbmSphere {
            radius: 0.05,
            position: [c.x, c.y, c.z],
        });
        let (world, id) = world_for(&p, &robot).expect("world");
        let fine = ArmChecker::new(&world, id, CheckerOptions::default()).expect("checker");
        assert!(!fine.is_valid(&home));
        assert_eq!(fine_check(&path, &fine).expect("check"), 1);
        assert!(fine_check(&[vec![0.0; 3]], &fine).is_err());
    }
}
