//! The task planner's view of the test bed's geometry: a collision world per task
//! state and arm (geom-gjk), the rules behind [`TaskGeometry`], and the strip planner
//! behind [`StripPlanner`] (motion-rrt's [`ToolLinePlanner`]).

use super::bed::*;
use anyhow::{Context, Result};
use geom_gjk::{
    ArmChecker, CheckerOptions, CollisionWorld, ObjectFilter, ObjectId, RobotCollider, RobotId,
    SweptBox, TaskRules,
};
use kin_urdf::RobotModel;
use motion_rrt::{StripConfig, ToolLineConstraint, ToolLinePlanner};
use nalgebra::Vector3;
use std::sync::Arc;
use tamp_core::planning::{MotionCheck, MotionValidator, PlanError, StateValidator, Termination};
use tamp_core::rand::Rng;
use tamp_core::{Pose, Shape};
use tamp_planner::{ArmId, ObstacleState, StripPlanner, TaskGeometry, TaskSpec, TaskState};

/// The collision world of one job: the table, the surface, both arms and the job's
/// obstacles, as seen by each arm.
pub struct TestbedGeometry<'a> {
    bed: &'a Testbed,
    spec: TaskSpec,
    /// Worlds by the arm that moves (the wiper's has the surface lowered).
    worlds: [CollisionWorld; 2],
    robots: [RobotId; 2],
    obstacles: Vec<ObjectId>,
    swept: Vec<SweptBox>,
    /// Per strip: the gripper arm against the space the wiper needs above it.
    wiper_space: Vec<ArmChecker>,
    options: CheckerOptions,
    gap: f64,
    /// How every obstacle is modelled (but one the hand closes on).
    margins: Inflate,
    /// With a height margin: the gripper arm against the surface raised by it.
    gripper_floor: Option<Box<dyn MotionValidator + Send + Sync>>,
    /// The gripper's hand and fingers (the primitives rigidly attached to its tool
    /// link), in the tool frame: the tool rule holds them against the table and the
    /// surface as well as against the obstacles.
    hand: Vec<(Pose, Arc<geom_gjk::Collider>)>,
}

/// How an obstacle box is modelled: `shrink` smaller on every side (a resting box does
/// not touch the surface), then `xy` larger in the plane and `up` taller (its bottom
/// stays where it is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inflate {
    /// Taken off every side (m).
    pub shrink: f64,
    /// Added to both sides along the box's x and y (m).
    pub xy: f64,
    /// Added to the top (m).
    pub up: f64,
}

impl Inflate {
    /// `shrink` smaller on every side, nothing added.
    pub fn shrunk(shrink: f64) -> Self {
        Self {
            shrink,
            xy: 0.0,
            up: 0.0,
        }
    }

    /// The box of full size `size` (centred at its pose) so modelled: a box, or with
    /// `up` the convex hull of its corners with the top raised.
    pub fn shape(&self, size: &Vector3<f64>) -> Shape {
        let h = size / 2.0;
        let (hx, hy) = (h.x - self.shrink + self.xy, h.y - self.shrink + self.xy);
        let (lo, hi) = (-(h.z - self.shrink), h.z - self.shrink + self.up);
        if self.up == 0.0 {
            return Shape::Box {
                half_extents: Vector3::new(hx, hy, hi),
            };
        }
        let points = (0..8)
            .map(|c| {
                nalgebra::Point3::new(
                    if c & 1 == 0 { -hx } else { hx },
                    if c & 2 == 0 { -hy } else { hy },
                    if c & 4 == 0 { lo } else { hi },
                )
            })
            .collect();
        Shape::Convex { points }
    }
}

/// The primitives of `collider` rigidly attached to link `tool_link`, posed in that
/// link's frame (measured at `q_ref`; they do not depend on it).
fn tool_parts(
    collider: &RobotCollider,
    tool_link: usize,
    q_ref: &[f64],
) -> Result<Vec<(Pose, Arc<geom_gjk::Collider>)>> {
    let kin = collider.kinematics();
    let mut poses = vec![Pose::identity(); kin.num_links()];
    kin.link_poses(q_ref, &mut poses)?;
    let inv = poses[tool_link].inverse();
    Ok(collider
        .parts()
        .iter()
        .filter(|p| collider.rigidly_attached(p.link, tool_link))
        .map(|p| (inv * poses[p.link] * p.origin, Arc::clone(&p.collider)))
        .collect())
}

