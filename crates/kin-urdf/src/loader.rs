//! URDF text -> validated tree description ([`Description`]): links in depth-first
//! order from the root (children in file order), one joint per non-root link, every
//! number checked finite, every inertia checked physical.

use crate::mesh::{self, HullError, MeshFormat};
use crate::package::{Resolved, Resolver};
use crate::report::{LoadOptions, LoadReport, LoadWarning, MeshMode, WarningKind};
use crate::{Error, Result};
use nalgebra::{Matrix3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use tamp_core::{JointLimits, Pose, Shape};

/// The kind of a joint as modelled here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rigid connection.
    Fixed,
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unbounded.
    Continuous,
    /// Translation along the axis.
    Prismatic,
}

impl JointKind {
    /// Whether the joint has a degree of freedom.
    pub fn is_movable(self) -> bool {
        !matches!(self, JointKind::Fixed)
    }
}

/// Mass properties of one link in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InertialDesc {
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the COM, link axes.
    pub inertia: Matrix3<f64>,
}

/// One link.
#[derive(Debug, Clone)]
pub(crate) struct LinkDesc {
    pub name: String,
    pub inertial: InertialDesc,
    pub collisions: Vec<(Pose, Shape)>,
}

/// A mimic relation as written in the URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct MimicJoint {
    /// The joint carrying the `<mimic>` tag.
    pub joint: String,
    /// The joint it follows.
    pub mimicked: String,
    /// `q_joint = multiplier * q_mimicked + offset`.
    pub multiplier: f64,
    /// Offset of the relation.
    pub offset: f64,
}

/// The joint into one (non-root) link.
#[derive(Debug, Clone)]
pub(crate) struct JointDesc {
    pub name: String,
    pub kind: JointKind,
    /// Parent link index (in [`Description::links`] order).
    pub parent: usize,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: Vector3<f64>,
    pub limits: JointLimits,
}

/// A validated kinematic tree.
#[derive(Debug, Clone)]
pub(crate) struct Description {
    pub name: String,
    /// Links in depth-first order; index 0 is the root.
    pub links: Vec<LinkDesc>,
    /// `joints[i]` is the joint into link `i` (`None` for the root).
    pub joints: Vec<Option<JointDesc>>,
    pub mimics: Vec<MimicJoint>,
    pub report: LoadReport,
}

fn finite3(v: &[f64; 3], location: impl FnOnce() -> String) -> Result<Vector3<f64>> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::new(v[0], v[1], v[2]))
    } else {
        Err(Error::NonFinite {
            location: location(),
        })
    }
}

fn finite(x: f64, location: impl FnOnce() -> String) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::NonFinite {
            location: location(),
        })
    }
}

/// URDF origin (xyz, rpy with R = Rz(yaw) Ry(pitch) Rx(roll)) as a pose.
fn origin_pose(o: &urdf_rs::Pose, what: &str) -> Result<Pose> {
    let xyz = finite3(&o.xyz, || format!("{what} origin xyz"))?;
    let rpy = finite3(&o.rpy, || format!("{what} origin rpy"))?;
    Ok(Pose::from_parts(
        Translation3::from(xyz),
        UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z),
    ))
}

/// Checks a rotational inertia (about the COM) for physical consistency.
pub(crate) fn check_inertia(link: &str, mass: f64, inertia: &Matrix3<f64>) -> Result<()> {
    let mut ev: Vec<f64> = inertia
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect();
    ev.sort_by(f64::total_cmp);
    let principal = [ev[0], ev[1], ev[2]];
    let fail = |reason| {
        Err(Error::NonPhysicalInertia {
            link: link.to_owned(),
            reason,
            mass,
            principal,
        })
    };
    let scale = ev[2].abs().max(1e-12);
    let tol = 1e-9 * scale;
    if mass < 0.0 {
        return fail("negative mass");
    }
    if mass > 0.0 {
        if principal[0] <= 0.0 {
            return fail("rotational inertia not positive definite");
        }
    } else if principal[0] < -tol {
        return fail("rotational inertia not positive semi-definite");
    }
    // Each principal moment at most the sum of the other two.
    if principal[2] > principal[0] + principal[1] + tol {
        return fail("principal moments violate the triangle inequality");
    }
    Ok(())
}

/// The shapes made from one mesh file at one scale, and what to report for each use.
type Converted = (Vec<Shape>, Vec<WarningKind>);

