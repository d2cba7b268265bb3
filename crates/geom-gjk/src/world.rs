//! The collision world: static objects, movable objects (that can be moved, attached to
//! a robot link with a grasp transform, and detached), and robots standing at base poses
//! with a current configuration.
//!
//! Queries between objects (intersection, distance, closest points, contact) go through
//! parry3d-f64's GJK/EPA and always see the current state: moving an object or a robot
//! changes the next answer. A [`crate::ArmChecker`] is a *snapshot* of the world
//! around one arm, built for speed; rebuild it after changing the world.
//!
//! An attached object's world pose is `base * link_pose(q) * grasp` at its robot's
//! current configuration; [`CollisionWorld::attach_here`] picks the grasp that keeps the
//! object where it is, and [`CollisionWorld::detach`] leaves it where it is.

use crate::collider::{Collider, check_pose, point_from_parry, vector_from_parry, within};
use crate::robot::RobotCollider;
use crate::{Error, Result};
use nalgebra::{Point3, Vector3};
use std::sync::Arc;
use tamp_core::{Pose, Shape};

/// Handle of an object in a [`CollisionWorld`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ObjectId(pub(crate) u32);

/// Handle of a robot in a [`CollisionWorld`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RobotId(pub(crate) u32);

impl ObjectId {
    /// The index of the object in insertion order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl RobotId {
    /// The index of the robot in insertion order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Whether an object can move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectKind {
    /// Fixed forever (table, whiteboard).
    Static,
    /// Can be moved, attached and detached (the obstacles on the surface).
    Movable,
}

/// How an object is carried by a robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Attachment {
    /// The robot carrying it.
    pub robot: RobotId,
    /// The link it is fixed to.
    pub link: usize,
    /// Pose of the object in the link frame.
    pub grasp: Pose,
    /// Links it may touch (besides the link it is fixed to and the links rigidly
    /// attached to that one), e.g. the fingers.
    pub touch_links: Vec<usize>,
}

#[derive(Debug, Clone)]
pub(crate) struct Object {
    pub(crate) name: String,
    pub(crate) collider: Arc<Collider>,
    pub(crate) kind: ObjectKind,
    pub(crate) pose: Pose,
    pub(crate) attached: Option<Attachment>,
}

#[derive(Debug, Clone)]
pub(crate) struct RobotEntry {
    pub(crate) name: String,
    pub(crate) model: Arc<RobotCollider>,
    pub(crate) base: Pose,
    pub(crate) q: Vec<f64>,
    /// World poses of the links at `q`.
    pub(crate) link_world: Vec<Pose>,
}

/// Which objects a shape query looks at.
#[derive(Debug, Clone, Copy, Default)]
pub struct ObjectFilter<'a> {
    /// Leave out static objects.
    pub skip_static: bool,
    /// Leave out movable objects (attached or not).
    pub skip_movable: bool,
    /// Leave out objects attached to a robot.
    pub skip_attached: bool,
    /// Leave out these objects.
    pub ignore: &'a [ObjectId],
}

impl ObjectFilter<'_> {
    /// Only the movable objects lying in the world (not attached), less `ignore`.
    pub fn obstacles(ignore: &[ObjectId]) -> ObjectFilter<'_> {
        ObjectFilter {
            skip_static: true,
            skip_movable: false,
            skip_attached: true,
            ignore,
        }
    }
    fn accepts(&self, id: ObjectId, o: &Object) -> bool {
        !(self.skip_static && o.kind == ObjectKind::Static
            || self.skip_movable && o.kind == ObjectKind::Movable
            || self.skip_attached && o.attached.is_some()
            || self.ignore.contains(&id))
    }
}

/// The closest points of two objects, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClosestPoints {
    /// The objects intersect.
    Intersecting,
    /// The closest points, on the first and on the second object.
    WithinMargin(Point3<f64>, Point3<f64>),
    /// Farther apart than the margin asked for.
    Disjoint,
}

/// A contact between two objects, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Point on the first object.
    pub point1: Point3<f64>,
    /// Point on the second object.
    pub point2: Point3<f64>,
    /// Unit normal pointing from the first object toward the second.
    pub normal: Vector3<f64>,
    /// Signed distance: negative is penetration depth.
    pub dist: f64,
}

/// Static and movable objects, and robots at their base poses and configurations.
#[derive(Debug, Clone, Default)]
pub struct CollisionWorld {
    pub(crate) objects: Vec<Object>,
    pub(crate) robots: Vec<RobotEntry>,
}

