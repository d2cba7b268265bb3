//! The fast configuration check of one arm in a frozen world, and the state and
//! motion validators built on it.
//!
//! An [`ArmChecker`] is a snapshot: the arm's primitives (plus the objects it carries)
//! and everything else (static and movable objects, the other robots at their current
//! configurations with their carried objects) expressed in the arm's base frame, so a
//! query is forward kinematics plus geometry, with no world transform per link.
//!
//! **The check, in three stages.**
//! 1. Broad phase, hierarchical: a sphere around the whole other robot, then one per
//!    link of it; for each environment item, the arm's per-link spheres in a
//!    struct-of-arrays loop the compiler vectorises (exact sphere-box distance against
//!    boxes such as the table, sphere-sphere otherwise), then each primitive's bounding
//!    sphere. Self pairs are grouped by link pair and culled by the link spheres first.
//! 2. Conservative fast path on the pairs left: outer approximations prove separation
//!    where they can (segment-segment distance for capsules, spheres and cylinders, a
//!    cylinder standing inside its capsule; covering spheres against exact oriented-box
//!    distance; bounding spheres for hulls), each a lower bound of the true distance.
//!    Where both cores are the shapes themselves (sphere, capsule, box) an analytic
//!    distance below the margin by [`crate::COLLISION_TOLERANCE`] (1e-6 m) settles a
//!    collision without parry.
//! 3. Exact: everything else goes to parry3d-f64's GJK (an intersection test, or a
//!    distance when a padding is set).
//!
//! **Margin.** A pair is called free by the fast path only when an outer bound is more
//! than `padding + 1e-7 m` ([`crate::FAST_PATH_EPSILON`]) from the other shape, so a
//! configuration reported free is free in the exact (parry) model; the seeded tests check
//! it on 1e4 (always) and 1e5 (`--ignored`) configurations of each test-bed arm.

//! **Pairs not checked per query**: primitives that move with no joint against the
//! environment (their status is constant: computed once at construction, a fixed
//! primitive overlapping a static object is a mounting contact and ignored, overlapping
//! anything else makes every configuration invalid, see [`ArmChecker::is_blocked`]);
//! self pairs excluded by [`crate::RobotCollider`] (same body, allowed list).
//!
//! **Segments.** [`MotionValidator::check_motion`] samples the straight segment with
//! `n = ceil(sum_j |b_j - a_j| * reach_j / resolution)` equal steps, where `reach_j`
//! bounds the distance of any point the joint moves from its axis (1 for prismatic
//! joints): between two consecutive checked states no point of the robot or of a
//! carried object moves more than `resolution` (default 5 mm) in the base frame.

use crate::collider::{
    Collider, FAST_PATH_EPSILON, PlacedCore, Verdict, core_verdict, exact_within,
};
use crate::robot::RobotCollider;
use crate::world::{CollisionWorld, ObjectId, ObjectKind, RobotId};
use crate::{Error, Result};
use std::cell::RefCell;
use std::sync::Arc;
use tamp_core::{Kinematics, MotionCheck, MotionValidator, Pose, StateValidator};

/// Default motion resolution: the largest displacement of any robot point between two
/// checked states of a segment (m).
pub const DEFAULT_RESOLUTION: f64 = 0.005;

/// Settings of an [`ArmChecker`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct CheckerOptions {
    /// Least distance the arm must keep from everything, itself included (m, >= 0).
    pub padding: f64,
    /// Segment resolution (m, > 0): see the module docs.
    pub resolution: f64,
}

impl Default for CheckerOptions {
    fn default() -> Self {
        Self {
            padding: 0.0,
            resolution: DEFAULT_RESOLUTION,
        }
    }
}

impl CheckerOptions {
    /// With a padding.
    #[must_use]
    pub fn with_padding(mut self, padding: f64) -> Self {
        self.padding = padding;
        self
    }
    /// With a segment resolution.
    #[must_use]
    pub fn with_resolution(mut self, resolution: f64) -> Self {
        self.resolution = resolution;
        self
    }
}

/// What an environment item is, for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnvSource {
    /// A world object.
    Object(ObjectId),
    /// A primitive (index into its parts) of another robot.
    Robot(RobotId, usize),
}

/// What a checker's primitive is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartSource {
    /// A primitive (index into [`RobotCollider::parts`]) of the arm.
    Link(usize),
    /// A carried object.
    Object(ObjectId),
}

