//! A clearance-bounded arm checker: segments certified by conservative advancement
//! instead of one state per resolution step.
//!
//! A [`ClearanceChecker`] is built from an [`ArmChecker`] (the same snapshot: parts,
//! environment, self pairs, padding, resolution). At a configuration it computes
//! **lower bounds** of distance, one per link of the arm against the environment and
//! one per checked pair of links:
//!
//! - the arm's primitives are covered by spheres (a sphere is itself; a capsule or a
//!   cylinder gets centres at most half its radius apart, each of radius
//!   `sqrt(r^2 + (s/2)^2)`, at most 3.1 % larger than `r`; a box a grid of near-cubic
//!   cells; a hull its bounding sphere), so the spheres contain every primitive;
//! - environment items are exact: the distance from a point to a sphere, box, capsule
//!   or cylinder in closed form (a convex hull: its bounding sphere); a sphere or
//!   capsule of the arm is taken whole against spheres, capsules and boxes (segment
//!   distances, exact), its covering spheres only against cylinders and hulls;
//! - self pairs: capsule-capsule segment distance where both primitives are spheres,
//!   capsules or cylinders (a cylinder inside its capsule), covering spheres otherwise.
//!
//! A state is valid when it is within the joint limits and every bound exceeds the
//! padding; where a bound does not, the [`ArmChecker`] decides (exactly, in the same
//! model), so both checkers accept the same states.
//!
//! **Segments.** On the straight joint-space segment from `a` to `b`, joint `j` moves a
//! point of link `l` at most `|b_j - a_j| c_jl` far, where `c_jl` bounds the point's
//! distance from the joint's axis over all configurations (1 for a prismatic joint);
//! `D_l = sum_j |b_j - a_j| c_jl`. If the link's bounds at the two ends satisfy
//! `d_l(a) + d_l(b) > D_l`, no point of the link reaches the environment anywhere on the
//! segment: at any instant it is within `s` of where it was at `a` and within
//! `D_l - s` of where it is at `b`. For a pair of links only the joints that move one
//! of them but not the other change their distance, so the pair's `D` sums those. A
//! segment not certified so is split at its midpoint, which must be valid, breadth
//! first (the coarse midpoints of the whole segment before the finer ones). A state
//! that only the exact check clears has the padding as its bounds (the exact check
//! proved every distance exceeds it), so the pieces next to it split down to about the
//! resolution (the padding being half of it), as the step check would; with no padding
//! they are checked as [`ArmChecker::check_motion`] does, a state every resolution
//! step. Bounds are computed only as far as the piece needs them (half its `D`), which
//! keeps the fine levels cheap, and hierarchically (a sphere per link, then per
//! primitive, then the covering spheres). In open space a segment is certified by a few
//! states instead of one per resolution step.

use crate::checker::{ArmChecker, group_pairs};
use crate::collider::{FAST_PATH_EPSILON, segment_segment_dist};
use crate::{Error, Result};
use nalgebra::{Matrix3, Vector3};
use std::cell::RefCell;
use std::collections::VecDeque;
use std::sync::Arc;
use tamp_core::{Kinematics, MotionCheck, MotionValidator, Pose, Shape, StateValidator};

mod shapes;

use shapes::*;

#[derive(Debug, Clone, Copy)]
struct EnvItem {
    shape: EnvShape,
    inflation: f64,
}

/// A segment (end points in a link frame) and a radius: a capsule.
type Segment = (Vector3<f64>, Vector3<f64>, f64);

/// One primitive of the arm (or a carried object) in its link's frame.
#[derive(Debug, Clone)]
struct Group {
    /// Its link cover.
    cover: u32,
    /// A sphere around its covering spheres.
    center: Vector3<f64>,
    radius: f64,
    /// The range of its covering spheres.
    k0: u32,
    k1: u32,
    /// Its core segment and radius: spheres and capsules (`exact`), and the capsule
    /// around a cylinder (a bound, for self pairs only).
    seg: Option<Segment>,
    exact: bool,
    /// A box: its origin and half extents.
    boxed: Option<(Pose, Vector3<f64>)>,
}