/// The table, the surface (lowered by `surface_drop`), both arms at home and the job's
/// obstacles, obstacle `i` modelled as `inflate(i)` says.
fn build_world(
    bed: &Testbed,
    spec: &TaskSpec,
    surface_drop: f64,
    inflate: impl Fn(usize) -> Inflate,
) -> geom_gjk::Result<(CollisionWorld, [RobotId; 2], Vec<ObjectId>)> {
    let homes = ArmId::BOTH.map(|id| spec.arms[id.index()].home.as_slice());
    let colliders = ArmId::BOTH.map(|id| &bed.arm(id).collider);
    bed.world_with(
        colliders,
        &spec.obstacles,
        homes,
        [0.0, -surface_drop],
        inflate,
    )
}

impl Testbed {
    /// The arms' collision models without their margins: every primitive
    /// [`MODEL_MARGIN`] smaller (radii, half lengths, box half extents), except the
    /// sponge's, whose box is only 2 mm larger than the sponge on its sides and not at
    /// all on its contact face (docs/robots.md). What the execution check counts as a
    /// collision is then a collision of the parts themselves.
    pub fn true_colliders(&self) -> Result<[Arc<RobotCollider>; 2]> {
        Ok([
            self.true_collider_without(ArmId::Wiper, &[])?,
            self.true_collider_without(ArmId::Gripper, &[])?,
        ])
    }

    /// The true collision model of arm `id` (see [`Testbed::true_colliders`]) without
    /// the primitives of the links named in `links`.
    pub fn true_collider_without(&self, id: ArmId, links: &[String]) -> Result<Arc<RobotCollider>> {
        {
            let a = self.arm(id);
            let mut g = a.collider.geometry().clone();
            g.shapes.retain(|s| {
                g.link_names
                    .get(s.link)
                    .is_none_or(|n| !links.iter().any(|l| l == n))
            });
            let names = g.link_names.clone();
            for s in &mut g.shapes {
                if names
                    .get(s.link)
                    .is_some_and(|n| a.pad_link.as_deref() == Some(n))
                {
                    continue;
                }
                let less = |x: &mut f64| *x = (*x - MODEL_MARGIN).max(1e-4);
                match &mut s.shape {
                    Shape::Sphere { radius } | Shape::Capsule { radius, .. } => less(radius),
                    Shape::Cylinder {
                        half_length,
                        radius,
                    } => {
                        less(half_length);
                        less(radius);
                    }
                    Shape::Box { half_extents } => half_extents.iter_mut().for_each(less),
                    Shape::Convex { .. } => {}
                }
            }
            Ok(Arc::new(
                RobotCollider::from_kinematics((*a.model).clone(), &g)
                    .with_context(|| format!("true collision model of {}", a.name))?,
            ))
        }
    }

    /// A collision world of the scene: the table and the surface raised by `offsets`
    /// (negative: lowered), both arms at `arms` (by [`ArmId::index`]) with the collision
    /// models `colliders`, and `obstacles` at their `initial` poses, obstacle `i`
    /// modelled as `inflate(i)` says. The planner's worlds (the arms' own models) and
    /// the execution check (the models without margins) are both built here.
    pub fn world_with(
        &self,
        colliders: [&Arc<RobotCollider>; 2],
        obstacles: &[tamp_planner::ObstacleSpec],
        arms: [&[f64]; 2],
        offsets: [f64; 2],
        inflate: impl Fn(usize) -> Inflate,
    ) -> geom_gjk::Result<(CollisionWorld, [RobotId; 2], Vec<ObjectId>)> {
        let scene = &self.scene;

        let mut w = CollisionWorld::new();
        let mut table = scene.table.pose();
        table.translation.z += offsets[0];
        w.add_static(
            "table",
            &Shape::Box {
                half_extents: scene.table.half_extents(),
            },
            table,
        )?;
        let mut surface = scene.surface.pose();
        surface.translation.z += offsets[1];
        w.add_static(
            "surface",
            &Shape::Box {
                half_extents: scene.surface.half_extents(),
            },
            surface,
        )?;
        let mut ids = Vec::with_capacity(2);
        for id in ArmId::BOTH {
            let a = self.arm(id);
            ids.push(w.add_robot(
                &a.name,
                Arc::clone(colliders[id.index()]),
                a.base,
                arms[id.index()],
            )?);
        }
        let robots = [ids[0], ids[1]];
        let mut objects = Vec::new();
        for (i, o) in obstacles.iter().enumerate() {
            objects.push(w.add_movable(&o.name, &inflate(i).shape(&o.size), o.initial)?);
        }
        Ok((w, robots, objects))
    }
}

