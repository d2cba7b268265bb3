//! The task planner's geometric feasibility rules (paper section 3.3.1, the object and
//! tool scope): checked at a motion's *target*, before any motion is planned.
//!
//! - [`TaskRules::place_ok`]: an obstacle at a place pose lies on the surface (every
//!   point of its footprint inside the surface's top face) and keeps a gap from the other
//!   obstacles.
//! - [`TaskRules::tool_ok`]: a tool (the gripper at a grasp pose, the wiper at a strip's
//!   start) placed at a pose does not intersect the obstacles (the grasped one excepted).
//! - [`TaskRules::strip_clear`]: the swept box, a strip's footprint extruded a height
//!   above the surface (the paper's 5 cm), meets no obstacle.
//!
//! "Obstacles" are the world's movable objects not carried by a robot.

use crate::collider::Collider;
use crate::robot::RobotCollider;
use crate::world::{CollisionWorld, ObjectFilter, ObjectId};
use crate::{Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use tamp_core::{Pose, Shape};

/// The primitives rigidly attached to a robot's tool link, in the tool frame.
#[derive(Debug, Clone)]
pub struct ToolModel {
    parts: Vec<(Pose, Arc<Collider>)>,
}

impl ToolModel {
    /// The primitives of the links rigidly attached to `tool_link` (the link itself
    /// included), posed in the tool link's frame (measured at `q_ref`; they do not
    /// depend on it).
    pub fn from_robot(robot: &RobotCollider, tool_link: &str, q_ref: &[f64]) -> Result<Self> {
        let t = robot.link(tool_link)?;
        let kin = robot.kinematics();
        let mut poses = vec![Pose::identity(); kin.num_links()];
        kin.link_poses(q_ref, &mut poses)?;
        let inv = poses[t].inverse();
        let parts: Vec<_> = robot
            .parts()
            .iter()
            .filter(|p| robot.rigidly_attached(p.link, t))
            .map(|p| (inv * poses[p.link] * p.origin, Arc::clone(&p.collider)))
            .collect();
        if parts.is_empty() {
            return Err(Error::GeometryMismatch(format!(
                "no collision primitive is rigidly attached to `{tool_link}`"
            )));
        }
        Ok(Self { parts })
    }

    /// Number of primitives.
    pub fn len(&self) -> usize {
        self.parts.len()
    }
    /// Whether it has no primitive (never, once built).
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }
}

/// A strip's swept box, ready to check.
#[derive(Debug, Clone)]
pub struct SweptBox {
    collider: Collider,
    pose: Pose,
}

impl SweptBox {
    /// The box over the strip from `start` to `end` (its centre line on the surface)
    /// `width` wide, extruded `height` above the surface.
    pub fn new(start: &Point3<f64>, end: &Point3<f64>, width: f64, height: f64) -> Result<Self> {
        let d = end - start;
        let shape = Shape::Box {
            half_extents: Vector3::new(d.norm() / 2.0, width / 2.0, height / 2.0),
        };
        let collider = Collider::new("swept box", &shape)?;
        let c = nalgebra::center(start, end);
        let pose = Isometry3::from_parts(
            Translation3::new(c.x, c.y, c.z + height / 2.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.y.atan2(d.x)),
        );
        crate::collider::check_pose("swept box", &pose)?;
        Ok(Self { collider, pose })
    }
    /// The box's world pose (centre).
    pub fn pose(&self) -> &Pose {
        &self.pose
    }
    /// The box.
    pub fn collider(&self) -> &Collider {
        &self.collider
    }
}

/// The rules over one surface.
#[derive(Debug, Clone)]
pub struct TaskRules {
    center: [f64; 2],
    half: [f64; 2],
    top: f64,
    strips: Vec<SweptBox>,
}