/// One link's covering spheres (link frame) with a sphere around them.
#[derive(Debug, Clone)]
struct LinkCover {
    link: usize,
    /// Range into the sphere arrays.
    start: usize,
    end: usize,
    /// Range into the part groups (one per primitive: a sphere around its spheres).
    g0: usize,
    g1: usize,
    center: Vector3<f64>,
    radius: f64,
    /// Whether the link moves (checked against the environment).
    moving: bool,
}

#[derive(Default)]
struct Scratch {
    poses: Vec<Pose>,
    /// Sphere centres in the arm's base frame, valid where `placed[link cover]` is the
    /// current generation.
    cx: Vec<f64>,
    cy: Vec<f64>,
    cz: Vec<f64>,
    /// Link cover spheres in the base frame.
    lc: Vec<Vector3<f64>>,
    /// Per group, placed with its link: its centre and segment end points in the base
    /// frame; and the generation its spheres were placed in.
    gc: Vec<Vector3<f64>>,
    sa: Vec<Vector3<f64>>,
    sb: Vec<Vector3<f64>>,
    gplaced: Vec<u64>,
    placed: Vec<u64>,
    generation: u64,
    rot: Vec<Matrix3<f64>>,
    /// Per checked state of a segment: its bounds (`num_bounds` values each).
    arena: Vec<f64>,
    /// Intervals `(t0, t1, state at t0, state at t1)` (offsets into `arena`).
    queue: VecDeque<(f64, f64, usize, usize)>,
    /// Per bound: the displacement bound of the whole segment, and the cap.
    travel: Vec<f64>,
    caps: Vec<f64>,
    q: Vec<f64>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    crate::checker::with_local(&SCRATCH, f)
}

/// Per bound (one per link against the environment, then one per link pair), per joint
/// (row-major): how far a unit motion of the joint can move the bound's points, for
/// links given as `(link index, largest distance of a point from the link origin)`
/// and pairs as `(link a, link b, ..)` into them. A joint that moves both links of a
/// pair moves them rigidly together (0).
pub(crate) fn travel_coefficients(
    model: &crate::RobotCollider,
    links: &[(usize, f64)],
    link_pairs: &[(u32, u32, u32, u32)],
) -> Vec<f64> {
    let dof = model.dof();
    // how far joint j can move a point of link l (0: it does not move it)
    let link_coef = |&(link, extent): &(usize, f64), j: usize| -> f64 {
        match model.chain_distance(j, link) {
            None => 0.0,
            Some(_) if model.is_prismatic(j) => 1.0,
            Some(d) => d + extent,
        }
    };
    let mut coef = Vec::with_capacity((links.len() + link_pairs.len()) * dof);
    for l in links {
        coef.extend((0..dof).map(|j| link_coef(l, j)));
    }
    for &(ga, gb, _, _) in link_pairs {
        let (la, lb) = (&links[ga as usize], &links[gb as usize]);
        coef.extend((0..dof).map(|j| {
            let (ca, cb) = (link_coef(la, j), link_coef(lb, j));
            match (ca > 0.0, cb > 0.0) {
                (true, false) => ca,
                (false, true) => cb,
                _ => 0.0,
            }
        }));
    }
    coef
}

/// Shortest piece of a segment (fraction of it) the certification splits down to.
pub(crate) const MIN_PIECE: f64 = 1.0 / (1u64 << 40) as f64;

/// Lower bounds of distance at one configuration (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// From the arm and what it carries to the environment.
    pub env: f64,
    /// Between the arm's checked self pairs.
    pub own: f64,
}