impl<'a> TestbedGeometry<'a> {
    pub(crate) fn new(bed: &'a Testbed, spec: &TaskSpec, margins: Vector3<f64>) -> Result<Self> {
        let scene = &bed.scene;
        let margins = Inflate {
            shrink: OBSTACLE_SHRINK,
            xy: margins.x.max(margins.y),
            up: margins.z,
        };
        let (wiper_world, robots, obstacles) = build_world(bed, spec, PAD_ALLOWANCE, |_| margins)?;
        let (gripper_world, _, _) = build_world(bed, spec, 0.0, |_| margins)?;
        // the wiper sweeps its own footprint: its width across the strip, which may
        // exceed the strip's, and half its length beyond each end
        let [wiper_width, wiper_length] = bed.arm(ArmId::Wiper).tool_extent;
        let strips: Vec<_> = scene
            .strips()
            .into_iter()
            .map(|mut s| {
                let d = s.direction() * (wiper_length / 2.0);
                s.start -= d;
                s.end += d;
                s.width = s.width.max(wiper_width);
                s
            })
            .collect();
        let swept = strips
            .iter()
            .map(|s| SweptBox::new(&s.start, &s.end, s.width, spec.swept_height))
            .collect::<geom_gjk::Result<Vec<_>>>()?;
        let options = CheckerOptions::default();
        let gripper = bed.arm(ArmId::Gripper);
        // a checker of the gripper arm against one static shape
        let gripper_against = |name: &str, shape: &Shape, pose: Pose| -> Result<ArmChecker> {
            let mut w = CollisionWorld::new();
            w.add_static(name, shape, pose)?;
            let id = w.add_robot(
                &gripper.name,
                Arc::clone(&gripper.collider),
                gripper.base,
                &spec.arms[ArmId::Gripper.index()].home,
            )?;
            Ok(ArmChecker::new(&w, id, options)?)
        };
        let mut wiper_space = Vec::new();
        for s in &strips {
            let space = SweptBox::new(&s.start, &s.end, s.width, WIPER_SPACE_HEIGHT)?;
            wiper_space.push(gripper_against(
                "wiper space",
                space.collider().shape(),
                *space.pose(),
            )?);
        }
        // the gripper arm's links (not what it carries) keep the height margin from the
        // surface too: its primitives carry MODEL_MARGIN already, the rest is a floor
        let lift = margins.up - MODEL_MARGIN;
        let gripper_floor = if lift > 0.0 {
            let mut floor = scene.surface.pose();
            floor.translation.z += lift;
            let slab = Shape::Box {
                half_extents: scene.surface.half_extents(),
            };
            Some(fast(gripper_against("surface margin", &slab, floor)?))
        } else {
            None
        };
        let hand = tool_parts(
            &gripper.collider,
            gripper.tool_link,
            &spec.arms[ArmId::Gripper.index()].home,
        )?;
        Ok(Self {
            bed,
            spec: spec.clone(),
            worlds: [wiper_world, gripper_world],
            robots,
            obstacles,
            swept,
            wiper_space,
            options,
            gap: scene.obstacles.min_gap.min(0.005),
            margins,
            gripper_floor,
            hand,
        })
    }

    /// The world as in `state`, for motions of `arm`.
    pub fn world(&self, state: &TaskState, arm: ArmId) -> geom_gjk::Result<CollisionWorld> {
        let mut w = self.worlds[arm.index()].clone();
        self.pose_world(&mut w, state)?;
        Ok(w)
    }

    /// Puts the arms and the obstacles of `w` where `state` has them.
    fn pose_world(&self, w: &mut CollisionWorld, state: &TaskState) -> geom_gjk::Result<()> {
        for id in ArmId::BOTH {
            w.set_robot_configuration(self.robots[id.index()], state.arm(id))?;
        }
        let gripper = self.bed.arm(ArmId::Gripper);
        for (i, o) in state.obstacles.iter().enumerate() {
            match o {
                ObstacleState::Resting { pose } => w.set_object_pose(self.obstacles[i], *pose)?,
                ObstacleState::Held { grasp, .. } => {
                    let touch: Vec<&str> = gripper.touch_links.iter().map(String::as_str).collect();
                    w.attach(
                        self.obstacles[i],
                        self.robots[ArmId::Gripper.index()],
                        &gripper.tool_name,
                        grasp.inverse(),
                        &touch,
                    )?;
                }
            }
        }
        Ok(())
    }
}

