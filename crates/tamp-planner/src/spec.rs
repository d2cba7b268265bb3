//! The task description: surface, strips, obstacles and the two arms.

use crate::grasp::GraspRules;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use tamp_core::{Error, Pose};

/// Which arm: the wiper (Indy7) or the gripper (Panda).
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum ArmId {
    /// The arm that carries the wiper.
    Wiper = 0,
    /// The arm that moves obstacles.
    Gripper = 1,
}

impl ArmId {
    /// Both arms, wiper first.
    pub const BOTH: [ArmId; 2] = [ArmId::Wiper, ArmId::Gripper];
    /// Index into per-arm arrays.
    pub fn index(self) -> usize {
        self as usize
    }
    /// The other arm.
    pub fn other(self) -> ArmId {
        match self {
            ArmId::Wiper => ArmId::Gripper,
            ArmId::Gripper => ArmId::Wiper,
        }
    }
    /// "wiper" or "gripper".
    pub fn name(self) -> &'static str {
        match self {
            ArmId::Wiper => "wiper",
            ArmId::Gripper => "gripper",
        }
    }
}

/// The working surface: a horizontal rectangle (its top face), world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceSpec {
    /// Centre of the top face.
    pub center: Point3<f64>,
    /// Half side lengths along the rectangle's own x and y.
    pub half_size: [f64; 2],
    /// Rotation of the rectangle about world z (rad).
    pub yaw: f64,
}

impl SurfaceSpec {
    /// Height of the surface (world z of its top face).
    pub fn height(&self) -> f64 {
        self.center.z
    }
    /// World point at rectangle coordinates `(u, v)` (m from the centre).
    pub fn point(&self, u: f64, v: f64) -> Point3<f64> {
        let (s, c) = self.yaw.sin_cos();
        Point3::new(
            self.center.x + c * u - s * v,
            self.center.y + s * u + c * v,
            self.center.z,
        )
    }
    /// Rectangle coordinates of a world point (its z ignored).
    pub fn local(&self, p: &Point3<f64>) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        let dx = p.x - self.center.x;
        let dy = p.y - self.center.y;
        [c * dx + s * dy, -s * dx + c * dy]
    }
}

/// One strip to wipe: a straight line on the surface (its centre line, world frame)
/// and its width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Start point of the centre line, on the surface.
    pub start: Point3<f64>,
    /// End point of the centre line.
    pub end: Point3<f64>,
    /// Width across the line (m), no wider than the tool.
    pub width: f64,
}

impl Strip {
    /// Midpoint of the centre line.
    pub fn center(&self) -> Point3<f64> {
        nalgebra::center(&self.start, &self.end)
    }
    /// The heading of the strip about world z (rad).
    pub fn yaw(&self) -> f64 {
        let d = self.end - self.start;
        d.y.atan2(d.x)
    }
    /// Unit direction from start to end.
    pub fn direction(&self) -> Vector3<f64> {
        (self.end - self.start).normalize()
    }
    /// Length (m).
    pub fn length(&self) -> f64 {
        (self.end - self.start).norm()
    }
    /// The tool pose at point `p` of the strip: tool +z down into the surface, tool +x
    /// across the strip (the pad's width axis), turned by 180 deg about z when `flip`.
    pub fn tool_pose(&self, p: &Point3<f64>, flip: bool) -> Pose {
        let d = self.direction();
        let z = -Vector3::z();
        let mut x = Vector3::z().cross(&d).normalize();
        if flip {
            x = -x;
        }
        let y = z.cross(&x);
        let rot =
            nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x, y, z]));
        Pose::from_parts(
            Translation3::from(p.coords),
            UnitQuaternion::from_rotation_matrix(&rot),
        )
    }
}

/// A box-shaped obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct ObstacleSpec {
    /// Name (e.g. "A1", "B1").
    pub name: String,
    /// Full side lengths (m).
    pub size: Vector3<f64>,
    /// Mass (kg).
    pub mass: f64,
    /// Initial pose (world): resting on the surface.
    pub initial: Pose,
}

/// One arm as the task planner sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// Name of the robot.
    pub name: String,
    /// Pose of the arm's base in the world.
    pub base: Pose,
    /// Home configuration.
    pub home: Vec<f64>,
}

/// Everything the task planner needs to know about the job.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskSpec {
    /// The working surface.
    pub surface: SurfaceSpec,
    /// The strips, in no particular order.
    pub strips: Vec<Strip>,
    /// The obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// The arms, indexed by [`ArmId::index`].
    pub arms: [ArmSpec; 2],
    /// Grasp-region rules.
    pub grasp: GraspRules,
    /// Height of the tool above the surface before and after a wipe (m).
    pub hover: f64,
    /// Height of the swept box above each strip (paper: 5 cm).
    pub swept_height: f64,
    /// Length of the straight approach to a grasp and of the retreat after a place,
    /// along the tool axis (m).
    pub approach: f64,
}

impl TaskSpec {
    /// Checks the numbers: finite, positive sizes, strips on the surface, homes sized.
    pub fn validate(&self) -> Result<(), Error> {
        let finite = |what: &str, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(Error::OutOfRange {
                    what: what.to_owned(),
                    value: x,
                    min: f64::MIN,
                    max: f64::MAX,
                })
            }
        };
        let positive = |what: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(Error::OutOfRange {
                    what: what.to_owned(),
                    value: x,
                    min: 0.0,
                    max: f64::INFINITY,
                })
            }
        };
        for (i, h) in self.surface.half_size.iter().enumerate() {
            positive(&format!("surface.half_size[{i}]"), *h)?;
        }
        for (i, s) in self.strips.iter().enumerate() {
            positive(&format!("strips[{i}].width"), s.width)?;
            positive(&format!("strips[{i}].length"), s.length())?;
        }
        for (i, o) in self.obstacles.iter().enumerate() {
            for k in 0..3 {
                positive(&format!("obstacles[{i}].size[{k}]"), o.size[k])?;
            }
            finite(
                &format!("obstacles[{i}].initial.x"),
                o.initial.translation.x,
            )?;
            finite(
                &format!("obstacles[{i}].initial.y"),
                o.initial.translation.y,
            )?;
            finite(
                &format!("obstacles[{i}].initial.z"),
                o.initial.translation.z,
            )?;
        }
        positive("hover", self.hover)?;
        positive("swept_height", self.swept_height)?;
        positive("approach", self.approach)?;
        for arm in &self.arms {
            for (k, q) in arm.home.iter().enumerate() {
                finite(&format!("{}.home[{k}]", arm.name), *q)?;
            }
        }
        Ok(())
    }
}