/// Per-load state for mesh collision elements: options, package look-ups, and the
/// shapes made from each (file, scale) so that a mesh used twice is read once.
pub(crate) struct MeshCtx<'a> {
    opts: &'a LoadOptions,
    resolver: Resolver<'a>,
    base_dir: Option<&'a Path>,
    cache: HashMap<(PathBuf, [u64; 3]), Converted>,
    report: LoadReport,
}

impl<'a> MeshCtx<'a> {
    pub(crate) fn new(
        opts: &'a LoadOptions,
        package_path: &'a crate::PackagePath,
        base_dir: Option<&'a Path>,
    ) -> Self {
        Self {
            opts,
            resolver: Resolver::new(package_path),
            base_dir,
            cache: HashMap::new(),
            report: LoadReport::default(),
        }
    }

    fn warn(&mut self, link: &str, collision: usize, kind: WarningKind) -> Result<()> {
        let w = LoadWarning {
            link: link.to_owned(),
            collision,
            kind,
        };
        if self.opts.strict_meshes && w.is_skip() {
            return Err(Error::MeshUnusable(Box::new(w)));
        }
        self.report.warnings.push(w);
        Ok(())
    }

    /// The shapes of one `<mesh>` element (empty when it is skipped; the report says why).
    fn mesh(
        &mut self,
        link: &str,
        collision: usize,
        filename: &str,
        scale: &Vector3<f64>,
    ) -> Result<Vec<Shape>> {
        if self.opts.mesh_mode == MeshMode::Skip {
            self.warn(
                link,
                collision,
                WarningKind::MeshSkipped {
                    filename: filename.to_owned(),
                },
            )?;
            return Ok(Vec::new());
        }
        let file = match self.resolver.resolve(filename, self.base_dir) {
            Resolved::Found(p) => p,
            Resolved::NotFound { searched, note } => {
                self.warn(
                    link,
                    collision,
                    WarningKind::MeshNotFound {
                        filename: filename.to_owned(),
                        searched,
                        note,
                    },
                )?;
                return Ok(Vec::new());
            }
            Resolved::UnsupportedScheme(_) => {
                self.warn(
                    link,
                    collision,
                    WarningKind::UnsupportedScheme {
                        filename: filename.to_owned(),
                    },
                )?;
                return Ok(Vec::new());
            }
        };
        let Some(format) = MeshFormat::from_path(&file) else {
            self.warn(
                link,
                collision,
                WarningKind::UnsupportedFormat {
                    filename: filename.to_owned(),
                    file,
                },
            )?;
            return Ok(Vec::new());
        };
        let key = (file.clone(), scale.map(f64::to_bits).into());
        if !self.cache.contains_key(&key) {
            let made = self.convert(&file, format, scale)?;
            self.cache.insert(key.clone(), made);
        }
        let (shapes, kinds) = self.cache[&key].clone();
        for k in kinds {
            self.warn(link, collision, k)?;
        }
        Ok(shapes)
    }

    /// Reads and converts one mesh file: the shapes and what to report.
    fn convert(&self, file: &Path, format: MeshFormat, scale: &Vector3<f64>) -> Result<Converted> {
        let m = mesh::read_mesh(file)?;
        let mut kinds: Vec<WarningKind> = m
            .notes
            .iter()
            .map(|n| WarningKind::MeshNote {
                file: file.to_owned(),
                message: n.clone(),
            })
            .collect();
        let degenerate = |HullError::Degenerate(reason)| WarningKind::DegenerateMesh {
            file: file.to_owned(),
            reason,
        };
        let shapes = match self.opts.mesh_mode {
            MeshMode::Decompose(params) => match mesh::decompose(&m, scale, &params) {
                Ok(parts) => {
                    kinds.push(WarningKind::MeshDecomposed {
                        file: file.to_owned(),
                        parts: parts.len(),
                        hull_points: parts.iter().map(Vec::len).sum(),
                        mesh_vertices: m.vertices.len(),
                        triangles: m.triangles.len(),
                    });
                    parts
                        .into_iter()
                        .map(|points| Shape::Convex { points })
                        .collect()
                }
                Err(e) => {
                    kinds.push(degenerate(e));
                    Vec::new()
                }
            },
            _ => match mesh::hull(&m.vertices, scale) {
                Ok(h) => {
                    kinds.push(if h.bounding_box_fallback {
                        WarningKind::MeshBoundingBox {
                            file: file.to_owned(),
                            mesh_vertices: m.vertices.len(),
                        }
                    } else {
                        WarningKind::MeshHull {
                            file: file.to_owned(),
                            format,
                            hull_points: h.points.len(),
                            mesh_vertices: m.vertices.len(),
                            triangles: m.triangles.len(),
                        }
                    });
                    vec![Shape::Convex { points: h.points }]
                }
                Err(e) => {
                    kinds.push(degenerate(e));
                    Vec::new()
                }
            },
        };
        Ok((shapes, kinds))
    }
}