/// The arm check of an [`ArmChecker`]'s snapshot by distance lower bounds, with
/// segments certified by conservative advancement (see the module docs). A
/// [`StateValidator`] and a [`MotionValidator`], `Send + Sync`.
///
/// ```
/// use geom_gjk::{CheckerOptions, ClearanceChecker, CollisionWorld, RobotCollider};
/// use nalgebra::{Isometry3, Vector3};
/// use std::sync::Arc;
/// use tamp_core::testing::TwoLinkArm;
/// use tamp_core::{LinkShape, MotionValidator, RobotGeometry, Shape, StateValidator};
///
/// // A planar two-link arm (links along x, 1 m each), a capsule on each link.
/// let along_x = |x: f64| {
///     Isometry3::new(Vector3::new(x, 0.0, 0.0), Vector3::y() * std::f64::consts::FRAC_PI_2)
/// };
/// let capsule = Shape::Capsule { half_length: 0.4, radius: 0.05 };
/// let geometry = RobotGeometry {
///     link_names: ["base", "link1", "link2", "tip"].map(String::from).to_vec(),
///     shapes: vec![
///         LinkShape { link: 1, origin: along_x(0.5), shape: capsule.clone() },
///         LinkShape { link: 2, origin: along_x(0.5), shape: capsule },
///     ],
///     allowed: Default::default(),
/// };
/// let arm = TwoLinkArm::default();
/// let robot = Arc::new(RobotCollider::from_kinematics(arm, &geometry).unwrap());
/// let mut world = CollisionWorld::new();
/// let post = Shape::Cylinder { half_length: 0.5, radius: 0.1 };
/// world.add_static("post", &post, Isometry3::translation(1.5, 0.0, 0.0)).unwrap();
/// let id = world.add_robot("arm", robot, Isometry3::identity(), &[1.5, 0.0]).unwrap();
///
/// let checker = ClearanceChecker::new(&world, id, CheckerOptions::default()).unwrap();
/// assert!(!checker.is_valid(&[0.0, 0.0]));
/// assert!(checker.is_valid(&[1.5, 0.0]));
/// // the straight motion sweeps the arm through the post; the short one does not
/// assert!(!checker.check_motion(&[1.5, 0.0], &[-1.5, 0.0]).is_valid());
/// assert!(checker.check_motion(&[1.5, 0.0], &[2.5, 0.0]).is_valid());
/// ```
#[derive(Clone)]
pub struct ClearanceChecker {
    kin: Arc<dyn Kinematics>,
    links: Vec<LinkCover>,
    /// Covering spheres in link frames, grouped by link cover.
    sphere_local: Vec<Vector3<f64>>,
    sphere_r: Vec<f64>,
    /// One per part, grouped by link cover.
    groups: Vec<Group>,
    /// Per part: its group in `groups`.
    part_group: Vec<u32>,
    env: Vec<EnvItem>,
    /// Self pairs grouped by link cover pair: `(cover a, cover b, start, end)` into
    /// `self_pairs` (part indices).
    link_pairs: Vec<(u32, u32, u32, u32)>,
    self_pairs: Vec<(u32, u32)>,
    /// Per bound (one per link cover against the environment, then one per link pair),
    /// per joint: how far a unit motion of the joint can move the bound's points
    /// (relative to each other for a link pair). Row-major, `dof` columns.
    coef: Vec<f64>,
    blocked: bool,
    padding: f64,
    /// The exact check, for states the bounds cannot clear.
    exact: ArmChecker,
    counts: Counts,
}

/// How many states a checker has bounded and checked exactly.
#[derive(Debug, Default)]
pub(crate) struct Counts {
    pub(crate) bounded: std::sync::atomic::AtomicU64,
    pub(crate) exact: std::sync::atomic::AtomicU64,
}

impl Clone for Counts {
    fn clone(&self) -> Self {
        let (b, e) = self.get();
        Self {
            bounded: b.into(),
            exact: e.into(),
        }
    }
}

impl Counts {
    pub(crate) fn get(&self) -> (u64, u64) {
        use std::sync::atomic::Ordering::Relaxed;
        (self.bounded.load(Relaxed), self.exact.load(Relaxed))
    }
}

