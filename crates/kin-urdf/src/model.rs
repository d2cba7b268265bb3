//! [`RobotModel`]: a URDF compiled into flat arrays for allocation-free kinematics.
//!
//! Every link keeps its URDF frame. For kinematics each non-root link is a *node*: a
//! constant joint-origin transform from its parent link (as a quaternion and a
//! translation) followed by the joint motion. For dynamics, links connected by fixed
//! joints are folded into one rigid *body* per movable joint (plus the fixed root), as
//! Pinocchio does.

use crate::loader::{self, Description, JointKind, MimicJoint};
use crate::{Error, LoadOptions, LoadReport, LoadWarning, Result};
use nalgebra::{Matrix3, Matrix6xX, Quaternion, Translation3, UnitQuaternion, Vector3};
use std::path::Path;
use tamp_core::{JointLimits, LinkShape, Pose, RobotGeometry};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum NodeKind {
    Fixed,
    Revolute,
    Prismatic,
}

/// One non-root link for kinematics.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Node {
    pub parent: usize,
    /// Rotation of the joint origin in the parent link frame.
    pub rot: Quaternion<f64>,
    /// `rot * (0, axis)`: with it the joint rotation is `c rot + s rot_axis`.
    pub rot_axis: Quaternion<f64>,
    /// Translation of the joint origin in the parent link frame.
    pub trans: Vector3<f64>,
    /// Axis in the link frame.
    pub axis: Vector3<f64>,
    /// The axis in the parent frame (prismatic displacement direction).
    pub dir: Vector3<f64>,
    pub kind: NodeKind,
    /// Index into `q` (movable nodes only).
    pub q: usize,
}

/// Mass properties about a body's frame origin: mass, first moment `h = m c`, and the
/// rotational inertia about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SpatialInertia {
    pub m: f64,
    pub h: Vector3<f64>,
    pub ibar: Matrix3<f64>,
}

impl SpatialInertia {
    pub(crate) fn zero() -> Self {
        Self {
            m: 0.0,
            h: Vector3::zeros(),
            ibar: Matrix3::zeros(),
        }
    }
}

/// One rigid body of the dynamics tree (a movable joint's child with everything fixed
/// to it).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Body {
    /// Parent body (0 = the fixed root).
    pub parent: usize,
    /// Joint frame rotation in the parent body frame, and the Rodrigues terms
    /// `r0 [a]x`, `r0 [a]x^2`: `R(q) = r0 + sin q b1 + (1 - cos q) b2`.
    pub r0: Matrix3<f64>,
    pub b1: Matrix3<f64>,
    pub b2: Matrix3<f64>,
    /// Joint frame origin in the parent body frame.
    pub t0: Vector3<f64>,
    /// `r0 a` (prismatic displacement direction, parent body axes).
    pub dir: Vector3<f64>,
    /// Joint axis in the body frame.
    pub axis: Vector3<f64>,
    pub prismatic: bool,
    /// The axis is exactly +z: `R(q) = r0 Rz(q)` by columns (the common case).
    pub z_axis: bool,
    pub inertia: SpatialInertia,
}

/// A robot model: kinematic tree, joint limits, mass properties and collision
/// primitives, read from a URDF.
///
/// Joint order (`q`): movable joints depth-first from the root link, children in file
/// order. Mimic joints are read and reported by [`RobotModel::mimic_joints`] but are
/// treated as ordinary independent joints (they have their own entry in `q`; keeping
/// them coupled is the caller's business, e.g. by locking them with
/// [`RobotModel::with_locked_joints`]).
#[derive(Debug, Clone)]
pub struct RobotModel {
    pub(crate) desc: Description,
    pub(crate) link_names: Vec<String>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) limits: Vec<JointLimits>,
    /// `nodes[i]` for link `i`; `nodes[0]` (the root) is unused.
    pub(crate) nodes: Vec<Node>,
    /// `chain[chain_start[i]..chain_start[i + 1]]`: links from below the root to `i`.
    pub(crate) chain: Vec<usize>,
    pub(crate) chain_start: Vec<usize>,
    /// `bodies[0]` is the root; body `k + 1` carries joint `k`.
    pub(crate) bodies: Vec<Body>,
    pub(crate) armature: Vec<f64>,
    pub(crate) gravity: Vector3<f64>,
    /// Link index of each movable joint's child.
    pub(crate) joint_link: Vec<usize>,
}