fn geometry_shapes(
    g: &urdf_rs::Geometry,
    link: &str,
    collision: usize,
    ctx: &mut MeshCtx<'_>,
) -> Result<Vec<Shape>> {
    let bad = |reason: String| Error::InvalidGeometry {
        link: link.to_owned(),
        reason,
    };
    let loc = |what: &str| format!("link `{link}` collision {what}");
    let pos = |x: f64, what: &str| -> Result<f64> {
        let x = finite(x, || loc(what))?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(bad(format!("{what} = {x} must be positive")))
        }
    };
    Ok(vec![match g {
        urdf_rs::Geometry::Box { size } => {
            let s = finite3(size, || loc("box size"))?;
            for (i, x) in s.iter().enumerate() {
                if *x <= 0.0 {
                    return Err(bad(format!("box size[{i}] = {x} must be positive")));
                }
            }
            Shape::Box {
                half_extents: s * 0.5,
            }
        }
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            half_length: 0.5 * pos(*length, "cylinder length")?,
            radius: pos(*radius, "cylinder radius")?,
        },
        urdf_rs::Geometry::Capsule { radius, length } => {
            let l = finite(*length, || loc("capsule length"))?;
            if l < 0.0 {
                return Err(bad(format!("capsule length = {l} must not be negative")));
            }
            Shape::Capsule {
                half_length: 0.5 * l,
                radius: pos(*radius, "capsule radius")?,
            }
        }
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere {
            radius: pos(*radius, "sphere radius")?,
        },
        urdf_rs::Geometry::Mesh { filename, scale } => {
            let scale = match scale {
                Some(s) => finite3(s, || loc("mesh scale"))?,
                None => Vector3::repeat(1.0),
            };
            return ctx.mesh(link, collision, filename, &scale);
        }
    }])
}

/// Finds a `<joint type="...">` whose type URDF does not define, to turn urdf-rs'
/// generic parse error into [`Error::UnknownJointType`].
fn find_unknown_joint_type(xml: &str) -> Option<(String, String)> {
    const KNOWN: [&str; 7] = [
        "revolute",
        "continuous",
        "prismatic",
        "fixed",
        "floating",
        "planar",
        "spherical",
    ];
    let mut rest = xml;
    while let Some(at) = rest.find("<joint") {
        rest = &rest[at + 6..];
        let end = rest.find('>').unwrap_or(rest.len());
        let tag = &rest[..end];
        let attr = |name: &str| -> Option<String> {
            let mut t = tag;
            loop {
                let i = t.find(name)?;
                let before_ok = i == 0 || t[..i].ends_with(char::is_whitespace);
                let after = t[i + name.len()..].trim_start();
                t = &t[i + name.len()..];
                if !before_ok {
                    continue;
                }
                let Some(after) = after.strip_prefix('=') else {
                    continue;
                };
                let after = after.trim_start();
                let quote = after.chars().next()?;
                if quote != '"' && quote != '\'' {
                    return None;
                }
                let body = &after[1..];
                let close = body.find(quote)?;
                return Some(body[..close].to_owned());
            }
        };
        if let Some(ty) = attr("type")
            && !KNOWN.contains(&ty.trim())
        {
            return Some((attr("name").unwrap_or_default(), ty));
        }
    }
    None
}

/// Parses and validates URDF text. `base_dir` resolves relative mesh paths.
pub(crate) fn parse(xml: &str, base_dir: Option<&Path>, opts: &LoadOptions) -> Result<Description> {
    let robot = match urdf_rs::read_from_string(xml) {
        Ok(r) => r,
        Err(e) => {
            if let Some((joint, joint_type)) = find_unknown_joint_type(xml) {
                return Err(Error::UnknownJointType { joint, joint_type });
            }
            return Err(Error::MalformedXml {
                message: e.to_string(),
            });
        }
    };
    let package_path = opts.effective_package_path();
    let mut ctx = MeshCtx::new(opts, &package_path, base_dir);
    build(&robot, &mut ctx)
}