impl TestbedGeometry<'_> {
    /// `v`, and for the gripper arm with a height margin also its floor check.
    fn with_floor<'b>(
        &'b self,
        arm: ArmId,
        v: Box<dyn MotionValidator + 'b>,
    ) -> Box<dyn MotionValidator + 'b> {
        match (&self.gripper_floor, arm) {
            (Some(floor), ArmId::Gripper) => Box::new(Both(v, floor.as_ref())),
            _ => v,
        }
    }
}

/// The batched checker of `c`'s snapshot (it accepts exactly the states `c` accepts,
/// eight at a time), or `c` itself where its kinematics give no kinematic tree.
fn fast(c: ArmChecker) -> Box<dyn MotionValidator + Send + Sync> {
    match geom_gjk::BatchChecker::from_checker(&c) {
        Ok(b) => Box::new(b),
        Err(_) => Box::new(c),
    }
}

/// Valid where both validators are.
struct Both<'b>(Box<dyn MotionValidator + 'b>, &'b dyn MotionValidator);

impl StateValidator for Both<'_> {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.0.is_valid(q) && self.1.is_valid(q)
    }
}

impl MotionValidator for Both<'_> {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        match (self.0.check_motion(a, b), self.1.check_motion(a, b)) {
            (MotionCheck::Valid, MotionCheck::Valid) => MotionCheck::Valid,
            (MotionCheck::Invalid { last_valid: x }, MotionCheck::Invalid { last_valid: y }) => {
                MotionCheck::Invalid {
                    last_valid: x.min(y),
                }
            }
            (c @ MotionCheck::Invalid { .. }, _) | (_, c @ MotionCheck::Invalid { .. }) => c,
        }
    }
}

/// A validator that rejects everything: what a world that could not be built offers.
struct Reject(usize);

impl StateValidator for Reject {
    fn dof(&self) -> usize {
        self.0
    }
    fn is_valid(&self, _q: &[f64]) -> bool {
        false
    }
}

impl MotionValidator for Reject {
    fn check_motion(&self, _a: &[f64], _b: &[f64]) -> MotionCheck {
        MotionCheck::Invalid { last_valid: 0.0 }
    }
}

