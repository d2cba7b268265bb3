//! A batched, vectorised clearance checker: eight configurations at a time in f32
//! lanes, with forward kinematics compiled from the arm's [`tamp_core::KinematicTree`].
//!
//! A [`BatchChecker`] is built from an [`ArmChecker`] (the same snapshot: parts,
//! environment, self pairs, padding, resolution) whose kinematics provide a
//! [`tamp_core::Kinematics::kinematic_tree`]. Like the [`crate::ClearanceChecker`] it
//! certifies segments by distance **lower bounds** (conservative advancement), but it
//! computes them for [`LANES`] configurations at once, each lane a configuration,
//! every operation an eight-wide f32 vector operation. Where the CPU has AVX2 and FMA
//! the lane operations are AVX2 instructions (through pulp's safe wrappers, checked
//! once per checker); elsewhere portable lane loops, which the compiler vectorises,
//! though not always across the lanes (across matrix entries it gathers, shuffles
//! and stalls on what it just stored, which made the batch 1.4x slower):
//!
//! - **Forward kinematics** per lane, link by link: `R = R_parent (r0 + sin q B1 +
//!   (1 - cos q) B2)` with a vectorised `sin`/`cos`;
//! - **The arm** is spheres and boxes: spheres and capsules are covered by spheres on
//!   their axis at most 0.3 radius apart (at most 1.2 % larger), cylinders by slabs,
//!   boxes stay boxes. Each covering sphere also has an *inner* radius (the largest
//!   ball about its centre inside the primitive), which gives **upper** bounds of
//!   distance as well;
//! - **The environment** is exact: signed distances from a point to a sphere, box,
//!   capsule or cylinder in closed form (a convex hull: its bounding sphere, lower
//!   bounds only). An arm box against a sphere is exact; against a box it is the
//!   separating-axis lower bound over the fifteen face and edge axes, against a
//!   capsule or cylinder the better of that bound for its bounding box and for its
//!   axis segment less its radius;
//! - **Self pairs:** capsule against capsule (a cylinder inside its capsule) by the
//!   distance of their segments, a box against spheres exactly, otherwise spheres;
//! - **Culling:** an environment item's bounding sphere and a link's sphere first,
//!   then the item against the link's sphere, each primitive's, the primitive's
//!   spheres; a level is skipped when every lane is already beyond what the piece of
//!   segment needs (half its travel, at most [`MAX_CAP`]) or beyond the best bound so
//!   far, and its bound is kept. Links are taken from the tip, and a batch stops at
//!   the first lane an upper bound proves in collision (most of a planner's extensions
//!   fail).
//!
//! f32 rounding is covered by [`BATCH_EPSILON`]: every lower bound is lowered and every
//! upper bound raised by it. A state is valid when every lower bound exceeds the
//! padding; it is invalid when an upper bound is below the padding (the exact model
//! then also has a distance below it); in between the [`ArmChecker`] decides exactly.
//! Both checkers therefore accept exactly the same states.
//!
//! **Segments** are certified as in the [`crate::ClearanceChecker`] (per link and per
//! link pair: the bounds at the two ends of a piece must add up to more than the most
//! its points can move over the piece), but sampled as a rake: the first batch puts
//! eight states evenly on the segment, and a piece that is not certified gets as many
//! evenly spaced states as its end bounds suggest (up to seven), gathered with the
//! other pieces of its level into batches of eight. A piece carries the bounds it has
//! yet to certify, and a batch computes only those of its pieces: once a link (or a
//! link pair) is certified on a piece, no state inside it computes that bound again.

mod bounds;
mod eval;
mod fk;
mod motion;
mod ops;

use bounds::*;
use fk::*;
use ops::*;

use crate::checker::{ArmChecker, group_pairs};
use crate::clearance::{Clearance, Counts, travel_coefficients};
use crate::{Error, Result};
use std::cell::RefCell;
use std::sync::Arc;
use tamp_core::{Kinematics, Shape, TreeJoint};