impl RobotModel {
    /// Reads a URDF file with the default [`LoadOptions`]: mesh collisions become
    /// convex hulls, `package://` paths are searched in `ROS_PACKAGE_PATH`, relative
    /// paths are relative to the file's folder. What was approximated or skipped is in
    /// [`RobotModel::load_report`].
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_urdf_file_with(path, &LoadOptions::default()).map(|(m, _)| m)
    }

    /// Reads URDF text with the default [`LoadOptions`] (relative mesh paths do not
    /// resolve: there is no folder; see [`RobotModel::from_urdf_str_with`]).
    pub fn from_urdf_str(xml: &str) -> Result<Self> {
        Self::from_urdf_str_with(xml, None, &LoadOptions::default()).map(|(m, _)| m)
    }

    /// Reads a URDF file with explicit options; returns the model and the report of
    /// every collision element that was approximated (meshes made convex) or skipped.
    ///
    /// ```no_run
    /// use kin_urdf::{LoadOptions, RobotModel};
    /// let opts = LoadOptions::new().with_package("example-robot-data", "/data/example-robot-data");
    /// let (robot, report) = RobotModel::from_urdf_file_with("ur5_robot.urdf", &opts)?;
    /// eprint!("{report}");
    /// # Ok::<(), kin_urdf::Error>(())
    /// ```
    pub fn from_urdf_file_with(
        path: impl AsRef<Path>,
        opts: &LoadOptions,
    ) -> Result<(Self, LoadReport)> {
        let path = path.as_ref();
        let xml = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        let base = path.parent().filter(|p| !p.as_os_str().is_empty());
        let base = base.unwrap_or(Path::new("."));
        Self::from_urdf_str_with(&xml, Some(base), opts)
    }

    /// Reads URDF text with explicit options; relative mesh paths are relative to
    /// `base_dir` (unresolved when `None`).
    pub fn from_urdf_str_with(
        xml: &str,
        base_dir: Option<&Path>,
        opts: &LoadOptions,
    ) -> Result<(Self, LoadReport)> {
        let desc = loader::parse(xml, base_dir, opts)?;
        let report = desc.report.clone();
        Ok((Self::compile(desc)?, report))
    }

    pub(crate) fn compile(desc: Description) -> Result<Self> {
        let nl = desc.links.len();
        let link_names: Vec<String> = desc.links.iter().map(|l| l.name.clone()).collect();
        let mut joint_names = Vec::new();
        let mut limits = Vec::new();
        let mut joint_link = Vec::new();
        let mut nodes = Vec::with_capacity(nl);
        // Root placeholder.
        nodes.push(Node {
            parent: 0,
            rot: Quaternion::identity(),
            rot_axis: Quaternion::new(0.0, 0.0, 0.0, 1.0),
            trans: Vector3::zeros(),
            axis: Vector3::z(),
            dir: Vector3::z(),
            kind: NodeKind::Fixed,
            q: 0,
        });
        for (i, j) in desc.joints.iter().enumerate().skip(1) {
            let Some(j) = j else {
                return Err(Error::Cycle {
                    link: desc.links[i].name.clone(),
                });
            };
            let kind = match j.kind {
                JointKind::Fixed => NodeKind::Fixed,
                JointKind::Revolute | JointKind::Continuous => NodeKind::Revolute,
                JointKind::Prismatic => NodeKind::Prismatic,
            };
            let q = joint_names.len();
            if kind != NodeKind::Fixed {
                joint_names.push(j.name.clone());
                limits.push(j.limits);
                joint_link.push(i);
            }
            let rot = *j.origin.rotation.quaternion();
            nodes.push(Node {
                parent: j.parent,
                rot,
                rot_axis: rot * Quaternion::from_imag(j.axis),
                trans: j.origin.translation.vector,
                axis: j.axis,
                dir: j.origin.rotation * j.axis,
                kind,
                q,
            });
        }
        let mut chain = Vec::new();
        let mut chain_start = Vec::with_capacity(nl + 1);
        let mut tmp = Vec::new();
        for i in 0..nl {
            chain_start.push(chain.len());
            tmp.clear();
            let mut l = i;
            while l != 0 {
                tmp.push(l);
                l = nodes[l].parent;
            }
            chain.extend(tmp.iter().rev());
        }
        chain_start.push(chain.len());

        // Dynamics bodies: fold fixed links into their parent's body.
        let mut body_of = vec![0usize; nl];
        let mut in_body = vec![Pose::identity(); nl];
        let mut bodies = vec![Body {
            parent: 0,
            r0: Matrix3::identity(),
            b1: Matrix3::zeros(),
            b2: Matrix3::zeros(),
            t0: Vector3::zeros(),
            dir: Vector3::zeros(),
            axis: Vector3::z(),
            prismatic: false,
            z_axis: false,
            inertia: SpatialInertia::zero(),
        }];
        for (i, j) in desc.joints.iter().enumerate().skip(1) {
            let Some(j) = j else { continue };
            let p = j.parent;
            let origin_in_body = in_body[p] * j.origin;
            if j.kind.is_movable() {
                let r0 = origin_in_body.rotation.to_rotation_matrix().into_inner();
                let ax = j.axis.cross_matrix();
                body_of[i] = bodies.len();
                bodies.push(Body {
                    parent: body_of[p],
                    r0,
                    b1: r0 * ax,
                    b2: r0 * ax * ax,
                    t0: origin_in_body.translation.vector,
                    dir: r0 * j.axis,
                    axis: j.axis,
                    prismatic: j.kind == JointKind::Prismatic,
                    z_axis: j.axis == Vector3::z(),
                    inertia: SpatialInertia::zero(),
                });
            } else {
                body_of[i] = body_of[p];
                in_body[i] = origin_in_body;
            }
        }
        for (i, link) in desc.links.iter().enumerate() {
            let b = &mut bodies[body_of[i]].inertia;
            let inl = &link.inertial;
            if inl.mass == 0.0 && inl.inertia.iter().all(|x| *x == 0.0) {
                continue;
            }
            let r = in_body[i].rotation.to_rotation_matrix().into_inner();
            let c = in_body[i] * nalgebra::Point3::from(inl.com);
            let c = c.coords;
            let icom = r * inl.inertia * r.transpose();
            b.m += inl.mass;
            b.h += inl.mass * c;
            b.ibar +=
                icom + inl.mass * (Matrix3::identity() * c.norm_squared() - c * c.transpose());
        }
        let n = joint_names.len();
        Ok(Self {
            desc,
            link_names,
            joint_names,
            limits,
            nodes,
            chain,
            chain_start,
            bodies,
            armature: vec![0.0; n],
            gravity: Vector3::new(0.0, 0.0, -9.81),
            joint_link,
        })
    }

    /// The robot's name (the `<robot name>` attribute).
    pub fn name(&self) -> &str {
        &self.desc.name
    }

    /// Number of movable joints.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Non-fatal findings of the loader: meshes made convex, collision elements
    /// skipped (the warnings of [`RobotModel::load_report`]).
    pub fn warnings(&self) -> &[LoadWarning] {
        &self.desc.report.warnings
    }

    /// The loader's report: every collision element approximated or skipped.
    pub fn load_report(&self) -> &LoadReport {
        &self.desc.report
    }

    /// The mimic relations of the URDF. They are *not* enforced: every mimic joint is
    /// an ordinary independent joint of `q`.
    pub fn mimic_joints(&self) -> &[MimicJoint] {
        &self.desc.mimics
    }

    /// Rotor armature per joint (added to the mass matrix diagonal).
    pub fn armature(&self) -> &[f64] {
        &self.armature
    }

    /// Index in `q` of the joint called `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joint_names.iter().position(|n| n == name)
    }

    /// Index of the child link of joint `joint` (in `q` order).
    pub fn joint_link(&self, joint: usize) -> Option<usize> {
        self.joint_link.get(joint).copied()
    }

    /// Index of the link called `name`, or a typed error.
    pub fn link_id(&self, name: &str) -> Result<usize> {
        self.link_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::UnknownName {
                kind: "link",
                name: name.to_owned(),
            })
    }

    /// Index of the parent link of link `link` (`None` for the root).
    pub fn parent_link(&self, link: usize) -> Option<usize> {
        (link != 0 && link < self.nodes.len()).then(|| self.nodes[link].parent)
    }

    /// A copy with rotor armature `armature` (one non-negative value per joint).
    pub fn with_armature(&self, armature: &[f64]) -> Result<Self> {
        if armature.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                what: "armature",
                expected: self.dof(),
                got: armature.len(),
            });
        }
        for (i, &a) in armature.iter().enumerate() {
            if !a.is_finite() || a < 0.0 {
                return Err(Error::OutOfRange {
                    what: format!("armature of `{}`", self.joint_names[i]),
                    value: a,
                    min: 0.0,
                    max: f64::INFINITY,
                });
            }
        }
        let mut m = self.clone();
        m.armature = armature.to_vec();
        Ok(m)
    }

    /// A copy with gravity `g` (root axes, m/s^2; default `[0, 0, -9.81]`).
    pub fn with_gravity(&self, g: Vector3<f64>) -> Result<Self> {
        if !g.iter().all(|x| x.is_finite()) {
            return Err(Error::NonFinite {
                location: "gravity".into(),
            });
        }
        let mut m = self.clone();
        m.gravity = g;
        Ok(m)
    }

    /// A copy with the acceleration limit of each named joint replaced.
    pub fn with_acceleration_limits(&self, limits: &[(&str, f64)]) -> Result<Self> {
        let mut m = self.clone();
        for &(name, a) in limits {
            let i = self.joint_index(name).ok_or_else(|| Error::UnknownName {
                kind: "joint",
                name: name.to_owned(),
            })?;
            if a.is_nan() || a <= 0.0 {
                return Err(Error::OutOfRange {
                    what: format!("acceleration limit of `{name}`"),
                    value: a,
                    min: 0.0,
                    max: f64::INFINITY,
                });
            }
            m.limits[i].acceleration = a;
        }
        Ok(m)
    }

    /// A reduced model in which each named joint is fixed at the given value (within its
    /// limits). Links, link order and geometry are unchanged; the remaining joints keep
    /// their order, and their armature.
    pub fn with_locked_joints(&self, locked: &[(&str, f64)]) -> Result<Self> {
        let mut desc = self.desc.clone();
        for &(name, value) in locked {
            let Some(j) = desc
                .joints
                .iter_mut()
                .flatten()
                .find(|j| j.name == name && j.kind.is_movable())
            else {
                return Err(Error::UnknownName {
                    kind: "joint",
                    name: name.to_owned(),
                });
            };
            let lim = j.limits;
            if !value.is_finite() || (j.kind != JointKind::Continuous && !lim.contains(value)) {
                return Err(Error::OutOfRange {
                    what: format!("locked value of `{name}`"),
                    value,
                    min: lim.lower,
                    max: lim.upper,
                });
            }
            let motion = match j.kind {
                JointKind::Prismatic => Pose::from_parts(
                    Translation3::from(j.axis * value),
                    UnitQuaternion::identity(),
                ),
                _ => Pose::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_scaled_axis(j.axis * value),
                ),
            };
            j.origin *= motion;
            j.kind = JointKind::Fixed;
        }
        let mut m = Self::compile(desc)?;
        m.gravity = self.gravity;
        for (i, name) in m.joint_names.iter().enumerate() {
            if let Some(k) = self.joint_index(name) {
                m.armature[i] = self.armature[k];
                m.limits[i] = self.limits[k];
            }
        }
        Ok(m)
    }

    /// The URDF's collision shapes per link, with their origins in the link frame:
    /// primitives as written, meshes as convex hulls (or parts; see
    /// [`RobotModel::load_report`]). No pairs are allowed.
    pub fn geometry(&self) -> RobotGeometry {
        let mut shapes = Vec::new();
        for (i, l) in self.desc.links.iter().enumerate() {
            for (origin, shape) in &l.collisions {
                shapes.push(LinkShape {
                    link: i,
                    origin: *origin,
                    shape: shape.clone(),
                });
            }
        }
        RobotGeometry {
            link_names: self.link_names.clone(),
            shapes,
            allowed: Default::default(),
        }
    }

    /// Pairs of links directly connected by a joint (parent, child), by name.
    pub fn adjacent_links(&self) -> Vec<(&str, &str)> {
        (1..self.nodes.len())
            .map(|i| {
                (
                    self.link_names[self.nodes[i].parent].as_str(),
                    self.link_names[i].as_str(),
                )
            })
            .collect()
    }

    /// Transform of link `node` relative to its parent for joint value `q`.
    #[inline(always)]
    pub(crate) fn local(&self, node: &Node, q: &[f64]) -> (Quaternion<f64>, Vector3<f64>) {
        match node.kind {
            NodeKind::Fixed => (node.rot, node.trans),
            NodeKind::Revolute => {
                let (s, c) = crate::math::sin_cos(0.5 * q[node.q]);
                (node.rot * c + node.rot_axis * s, node.trans)
            }
            NodeKind::Prismatic => (node.rot, node.trans + node.dir * q[node.q]),
        }
    }

    /// Forward kinematics of all links into `poses` (sizes unchecked).
    #[inline]
    pub(crate) fn fk_unchecked(&self, q: &[f64], poses: &mut [Pose]) {
        poses[0] = Pose::identity();
        for i in 1..self.nodes.len() {
            let node = &self.nodes[i];
            let (lr, lt) = self.local(node, q);
            let parent = poses[node.parent];
            let pr = parent.rotation.quaternion();
            let rot = pr * lr;
            let pos = parent.translation.vector + rotate(pr, &lt);
            poses[i] =
                Pose::from_parts(Translation3::from(pos), UnitQuaternion::new_unchecked(rot));
        }
    }

    /// Pose of `link` and its frame Jacobian at `q` (unchecked sizes). Only the chain
    /// from the root to `link` is evaluated.
    #[inline]
    pub(crate) fn pose_jacobian_unchecked(
        &self,
        q: &[f64],
        link: usize,
        jac: &mut Matrix6xX<f64>,
    ) -> Pose {
        jac.fill(0.0);
        let mut rot = Quaternion::identity();
        let mut pos = Vector3::zeros();
        let chain = &self.chain[self.chain_start[link]..self.chain_start[link + 1]];
        for &l in chain {
            let node = &self.nodes[l];
            let (lr, lt) = self.local(node, q);
            pos += rotate(&rot, &lt);
            rot *= lr;
            match node.kind {
                NodeKind::Fixed => {}
                NodeKind::Revolute => {
                    let w = rotate(&rot, &node.axis);
                    let mut col = jac.column_mut(node.q);
                    col.fixed_rows_mut::<3>(0).copy_from(&pos);
                    col.fixed_rows_mut::<3>(3).copy_from(&w);
                }
                NodeKind::Prismatic => {
                    let d = rotate(&rot, &node.axis);
                    jac.column_mut(node.q).fixed_rows_mut::<3>(0).copy_from(&d);
                }
            }
        }
        for &l in chain {
            let node = &self.nodes[l];
            if node.kind == NodeKind::Revolute {
                let mut col = jac.column_mut(node.q);
                let w: Vector3<f64> = col.fixed_rows::<3>(3).into_owned();
                let pj: Vector3<f64> = col.fixed_rows::<3>(0).into_owned();
                col.fixed_rows_mut::<3>(0).copy_from(&w.cross(&(pos - pj)));
            }
        }
        Pose::from_parts(Translation3::from(pos), UnitQuaternion::new_unchecked(rot))
    }

    /// Pose of link `link` and its frame Jacobian at `q` in one pass (the cheapest way
    /// to get both, used by the IK solver).
    pub fn pose_and_jacobian(
        &self,
        q: &[f64],
        link: usize,
        jac: &mut Matrix6xX<f64>,
    ) -> tamp_core::Result<Pose> {
        tamp_core::error::check_vector("q", q, self.dof())?;
        self.check_link(link)?;
        if jac.ncols() != self.dof() {
            *jac = Matrix6xX::zeros(self.dof());
        }
        Ok(self.pose_jacobian_unchecked(q, link, jac))
    }

    /// Pose of one link at `q`, evaluating only its chain (no buffer needed).
    pub fn frame_pose(&self, q: &[f64], link: usize) -> tamp_core::Result<Pose> {
        tamp_core::error::check_vector("q", q, self.dof())?;
        self.check_link(link)?;
        Ok(self.chain_pose_unchecked(q, link))
    }

    #[inline]
    pub(crate) fn chain_pose_unchecked(&self, q: &[f64], link: usize) -> Pose {
        let mut rot = Quaternion::identity();
        let mut pos = Vector3::zeros();
        for &l in &self.chain[self.chain_start[link]..self.chain_start[link + 1]] {
            let (lr, lt) = self.local(&self.nodes[l], q);
            pos += rotate(&rot, &lt);
            rot *= lr;
        }
        Pose::from_parts(Translation3::from(pos), UnitQuaternion::new_unchecked(rot))
    }

    fn check_link(&self, link: usize) -> tamp_core::Result<()> {
        if link >= self.nodes.len() {
            return Err(tamp_core::Error::IndexOutOfRange {
                what: "link",
                index: link,
                len: self.nodes.len(),
            });
        }
        Ok(())
    }
}