/// A colliding pair found by [`ArmChecker::first_collision`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CollisionPair {
    /// Two primitives of the arm (or its carried objects).
    SelfCollision(PartSource, PartSource),
    /// A primitive of the arm and an environment item.
    Environment(PartSource, EnvSource),
    /// A fixed primitive overlaps a non-static item: every configuration collides.
    Blocked(PartSource, EnvSource),
}

#[derive(Debug, Clone)]
struct Part {
    link: usize,
    origin: Pose,
    collider: Arc<Collider>,
    source: PartSource,
    /// The core in the link frame.
    lcore: PlacedCore,
}

impl Part {
    fn new(link: usize, origin: Pose, collider: Arc<Collider>, source: PartSource) -> Self {
        Self {
            lcore: PlacedCore::new(&collider, &origin),
            link,
            origin,
            collider,
            source,
        }
    }
}

#[derive(Debug, Clone)]
struct EnvItem {
    collider: Arc<Collider>,
    pose: Pose,
    core: PlacedCore,
    source: EnvSource,
}

#[derive(Debug, Clone)]
struct LinkGroup {
    link: usize,
    parts: Vec<u32>,
    moving_parts: Vec<u32>,
    center: nalgebra::Vector3<f64>,
    radius: f64,
}

#[derive(Default)]
struct Scratch {
    // link group spheres, struct of arrays
    gx: Vec<f64>,
    gy: Vec<f64>,
    gz: Vec<f64>,
    gr: Vec<f64>,
    /// Broad-phase slack per link group: `<= 0` means the spheres overlap.
    gflags: Vec<f64>,
    poses: Vec<Pose>,
    mats: Vec<nalgebra::Matrix3<f64>>,
    world: Vec<Pose>,
    // per-part placed cores, valid where `core_gen` equals `generation`
    cores: Vec<PlacedCore>,
    core_gen: Vec<u64>,
    generation: u64,
    // bounding spheres of the moving parts, struct of arrays
    px: Vec<f64>,
    py: Vec<f64>,
    pz: Vec<f64>,
    pr: Vec<f64>,
    q: Vec<f64>,
}

/// A run of self pairs between two groups: `(group a, group b, start, end)`.
pub(crate) type PairRun = (u32, u32, u32, u32);

/// Self pairs `(part, part)` sorted by the pair of groups `group_of` puts their parts in,
/// and the runs of one group pair: `(group a, group b, start, end)`, `a <= b`.
pub(crate) fn group_pairs(
    pairs: &[(u32, u32)],
    group_of: impl Fn(u32) -> u32,
) -> (Vec<(u32, u32)>, Vec<PairRun>) {
    let mut keyed: Vec<((u32, u32), (u32, u32))> = pairs
        .iter()
        .map(|&(i, k)| {
            let (a, b) = (group_of(i), group_of(k));
            ((a.min(b), a.max(b)), (i, k))
        })
        .collect();
    keyed.sort_unstable();
    let sorted = keyed.iter().map(|x| x.1).collect();
    let mut runs = Vec::new();
    let mut i = 0;
    while i < keyed.len() {
        let mut j = i;
        while j < keyed.len() && keyed[j].0 == keyed[i].0 {
            j += 1;
        }
        runs.push((keyed[i].0.0, keyed[i].0.1, i as u32, j as u32));
        i = j;
    }
    (sorted, runs)
}

#[inline]
fn core_of(s: &mut Scratch, i: usize, part: &Part) -> PlacedCore {
    let (m, t) = (&s.mats[part.link], &s.poses[part.link].translation.vector);
    if s.core_gen[i] != s.generation {
        s.cores[i] = part.lcore.transformed(m, t);
        s.core_gen[i] = s.generation;
    }
    s.cores[i]
}