/// Configurations evaluated at once.
pub const LANES: usize = 8;

/// Margin covering the f32 rounding of the batched forward kinematics and distances
/// (m): lower bounds are lowered, upper bounds raised by it.
pub const BATCH_EPSILON: f64 = 5e-5;

/// Per-thread working memory.
#[derive(Default)]
struct Scratch {
    /// Joint values per joint, lanes.
    q: Vec<V>,
    rot: Vec<M3>,
    pos: Vec<V3>,
    /// Per link: its cover centre, placed this batch.
    lc: Vec<V3>,
    /// Sphere centres (base frame), placed lazily per part.
    sc: Vec<V3>,
    placed: Vec<u64>,
    /// Per part, placed lazily: its sphere's centre and its segment's end points.
    pc: Vec<V3>,
    pseg: Vec<(V3, V3)>,
    pc_gen: Vec<u64>,
    pseg_gen: Vec<u64>,
    /// Arm boxes placed lazily.
    boxes: Vec<PlacedBoxStore>,
    box_gen: Vec<u64>,
    generation: u64,
    /// An upper bound below this proves its lane in collision: the batch stops
    /// (`-inf`: never), and `invalid` says so.
    early: f32,
    invalid: bool,
    /// Per bound: the cap (what the pieces need) and the lower bounds found.
    caps: Vec<f32>,
    lo: Vec<V>,
    up: V,
    /// Per evaluated state: its `t` and bounds (`num_bounds` each, f64).
    arena: Vec<f64>,
    ts: Vec<f64>,
    /// Per evaluated state: cleared only by the exact check with no padding (its
    /// pieces are then checked step by step).
    stepped: Vec<bool>,
    /// Pieces `(state index at t0, state index at t1, mask)` of the current and next
    /// level; a mask (an offset into `masks`) holds the bounds the piece has yet to
    /// certify.
    level: Vec<(usize, usize, usize)>,
    next: Vec<(usize, usize, usize)>,
    masks: Vec<u64>,
    /// The bounds the current batch computes (a bit set).
    active: Vec<u64>,
    /// States waiting for a batch: `(t, piece width, mask)`.
    pending: Vec<(f64, f64, usize)>,
    travel: Vec<f64>,
    /// `|b - a|` per joint of the segment being checked.
    dq: Vec<f64>,
    qf: Vec<f64>,
}

#[derive(Clone, Copy)]
struct PlacedBoxStore {
    c: V3,
    rot: M3,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    crate::checker::with_local(&SCRATCH, f)
}

/// The most clearance a bound is looked into for (m): what lies farther from a link
/// keeps the bound of its culling sphere.
pub const MAX_CAP: f64 = 0.05;