impl TaskRules {
    /// Rules for a rectangular surface, axis-aligned, centred at `center` with half
    /// sides `half`, top face at height `top`, with the strips' swept boxes.
    pub fn new(center: [f64; 2], half: [f64; 2], top: f64, strips: Vec<SweptBox>) -> Result<Self> {
        if !(half[0] > 0.0
            && half[1] > 0.0
            && top.is_finite()
            && center.iter().all(|x| x.is_finite()))
        {
            return Err(Error::InvalidShape {
                what: "surface".into(),
                reason: "half sides must be positive, centre and height finite".into(),
            });
        }
        Ok(Self {
            center,
            half,
            top,
            strips,
        })
    }

    /// Height of the surface.
    pub fn surface_height(&self) -> f64 {
        self.top
    }

    /// The swept box of strip `k`.
    pub fn swept_box(&self, k: usize) -> Result<&SweptBox> {
        self.strips
            .get(k)
            .ok_or(Error::Model(tamp_core::Error::IndexOutOfRange {
                what: "strip",
                index: k,
                len: self.strips.len(),
            }))
    }

    fn inside(&self, x: f64, y: f64) -> bool {
        (x - self.center[0]).abs() <= self.half[0] && (y - self.center[1]).abs() <= self.half[1]
    }

    /// Whether the object's footprint at `pose` lies over the surface's top face.
    pub fn on_surface(&self, collider: &Collider, pose: &Pose) -> bool {
        match collider.shape() {
            Shape::Box { half_extents: h } => [-1.0, 1.0].iter().all(|sx| {
                [-1.0, 1.0].iter().all(|sy| {
                    [-1.0, 1.0].iter().all(|sz| {
                        let p = pose * nalgebra::Point3::new(sx * h.x, sy * h.y, sz * h.z);
                        self.inside(p.x, p.y)
                    })
                })
            }),
            Shape::Convex { points } => points.iter().all(|p| {
                let w = pose * p;
                self.inside(w.x, w.y)
            }),
            _ => collider.cover.iter().all(|(c, r)| {
                let w = pose * nalgebra::Point3::from(*c);
                self.inside(w.x - r, w.y - r) && self.inside(w.x + r, w.y + r)
            }),
        }
    }

    /// The place rule: object `id` at world pose `pose` lies on the surface and stays
    /// more than `gap` from every other obstacle.
    pub fn place_ok(
        &self,
        world: &CollisionWorld,
        id: ObjectId,
        pose: &Pose,
        gap: f64,
    ) -> Result<bool> {
        crate::collider::check_pose("place pose", pose)?;
        let c = world.collider(id)?;
        if !self.on_surface(c, pose) {
            return Ok(false);
        }
        Ok(!world.shape_within(c, pose, gap.max(0.0), ObjectFilter::obstacles(&[id]))?)
    }

    /// The tool rule: `tool` with its frame at world pose `tool_pose` meets no obstacle
    /// but those in `ignore`.
    pub fn tool_ok(
        &self,
        world: &CollisionWorld,
        tool: &ToolModel,
        tool_pose: &Pose,
        ignore: &[ObjectId],
    ) -> Result<bool> {
        crate::collider::check_pose("tool pose", tool_pose)?;
        for (local, c) in &tool.parts {
            if world.shape_within(
                c,
                &(tool_pose * local),
                0.0,
                ObjectFilter::obstacles(ignore),
            )? {
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// The swept-box rule: strip `k`'s box meets no obstacle but those in `ignore`.
    pub fn strip_clear(
        &self,
        world: &CollisionWorld,
        k: usize,
        ignore: &[ObjectId],
    ) -> Result<bool> {
        let b = self.swept_box(k)?;
        Self::swept_box_clear(world, b, ignore)
    }

    /// The swept-box rule for any box.
    pub fn swept_box_clear(
        world: &CollisionWorld,
        b: &SweptBox,
        ignore: &[ObjectId],
    ) -> Result<bool> {
        Ok(!world.shape_within(&b.collider, &b.pose, 0.0, ObjectFilter::obstacles(ignore))?)
    }
}