fn build(robot: &urdf_rs::Robot, ctx: &mut MeshCtx<'_>) -> Result<Description> {
    if robot.links.is_empty() {
        return Err(Error::NoLinks);
    }
    // Link name -> file index.
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(Error::DuplicateName {
                kind: "link",
                name: l.name.clone(),
            });
        }
    }
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    // For each file link: the file index of its parent joint.
    let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
    // For each file link: the file indices of child joints, in file order.
    let mut child_joints: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        if joint_names.insert(j.name.as_str(), ji).is_some() {
            return Err(Error::DuplicateName {
                kind: "joint",
                name: j.name.clone(),
            });
        }
        let lookup = |link: &str, role| {
            link_index
                .get(link)
                .copied()
                .ok_or_else(|| Error::MissingLink {
                    joint: j.name.clone(),
                    role,
                    link: link.to_owned(),
                })
        };
        let p = lookup(&j.parent.link, "parent")?;
        let c = lookup(&j.child.link, "child")?;
        if let Some(first) = parent_joint[c] {
            return Err(Error::MultipleParents {
                link: j.child.link.clone(),
                first: robot.joints[first].name.clone(),
                second: j.name.clone(),
            });
        }
        parent_joint[c] = Some(ji);
        child_joints[p].push(ji);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_joint[i].is_none())
        .collect();
    match roots.len() {
        0 => {
            return Err(Error::Cycle {
                link: robot.links[0].name.clone(),
            });
        }
        1 => {}
        _ => {
            return Err(Error::MultipleRoots {
                roots: roots.iter().map(|&i| robot.links[i].name.clone()).collect(),
            });
        }
    }
    // Depth-first order from the root, children in file order.
    let mut order: Vec<usize> = Vec::with_capacity(robot.links.len());
    let mut new_index = vec![usize::MAX; robot.links.len()];
    let mut stack = vec![roots[0]];
    while let Some(l) = stack.pop() {
        new_index[l] = order.len();
        order.push(l);
        for &ji in child_joints[l].iter().rev() {
            if let Some(&c) = link_index.get(robot.joints[ji].child.link.as_str()) {
                stack.push(c);
            }
        }
    }
    if order.len() != robot.links.len() {
        let unreached = (0..robot.links.len())
            .find(|&i| new_index[i] == usize::MAX)
            .unwrap_or(0);
        return Err(Error::Cycle {
            link: robot.links[unreached].name.clone(),
        });
    }

    let mut links = Vec::with_capacity(order.len());
    let mut joints = Vec::with_capacity(order.len());
    for &fi in &order {
        let l = &robot.links[fi];
        links.push(link_desc(l, ctx)?);
        joints.push(match parent_joint[fi] {
            None => None,
            Some(ji) => Some(joint_desc(
                &robot.joints[ji],
                new_index[link_index[robot.joints[ji].parent.link.as_str()]],
            )?),
        });
    }
    let mut mimics = Vec::new();
    for j in &robot.joints {
        if let Some(m) = &j.mimic {
            let multiplier = finite(m.multiplier.unwrap_or(1.0), || {
                format!("joint `{}` mimic multiplier", j.name)
            })?;
            let offset = finite(m.offset.unwrap_or(0.0), || {
                format!("joint `{}` mimic offset", j.name)
            })?;
            if !joint_names.contains_key(m.joint.as_str()) {
                return Err(Error::UnknownName {
                    kind: "joint",
                    name: m.joint.clone(),
                });
            }
            mimics.push(MimicJoint {
                joint: j.name.clone(),
                mimicked: m.joint.clone(),
                multiplier,
                offset,
            });
        }
    }
    Ok(Description {
        name: robot.name.clone(),
        links,
        joints,
        mimics,
        report: std::mem::take(&mut ctx.report),
    })
}

fn link_desc(l: &urdf_rs::Link, ctx: &mut MeshCtx<'_>) -> Result<LinkDesc> {
    let what = format!("link `{}` inertial", l.name);
    let origin = origin_pose(&l.inertial.origin, &what)?;
    let mass = finite(l.inertial.mass.value, || format!("{what} mass"))?;
    let i = &l.inertial.inertia;
    for (v, n) in [
        (i.ixx, "ixx"),
        (i.ixy, "ixy"),
        (i.ixz, "ixz"),
        (i.iyy, "iyy"),
        (i.iyz, "iyz"),
        (i.izz, "izz"),
    ] {
        finite(v, || format!("{what} inertia {n}"))?;
    }
    let local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    check_inertia(&l.name, mass, &local)?;
    let r = origin.rotation.to_rotation_matrix();
    let inertia = r.matrix() * local * r.matrix().transpose();
    let mut collisions = Vec::new();
    for (ci, c) in l.collision.iter().enumerate() {
        let pose = origin_pose(&c.origin, &format!("link `{}` collision", l.name))?;
        for shape in geometry_shapes(&c.geometry, &l.name, ci, ctx)? {
            collisions.push((pose, shape));
        }
    }
    Ok(LinkDesc {
        name: l.name.clone(),
        inertial: InertialDesc {
            mass,
            com: origin.translation.vector,
            inertia,
        },
        collisions,
    })
}