impl TaskGeometry for TestbedGeometry<'_> {
    fn motion_validator<'b>(
        &'b self,
        state: &TaskState,
        arm: ArmId,
    ) -> Box<dyn MotionValidator + 'b> {
        let dof = self.bed.arm(arm).model.dof();
        match self
            .world(state, arm)
            .and_then(|w| ArmChecker::new(&w, self.robots[arm.index()], self.options))
        {
            Ok(c) => self.with_floor(arm, fast(c)),
            Err(_) => Box::new(Reject(dof)),
        }
    }

    fn contact_validator<'b>(
        &'b self,
        state: &TaskState,
        arm: ArmId,
        obstacle: usize,
    ) -> Box<dyn MotionValidator + 'b> {
        let dof = self.bed.arm(arm).model.dof();
        let drop = if arm == ArmId::Wiper {
            PAD_ALLOWANCE
        } else {
            0.0
        };
        // the obstacle the hand closes on: its contact allowance, not the margins
        let world = build_world(self.bed, &self.spec, drop, |i| {
            if i == obstacle {
                Inflate::shrunk(CONTACT_SHRINK)
            } else {
                self.margins
            }
        })
        .and_then(|(mut w, _, _)| {
            self.pose_world(&mut w, state)?;
            Ok(w)
        });
        // stepped exactly at the resolution: the tool comes within the contact allowance
        // of the obstacle, where the batched checker's bounds cannot certify a piece
        match world.and_then(|w| ArmChecker::new(&w, self.robots[arm.index()], self.options)) {
            Ok(c) => self.with_floor(arm, Box::new(c)),
            Err(_) => Box::new(Reject(dof)),
        }
    }

    fn place_clear(&self, state: &TaskState, obstacle: usize, pose: &Pose) -> bool {
        self.world(state, ArmId::Gripper)
            .and_then(|w| {
                self.bed
                    .rules
                    .place_ok(&w, self.obstacles[obstacle], pose, self.gap)
            })
            .unwrap_or(false)
    }

    fn grasp_clear(&self, state: &TaskState, obstacle: usize, tool: &Pose) -> bool {
        let gripper = self.bed.arm(ArmId::Gripper);
        // the hand and fingers must also stay clear of the table and the surface (a
        // side grasp closing up and down would put a finger under the obstacle); the
        // static objects are where the job's base world has them
        let statics = ObjectFilter {
            skip_movable: true,
            ..Default::default()
        };
        let world = &self.worlds[ArmId::Gripper.index()];
        let above = tool.translation.z > self.bed.rules.surface_height()
            && self.hand.iter().all(|(local, c)| {
                matches!(
                    world.shape_within(c, &(tool * local), 0.0, statics),
                    Ok(false)
                )
            });
        above
            && self
                .world(state, ArmId::Gripper)
                .and_then(|w| {
                    self.bed
                        .rules
                        .tool_ok(&w, &gripper.tool, tool, &[self.obstacles[obstacle]])
                })
                .unwrap_or(false)
    }

    fn wiper_clear(&self, state: &TaskState, tool: &Pose) -> bool {
        let wiper = self.bed.arm(ArmId::Wiper);
        self.world(state, ArmId::Wiper)
            .and_then(|w| self.bed.rules.tool_ok(&w, &wiper.tool, tool, &[]))
            .unwrap_or(false)
    }

    fn strip_clear(&self, state: &TaskState, strip: usize, _height: f64) -> bool {
        let Some(b) = self.swept.get(strip) else {
            return false;
        };
        let gripper_clear = self
            .wiper_space
            .get(strip)
            .is_some_and(|c| matches!(c.collides(state.arm(ArmId::Gripper)), Ok(false)));
        gripper_clear
            && self
                .world(state, ArmId::Wiper)
                .and_then(|w| TaskRules::swept_box_clear(&w, b, &[]))
                .unwrap_or(false)
    }

    fn obstacle_clear_of_strip(
        &self,
        obstacle: usize,
        pose: &Pose,
        strip: usize,
        _height: f64,
    ) -> bool {
        let Some(b) = self.swept.get(strip) else {
            return false;
        };
        let mut w = self.worlds[ArmId::Gripper.index()].clone();
        if w.set_object_pose(self.obstacles[obstacle], *pose).is_err() {
            return false;
        }
        let others: Vec<ObjectId> = self
            .obstacles
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != obstacle)
            .map(|(_, id)| *id)
            .collect();
        TaskRules::swept_box_clear(&w, b, &others).unwrap_or(false)
    }
}

/// The wiper's constrained strip motion through motion-rrt's strip planner: the tool
/// on the strip's line with its axis along the surface normal.
pub struct StripAdapter {
    pub(crate) model: Arc<RobotModel>,
    pub(crate) tool_link: usize,
    pub(crate) base: Pose,
    pub(crate) config: StripConfig,
    /// The pad's contact face (m): along the tool's x (across the strip) and y.
    pub(crate) pad: [f64; 2],
    /// The strips' width (m): the pad must span it at every waypoint.
    pub(crate) width: f64,
}

impl StripAdapter {
    /// The first waypoint of `path` where the pad, turned about the tool axis as the
    /// path has it there, spans less than the strip's width across the line along
    /// `dir` (base frame): the constraint leaves that turn free, and a pad turned too
    /// far leaves the strip's edges unwiped.
    fn short_of_width(&self, path: &[Vec<f64>], dir: &Vector3<f64>) -> Option<usize> {
        use tamp_core::Kinematics as _;
        let along = dir.normalize();
        path.iter()
            .position(|q| match self.model.link_pose(q, self.tool_link) {
                Ok(p) => {
                    let (x, y, z) = (
                        p.rotation * Vector3::x(),
                        p.rotation * Vector3::y(),
                        p.rotation * Vector3::z(),
                    );
                    let across = z.cross(&along).normalize();
                    let span =
                        self.pad[0] * x.dot(&across).abs() + self.pad[1] * y.dot(&across).abs();
                    span < self.width - 1e-6
                }
                Err(_) => true,
            })
    }
}