impl std::fmt::Debug for ClearanceChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClearanceChecker")
            .field("spheres", &self.sphere_r.len())
            .field("env", &self.env.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("blocked", &self.blocked)
            .finish()
    }
}

impl ClearanceChecker {
    /// A snapshot of `world` around `robot` (see [`ArmChecker::new`]).
    pub fn new(
        world: &crate::CollisionWorld,
        robot: crate::RobotId,
        options: crate::CheckerOptions,
    ) -> Result<Self> {
        Ok(Self::from_checker(&ArmChecker::new(world, robot, options)?))
    }

    /// The same snapshot, padding and resolution as `checker`.
    pub fn from_checker(checker: &ArmChecker) -> Self {
        let model = checker.robot();
        let kin = Arc::clone(model.kinematics());
        let parts = checker.parts_view();
        let mut by_link: Vec<usize> = parts.iter().map(|p| p.0).collect();
        by_link.sort_unstable();
        by_link.dedup();
        let (mut sphere_local, mut sphere_r) = (Vec::new(), Vec::new());
        let mut groups: Vec<Group> = Vec::new();
        let mut part_cover = vec![0u32; parts.len()];
        let mut part_group = vec![0u32; parts.len()];
        let mut links = Vec::new();
        for &l in &by_link {
            let start = sphere_local.len();
            let g0 = groups.len();
            let mut moving = false;
            for (i, (link, origin, shape, m)) in parts.iter().enumerate() {
                if *link != l {
                    continue;
                }
                moving |= *m;
                let s0 = sphere_local.len();
                for (c, r) in cover(shape) {
                    sphere_local.push((origin * nalgebra::Point3::from(c)).coords);
                    sphere_r.push(r);
                }
                part_cover[i] = links.len() as u32;
                let center = origin.translation.vector;
                let radius = (s0..sphere_local.len())
                    .map(|k| (sphere_local[k] - center).norm() + sphere_r[k])
                    .fold(0.0, f64::max);
                let (seg, exact) = match shape {
                    Shape::Sphere { radius } => (Some((0.0, *radius)), true),
                    Shape::Capsule {
                        half_length,
                        radius,
                    } => (Some((*half_length, *radius)), true),
                    Shape::Cylinder {
                        half_length,
                        radius,
                    } => (Some((*half_length, *radius)), false),
                    _ => (None, false),
                };
                let end = |z: f64| (origin * nalgebra::Point3::new(0.0, 0.0, z)).coords;
                part_group[i] = groups.len() as u32;
                groups.push(Group {
                    cover: links.len() as u32,
                    center,
                    radius,
                    k0: s0 as u32,
                    k1: sphere_local.len() as u32,
                    seg: seg.map(|(h, r)| (end(-h), end(h), r)),
                    exact,
                    boxed: match shape {
                        Shape::Box { half_extents } => Some((*origin, *half_extents)),
                        _ => None,
                    },
                });
            }
            let end = sphere_local.len();
            let (mut lo, mut hi) = (
                Vector3::repeat(f64::INFINITY),
                -Vector3::repeat(f64::INFINITY),
            );
            for c in &sphere_local[start..end] {
                lo = lo.inf(c);
                hi = hi.sup(c);
            }
            let center = if end > start {
                (lo + hi) / 2.0
            } else {
                Vector3::zeros()
            };
            let radius = (start..end)
                .map(|k| (sphere_local[k] - center).norm() + sphere_r[k])
                .fold(0.0, f64::max);
            links.push(LinkCover {
                link: l,
                start,
                end,
                g0,
                g1: groups.len(),
                center,
                radius,
                moving,
            });
        }
        let env = checker
            .env_view()
            .into_iter()
            .map(|(shape, pose)| {
                let shape = env_shape(shape, &pose);
                EnvItem {
                    inflation: shape.inflation(),
                    shape,
                }
            })
            .collect();
        let (self_pairs, link_pairs) =
            group_pairs(checker.self_pairs_view(), |i| part_cover[i as usize]);
        let links_extent: Vec<(usize, f64)> = links
            .iter()
            .map(|l| {
                let extent = (l.start..l.end)
                    .map(|k| sphere_local[k].norm() + sphere_r[k])
                    .fold(0.0, f64::max);
                (l.link, extent)
            })
            .collect();
        let coef = travel_coefficients(model, &links_extent, &link_pairs);
        Self {
            kin,
            links,
            sphere_local,
            sphere_r,
            groups,
            part_group,
            env,
            link_pairs,
            self_pairs,
            coef,
            blocked: checker.is_blocked().is_some(),
            padding: checker.options().padding,
            exact: checker.clone(),
            counts: Counts::default(),
        }
    }