impl CollisionWorld {
    /// An empty world.
    pub fn new() -> Self {
        Self::default()
    }

    fn add(&mut self, name: &str, shape: &Shape, pose: Pose, kind: ObjectKind) -> Result<ObjectId> {
        if self.objects.iter().any(|o| o.name == name) {
            return Err(Error::DuplicateName { name: name.into() });
        }
        check_pose(&format!("object `{name}`"), &pose)?;
        let collider = Arc::new(Collider::new(&format!("object `{name}`"), shape)?);
        self.objects.push(Object {
            name: name.into(),
            collider,
            kind,
            pose,
            attached: None,
        });
        Ok(ObjectId((self.objects.len() - 1) as u32))
    }

    /// Adds a static object (never moves) at world pose `pose`.
    pub fn add_static(&mut self, name: &str, shape: &Shape, pose: Pose) -> Result<ObjectId> {
        self.add(name, shape, pose, ObjectKind::Static)
    }

    /// Adds a movable object at world pose `pose`.
    pub fn add_movable(&mut self, name: &str, shape: &Shape, pose: Pose) -> Result<ObjectId> {
        self.add(name, shape, pose, ObjectKind::Movable)
    }

    fn obj(&self, id: ObjectId) -> Result<&Object> {
        self.objects
            .get(id.index())
            .ok_or_else(|| Error::UnknownObject {
                what: format!("#{}", id.0),
            })
    }

    fn robot_entry(&self, id: RobotId) -> Result<&RobotEntry> {
        self.robots
            .get(id.index())
            .ok_or_else(|| Error::UnknownRobot {
                what: format!("#{}", id.0),
            })
    }

    /// The id of the object called `name`.
    pub fn object_id(&self, name: &str) -> Result<ObjectId> {
        self.objects
            .iter()
            .position(|o| o.name == name)
            .map(|i| ObjectId(i as u32))
            .ok_or_else(|| Error::UnknownObject {
                what: format!("`{name}`"),
            })
    }