/// The arm check of an [`ArmChecker`]'s snapshot, eight configurations at a time (see
/// the module docs). A [`StateValidator`] and a [`MotionValidator`], `Send + Sync`.
///
/// ```
/// use geom_gjk::{BatchChecker, CheckerOptions, CollisionWorld, RobotCollider};
/// use kin_urdf::RobotModel;
/// use nalgebra::Isometry3;
/// use std::sync::Arc;
/// use tamp_core::{MotionValidator, Shape, StateValidator};
///
/// // A two-link planar arm (links along x, 1 m each), a capsule on each link.
/// let urdf = r#"<robot name="arm">
///   <link name="base"/>
///   <link name="l1"><collision><origin xyz="0.5 0 0" rpy="0 1.5707963 0"/>
///     <geometry><capsule radius="0.05" length="0.8"/></geometry></collision></link>
///   <link name="l2"><collision><origin xyz="0.5 0 0" rpy="0 1.5707963 0"/>
///     <geometry><capsule radius="0.05" length="0.8"/></geometry></collision></link>
///   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
///     <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
///   <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
///     <origin xyz="1 0 0"/><axis xyz="0 0 1"/>
///     <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
/// </robot>"#;
/// let model = RobotModel::from_urdf_str(urdf).unwrap();
/// let geometry = model.geometry();
/// let robot = Arc::new(RobotCollider::from_kinematics(model, &geometry).unwrap());
/// let mut world = CollisionWorld::new();
/// let post = Shape::Cylinder { half_length: 0.5, radius: 0.1 };
/// world.add_static("post", &post, Isometry3::translation(1.5, 0.0, 0.0)).unwrap();
/// let id = world.add_robot("arm", robot, Isometry3::identity(), &[1.5, 0.0]).unwrap();
///
/// let checker = BatchChecker::new(&world, id, CheckerOptions::default()).unwrap();
/// assert!(!checker.is_valid(&[0.0, 0.0]));
/// assert!(checker.is_valid(&[1.5, 0.0]));
/// // the straight motion sweeps the arm through the post; the short one does not
/// assert!(!checker.check_motion(&[1.5, 0.0], &[-1.5, 0.0]).is_valid());
/// assert!(checker.check_motion(&[1.5, 0.0], &[2.5, 0.0]).is_valid());
/// ```
#[derive(Clone)]
pub struct BatchChecker {
    dof: usize,
    /// Per joint: whether it is revolute (its angle is wrapped before f32).
    revolute: Vec<bool>,
    fk: Vec<FkLink>,
    links: Vec<Link>,
    parts: Vec<Part>,
    /// Covering spheres (link frame): centre, outer and inner radius.
    sphere_c: Vec<[f32; 3]>,
    sphere_r: Vec<f32>,
    sphere_in: Vec<f32>,
    boxes: Vec<ArmBox>,
    /// Per part: its link (index into `links`).
    part_link: Vec<usize>,
    env: Vec<Env>,
    /// Per environment item: a sphere around it (centre, radius), the first cull.
    env_ball: Vec<([f32; 3], f32)>,
    /// Self pairs grouped by link pair: `(link a, link b, start, end)` into
    /// `self_pairs` (part indices).
    link_pairs: Vec<(u32, u32, u32, u32)>,
    self_pairs: Vec<(u32, u32)>,
    /// Per bound (one per link against the environment, then one per link pair), per
    /// joint: how far a unit motion of the joint can move the bound's points.
    coef: Vec<f64>,
    blocked: bool,
    padding: f64,
    exact: ArmChecker,
    counts: Arc<Counts>,
    /// The AVX2 + FMA token where the CPU has them (forward kinematics by
    /// intrinsics), checked once when the checker is built.
    #[cfg(target_arch = "x86_64")]
    v3: Option<pulp::x86::V3>,
    /// Which code the batches run.
    path: SimdPath,
}

/// Which code a [`BatchChecker`]'s batches run. Every path gives the same answers (a
/// test checks it); they differ in speed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum SimdPath {
    /// The best the CPU offers: the AVX2 + FMA lane operations where it has them (in
    /// code compiled for AVX-512 where it has that too), the portable loops elsewhere.
    #[default]
    Native,
    /// The AVX2 + FMA lane operations in code compiled for AVX2: what a CPU without
    /// AVX-512 runs (the portable loops where the CPU lacks AVX2).
    Avx2,
    /// The portable lane loops.
    Portable,
}

impl SimdPath {
    /// The path `GEOM_GJK_SIMD` names (`native`, `avx2`, `portable`; unset or anything
    /// else: native): how to measure, on one machine, what other CPUs run.
    pub fn from_env() -> Self {
        match std::env::var("GEOM_GJK_SIMD").as_deref() {
            Ok("avx2") => SimdPath::Avx2,
            Ok("portable") => SimdPath::Portable,
            _ => SimdPath::Native,
        }
    }
}

impl std::fmt::Debug for BatchChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BatchChecker")
            .field("spheres", &self.sphere_r.len())
            .field("boxes", &self.boxes.len())
            .field("env", &self.env.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("padding", &self.padding)
            .finish()
    }
}