    /// How many states it has computed bounds for, and how many of them went to the
    /// exact check, since it was built (all threads together).
    pub fn states_checked(&self) -> (u64, u64) {
        self.counts.get()
    }

    /// Number of covering spheres of the arm and what it carries.
    pub fn num_spheres(&self) -> usize {
        self.sphere_r.len()
    }

    fn num_bounds(&self) -> usize {
        self.links.len() + self.link_pairs.len()
    }

    fn in_limits(&self, q: &[f64]) -> bool {
        self.exact.in_limits(q)
    }

    /// Places link cover `li`'s groups: their centres and segments (once per
    /// generation).
    #[inline]
    fn place(&self, s: &mut Scratch, li: usize) {
        if s.placed[li] == s.generation {
            return;
        }
        s.placed[li] = s.generation;
        let lc = &self.links[li];
        let (m, t) = (&s.rot[li], s.poses[lc.link].translation.vector);
        for g in lc.g0..lc.g1 {
            let group = &self.groups[g];
            s.gc[g] = m * group.center + t;
            if let Some((a, b, _)) = &group.seg {
                s.sa[g] = m * a + t;
                s.sb[g] = m * b + t;
            }
        }
    }

    /// Places group `g`'s covering spheres (once per generation; its link placed).
    #[inline]
    fn place_spheres(&self, s: &mut Scratch, g: usize) {
        if s.gplaced[g] == s.generation {
            return;
        }
        s.gplaced[g] = s.generation;
        let group = &self.groups[g];
        let li = group.cover as usize;
        let (m, t) = (&s.rot[li], s.poses[self.links[li].link].translation.vector);
        for k in group.k0 as usize..group.k1 as usize {
            let c = m * self.sphere_local[k] + t;
            s.cx[k] = c.x;
            s.cy[k] = c.y;
            s.cz[k] = c.z;
        }
    }