/// Broad-phase slack of the spheres `(x, y, z, r)` against one environment item (squared
/// distance minus squared radius; `<= 0` overlaps): exact sphere-box distance for boxes,
/// sphere-sphere otherwise.
#[inline]
fn sphere_flags(
    core: &PlacedCore,
    e: &EnvItem,
    px: &[f64],
    py: &[f64],
    pz: &[f64],
    pr: &[f64],
    slack: &mut [f64],
) {
    let lanes = slack.iter_mut().zip(px).zip(py).zip(pz).zip(pr);
    match core {
        PlacedCore::Obb { center, rot, half } => {
            let (cx, cy, cz) = (center.x, center.y, center.z);
            let (hx, hy, hz) = (half.x, half.y, half.z);
            let (r00, r10, r20) = (rot[(0, 0)], rot[(1, 0)], rot[(2, 0)]);
            let (r01, r11, r21) = (rot[(0, 1)], rot[(1, 1)], rot[(2, 1)]);
            let (r02, r12, r22) = (rot[(0, 2)], rot[(1, 2)], rot[(2, 2)]);
            for ((((f, x), y), z), r) in lanes {
                let (dx, dy, dz) = (x - cx, y - cy, z - cz);
                let lx = ((r00 * dx + r10 * dy + r20 * dz).abs() - hx).max(0.0);
                let ly = ((r01 * dx + r11 * dy + r21 * dz).abs() - hy).max(0.0);
                let lz = ((r02 * dx + r12 * dy + r22 * dz).abs() - hz).max(0.0);
                *f = lx * lx + ly * ly + lz * lz - r * r;
            }
        }
        _ => {
            let c = e.pose.translation.vector;
            let er = e.collider.bounding_radius();
            for ((((f, x), y), z), r) in lanes {
                let (dx, dy, dz) = (x - c.x, y - c.y, z - c.z);
                let rr = r + er;
                *f = dx * dx + dy * dy + dz * dz - rr * rr;
            }
        }
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    with_local(&SCRATCH, f)
}

/// Runs `f` on this thread's scratch in `key`, or on a fresh one where the thread's is
/// already borrowed (a validator called from inside another's callback).
pub(crate) fn with_local<S: Default + 'static, R>(
    key: &'static std::thread::LocalKey<RefCell<S>>,
    f: impl FnOnce(&mut S) -> R,
) -> R {
    key.with(|s| match s.try_borrow_mut() {
        Ok(mut g) => f(&mut g),
        Err(_) => f(&mut S::default()),
    })
}

/// The collision check of one arm in a frozen world; a [`StateValidator`] and a
/// [`MotionValidator`], `Send + Sync`, usable from several threads at once.
#[derive(Clone)]
pub struct ArmChecker {
    kin: Arc<dyn Kinematics>,
    robot: Arc<RobotCollider>,
    parts: Vec<Part>,
    /// Parts that move with some joint: checked against the environment.
    moving: Vec<u32>,
    /// Links that carry parts.
    part_links: Vec<usize>,
    /// Per link group (one per link carrying parts): the link, its parts, and a sphere
    /// around them in the link frame (centre, radius).
    link_groups: Vec<LinkGroup>,
    /// Self pairs grouped by link pair: `(group a, group b, start, end)` into
    /// `self_pairs`.
    link_pairs: Vec<(u32, u32, u32, u32)>,
    self_pairs: Vec<(u32, u32)>,
    env: Vec<EnvItem>,
    /// Runs of environment items with one bounding sphere (another robot's primitives
    /// on one link):
    /// `(start, end, centre, radius)`.
    groups: Vec<(usize, usize, nalgebra::Vector3<f64>, f64)>,
    /// Where a run of one robot's groups starts: `(end group, centre, radius)`.
    robot_spans: Vec<Option<(usize, nalgebra::Vector3<f64>, f64)>>,
    blocked: Option<CollisionPair>,
    reach: Vec<f64>,
    options: CheckerOptions,
}

impl std::fmt::Debug for ArmChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ArmChecker")
            .field("parts", &self.parts.len())
            .field("moving", &self.moving.len())
            .field("self_pairs", &self.self_pairs.len())
            .field("env", &self.env.len())
            .field("blocked", &self.blocked)
            .finish()
    }
}

