//! The collision model of one robot: its link primitives over a [`Kinematics`], the
//! link pairs checked for self-collision, and the motion bounds the segment checker
//! uses.
//!
//! The robot is described in its own base (root) frame; where it stands in the world is
//! the world's business ([`crate::CollisionWorld::add_robot`]).
//!
//! **Which pairs are checked.** Two primitives are checked for self-collision unless
//! they are on the same link, their links are an allowed pair of the
//! [`tamp_core::AllowedCollisions`] list, or neither moves with any joint (their
//! relative pose is then constant).
//!
//! **Motion bound.** For every joint `j`, [`RobotCollider::joint_reach`] bounds the
//! distance from joint `j`'s axis to any point of the geometry that `j` moves, over all
//! configurations: the sum of the (constant) distances between consecutive link origins
//! from the joint's child link down to each link, plus the span of every prismatic joint
//! on the way, plus the primitive's offset and bounding radius. A straight joint-space
//! step `dq` then moves no point of the robot more than `sum_j |dq_j| * reach_j`
//! (revolute) or `|dq_j|` (prismatic).

use crate::collider::Collider;
use crate::{Error, Result};
use std::sync::Arc;
use tamp_core::{Kinematics, Pose, RobotGeometry};

/// One primitive fixed to a link.
#[derive(Debug, Clone)]
pub struct RobotPart {
    /// Link index.
    pub link: usize,
    /// Pose of the primitive in the link frame.
    pub origin: Pose,
    /// The primitive.
    pub collider: Arc<Collider>,
}

/// Joint sets per link, prismatic flags per joint, chain distances per joint and link.
type Analysis = (Vec<u128>, Vec<bool>, Vec<Vec<f64>>);

/// The collision model of a robot over its kinematic model.
#[derive(Clone)]
pub struct RobotCollider {
    kin: Arc<dyn Kinematics>,
    parts: Vec<RobotPart>,
    /// Part index pairs checked for self-collision.
    self_pairs: Vec<(u32, u32)>,
    /// For each link, the set of joints that move it (bit j = joint j).
    moved_by: Vec<u128>,
    /// For each joint, whether it is prismatic.
    prismatic: Vec<bool>,
    /// `chain[j][m]`: bound on the distance from joint j's axis to link m's origin
    /// (NaN when j does not move m).
    chain: Vec<Vec<f64>>,
    geometry: RobotGeometry,
}

impl std::fmt::Debug for RobotCollider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RobotCollider")
            .field("dof", &self.kin.dof())
            .field("parts", &self.parts.len())
            .field("self_pairs", &self.self_pairs.len())
            .finish()
    }
}

/// A reference configuration inside the limits (the middle, clamped to +/-1 where a
/// limit is infinite).
pub(crate) fn reference_configuration(kin: &dyn Kinematics) -> Vec<f64> {
    kin.joint_limits()
        .iter()
        .map(|l| {
            let lo = if l.lower.is_finite() { l.lower } else { -1.0 };
            let hi = if l.upper.is_finite() { l.upper } else { 1.0 };
            0.5 * (lo + hi)
        })
        .collect()
}

impl RobotCollider {
    /// Builds the model of `kin` with the primitives and allowed pairs of `geometry`.
    ///
    /// Errors: link names that differ from the model's, a shape on a link index out
    /// of range, a degenerate shape or a non-finite shape origin, an allowed pair
    /// naming an unknown link, more than 128 joints.
    pub fn new(kin: Arc<dyn Kinematics>, geometry: &RobotGeometry) -> Result<Self> {
        let names = kin.link_names();
        if geometry.link_names.as_slice() != names {
            return Err(Error::GeometryMismatch(format!(
                "geometry has links {:?}, the model {:?}",
                geometry.link_names, names
            )));
        }
        let n = kin.dof();
        if n > 128 {
            return Err(Error::GeometryMismatch(format!("{n} joints (at most 128)")));
        }
        let mut parts = Vec::with_capacity(geometry.shapes.len());
        for s in &geometry.shapes {
            let name = names.get(s.link).ok_or_else(|| {
                Error::GeometryMismatch(format!(
                    "shape on link index {} of {}",
                    s.link,
                    names.len()
                ))
            })?;
            crate::collider::check_pose(&format!("a shape of link `{name}`"), &s.origin)?;
            parts.push(RobotPart {
                link: s.link,
                origin: s.origin,
                collider: Arc::new(Collider::new(&format!("link `{name}`"), &s.shape)?),
            });
        }
        for (a, b) in geometry.allowed.pairs() {
            for x in [a, b] {
                if kin.link_index(x).is_none() {
                    return Err(Error::UnknownLink { name: x.into() });
                }
            }
        }
        let (moved_by, prismatic, chain) = Self::analyse(kin.as_ref())?;
        let mut me = Self {
            kin,
            parts,
            self_pairs: Vec::new(),
            moved_by,
            prismatic,
            chain,
            geometry: geometry.clone(),
        };
        me.self_pairs = me.compute_self_pairs();
        Ok(me)
    }