    /// A lower bound of the distance between group `sg`'s covering spheres and the box
    /// `bx` (origin in the link frame of group `bg`, half extents), both placed.
    fn spheres_to_box(
        &self,
        s: &mut Scratch,
        sg: usize,
        bg: usize,
        bx: &(Pose, Vector3<f64>),
    ) -> f64 {
        self.place_spheres(s, sg);
        let link = self.links[self.groups[bg].cover as usize].link;
        let pose = s.poses[link] * bx.0;
        let shape = EnvShape::Box {
            c: pose.translation.vector,
            rot: pose.rotation.to_rotation_matrix().into_inner(),
            half: bx.1,
        };
        let group = &self.groups[sg];
        (group.k0 as usize..group.k1 as usize)
            .map(|k| {
                shape
                    .core_dist2(&Vector3::new(s.cx[k], s.cy[k], s.cz[k]))
                    .sqrt()
                    - self.sphere_r[k]
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The bounds at `q` into `out` (`num_bounds` values; entry `b` at most
    /// `caps[b]`). Returns `false` as soon as a bound is at or below `stop` (`out` is
    /// then incomplete). Limits not looked at.
    fn bounds_in(
        &self,
        q: &[f64],
        caps: &[f64],
        stop: f64,
        out: &mut [f64],
        s: &mut Scratch,
    ) -> Result<bool> {
        if self.blocked {
            return Ok(false);
        }
        let nl = self.kin.num_links();
        if s.poses.len() != nl {
            s.poses.resize(nl, Pose::identity());
        }
        self.kin.link_poses(q, &mut s.poses)?;
        let nlc = self.links.len();
        let ns = self.sphere_r.len();
        // the scratch is shared by every checker on this thread: sized for this one
        if s.placed.len() != nlc || s.cx.len() != ns || s.gc.len() != self.groups.len() {
            s.placed = vec![0; nlc];
            s.generation = 0;
            s.cx.resize(ns, 0.0);
            s.cy.resize(ns, 0.0);
            s.cz.resize(ns, 0.0);
            s.rot.resize(nlc, Matrix3::identity());
            s.lc.resize(nlc, Vector3::zeros());
            let ng = self.groups.len();
            s.gc.resize(ng, Vector3::zeros());
            s.sa.resize(ng, Vector3::zeros());
            s.sb.resize(ng, Vector3::zeros());
            s.gplaced = vec![0; ng];
        }
        s.generation += 1;
        for (li, lc) in self.links.iter().enumerate() {
            let pose = &s.poses[lc.link];
            let m = pose.rotation.to_rotation_matrix().into_inner();
            s.lc[li] = m * lc.center + pose.translation.vector;
            s.rot[li] = m;
        }
        for (li, lc) in self.links.iter().enumerate() {
            let mut best = caps[li];
            if lc.moving {
                let c = s.lc[li];
                for e in &self.env {
                    // the link's sphere first: a lower bound for all of its spheres;
                    // squared distances, a root only where a bound improves
                    let t = best + e.inflation + lc.radius;
                    if t <= 0.0 || e.shape.core_dist2(&c) >= t * t {
                        continue;
                    }
                    self.place(s, li);
                    for g in lc.g0..lc.g1 {
                        let group = &self.groups[g];
                        let t = best + e.inflation + group.radius;
                        if t <= 0.0 || e.shape.core_dist2(&s.gc[g]) >= t * t {
                            continue;
                        }
                        if let (Some((_, _, r)), true) = (&group.seg, group.exact)
                            && let Some(d2) = e.shape.segment_core_dist2(&s.sa[g], &s.sb[g])
                        {
                            best = best.min(d2.sqrt() - e.inflation - r);
                            continue;
                        }
                        self.place_spheres(s, g);
                        for k in group.k0 as usize..group.k1 as usize {
                            let rk = e.inflation + self.sphere_r[k];
                            let t = best + rk;
                            if t <= 0.0 {
                                continue;
                            }
                            let d2 = e.shape.core_dist2(&Vector3::new(s.cx[k], s.cy[k], s.cz[k]));
                            if d2 < t * t {
                                best = d2.sqrt() - rk;
                            }
                        }
                    }
                    if best <= stop {
                        return Ok(false);
                    }
                }
            }
            out[li] = best;
        }
        for (pi, &(ga, gb, p0, p1)) in self.link_pairs.iter().enumerate() {
            let b = nlc + pi;
            let mut best = caps[b];
            let (ga, gb) = (ga as usize, gb as usize);
            let lb = (s.lc[ga] - s.lc[gb]).norm() - self.links[ga].radius - self.links[gb].radius;
            if lb < best {
                self.place(s, ga);
                self.place(s, gb);
                for &(i, k) in &self.self_pairs[p0 as usize..p1 as usize] {
                    let (i, k) = (i as usize, k as usize);
                    let (gi, gk) = (self.part_group[i] as usize, self.part_group[k] as usize);
                    let (a, b) = (&self.groups[gi], &self.groups[gk]);
                    let lb = (s.gc[gi] - s.gc[gk]).norm() - a.radius - b.radius;
                    if lb >= best {
                        continue;
                    }
                    let d = match (&a.seg, &b.seg, &a.boxed, &b.boxed) {
                        (Some((_, _, ra)), Some((_, _, rb)), _, _) => {
                            segment_segment_dist(&s.sa[gi], &s.sb[gi], &s.sa[gk], &s.sb[gk])
                                - ra
                                - rb
                        }
                        // the other part's spheres against the box itself
                        (_, _, Some(bx), _) => self.spheres_to_box(s, gk, gi, bx),
                        (_, _, None, Some(bx)) => self.spheres_to_box(s, gi, gk, bx),
                        _ => {
                            self.place_spheres(s, gi);
                            self.place_spheres(s, gk);
                            let mut d = f64::INFINITY;
                            for x in a.k0 as usize..a.k1 as usize {
                                for y in b.k0 as usize..b.k1 as usize {
                                    let (dx, dy, dz) =
                                        (s.cx[x] - s.cx[y], s.cy[x] - s.cy[y], s.cz[x] - s.cz[y]);
                                    d = d.min(
                                        (dx * dx + dy * dy + dz * dz).sqrt()
                                            - self.sphere_r[x]
                                            - self.sphere_r[y],
                                    );
                                }
                            }
                            d
                        }
                    };
                    best = best.min(d);
                }
                if best <= stop {
                    return Ok(false);
                }
            }
            out[b] = best;
        }
        Ok(true)
    }

    /// Lower bounds of the distance at `q` from the arm to the environment and
    /// between its checked self pairs (joint limits not looked at).
    pub fn clearance_bounds(&self, q: &[f64]) -> Result<Clearance> {
        if q.len() != self.kin.dof() || q.iter().any(|x| !x.is_finite()) {
            return Err(Error::BadParameter {
                what: "q",
                value: q.len() as f64,
                expected: "finite, one value per joint",
            });
        }
        if self.blocked {
            return Ok(Clearance { env: 0.0, own: 0.0 });
        }
        let nb = self.num_bounds();
        let caps = vec![f64::INFINITY; nb];
        let mut out = vec![0.0; nb];
        with_scratch(|s| self.bounds_in(q, &caps, f64::NEG_INFINITY, &mut out, s))?;
        let nlc = self.links.len();
        let fold = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        Ok(Clearance {
            env: fold(&out[..nlc]),
            own: fold(&out[nlc..]),
        })
    }

    /// Whether `q` is valid, with its bounds in `out` (see [`Self::bounds_in`]); where
    /// the bounds fall to the padding but the exact check finds `q` valid, `out` is
    /// filled with the padding, or with `-inf` when there is none (the pieces next to
    /// it are then checked step by step).
    fn state_in(
        &self,
        q: &[f64],
        caps: &[f64],
        stop: f64,
        out: &mut [f64],
        s: &mut Scratch,
    ) -> Result<bool> {
        use std::sync::atomic::Ordering::Relaxed;
        self.counts.bounded.fetch_add(1, Relaxed);
        if self.bounds_in(q, caps, stop, out, s)? {
            return Ok(true);
        }
        self.counts.exact.fetch_add(1, Relaxed);
        if self.blocked || !self.exact.is_valid(q) {
            return Ok(false);
        }
        // valid with the padding in the exact model: every distance exceeds it
        out.fill(if self.padding > 0.0 {
            self.padding
        } else {
            f64::NEG_INFINITY
        });
        Ok(true)
    }

    fn check_motion_in(&self, a: &[f64], b: &[f64], s: &mut Scratch) -> Result<bool> {
        if !self.in_limits(a) || !self.in_limits(b) {
            return Ok(false);
        }
        let dof = a.len();
        let nb = self.num_bounds();
        let mut travel = std::mem::take(&mut s.travel);
        let mut caps = std::mem::take(&mut s.caps);
        let mut arena = std::mem::take(&mut s.arena);
        let mut queue = std::mem::take(&mut s.queue);
        let mut q = std::mem::take(&mut s.q);
        travel.clear();
        caps.clear();
        arena.clear();
        queue.clear();
        q.clear();
        q.extend_from_slice(a);
        for row in self.coef.chunks_exact(dof) {
            let d: f64 = row
                .iter()
                .zip(a.iter().zip(b))
                .map(|(c, (x, y))| c * (y - x).abs())
                .sum();
            travel.push(d);
        }
        // A state bounding an interval of width w needs its bounds only up to half the
        // interval's travel (the other end adds at least as much, or the interval is
        // split); above the padding in any case, to tell validity.
        let set_caps = |caps: &mut Vec<f64>, w: f64| {
            caps.clear();
            caps.extend(
                travel
                    .iter()
                    .map(|d| (0.5 * d * w).max(self.padding) + 2.0 * FAST_PATH_EPSILON),
            );
        };
        let stop = self.padding + FAST_PATH_EPSILON;
        let result = (|| -> Result<bool> {
            arena.resize(2 * nb, 0.0);
            set_caps(&mut caps, 1.0);
            if !self.state_in(b, &caps, stop, &mut arena[nb..2 * nb], s)?
                || !self.state_in(a, &caps, stop, &mut arena[..nb], s)?
            {
                return Ok(false);
            }
            queue.push_back((0.0, 1.0, 0, nb));
            let slack = FAST_PATH_EPSILON;
            while let Some((t0, t1, i0, i1)) = queue.pop_front() {
                let w = t1 - t0;
                if arena[i0] == f64::NEG_INFINITY || arena[i1] == f64::NEG_INFINITY {
                    // an end the bounds cannot clear: every resolution step, exactly
                    if !self.exact.piece_steps_valid(a, b, (t0, t1), &mut q) {
                        return Ok(false);
                    }
                    continue;
                }
                if w < MIN_PIECE {
                    // a graze closer than the padding can tell: not certified
                    return Ok(false);
                }
                let certified =
                    (0..nb).all(|k| arena[i0 + k] + arena[i1 + k] > travel[k] * w + slack);
                if certified {
                    continue;
                }
                let tm = 0.5 * (t0 + t1);
                for (k, x) in q.iter_mut().enumerate() {
                    *x = a[k] + tm * (b[k] - a[k]);
                }
                let im = arena.len();
                arena.resize(im + nb, 0.0);
                set_caps(&mut caps, 0.5 * w);
                if !self.state_in(&q, &caps, stop, &mut arena[im..], s)? {
                    return Ok(false);
                }
                queue.push_back((t0, tm, i0, im));
                queue.push_back((tm, t1, im, i1));
            }
            Ok(true)
        })();
        s.travel = travel;
        s.caps = caps;
        s.arena = arena;
        s.queue = queue;
        s.q = q;
        result
    }
}

impl StateValidator for ClearanceChecker {
    fn dof(&self) -> usize {
        self.kin.dof()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        if !self.in_limits(q) {
            return false;
        }
        with_scratch(|s| {
            let nb = self.num_bounds();
            let mut caps = std::mem::take(&mut s.caps);
            let mut out = std::mem::take(&mut s.arena);
            caps.clear();
            caps.resize(nb, self.padding + 2.0 * FAST_PATH_EPSILON);
            out.resize(nb, 0.0);
            let stop = self.padding + FAST_PATH_EPSILON;
            let ok = matches!(self.state_in(q, &caps, stop, &mut out, s), Ok(true));
            s.caps = caps;
            s.arena = out;
            ok
        })
    }
    fn clearance(&self, q: &[f64]) -> Option<f64> {
        self.clearance_bounds(q).ok().map(|c| c.env.min(c.own))
    }
}

impl MotionValidator for ClearanceChecker {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let n = self.kin.dof();
        if a.len() != n || b.len() != n {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        match with_scratch(|s| self.check_motion_in(a, b, s)) {
            Ok(true) => MotionCheck::Valid,
            _ => MotionCheck::Invalid { last_valid: 0.0 },
        }
    }
}

#[cfg(test)]
mod tests;
