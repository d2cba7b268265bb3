//! The collision world of a [`Scene`]: the table and the whiteboard as static boxes,
//! the arms at their bases and home configurations, and seeded random obstacles on the
//! target region.
//!
//! The robot models come from the caller (geom-gjk knows no URDF): one
//! [`RobotCollider`] per scene robot, matched by name.

use geom_gjk::{
    CollisionWorld, Error, ObjectId, Result, RobotCollider, RobotId, SweptBox, TaskRules,
};
use std::collections::BTreeMap;
use std::sync::Arc;
use tamp_core::Shape;
use tamp_planner::scene::Scene;
use tamp_planner::{ObstacleSpec, SceneTaskError, random_obstacles};

/// Name of the table object.
pub const TABLE: &str = "table";
/// Name of the whiteboard (surface) object.
pub const SURFACE: &str = "surface";

/// A world built from a scene, with the ids of what it holds.
#[derive(Debug, Clone)]
pub struct SceneWorld {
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

impl SceneWorld {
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
    /// target region with [`tamp_planner::random_obstacles`]: upright, random yaw,
    /// wholly inside the region, at least `obstacles.min_gap` apart. Names are
    /// `<type><k>` (`A1`, `A2`, `B1`, ...).
    pub fn place_obstacles(
        &mut self,
        scene: &Scene,
        rng: &mut dyn tamp_core::rand::Rng,
    ) -> Result<()> {
        let counts: Vec<(&str, u32)> = scene
            .obstacles
            .count
            .iter()
            .map(|(k, n)| (k.as_str(), *n))
            .collect();
        let obstacles = random_obstacles(scene, &counts, rng).map_err(|e| match e {
            SceneTaskError::UnknownType(t) => Error::UnknownObject {
                what: format!("obstacle type `{t}`"),
            },
            _ => Error::BadParameter {
                what: "obstacles.count",
                value: counts.iter().map(|(_, n)| f64::from(*n)).sum(),
                expected: "few enough obstacles to fit the region with min_gap",
            },
        })?;
        self.add_obstacles(&obstacles)
    }

    /// Adds box obstacles at their initial poses as movable objects.
    pub fn add_obstacles(&mut self, obstacles: &[ObstacleSpec]) -> Result<()> {
        for o in obstacles {
            let shape = Shape::Box {
                half_extents: o.size / 2.0,
            };
            let id = self.world.add_movable(&o.name, &shape, o.initial)?;
            self.obstacles.push(id);
        }
        Ok(())
    }
}

/// The geometric task rules of the scene's surface, with each strip's swept box
/// `region.swept_height` high over the strip itself.
pub fn task_rules(scene: &Scene) -> Result<TaskRules> {
    let s = &scene.surface;
    let swept = scene
        .strips()
        .iter()
        .map(|k| SweptBox::new(&k.start, &k.end, k.width, scene.region.swept_height))
        .collect::<Result<Vec<_>>>()?;
    TaskRules::new(
        [s.center[0], s.center[1]],
        [s.size[0] / 2.0, s.size[1] / 2.0],
        scene.surface_height(),
        swept,
    )
}
