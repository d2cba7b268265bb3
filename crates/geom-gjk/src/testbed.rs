//! The test-bed world from a [`Scene`]: the table and the whiteboard as static boxes,
//! the arms at their bases and home configurations, and seeded random obstacles on the
//! target region.
//!
//! The robot models come from the caller (geom-gjk knows no URDF): one
//! [`RobotCollider`] per scene robot, matched by name.

use crate::robot::RobotCollider;
use crate::world::{CollisionWorld, ObjectId, RobotId};
use crate::{Error, Result};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use std::collections::BTreeMap;
use std::sync::Arc;
use tamp_core::planning::uniform01;
use tamp_core::scene::Scene;
use tamp_core::{Pose, Shape};

/// Name of the table object.
pub const TABLE: &str = "table";
/// Name of the whiteboard (surface) object.
pub const SURFACE: &str = "surface";

/// A world built from a scene, with the ids of what it holds.
#[derive(Debug, Clone)]
pub struct Testbed {
    /// The world.
    pub world: CollisionWorld,
    /// The table.
    pub table: ObjectId,
    /// The whiteboard.
    pub surface: ObjectId,
    /// The robots by scene name.
    pub robots: BTreeMap<String, RobotId>,
    /// The obstacles placed so far.
    pub obstacles: Vec<ObjectId>,
}

impl Testbed {
    /// The table, the whiteboard and the robots (`models` by scene robot name) at
    /// their home configurations. Every scene robot needs a model.
    pub fn new(scene: &Scene, models: &[(&str, Arc<RobotCollider>)]) -> Result<Self> {
        let mut world = CollisionWorld::new();
        let table = world.add_static(
            TABLE,
            &Shape::Box {
                half_extents: scene.table.half_extents(),
            },
            scene.table.pose(),
        )?;
        let surface = world.add_static(
            SURFACE,
            &Shape::Box {
                half_extents: scene.surface.half_extents(),
            },
            scene.surface.pose(),
        )?;
        let mut robots = BTreeMap::new();
        for r in &scene.robots {
            let model = models
                .iter()
                .find(|(n, _)| *n == r.name)
                .map(|(_, m)| Arc::clone(m))
                .ok_or_else(|| Error::UnknownRobot {
                    what: format!("`{}` (no model given)", r.name),
                })?;
            let id = world.add_robot(&r.name, model, r.base_pose(), &r.home)?;
            robots.insert(r.name.clone(), id);
        }
        Ok(Self {
            world,
            table,
            surface,
            robots,
            obstacles: Vec::new(),
        })
    }

    /// Places the scene's obstacles (`obstacles.count` of each type) at random on the
    /// target region: upright, random yaw, wholly inside the region, at least
    /// `obstacles.min_gap` apart. Names are `<type><k>` (`A0`, `A1`, `B0`, ...).
    pub fn place_obstacles(
        &mut self,
        scene: &Scene,
        rng: &mut dyn tamp_core::rand::Rng,
    ) -> Result<()> {
        let top = scene.surface_height();
        let (u, v) = scene.region_axes();
        let half = [scene.region.size[0] / 2.0, scene.region.size[1] / 2.0];
        let rc = scene.region.center;
        for (ty, n) in &scene.obstacles.count {
            let spec = scene
                .obstacles
                .types
                .get(ty)
                .ok_or_else(|| Error::UnknownObject {
                    what: format!("obstacle type `{ty}`"),
                })?;
            let h = Vector3::from(spec.size) / 2.0;
            let shape = Shape::Box { half_extents: h };
            for k in 0..*n {
                let name = format!("{ty}{k}");
                let mut placed = None;
                for _ in 0..10_000 {
                    let yaw = (uniform01(rng) * 2.0 - 1.0) * std::f64::consts::PI;
                    let a = (uniform01(rng) * 2.0 - 1.0) * half[0];
                    let b = (uniform01(rng) * 2.0 - 1.0) * half[1];
                    let c = Vector3::new(rc[0], rc[1], top + h.z) + u * a + v * b;
                    let pose = Isometry3::from_parts(
                        Translation3::from(c),
                        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
                    );
                    if !footprint_in_region(scene, &pose, &h) {
                        continue;
                    }
                    let collider = crate::Collider::new(&name, &shape)?;
                    let clash = self.world.shape_within(
                        &collider,
                        &pose,
                        scene.obstacles.min_gap,
                        crate::ObjectFilter::obstacles(&[]),
                    )?;
                    if !clash {
                        placed = Some(pose);
                        break;
                    }
                }
                let pose = placed.ok_or_else(|| Error::BadParameter {
                    what: "obstacles.count",
                    value: f64::from(*n),
                    expected: "few enough obstacles to fit the region with min_gap",
                })?;
                let id = self.world.add_movable(&name, &shape, pose)?;
                self.obstacles.push(id);
            }
        }
        Ok(())
    }
}

fn footprint_in_region(scene: &Scene, pose: &Pose, h: &Vector3<f64>) -> bool {
    let (u, v) = scene.region_axes();
    let c = Vector3::new(scene.region.center[0], scene.region.center[1], 0.0);
    let half = [scene.region.size[0] / 2.0, scene.region.size[1] / 2.0];
    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .iter()
        .all(|(sx, sy)| {
            let p = pose * nalgebra::Point3::new(sx * h.x, sy * h.y, 0.0);
            let d = Vector3::new(p.x, p.y, 0.0) - c;
            d.dot(&u).abs() <= half[0] && d.dot(&v).abs() <= half[1]
        })
}