/// `q v q*` for a unit quaternion `q`.
#[inline(always)]
pub(crate) fn rotate(q: &Quaternion<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let u = q.imag();
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(&t)
}

impl tamp_core::Kinematics for RobotModel {
    fn dof(&self) -> usize {
        self.joint_names.len()
    }
    fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    fn joint_limits(&self) -> &[JointLimits] {
        &self.limits
    }
    fn link_names(&self) -> &[String] {
        &self.link_names
    }
    fn num_links(&self) -> usize {
        self.link_names.len()
    }
    fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> tamp_core::Result<()> {
        tamp_core::error::check_vector("q", q, self.dof())?;
        if poses.len() != self.nodes.len() {
            return Err(tamp_core::Error::DimensionMismatch {
                what: "poses",
                expected: self.nodes.len(),
                got: poses.len(),
            });
        }
        self.fk_unchecked(q, poses);
        Ok(())
    }
    fn jacobian(&self, q: &[f64], link: usize, jac: &mut Matrix6xX<f64>) -> tamp_core::Result<()> {
        self.pose_and_jacobian(q, link, jac).map(|_| ())
    }
    fn link_pose(&self, q: &[f64], link: usize) -> tamp_core::Result<Pose> {
        self.frame_pose(q, link)
    }
    fn kinematic_tree(&self) -> Option<tamp_core::KinematicTree> {
        use tamp_core::{TreeJoint, TreeLink};
        let links = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                if i == 0 {
                    return TreeLink {
                        parent: 0,
                        origin: Pose::identity(),
                        joint: TreeJoint::Fixed,
                    };
                }
                let (index, axis) = (n.q, n.axis);
                TreeLink {
                    parent: n.parent,
                    origin: Pose::from_parts(
                        Translation3::from(n.trans),
                        UnitQuaternion::new_normalize(n.rot),
                    ),
                    joint: match n.kind {
                        NodeKind::Fixed => TreeJoint::Fixed,
                        NodeKind::Revolute => TreeJoint::Revolute { index, axis },
                        NodeKind::Prismatic => TreeJoint::Prismatic { index, axis },
                    },
                }
            })
            .collect();
        Some(tamp_core::KinematicTree { links })
    }
}