impl BatchChecker {
    /// A snapshot of `world` around `robot` (see [`ArmChecker::new`]).
    pub fn new(
        world: &crate::CollisionWorld,
        robot: crate::RobotId,
        options: crate::CheckerOptions,
    ) -> Result<Self> {
        Self::from_checker(&ArmChecker::new(world, robot, options)?)
    }

    /// The same snapshot, padding and resolution as `checker`. Fails with
    /// [`Error::NoKinematicTree`] when its kinematics have no
    /// [`tamp_core::Kinematics::kinematic_tree`].
    pub fn from_checker(checker: &ArmChecker) -> Result<Self> {
        let model = checker.robot();
        let kin: &Arc<dyn Kinematics> = model.kinematics();
        let dof = kin.dof();
        let tree = kin.kinematic_tree().ok_or(Error::NoKinematicTree(
            "the kinematics provide no kinematic_tree",
        ))?;
        tree.validate(dof)?;
        if tree.links.len() != kin.num_links() {
            return Err(Error::NoKinematicTree(
                "the kinematic tree has another number of links than the kinematics",
            ));
        }
        let fk = tree
            .links
            .iter()
            .map(|l| {
                let r0 = l.origin.rotation.to_rotation_matrix().into_inner();
                let (joint, axis) = match l.joint {
                    TreeJoint::Fixed => (Joint::Fixed, nalgebra::Vector3::zeros()),
                    TreeJoint::Revolute { index, axis } => (Joint::Revolute(index), axis),
                    TreeJoint::Prismatic { index, axis } => (Joint::Prismatic(index), axis),
                };
                let k = axis.cross_matrix();
                FkLink {
                    parent: l.parent,
                    r0: f32x9(&r0),
                    b1: f32x9(&(r0 * k)),
                    b2: f32x9(&(r0 * k * k)),
                    t0: f32x3(&l.origin.translation.vector),
                    dir: f32x3(&(r0 * axis)),
                    joint,
                    ident: (r0 - nalgebra::Matrix3::identity()).abs().max() < 1e-12,
                    needed: false,
                }
            })
            .collect();
        let mut fk: Vec<FkLink> = fk;
        let parts_view = checker.parts_view();
        for (link, ..) in &parts_view {
            let mut l = *link;
            while !fk[l].needed {
                fk[l].needed = true;
                if l == 0 {
                    break;
                }
                l = fk[l].parent;
            }
        }
        let mut by_link: Vec<usize> = parts_view.iter().map(|p| p.0).collect();
        by_link.sort_unstable();
        by_link.dedup();
        let (mut sphere_c, mut sphere_r, mut sphere_in) = (Vec::new(), Vec::new(), Vec::new());
        let mut boxes = Vec::new();
        let mut parts = Vec::new();
        let mut part_of = vec![0usize; parts_view.len()];
        let mut part_link = Vec::new();
        let mut links = Vec::new();
        // per link: the largest distance of a point of it from its origin (for the
        // travel coefficients)
        let mut extent = Vec::new();
        for &l in &by_link {
            let p0 = parts.len();
            let mut moving = false;
            // points bounding the link: (centre, radius) in the link frame
            let mut balls: Vec<(nalgebra::Vector3<f64>, f64)> = Vec::new();
            for (i, (link, origin, shape, m)) in parts_view.iter().enumerate() {
                if *link != l {
                    continue;
                }
                moving |= *m;
                part_of[i] = parts.len();
                let s0 = sphere_c.len();
                let (center, radius, boxed) = match arm_cover(shape) {
                    Some(cover) => {
                        for (c, r, ri) in cover {
                            let c = (origin * nalgebra::Point3::from(c)).coords;
                            sphere_c.push(f32x3(&c));
                            sphere_r.push(r as f32);
                            sphere_in.push(ri as f32);
                            balls.push((c, r));
                        }
                        let center = origin.translation.vector;
                        let radius = balls[balls.len() - (sphere_c.len() - s0)..]
                            .iter()
                            .map(|(c, r)| (c - center).norm() + r)
                            .fold(0.0, f64::max);
                        (center, radius, None)
                    }
                    None => {
                        let Shape::Box { half_extents: h } = shape else {
                            unreachable!("arm_cover covers every shape but boxes")
                        };
                        boxes.push(ArmBox {
                            rot: f32x9(&origin.rotation.to_rotation_matrix().into_inner()),
                            c: f32x3(&origin.translation.vector),
                            h: f32x3(h),
                        });
                        let center = origin.translation.vector;
                        balls.push((center, h.norm()));
                        (center, h.norm(), Some(boxes.len() - 1))
                    }
                };
                let end = |z: f64| f32x3(&(origin * nalgebra::Point3::new(0.0, 0.0, z)).coords);
                let seg = match shape {
                    Shape::Sphere { radius } => Some((end(0.0), end(0.0), *radius as f32, true)),
                    Shape::Capsule {
                        half_length: h,
                        radius,
                    } => Some((end(-h), end(*h), *radius as f32, true)),
                    Shape::Cylinder {
                        half_length: h,
                        radius,
                    } => Some((end(-h), end(*h), *radius as f32, false)),
                    _ => None,
                };
                parts.push(Part {
                    center: f32x3(&center),
                    // rounding of the f32 centre and radius covered by the margin
                    radius: radius as f32,
                    s0,
                    s1: sphere_c.len(),
                    boxed,
                    seg,
                });
                part_link.push(links.len());
            }
            let (mut lo, mut hi) = (
                nalgebra::Vector3::repeat(f64::INFINITY),
                -nalgebra::Vector3::repeat(f64::INFINITY),
            );
            for (c, _) in &balls {
                lo = lo.inf(c);
                hi = hi.sup(c);
            }
            let center = (lo + hi) / 2.0;
            let radius = balls
                .iter()
                .map(|(c, r)| (c - center).norm() + r)
                .fold(0.0, f64::max);
            extent.push(balls.iter().map(|(c, r)| c.norm() + r).fold(0.0, f64::max));
            links.push(Link {
                link: l,
                center: f32x3(&center),
                radius: radius as f32,
                p0,
                p1: parts.len(),
                moving,
            });
        }
        let env_view = checker.env_view();
        let env = env_view
            .iter()
            .map(|(shape, pose)| Env::new(shape, pose))
            .collect();
        let env_ball = env_view
            .iter()
            .map(|(shape, pose)| {
                // rounded up: the f32 radius must not shrink the sphere
                let r = shape.bounding_radius() * (1.0 + 1e-6) + 1e-6;
                (f32x3(&pose.translation.vector), r as f32)
            })
            .collect();
        // self pairs in part order (checker part index -> our part index)
        let pairs: Vec<(u32, u32)> = checker
            .self_pairs_view()
            .iter()
            .map(|&(i, k)| (part_of[i as usize] as u32, part_of[k as usize] as u32))
            .collect();
        let (self_pairs, link_pairs) = group_pairs(&pairs, |p| part_link[p as usize] as u32);
        let links_extent: Vec<(usize, f64)> = links
            .iter()
            .zip(&extent)
            .map(|(l, e)| (l.link, *e))
            .collect();
        let coef = travel_coefficients(model, &links_extent, &link_pairs);
        let mut revolute = vec![false; dof];
        for l in &fk {
            if let Joint::Revolute(j) = l.joint {
                revolute[j] = true;
            }
        }
        Ok(Self {
            dof,
            revolute,
            fk,
            links,
            parts,
            sphere_c,
            sphere_r,
            sphere_in,
            boxes,
            part_link,
            env,
            env_ball,
            link_pairs,
            self_pairs,
            coef,
            blocked: checker.is_blocked().is_some(),
            padding: checker.options().padding,
            exact: checker.clone(),
            counts: Arc::default(),
            #[cfg(target_arch = "x86_64")]
            v3: pulp::x86::V3::try_new(),
            path: SimdPath::from_env(),
        })
    }