impl ArmChecker {
    /// A snapshot of `world` around `robot`, with `options`.
    pub fn new(world: &CollisionWorld, robot: RobotId, options: CheckerOptions) -> Result<Self> {
        if !(options.padding >= 0.0 && options.padding.is_finite()) {
            return Err(Error::BadParameter {
                what: "padding",
                value: options.padding,
                expected: "finite and >= 0",
            });
        }
        if !(options.resolution > 0.0 && options.resolution.is_finite()) {
            return Err(Error::BadParameter {
                what: "resolution",
                value: options.resolution,
                expected: "finite and > 0",
            });
        }
        let me = world
            .robots
            .get(robot.index())
            .ok_or_else(|| Error::UnknownRobot {
                what: format!("#{}", robot.0),
            })?;
        let model = Arc::clone(&me.model);
        let to_base = me.base.inverse();
        let mut parts: Vec<Part> = model
            .parts()
            .iter()
            .enumerate()
            .map(|(i, p)| {
                Part::new(
                    p.link,
                    p.origin,
                    Arc::clone(&p.collider),
                    PartSource::Link(i),
                )
            })
            .collect();
        let mut self_pairs = model.self_pairs().to_vec();
        let n_robot = parts.len();
        let mut env = Vec::new();
        for (i, o) in world.objects.iter().enumerate() {
            let id = ObjectId(i as u32);
            match &o.attached {
                Some(a) if a.robot == robot => {
                    let k = parts.len();
                    parts.push(Part::new(
                        a.link,
                        a.grasp,
                        Arc::clone(&o.collider),
                        PartSource::Object(id),
                    ));
                    // against the arm's links: not its own body, not its touch links
                    for (j, p) in parts.iter().enumerate().take(n_robot) {
                        if !model.rigidly_attached(p.link, a.link)
                            && !a.touch_links.contains(&p.link)
                        {
                            self_pairs.push((j as u32, k as u32));
                        }
                    }
                    // against the other carried objects not on the same body
                    for (j, p) in parts.iter().enumerate().take(k).skip(n_robot) {
                        if !model.rigidly_attached(p.link, a.link) {
                            self_pairs.push((j as u32, k as u32));
                        }
                    }
                }
                _ => {
                    let pose = to_base * world.pose_of(o);
                    env.push(EnvItem {
                        core: PlacedCore::new(&o.collider, &pose),
                        collider: Arc::clone(&o.collider),
                        pose,
                        source: EnvSource::Object(id),
                    })
                }
            }
        }
        for (ri, r) in world.robots.iter().enumerate() {
            if ri == robot.index() {
                continue;
            }
            for (pi, p) in r.model.parts().iter().enumerate() {
                let pose = to_base * r.link_world[p.link] * p.origin;
                env.push(EnvItem {
                    core: PlacedCore::new(&p.collider, &pose),
                    collider: Arc::clone(&p.collider),
                    pose,
                    source: EnvSource::Robot(RobotId(ri as u32), pi),
                });
            }
        }
        let pad = options.padding;
        // fixed primitives: constant status, decided once
        let kin = Arc::clone(model.kinematics());
        let mut poses = vec![Pose::identity(); kin.num_links()];
        kin.link_poses(
            &crate::robot::reference_configuration(kin.as_ref()),
            &mut poses,
        )?;
        let mut moving = Vec::new();
        let mut blocked = None;
        for (i, p) in parts.iter().enumerate() {
            if model.link_moves(p.link) {
                moving.push(i as u32);
                continue;
            }
            let wp = poses[p.link] * p.origin;
            for e in &env {
                if blocked.is_none()
                    && crate::collider::within(&p.collider, &wp, &e.collider, &e.pose, pad)?
                {
                    let static_obj = matches!(e.source, EnvSource::Object(id)
                        if world.objects[id.index()].kind == ObjectKind::Static);
                    if !static_obj {
                        blocked = Some(CollisionPair::Blocked(p.source, e.source));
                    }
                }
            }
        }
        let reach = (0..kin.dof())
            .map(|j| {
                if model.is_prismatic(j) {
                    return 1.0;
                }
                parts
                    .iter()
                    .filter_map(|p| {
                        model.chain_distance(j, p.link).map(|d| {
                            d + p.origin.translation.vector.norm() + p.collider.bounding_radius()
                        })
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut groups = Vec::new();
        let mut i = 0;
        while i < env.len() {
            let mut j = i + 1;
            // another robot's primitives on one link form a group
            let link_of = |e: &EnvItem| match e.source {
                EnvSource::Robot(r, p) => Some((r, world.robots[r.index()].model.parts()[p].link)),
                EnvSource::Object(_) => None,
            };
            if let Some(key) = link_of(&env[i]) {
                while j < env.len() && link_of(&env[j]) == Some(key) {
                    j += 1;
                }
            }
            let (mut lo, mut hi) = (
                env[i].pose.translation.vector,
                env[i].pose.translation.vector,
            );
            for e in &env[i..j] {
                lo = lo.inf(&e.pose.translation.vector);
                hi = hi.sup(&e.pose.translation.vector);
            }
            let c = (lo + hi) / 2.0;
            let r = env[i..j]
                .iter()
                .map(|e| (e.pose.translation.vector - c).norm() + e.collider.bounding_radius())
                .fold(0.0, f64::max);
            groups.push((i, j, c, r));
            i = j;
        }
        // runs of groups of one robot, with a sphere around all of them
        let mut robot_spans = vec![None; groups.len()];
        let robot_of = |g: &(usize, usize, nalgebra::Vector3<f64>, f64)| match env[g.0].source {
            EnvSource::Robot(r, _) => Some(r),
            EnvSource::Object(_) => None,
        };
        let mut gi = 0;
        while gi < groups.len() {
            let mut gj = gi + 1;
            if let Some(r) = robot_of(&groups[gi]) {
                while gj < groups.len() && robot_of(&groups[gj]) == Some(r) {
                    gj += 1;
                }
                let (mut lo, mut hi) = (groups[gi].2, groups[gi].2);
                for g in &groups[gi..gj] {
                    lo = lo.inf(&g.2);
                    hi = hi.sup(&g.2);
                }
                let c = (lo + hi) / 2.0;
                let rad = groups[gi..gj]
                    .iter()
                    .map(|g| (g.2 - c).norm() + g.3)
                    .fold(0.0, f64::max);
                robot_spans[gi] = Some((gj, c, rad));
            }
            gi = gj;
        }
        let mut part_links: Vec<usize> = parts.iter().map(|p| p.link).collect();
        part_links.sort_unstable();
        part_links.dedup();
        let mut link_groups: Vec<LinkGroup> = part_links
            .iter()
            .map(|&l| {
                let idx: Vec<u32> = (0..parts.len() as u32)
                    .filter(|&i| parts[i as usize].link == l)
                    .collect();
                let (mut lo, mut hi) = (
                    nalgebra::Vector3::repeat(f64::INFINITY),
                    nalgebra::Vector3::repeat(f64::NEG_INFINITY),
                );
                for &i in &idx {
                    let c = parts[i as usize].origin.translation.vector;
                    lo = lo.inf(&c);
                    hi = hi.sup(&c);
                }
                let center = (lo + hi) / 2.0;
                let radius = idx
                    .iter()
                    .map(|&i| {
                        let p = &parts[i as usize];
                        (p.origin.translation.vector - center).norm() + p.collider.bounding_radius()
                    })
                    .fold(0.0, f64::max);
                let moving_parts = idx.iter().copied().filter(|i| moving.contains(i)).collect();
                LinkGroup {
                    link: l,
                    parts: idx,
                    moving_parts,
                    center,
                    radius,
                }
            })
            .collect();
        link_groups.retain(|g| !g.parts.is_empty());
        let group_of = |part: u32| -> u32 {
            link_groups
                .iter()
                .position(|g| g.parts.contains(&part))
                .unwrap_or(0) as u32
        };
        let (self_pairs, link_pairs) = group_pairs(&self_pairs, group_of);
        Ok(Self {
            robot_spans,
            link_groups,
            link_pairs,
            part_links,
            kin,
            groups,
            robot: model,
            parts,
            moving,
            self_pairs,
            env,
            blocked,
            reach,
            options,
        })
    }

    /// Per part: its link, its origin in the link frame, its shape, whether it moves.
    pub(crate) fn parts_view(&self) -> Vec<(usize, Pose, &tamp_core::Shape, bool)> {
        self.parts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                (
                    p.link,
                    p.origin,
                    p.collider.shape(),
                    self.moving.contains(&(i as u32)),
                )
            })
            .collect()
    }
    /// Every environment item's shape and pose in the arm's base frame.
    pub(crate) fn env_view(&self) -> Vec<(&tamp_core::Shape, Pose)> {
        self.env
            .iter()
            .map(|e| (e.collider.shape(), e.pose))
            .collect()
    }
    /// The checked self pairs (part indices).
    pub(crate) fn self_pairs_view(&self) -> &[(u32, u32)] {
        &self.self_pairs
    }

    /// The arm's collision model.
    pub fn robot(&self) -> &Arc<RobotCollider> {
        &self.robot
    }
    /// The options it was built with.
    pub fn options(&self) -> CheckerOptions {
        self.options
    }
    /// Number of environment items (objects and other robots' primitives).
    pub fn num_env_items(&self) -> usize {
        self.env.len()
    }
    /// Number of primitives of the arm, carried objects included.
    pub fn num_parts(&self) -> usize {
        self.parts.len()
    }
    /// Number of self-collision pairs checked.
    pub fn num_self_pairs(&self) -> usize {
        self.self_pairs.len()
    }
    /// `Some` when a fixed primitive overlaps a non-static item, so that every
    /// configuration is in collision.
    pub fn is_blocked(&self) -> Option<CollisionPair> {
        self.blocked
    }
    /// The per-joint reach used by the segment check (m; 1 for prismatic joints).
    pub fn joint_reach(&self) -> &[f64] {
        &self.reach
    }

    /// Whether `q` has one finite value per joint, each within its limits.
    pub(crate) fn in_limits(&self, q: &[f64]) -> bool {
        q.len() == self.kin.dof()
            && q.iter()
                .zip(self.kin.joint_limits())
                .all(|(x, l)| x.is_finite() && l.contains(*x))
    }

    fn fk(&self, q: &[f64], s: &mut Scratch) -> Result<()> {
        let nl = self.kin.num_links();
        if s.poses.len() != nl {
            s.poses.resize(nl, Pose::identity());
        }
        self.kin.link_poses(q, &mut s.poses)?;
        s.world.clear();
        for p in &self.parts {
            s.world.push(s.poses[p.link] * p.origin);
        }
        Ok(())
    }

    /// The fast check: the first colliding pair at `q`, or `None` when free. Joint
    /// limits are not looked at here (see [`StateValidator::is_valid`]).
    pub fn first_collision(&self, q: &[f64]) -> Result<Option<CollisionPair>> {
        with_scratch(|s| self.first_collision_in(q, s))
    }

    fn first_collision_in(&self, q: &[f64], s: &mut Scratch) -> Result<Option<CollisionPair>> {
        if let Some(b) = self.blocked {
            return Ok(Some(b));
        }
        let nl = self.kin.num_links();
        if s.poses.len() != nl {
            s.poses.resize(nl, Pose::identity());
            s.mats.resize(nl, nalgebra::Matrix3::identity());
        }
        self.kin.link_poses(q, &mut s.poses)?;
        for &l in &self.part_links {
            s.mats[l] = s.poses[l].rotation.to_rotation_matrix().into_inner();
        }
        let pad = self.options.padding;
        let reach = pad + FAST_PATH_EPSILON;
        let np = self.parts.len();
        if np == 0 {
            return Ok(None);
        }
        if s.cores.len() != np {
            s.cores.resize(np, self.parts[0].lcore);
            s.core_gen.clear();
            s.core_gen.resize(np, 0);
        }
        s.generation += 1;
        s.px.clear();
        s.py.clear();
        s.pz.clear();
        s.pr.clear();
        for p in &self.parts {
            let c =
                s.mats[p.link] * p.origin.translation.vector + s.poses[p.link].translation.vector;
            s.px.push(c.x);
            s.py.push(c.y);
            s.pz.push(c.z);
            s.pr.push(p.collider.bounding_radius() + reach);
        }
        let ng = self.link_groups.len();
        s.gx.clear();
        s.gy.clear();
        s.gz.clear();
        s.gr.clear();
        for g in &self.link_groups {
            let c = s.mats[g.link] * g.center + s.poses[g.link].translation.vector;
            s.gx.push(c.x);
            s.gy.push(c.y);
            s.gz.push(c.z);
            s.gr.push(g.radius + reach);
        }
        s.gflags.clear();
        s.gflags.resize(ng, 0.0);
        let mut gi = 0;
        while gi < self.groups.len() {
            let (g0, g1, gc, gr) = self.groups[gi];
            let here = gi;
            gi += 1;
            if let Some((end, sc, sr)) = self.robot_spans[here] {
                // one sphere around the whole robot first
                let mut any = false;
                for (((x, y), z), r) in s.gx.iter().zip(&s.gy).zip(&s.gz).zip(&s.gr) {
                    let (dx, dy, dz) = (x - sc.x, y - sc.y, z - sc.z);
                    let rr = r + sr;
                    any |= dx * dx + dy * dy + dz * dz <= rr * rr;
                }
                if !any {
                    gi = end;
                    continue;
                }
            }
            if g1 - g0 > 1 {
                // one sphere around the whole group first
                let mut any = false;
                for (((x, y), z), r) in s.gx.iter().zip(&s.gy).zip(&s.gz).zip(&s.gr) {
                    let (dx, dy, dz) = (x - gc.x, y - gc.y, z - gc.z);
                    let rr = r + gr;
                    any |= dx * dx + dy * dy + dz * dz <= rr * rr;
                }
                if !any {
                    continue;
                }
            }
            for (ei, e) in self.env.iter().enumerate().take(g1).skip(g0) {
                // broad phase over the link spheres, struct of arrays: vectorises
                sphere_flags(&e.core, e, &s.gx, &s.gy, &s.gz, &s.gr, &mut s.gflags);
                for g in 0..ng {
                    if s.gflags[g] > 0.0 {
                        continue;
                    }
                    for &k in &self.link_groups[g].moving_parts {
                        let k = k as usize;
                        let c = nalgebra::Vector3::new(s.px[k], s.py[k], s.pz[k]);
                        let gap = match &e.core {
                            PlacedCore::Obb { .. } => e.core.sphere_gap(&c, s.pr[k]),
                            _ => {
                                (c - e.pose.translation.vector).norm()
                                    - s.pr[k]
                                    - e.collider.bounding_radius()
                            }
                        };
                        if gap > 0.0 {
                            continue;
                        }
                        let part = &self.parts[k];
                        let pc = core_of(s, k, part);
                        let hit = match core_verdict(&part.collider, &pc, &e.collider, &e.core, pad)
                        {
                            Verdict::Separated => false,
                            Verdict::Colliding => true,
                            Verdict::Unknown => {
                                let wp = s.poses[part.link] * part.origin;
                                exact_within(&part.collider, &wp, &e.collider, &e.pose, pad)?
                            }
                        };
                        if hit {
                            return Ok(Some(CollisionPair::Environment(
                                part.source,
                                self.env[ei].source,
                            )));
                        }
                    }
                }
            }
        }
        for &(ga, gb, p0, p1) in &self.link_pairs {
            let (ga, gb) = (ga as usize, gb as usize);
            let (dx, dy, dz) = (
                s.gx[ga] - s.gx[gb],
                s.gy[ga] - s.gy[gb],
                s.gz[ga] - s.gz[gb],
            );
            let rr = s.gr[ga] + s.gr[gb] - reach;
            if dx * dx + dy * dy + dz * dz > rr * rr {
                continue;
            }
            for &(i, k) in &self.self_pairs[p0 as usize..p1 as usize] {
                let (i, k) = (i as usize, k as usize);
                let (a, b) = (&self.parts[i], &self.parts[k]);
                let (dx, dy, dz) = (s.px[i] - s.px[k], s.py[i] - s.py[k], s.pz[i] - s.pz[k]);
                let rr = s.pr[i] + s.pr[k] - reach;
                if dx * dx + dy * dy + dz * dz > rr * rr {
                    continue;
                }
                let ca = core_of(s, i, a);
                let cb = core_of(s, k, b);
                let hit = match core_verdict(&a.collider, &ca, &b.collider, &cb, pad) {
                    Verdict::Separated => false,
                    Verdict::Colliding => true,
                    Verdict::Unknown => {
                        let (pa, pb) = (s.poses[a.link] * a.origin, s.poses[b.link] * b.origin);
                        exact_within(&a.collider, &pa, &b.collider, &pb, pad)?
                    }
                };
                if hit {
                    return Ok(Some(CollisionPair::SelfCollision(a.source, b.source)));
                }
            }
        }
        Ok(None)
    }

    /// Whether `q` collides (fast check; limits not looked at).
    pub fn collides(&self, q: &[f64]) -> Result<bool> {
        Ok(self.first_collision(q)?.is_some())
    }

    /// The naive reference check: every checked pair through parry, no broad phase, no
    /// fast path. Same pairs and padding as [`ArmChecker::collides`], so it defines the
    /// exact model the fast check must agree with.
    pub fn collides_exact(&self, q: &[f64]) -> Result<bool> {
        with_scratch(|s| {
            if self.blocked.is_some() {
                return Ok(true);
            }
            self.fk(q, s)?;
            let pad = self.options.padding;
            for &pi in &self.moving {
                let pi = pi as usize;
                for e in &self.env {
                    if exact_within(
                        &self.parts[pi].collider,
                        &s.world[pi],
                        &e.collider,
                        &e.pose,
                        pad,
                    )? {
                        return Ok(true);
                    }
                }
            }
            for &(i, k) in &self.self_pairs {
                let (i, k) = (i as usize, k as usize);
                if exact_within(
                    &self.parts[i].collider,
                    &s.world[i],
                    &self.parts[k].collider,
                    &s.world[k],
                    pad,
                )? {
                    return Ok(true);
                }
            }
            Ok(false)
        })
    }

    /// The smallest exact distance over every checked pair at `q` (0 when colliding).
    pub fn min_distance(&self, q: &[f64]) -> Result<f64> {
        with_scratch(|s| {
            if self.blocked.is_some() {
                return Ok(0.0);
            }
            self.fk(q, s)?;
            let dist = |a: &Part, pa: &Pose, c: &Collider, pc: &Pose| -> Result<f64> {
                parry3d_f64::query::distance(
                    &a.collider.parry_pose(pa),
                    a.collider.parry_shape().as_ref(),
                    &c.parry_pose(pc),
                    c.parry_shape().as_ref(),
                )
                .map(|d| d.distance)
                .map_err(|e| Error::Unsupported(format!("{e:?}")))
            };
            let mut best = f64::INFINITY;
            for &pi in &self.moving {
                let pi = pi as usize;
                for e in &self.env {
                    best = best.min(dist(&self.parts[pi], &s.world[pi], &e.collider, &e.pose)?);
                }
            }
            for &(i, k) in &self.self_pairs {
                let (i, k) = (i as usize, k as usize);
                best = best.min(dist(
                    &self.parts[i],
                    &s.world[i],
                    &self.parts[k].collider,
                    &s.world[k],
                )?);
            }
            Ok(best)
        })
    }

    /// Whether every state at the resolution steps strictly inside the piece
    /// `[t0, t1]` of the segment `a`-`b` is valid (exactly; `q` is scratch): what the
    /// bounded checkers fall back to next to a state only the exact check clears.
    pub(crate) fn piece_steps_valid(
        &self,
        a: &[f64],
        b: &[f64],
        (t0, t1): (f64, f64),
        q: &mut Vec<f64>,
    ) -> bool {
        let w = t1 - t0;
        let n = ((self.motion_steps(a, b) as f64 * w).ceil() as usize).max(1);
        (1..n).all(|i| {
            let t = t0 + w * i as f64 / n as f64;
            q.clear();
            q.extend(a.iter().zip(b).map(|(x, y)| x + t * (y - x)));
            self.is_valid(q)
        })
    }

    /// Number of states a segment from `a` to `b` is checked at (end points included:
    /// the steps plus one).
    pub fn motion_steps(&self, a: &[f64], b: &[f64]) -> usize {
        let travel: f64 = a
            .iter()
            .zip(b)
            .zip(&self.reach)
            .map(|((x, y), r)| (y - x).abs() * r)
            .sum();
        let n = (travel / self.options.resolution).ceil();
        if n.is_finite() {
            (n as usize).max(1)
        } else {
            1
        }
    }

    fn valid_in(&self, q: &[f64], s: &mut Scratch) -> bool {
        self.in_limits(q) && matches!(self.first_collision_in(q, s), Ok(None))
    }
}

impl StateValidator for ArmChecker {
    fn dof(&self) -> usize {
        self.kin.dof()
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        with_scratch(|s| self.valid_in(q, s))
    }
    fn clearance(&self, q: &[f64]) -> Option<f64> {
        self.min_distance(q).ok()
    }
}

impl MotionValidator for ArmChecker {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        let invalid0 = MotionCheck::Invalid { last_valid: 0.0 };
        let n = self.kin.dof();
        if a.len() != n || b.len() != n {
            return invalid0;
        }
        let steps = self.motion_steps(a, b);
        with_scratch(|s| {
            let mut q = std::mem::take(&mut s.q);
            q.clear();
            q.extend_from_slice(a);
            let mut out = MotionCheck::Valid;
            let mut last = 0.0;
            for i in 0..=steps {
                let t = i as f64 / steps as f64;
                for k in 0..n {
                    q[k] = a[k] + t * (b[k] - a[k]);
                }
                if i == steps {
                    q.copy_from_slice(b);
                }
                if !self.valid_in(&q, s) {
                    out = MotionCheck::Invalid { last_valid: last };
                    break;
                }
                last = t;
            }
            s.q = q;
            out
        })
    }
}

impl CollisionWorld {
    /// A checker for `robot` in the current world, with default options.
    pub fn checker(&self, robot: RobotId) -> Result<ArmChecker> {
        ArmChecker::new(self, robot, CheckerOptions::default())
    }
}