    /// Every object id, in insertion order.
    pub fn object_ids(&self) -> impl Iterator<Item = ObjectId> + '_ {
        (0..self.objects.len()).map(|i| ObjectId(i as u32))
    }

    /// The name of an object.
    pub fn object_name(&self, id: ObjectId) -> Result<&str> {
        Ok(&self.obj(id)?.name)
    }

    /// The kind of an object.
    pub fn object_kind(&self, id: ObjectId) -> Result<ObjectKind> {
        Ok(self.obj(id)?.kind)
    }

    /// The collider of an object.
    pub fn collider(&self, id: ObjectId) -> Result<&Arc<Collider>> {
        Ok(&self.obj(id)?.collider)
    }

    /// How the object is carried, if it is.
    pub fn attachment(&self, id: ObjectId) -> Result<Option<&Attachment>> {
        Ok(self.obj(id)?.attached.as_ref())
    }

    /// The current world pose of an object (carried objects follow their link).
    pub fn object_pose(&self, id: ObjectId) -> Result<Pose> {
        let o = self.obj(id)?;
        Ok(self.pose_of(o))
    }

    pub(crate) fn pose_of(&self, o: &Object) -> Pose {
        match &o.attached {
            None => o.pose,
            Some(a) => self.robots[a.robot.index()].link_world[a.link] * a.grasp,
        }
    }

    /// Moves a movable, unattached object to world pose `pose`.
    pub fn set_object_pose(&mut self, id: ObjectId, pose: Pose) -> Result<()> {
        let o = self.obj(id)?;
        check_pose(&format!("object `{}`", o.name), &pose)?;
        if o.kind == ObjectKind::Static {
            return Err(Error::WrongObjectState {
                name: o.name.clone(),
                reason: "a static object cannot move",
            });
        }
        if o.attached.is_some() {
            return Err(Error::WrongObjectState {
                name: o.name.clone(),
                reason: "an attached object moves with its robot; detach it first",
            });
        }
        self.objects[id.index()].pose = pose;
        Ok(())
    }

    /// Adds a robot standing at world pose `base`, at configuration `q`.
    pub fn add_robot(
        &mut self,
        name: &str,
        model: Arc<RobotCollider>,
        base: Pose,
        q: &[f64],
    ) -> Result<RobotId> {
        if self.robots.iter().any(|r| r.name == name) {
            return Err(Error::DuplicateName { name: name.into() });
        }
        check_pose(&format!("base of robot `{name}`"), &base)?;
        let mut entry = RobotEntry {
            name: name.into(),
            link_world: vec![Pose::identity(); model.kinematics().num_links()],
            model,
            base,
            q: Vec::new(),
        };
        Self::update_entry(&mut entry, q)?;
        self.robots.push(entry);
        Ok(RobotId((self.robots.len() - 1) as u32))
    }

    fn update_entry(e: &mut RobotEntry, q: &[f64]) -> Result<()> {
        let kin = e.model.kinematics();
        tamp_core::error::check_vector("q", q, kin.dof())?;
        kin.link_poses(q, &mut e.link_world)?;
        for p in &mut e.link_world {
            *p = e.base * *p;
        }
        e.q = q.to_vec();
        Ok(())
    }

    /// The id of the robot called `name`.
    pub fn robot_id(&self, name: &str) -> Result<RobotId> {
        self.robots
            .iter()
            .position(|r| r.name == name)
            .map(|i| RobotId(i as u32))
            .ok_or_else(|| Error::UnknownRobot {
                what: format!("`{name}`"),
            })
    }

    /// Every robot id.
    pub fn robot_ids(&self) -> impl Iterator<Item = RobotId> + '_ {
        (0..self.robots.len()).map(|i| RobotId(i as u32))
    }

    /// The collision model of a robot.
    pub fn robot(&self, id: RobotId) -> Result<&Arc<RobotCollider>> {
        Ok(&self.robot_entry(id)?.model)
    }

    /// The base pose of a robot.
    pub fn robot_base(&self, id: RobotId) -> Result<Pose> {
        Ok(self.robot_entry(id)?.base)
    }

    /// The current configuration of a robot.
    pub fn robot_configuration(&self, id: RobotId) -> Result<&[f64]> {
        Ok(&self.robot_entry(id)?.q)
    }

    /// Moves a robot to configuration `q` (carried objects follow).
    pub fn set_robot_configuration(&mut self, id: RobotId, q: &[f64]) -> Result<()> {
        self.robot_entry(id)?;
        Self::update_entry(&mut self.robots[id.index()], q)
    }

    /// The current world pose of a robot link.
    pub fn link_pose(&self, id: RobotId, link: &str) -> Result<Pose> {
        let r = self.robot_entry(id)?;
        let l = r.model.link(link)?;
        Ok(r.link_world[l])
    }

    /// Attaches a movable object to `link` of `robot` with `grasp` (the object's pose in
    /// the link frame); it may touch `touch_links` besides the link's own body.
    pub fn attach(
        &mut self,
        id: ObjectId,
        robot: RobotId,
        link: &str,
        grasp: Pose,
        touch_links: &[&str],
    ) -> Result<()> {
        let o = self.obj(id)?;
        check_pose(&format!("grasp of `{}`", o.name), &grasp)?;
        if o.kind == ObjectKind::Static {
            return Err(Error::WrongObjectState {
                name: o.name.clone(),
                reason: "a static object cannot be attached",
            });
        }
        if o.attached.is_some() {
            return Err(Error::WrongObjectState {
                name: o.name.clone(),
                reason: "already attached",
            });
        }
        let r = self.robot_entry(robot)?;
        let l = r.model.link(link)?;
        let touch = touch_links
            .iter()
            .map(|n| r.model.link(n))
            .collect::<Result<Vec<_>>>()?;
        self.objects[id.index()].attached = Some(Attachment {
            robot,
            link: l,
            grasp,
            touch_links: touch,
        });
        Ok(())
    }

    /// Attaches an object to `link` with the grasp that keeps its current world pose.
    /// Returns the grasp.
    pub fn attach_here(
        &mut self,
        id: ObjectId,
        robot: RobotId,
        link: &str,
        touch_links: &[&str],
    ) -> Result<Pose> {
        let here = self.object_pose(id)?;
        let lp = self.link_pose(robot, link)?;
        let grasp = lp.inverse() * here;
        self.attach(id, robot, link, grasp, touch_links)?;
        Ok(grasp)
    }

    /// Detaches an object; it stays at its current world pose, which is returned.
    pub fn detach(&mut self, id: ObjectId) -> Result<Pose> {
        let o = self.obj(id)?;
        if o.attached.is_none() {
            return Err(Error::WrongObjectState {
                name: o.name.clone(),
                reason: "not attached",
            });
        }
        let pose = self.pose_of(o);
        let o = &mut self.objects[id.index()];
        o.pose = pose;
        o.attached = None;
        Ok(pose)
    }

    fn pair(&self, a: ObjectId, b: ObjectId) -> Result<(&Collider, Pose, &Collider, Pose)> {
        let (oa, ob) = (self.obj(a)?, self.obj(b)?);
        Ok((
            &oa.collider,
            self.pose_of(oa),
            &ob.collider,
            self.pose_of(ob),
        ))
    }

    /// Whether two objects intersect (parry's exact test behind a sphere broad phase).
    pub fn intersects(&self, a: ObjectId, b: ObjectId) -> Result<bool> {
        let (ca, pa, cb, pb) = self.pair(a, b)?;
        within(ca, &pa, cb, &pb, 0.0)
    }

    /// Distance between two objects (0 when they intersect).
    pub fn distance(&self, a: ObjectId, b: ObjectId) -> Result<f64> {
        let (ca, pa, cb, pb) = self.pair(a, b)?;
        parry3d_f64::query::distance(
            &ca.parry_pose(&pa),
            ca.parry_shape().as_ref(),
            &cb.parry_pose(&pb),
            cb.parry_shape().as_ref(),
        )
        .map(|d| d.distance)
        .map_err(|e| Error::Unsupported(format!("{e:?}")))
    }

    /// The closest points of two objects if they are at most `max_dist` apart.
    pub fn closest_points(&self, a: ObjectId, b: ObjectId, max_dist: f64) -> Result<ClosestPoints> {
        if max_dist.is_nan() || max_dist < 0.0 {
            return Err(Error::BadParameter {
                what: "max_dist",
                value: max_dist,
                expected: ">= 0",
            });
        }
        let (ca, pa, cb, pb) = self.pair(a, b)?;
        let r = parry3d_f64::query::closest_points(
            &ca.parry_pose(&pa),
            ca.parry_shape().as_ref(),
            &cb.parry_pose(&pb),
            cb.parry_shape().as_ref(),
            max_dist,
        )
        .map_err(|e| Error::Unsupported(format!("{e:?}")))?;
        Ok(match r {
            parry3d_f64::query::ClosestPoints::Intersecting => ClosestPoints::Intersecting,
            parry3d_f64::query::ClosestPoints::WithinMargin(p1, p2) => {
                ClosestPoints::WithinMargin(point_from_parry(p1), point_from_parry(p2))
            }
            parry3d_f64::query::ClosestPoints::Disjoint => ClosestPoints::Disjoint,
        })
    }

    /// The contact of two objects if they are at most `prediction` apart (penetrating
    /// contacts have a negative `dist`).
    pub fn contact(&self, a: ObjectId, b: ObjectId, prediction: f64) -> Result<Option<Contact>> {
        if prediction.is_nan() || prediction < 0.0 {
            return Err(Error::BadParameter {
                what: "prediction",
                value: prediction,
                expected: ">= 0",
            });
        }
        let (ca, pa, cb, pb) = self.pair(a, b)?;
        let r = parry3d_f64::query::contact(
            &ca.parry_pose(&pa),
            ca.parry_shape().as_ref(),
            &cb.parry_pose(&pb),
            cb.parry_shape().as_ref(),
            prediction,
        )
        .map_err(|e| Error::Unsupported(format!("{e:?}")))?;
        Ok(r.map(|c| Contact {
            point1: point_from_parry(c.point1),
            point2: point_from_parry(c.point2),
            normal: vector_from_parry(c.normal1),
            dist: c.dist,
        }))
    }

    /// Whether `collider` at world pose `pose` comes within `margin` of any object the
    /// filter accepts.
    pub fn shape_within(
        &self,
        collider: &Collider,
        pose: &Pose,
        margin: f64,
        filter: ObjectFilter<'_>,
    ) -> Result<bool> {
        for (i, o) in self.objects.iter().enumerate() {
            if !filter.accepts(ObjectId(i as u32), o) {
                continue;
            }
            if within(collider, pose, &o.collider, &self.pose_of(o), margin)? {
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// The objects (that the filter accepts) intersecting `collider` at `pose`, into
    /// `out`.
    pub fn intersecting_objects(
        &self,
        collider: &Collider,
        pose: &Pose,
        filter: ObjectFilter<'_>,
        out: &mut Vec<ObjectId>,
    ) -> Result<()> {
        out.clear();
        for (i, o) in self.objects.iter().enumerate() {
            let id = ObjectId(i as u32);
            if filter.accepts(id, o) && within(collider, pose, &o.collider, &self.pose_of(o), 0.0)?
            {
                out.push(id);
            }
        }
        Ok(())
    }
}