    /// This checker running `path` (by default [`SimdPath::from_env`]).
    pub fn with_simd_path(mut self, path: SimdPath) -> Self {
        self.path = path;
        self
    }

    /// How many states it has bounded, and how many of them went to the exact check,
    /// since it was built (all threads and clones together).
    pub fn states_checked(&self) -> (u64, u64) {
        self.counts.get()
    }

    /// Lower bounds of the distance at `q` from the arm to the environment and
    /// between its checked self pairs (joint limits not looked at), as the batch
    /// computes them.
    pub fn clearance_bounds(&self, q: &[f64]) -> Result<Clearance> {
        if q.len() != self.dof || q.iter().any(|x| !x.is_finite()) {
            return Err(Error::BadParameter {
                what: "q",
                value: q.len() as f64,
                expected: "finite, one value per joint",
            });
        }
        if self.blocked {
            return Ok(Clearance { env: 0.0, own: 0.0 });
        }
        Ok(with_scratch(|s| {
            self.prepare(s);
            for (j, x) in q.iter().enumerate() {
                s.q[j] = splat(self.lane_value(j, *x));
            }
            s.caps.fill(f32::INFINITY);
            s.active.clear();
            s.active.resize(self.num_bounds().div_ceil(64), u64::MAX);
            s.early = f32::NEG_INFINITY;
            self.eval(s);
            let nl = self.links.len();
            let fold = |v: &[V]| {
                v.iter()
                    .map(|x| f64::from(x[0]) - BATCH_EPSILON)
                    .fold(f64::INFINITY, f64::min)
            };
            Clearance {
                env: fold(&s.lo[..nl]),
                own: fold(&s.lo[nl..]),
            }
        }))
    }