    /// Convenience: [`RobotCollider::new`] taking the model by value.
    pub fn from_kinematics<K: Kinematics + 'static>(
        kin: K,
        geometry: &RobotGeometry,
    ) -> Result<Self> {
        Self::new(Arc::new(kin), geometry)
    }

    fn analyse(kin: &dyn Kinematics) -> Result<Analysis> {
        let n = kin.dof();
        let nl = kin.num_links();
        let q0 = reference_configuration(kin);
        let mut p0 = vec![Pose::identity(); nl];
        kin.link_poses(&q0, &mut p0)?;
        let mut p1 = p0.clone();
        let mut moved_by = vec![0u128; nl];
        let mut prismatic = vec![false; n];
        let mut child = vec![usize::MAX; n];
        let limits = kin.joint_limits();
        for j in 0..n {
            let mut q = q0.clone();
            let span = limits[j].upper - limits[j].lower;
            let h = if span.is_finite() {
                (0.1 * span).min(0.1)
            } else {
                0.1
            };
            q[j] += h;
            kin.link_poses(&q, &mut p1)?;
            for m in 0..nl {
                let dt = (p1[m].translation.vector - p0[m].translation.vector).norm();
                let dr = p1[m].rotation.angle_to(&p0[m].rotation);
                if dt > 1e-9 || dr > 1e-9 {
                    moved_by[m] |= 1u128 << j;
                    if child[j] == usize::MAX {
                        child[j] = m;
                        prismatic[j] = dr <= 1e-9;
                    }
                }
            }
        }
        // parent of each link: the earlier link whose joint set is the largest subset
        let mut parent = vec![usize::MAX; nl];
        for m in 1..nl {
            let mut best: Option<(u32, usize)> = None;
            for p in 0..m {
                if moved_by[p] & !moved_by[m] == 0 {
                    let k = moved_by[p].count_ones();
                    if best.is_none_or(|(bk, _)| k >= bk) {
                        best = Some((k, p));
                    }
                }
            }
            if let Some((_, p)) = best {
                parent[m] = p;
            }
        }
        // edge length bound: measured distance between origins, plus the span of the
        // prismatic joint (if any) between parent and child
        let edge = |m: usize| -> f64 {
            let p = parent[m];
            if p == usize::MAX {
                return 0.0;
            }
            let mut d = (p0[m].translation.vector - p0[p].translation.vector).norm();
            let own = moved_by[m] & !moved_by[p];
            for (j, pr) in prismatic.iter().enumerate() {
                if own & (1u128 << j) != 0 && *pr {
                    let s = limits[j].upper - limits[j].lower;
                    d += if s.is_finite() { s } else { 1e3 };
                }
            }
            d
        };
        let mut chain = vec![vec![f64::NAN; nl]; n];
        for j in 0..n {
            let c = child[j];
            if c == usize::MAX {
                continue;
            }
            for m in 0..nl {
                if moved_by[m] & (1u128 << j) == 0 {
                    continue;
                }
                // walk up from m to c
                let mut d = 0.0;
                let mut k = m;
                let mut steps = 0;
                while k != c && k != usize::MAX && steps <= nl {
                    d += edge(k);
                    k = parent[k];
                    steps += 1;
                }
                if k != c {
                    // not a tree as expected: fall back to a loose but safe bound
                    d = p0
                        .iter()
                        .map(|p| (p.translation.vector - p0[c].translation.vector).norm())
                        .fold(0.0, f64::max)
                        * 2.0
                        + 1.0;
                }
                chain[j][m] = d;
            }
        }
        Ok((moved_by, prismatic, chain))
    }

    fn compute_self_pairs(&self) -> Vec<(u32, u32)> {
        let names = self.kin.link_names();
        let mut out = Vec::new();
        for i in 0..self.parts.len() {
            for k in (i + 1)..self.parts.len() {
                let (a, b) = (self.parts[i].link, self.parts[k].link);
                if a == b
                    || self.geometry.allowed.is_allowed(&names[a], &names[b])
                    || (self.moved_by[a] == 0 && self.moved_by[b] == 0)
                    || self.moved_by[a] == self.moved_by[b]
                {
                    continue;
                }
                out.push((i as u32, k as u32));
            }
        }
        out
    }

    /// The kinematic model.
    pub fn kinematics(&self) -> &Arc<dyn Kinematics> {
        &self.kin
    }
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.kin.dof()
    }
    /// The primitives.
    pub fn parts(&self) -> &[RobotPart] {
        &self.parts
    }
    /// The geometry it was built from.
    pub fn geometry(&self) -> &RobotGeometry {
        &self.geometry
    }
    /// Part index pairs checked for self-collision.
    pub fn self_pairs(&self) -> &[(u32, u32)] {
        &self.self_pairs
    }
    /// Index of the link `name`, or a typed error.
    pub fn link(&self, name: &str) -> Result<usize> {
        self.kin
            .link_index(name)
            .ok_or_else(|| Error::UnknownLink { name: name.into() })
    }
    /// Whether link `m` moves with any joint.
    pub fn link_moves(&self, m: usize) -> bool {
        self.moved_by.get(m).is_some_and(|b| *b != 0)
    }
    /// Whether links `a` and `b` are rigidly attached to each other (moved by the same
    /// joints).
    pub fn rigidly_attached(&self, a: usize, b: usize) -> bool {
        match (self.moved_by.get(a), self.moved_by.get(b)) {
            (Some(x), Some(y)) => x == y,
            _ => false,
        }
    }
    /// Whether joint `j` is prismatic.
    pub fn is_prismatic(&self, j: usize) -> bool {
        self.prismatic.get(j).copied().unwrap_or(false)
    }
    /// Bound on the distance from joint `j`'s axis to the origin of link `m` over all
    /// configurations (`None` when `j` does not move `m`).
    pub fn chain_distance(&self, j: usize, m: usize) -> Option<f64> {
        self.chain
            .get(j)
            .and_then(|c| c.get(m))
            .copied()
            .filter(|d| !d.is_nan())
    }
    /// Bound on how far from joint `j`'s axis any point of a primitive that `j` moves
    /// can be, over all configurations (0 when `j` moves no primitive).
    pub fn joint_reach(&self, j: usize) -> f64 {
        self.parts
            .iter()
            .filter_map(|p| {
                self.chain_distance(j, p.link)
                    .map(|d| d + p.origin.translation.vector.norm() + p.collider.bounding_radius())
            })
            .fold(0.0, f64::max)
    }
    /// Link pairs (by index, smaller first) whose primitives intersect at `q`, every pair
    /// of distinct links considered (the allowed list ignored): what an allowed-collision
    /// generator samples.
    pub fn colliding_link_pairs(&self, q: &[f64], out: &mut Vec<(usize, usize)>) -> Result<()> {
        out.clear();
        let mut poses = vec![Pose::identity(); self.kin.num_links()];
        self.kin.link_poses(q, &mut poses)?;
        let world: Vec<Pose> = self
            .parts
            .iter()
            .map(|p| poses[p.link] * p.origin)
            .collect();
        for i in 0..self.parts.len() {
            for k in (i + 1)..self.parts.len() {
                let (a, b) = (self.parts[i].link, self.parts[k].link);
                if a == b {
                    continue;
                }
                let key = (a.min(b), a.max(b));
                if out.contains(&key) {
                    continue;
                }
                if crate::collider::within(
                    &self.parts[i].collider,
                    &world[i],
                    &self.parts[k].collider,
                    &world[k],
                    0.0,
                )? {
                    out.push(key);
                }
            }
        }
        out.sort_unstable();
        Ok(())
    }
}