impl StripPlanner for StripAdapter {
    fn plan_strip(
        &self,
        q_start: &[f64],
        start: &Pose,
        end: &Pose,
        validator: &dyn MotionValidator,
        termination: &Termination,
        rng: &mut dyn Rng,
    ) -> Result<Vec<Vec<f64>>, PlanError> {
        let inv = self.base.inverse();
        let (s, e) = (inv * start, inv * end);
        let dir = e.translation.vector - s.translation.vector;
        let axis = s.rotation * Vector3::z();
        let bad = |err: motion_rrt::Error| PlanError::BadProblem(err.to_string());
        let constraint = ToolLineConstraint::new(
            Arc::clone(&self.model),
            self.tool_link,
            Pose::identity(),
            s.translation.vector,
            dir,
            axis,
            1e-3,
            0.05,
        )
        .map_err(bad)?;
        let mut planner =
            ToolLinePlanner::new(Arc::new(constraint), self.config.clone()).map_err(bad)?;
        let path = planner
            .plan(q_start, &e.translation.vector, validator, termination, rng)
            .map(|p| p.path)
            .map_err(bad)?;
        match self.short_of_width(&path, &dir) {
            None => Ok(path),
            Some(k) => Err(PlanError::BadProblem(format!(
                "the pad turns at waypoint {k} of the strip and no longer spans its {:.3} m",
                self.width
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_strip_path_whose_pad_does_not_span_the_strip_is_refused() {
        use tamp_core::{InverseKinematics, Kinematics};
        let root = crate::repo_root();
        let bed = Testbed::load(
            &root.join("assets/scenes/testbed.toml"),
            &root.join("assets/models"),
        )
        .expect("the bundled test bed");
        let spec = TaskSpec::from_scene(&bed.scene, Vec::new()).expect("spec");
        let geometry = bed.geometry(&spec).expect("geometry");
        let validator = geometry.motion_validator(&TaskState::initial(&spec), ArmId::Wiper);
        let strip = &spec.strips[1];
        let (start, end) = (
            strip.tool_pose(&strip.start, false),
            strip.tool_pose(&strip.end, false),
        );
        let w = bed.arm(ArmId::Wiper);
        let mut rng = <rand_pcg::Pcg64Mcg as tamp_core::rand::SeedableRng>::seed_from_u64(1);
        let q0 =
            w.ik.solve(
                &(w.base.inverse() * start),
                Some(&spec.arms[0].home),
                &mut rng,
            )
            .expect("the strip's start is reachable")
            .q;
        let term = Termination::timeout(std::time::Duration::from_secs(2));
        let adapter = bed.strip_planner();
        let path = adapter
            .plan_strip(&q0, &start, &end, &*validator, &term, &mut rng)
            .expect("the 10 cm strip under the 14 cm pad");
        let dir = w.base.inverse().rotation * strip.direction();
        assert_eq!(adapter.short_of_width(&path, &dir), None);
        // the pad turned a quarter about the tool axis (the last joint): 5 cm across
        let turned: Vec<Vec<f64>> = path
            .iter()
            .map(|q| {
                let mut q = q.clone();
                q[5] += std::f64::consts::FRAC_PI_2;
                q
            })
            .collect();
        let z =
            |q: &[f64]| w.model.link_pose(q, w.tool_link).expect("pose").rotation * Vector3::z();
        assert!(
            (z(&turned[0]) - z(&path[0])).norm() < 1e-9,
            "the last joint turns about the tool axis"
        );
        assert_eq!(adapter.short_of_width(&turned, &dir), Some(0));
        // a strip wider than the pad: no path spans it
        let wide = StripAdapter {
            width: 0.15,
            ..bed.strip_planner()
        };
        let e = wide
            .plan_strip(&q0, &start, &end, &*validator, &term, &mut rng)
            .expect_err("wider than the pad");
        assert!(e.to_string().contains("no longer spans"), "{e}");
    }

    #[test]
    fn inflation_grows_boxes_in_the_plane_and_upward_only() {
        let size = Vector3::new(0.10, 0.05, 0.05);
        let Shape::Box { half_extents: h } = Inflate::shrunk(0.001).shape(&size) else {
            panic!("a shrunk box stays a box");
        };
        assert!((h - Vector3::new(0.049, 0.024, 0.024)).norm() < 1e-12);
        let grown = Inflate {
            shrink: 0.001,
            xy: 0.005,
            up: 0.01,
        };
        let Shape::Convex { points } = grown.shape(&size) else {
            panic!("a box grown upward is a hull");
        };
        let (lo, hi) = points
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.z), b.max(p.z)));
        // the bottom stays 1 mm above the surface, the top rises by 1 cm
        assert!(
            (lo + 0.024).abs() < 1e-12 && (hi - 0.034).abs() < 1e-12,
            "{lo} {hi}"
        );
        let xmax = points.iter().map(|p| p.x).fold(f64::MIN, f64::max);
        assert!((xmax - 0.054).abs() < 1e-12);
        assert!(tamp_core::Shape::Convex { points }.is_valid());
    }
}