    /// Joint `j`'s value `x` for an f32 lane: a large angle of a revolute joint (an
    /// unbounded one can be far from zero) is first wrapped in f64, so that the f32
    /// rounding stays within [`BATCH_EPSILON`].
    #[inline]
    fn lane_value(&self, j: usize, x: f64) -> f32 {
        if self.revolute[j] && x.abs() > 16.0 {
            x.rem_euclid(std::f64::consts::TAU) as f32
        } else {
            x as f32
        }
    }

    fn num_bounds(&self) -> usize {
        self.links.len() + self.link_pairs.len()
    }

    /// Sizes the scratch for this checker.
    fn prepare(&self, s: &mut Scratch) {
        let nl = self.fk.len();
        if s.rot.len() != nl
            || s.sc.len() != self.sphere_c.len()
            || s.placed.len() != self.parts.len()
            || s.pc.len() != self.parts.len()
            || s.lc.len() != self.links.len()
            || s.boxes.len() != self.boxes.len()
            || s.lo.len() != self.num_bounds()
        {
            s.rot = vec![[splat(0.0); 9]; nl];
            s.pos = vec![[splat(0.0); 3]; nl];
            s.sc = vec![[splat(0.0); 3]; self.sphere_c.len()];
            s.placed = vec![0; self.parts.len()];
            s.pc = vec![[splat(0.0); 3]; self.parts.len()];
            s.pseg = vec![([splat(0.0); 3], [splat(0.0); 3]); self.parts.len()];
            s.pc_gen = vec![0; self.parts.len()];
            s.pseg_gen = vec![0; self.parts.len()];
            s.lc = vec![[splat(0.0); 3]; self.links.len()];
            s.boxes = vec![
                PlacedBoxStore {
                    c: [splat(0.0); 3],
                    rot: [splat(0.0); 9],
                };
                self.boxes.len()
            ];
            s.box_gen = vec![0; self.boxes.len()];
            s.lo = vec![splat(0.0); self.num_bounds()];
            s.caps = vec![0.0; self.num_bounds()];
            s.generation = 0;
        }
        s.q.resize(self.dof, splat(0.0));
    }
}

#[cfg(test)]
mod tests;