fn joint_desc(j: &urdf_rs::Joint, parent: usize) -> Result<JointDesc> {
    use urdf_rs::JointType as T;
    let kind = match j.joint_type {
        T::Fixed => JointKind::Fixed,
        T::Revolute => JointKind::Revolute,
        T::Continuous => JointKind::Continuous,
        T::Prismatic => JointKind::Prismatic,
        T::Floating | T::Planar | T::Spherical => {
            return Err(Error::UnsupportedJointType {
                joint: j.name.clone(),
                joint_type: format!("{:?}", j.joint_type).to_lowercase(),
            });
        }
    };
    let origin = origin_pose(&j.origin, &format!("joint `{}`", j.name))?;
    let axis = finite3(&j.axis.xyz, || format!("joint `{}` axis", j.name))?;
    let norm = axis.norm();
    if kind.is_movable() && norm < 1e-12 {
        return Err(Error::ZeroAxis {
            joint: j.name.clone(),
        });
    }
    let axis = if norm > 0.0 {
        axis / norm
    } else {
        Vector3::z()
    };
    let lim = &j.limit;
    let bad = |reason: String| Error::InvalidLimits {
        joint: j.name.clone(),
        reason,
    };
    for (v, n) in [
        (lim.lower, "lower"),
        (lim.upper, "upper"),
        (lim.effort, "effort"),
        (lim.velocity, "velocity"),
        (lim.acceleration, "acceleration"),
    ] {
        if v.is_nan() {
            return Err(Error::NonFinite {
                location: format!("joint `{}` limit {n}", j.name),
            });
        }
    }
    let limits = match kind {
        JointKind::Fixed => JointLimits::new(0.0, 0.0),
        JointKind::Continuous => JointLimits {
            lower: -std::f64::consts::PI,
            upper: std::f64::consts::PI,
            velocity: positive_or_inf(lim.velocity),
            acceleration: positive_or_inf(lim.acceleration),
            effort: positive_or_inf(lim.effort),
        },
        JointKind::Revolute | JointKind::Prismatic => {
            if lim.lower > lim.upper {
                return Err(bad(format!("lower {} > upper {}", lim.lower, lim.upper)));
            }
            JointLimits {
                lower: lim.lower,
                upper: lim.upper,
                velocity: positive_or_inf(lim.velocity),
                acceleration: positive_or_inf(lim.acceleration),
                effort: positive_or_inf(lim.effort),
            }
        }
    };
    if lim.velocity < 0.0 || lim.effort < 0.0 {
        return Err(bad(format!(
            "negative velocity ({}) or effort ({})",
            lim.velocity, lim.effort
        )));
    }
    Ok(JointDesc {
        name: j.name.clone(),
        kind,
        parent,
        origin,
        axis,
        limits,
    })
}

/// URDF writes 0 for "not given" in several limit fields; infinite means unbounded.
fn positive_or_inf(x: f64) -> f64 {
    if x > 0.0 { x } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_joint_type_is_found_in_raw_xml() {
        let xml = r#"<robot name="r"><link name="a"/><link name="b"/>
            <joint name="j" type="hinge"><parent link="a"/><child link="b"/></joint></robot>"#;
        assert_eq!(
            find_unknown_joint_type(xml),
            Some(("j".to_owned(), "hinge".to_owned()))
        );
        assert_eq!(
            find_unknown_joint_type("<joint type='fixed' name='x'>"),
            None
        );
    }

    #[test]
    fn triangle_inequality_is_checked() {
        let ok = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.5));
        assert!(check_inertia("l", 1.0, &ok).is_ok());
        let bad = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 2.5));
        assert!(matches!(
            check_inertia("l", 1.0, &bad),
            Err(Error::NonPhysicalInertia { .. })
        ));
        assert!(check_inertia("l", 0.0, &Matrix3::zeros()).is_ok());
        assert!(check_inertia("l", -1.0, &ok).is_err());
    }
}
