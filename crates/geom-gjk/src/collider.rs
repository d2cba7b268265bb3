//! A validated collision shape: the parry shape used for exact queries, plus the cheap
//! conservative geometry used to prove separation quickly.
//!
//! Every [`Collider`] carries
//! - the exact shape (parry3d-f64; a cylinder along its local z, as in tamp-core, is
//!   parry's y-axis cylinder turned by +90 deg about x),
//! - a bounding sphere about its origin,
//! - a *core* for fast tests: a segment with a radius (sphere, capsule, and a cylinder's
//!   enclosing capsule), an oriented box, or nothing (convex hulls: bounding sphere only),
//! - a set of *covering spheres* whose union contains the shape (a capsule's spheres
//!   along its axis, a box's grid cells, a hull's bounding sphere).
//!
//! The fast tests only ever prove *separation*: a gap computed between outer
//! approximations is a lower bound of the true distance. Anything they cannot prove
//! goes to parry's GJK/EPA.

use crate::{Error, Result};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use parry3d_f64::math::{Pose as PPose, Rotation as PRot, Vector as PVec};
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder, SharedShape};
use tamp_core::{Pose, Shape};

/// Converts a nalgebra isometry to parry's (glam) pose by copying fields.
#[inline]
pub fn to_parry(p: &Pose) -> PPose {
    let t = &p.translation.vector;
    let q = p.rotation.quaternion();
    PPose::from_parts(
        PVec::new(t.x, t.y, t.z),
        PRot::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// Converts a parry (glam) vector to a nalgebra point.
#[inline]
pub fn point_from_parry(v: PVec) -> Point3<f64> {
    Point3::new(v.x, v.y, v.z)
}

/// Converts a parry (glam) vector to a nalgebra vector.
#[inline]
pub fn vector_from_parry(v: PVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Whether every entry of the pose is finite.
pub fn pose_is_finite(p: &Pose) -> bool {
    p.translation.vector.iter().all(|x| x.is_finite())
        && p.rotation.coords.iter().all(|x| x.is_finite())
}

pub(crate) fn check_pose(what: &str, p: &Pose) -> Result<()> {
    if pose_is_finite(p) {
        Ok(())
    } else {
        Err(Error::NonFinitePose { what: what.into() })
    }
}

/// The core of a shape for fast separation tests, in the shape's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Core {
    /// All points within `radius` of the segment `a`-`b` (contains the shape).
    Segment {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    /// The box `[-half, half]` (exactly the shape).
    Obb { half: Vector3<f64> },
    /// Only the bounding sphere is known.
    Hull,
}

/// A validated collision shape with its exact (parry) and conservative (sphere) forms.
#[derive(Clone)]
pub struct Collider {
    shape: Shape,
    parry: SharedShape,
    /// Extra transform from the shape's frame to parry's shape frame (cylinders).
    parry_offset: Option<Pose>,
    bound_radius: f64,
    pub(crate) core: Core,
    /// Whether the core is the shape itself (sphere, capsule, box), not an outer bound.
    pub(crate) core_exact: bool,
    /// Covering spheres: centres in the shape's frame and radii.
    pub(crate) cover: Vec<(Vector3<f64>, f64)>,
}

impl std::fmt::Debug for Collider {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Collider")
            .field("shape", &self.shape)
            .field("bound_radius", &self.bound_radius)
            .field("cover", &self.cover.len())
            .finish()
    }
}

/// Covering spheres of the segment `a`-`b` inflated by `r`: `n` centres spaced `s`
/// apart with radius `sqrt(r^2 + (s/2)^2)`, at most 15 % larger than `r`.
fn segment_cover(a: Vector3<f64>, b: Vector3<f64>, r: f64) -> Vec<(Vector3<f64>, f64)> {
    // spacing s with s/2 <= 0.57 r keeps the radius within 1.15 r
    spaced_cover(a, b, r, 1.14, 32)
}

/// Covering spheres of the segment `a`-`b` inflated by `r`, centres on both end points
/// and between, at most `spacing * r` apart (and at most `max_gaps` gaps), each of
/// radius `sqrt(r^2 + (s/2)^2)`.
pub(crate) fn spaced_cover(
    a: Vector3<f64>,
    b: Vector3<f64>,
    r: f64,
    spacing: f64,
    max_gaps: usize,
) -> Vec<(Vector3<f64>, f64)> {
    let len = (b - a).norm();
    if len <= 1e-12 {
        return vec![(a, r)];
    }
    let n = ((len / (spacing * r)).ceil() as usize).clamp(1, max_gaps) + 1;
    let s = len / (n - 1) as f64;
    let rr = (r * r + 0.25 * s * s).sqrt();
    (0..n)
        .map(|i| (a + (b - a) * (i as f64 / (n - 1) as f64), rr))
        .collect()
}

/// Covering spheres of the box `[-h, h]`: a grid of near-cubic cells (at most 4 per
/// axis), one sphere per cell through the cell's corners.
fn box_cover(h: Vector3<f64>) -> Vec<(Vector3<f64>, f64)> {
    let m = h.min();
    box_grid(&h, &h.map(|x| ((x / m).round() as usize).clamp(1, 4)))
}

/// Covering spheres of the box `[-h, h]` on a grid of `k` cells a side: one sphere per
/// cell through the cell's corners.
pub(crate) fn box_grid(h: &Vector3<f64>, k: &Vector3<usize>) -> Vec<(Vector3<f64>, f64)> {
    let cell = Vector3::new(h.x / k.x as f64, h.y / k.y as f64, h.z / k.z as f64);
    let r = cell.norm();
    let mut out = Vec::with_capacity(k.x * k.y * k.z);
    for i in 0..k.x {
        for j in 0..k.y {
            for l in 0..k.z {
                let c = Vector3::new(
                    -h.x + (2 * i + 1) as f64 * cell.x,
                    -h.y + (2 * j + 1) as f64 * cell.y,
                    -h.z + (2 * l + 1) as f64 * cell.z,
                );
                out.push((c, r));
            }
        }
    }
    out
}

impl Collider {
    /// Validates `shape` (`what` names it in errors) and builds its exact and
    /// conservative forms.
    ///
    /// ```
    /// use geom_gjk::Collider;
    /// use tamp_core::Shape;
    /// let c = Collider::new("pad", &Shape::Sphere { radius: 0.1 }).unwrap();
    /// assert_eq!(c.bounding_radius(), 0.1);
    /// assert!(Collider::new("bad", &Shape::Sphere { radius: 0.0 }).is_err());
    /// ```
    pub fn new(what: &str, shape: &Shape) -> Result<Self> {
        let bad = |reason: &str| Error::InvalidShape {
            what: what.into(),
            reason: reason.into(),
        };
        if !shape.is_valid() {
            return Err(bad(
                "sizes must be finite and positive (a hull needs >= 4 finite points)",
            ));
        }
        let (parry, parry_offset, core, cover): (SharedShape, _, _, _) = match shape {
            Shape::Sphere { radius } => (
                SharedShape::new(Ball::new(*radius)),
                None,
                Core::Segment {
                    a: Vector3::zeros(),
                    b: Vector3::zeros(),
                    radius: *radius,
                },
                vec![(Vector3::zeros(), *radius)],
            ),
            Shape::Box { half_extents: h } => (
                SharedShape::new(Cuboid::new(PVec::new(h.x, h.y, h.z))),
                None,
                Core::Obb { half: *h },
                box_cover(*h),
            ),
            Shape::Capsule {
                half_length,
                radius,
            } => {
                let a = Vector3::new(0.0, 0.0, -half_length);
                let b = Vector3::new(0.0, 0.0, *half_length);
                (
                    SharedShape::new(Capsule::new_z(*half_length, *radius)),
                    None,
                    Core::Segment {
                        a,
                        b,
                        radius: *radius,
                    },
                    segment_cover(a, b, *radius),
                )
            }
            Shape::Cylinder {
                half_length,
                radius,
            } => {
                let a = Vector3::new(0.0, 0.0, -half_length);
                let b = Vector3::new(0.0, 0.0, *half_length);
                let offset = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
                (
                    SharedShape::new(Cylinder::new(*half_length, *radius)),
                    Some(offset),
                    // the capsule with the same axis and radius contains the cylinder
                    Core::Segment {
                        a,
                        b,
                        radius: *radius,
                    },
                    segment_cover(a, b, *radius),
                )
            }
            Shape::Convex { points } => {
                if !spans_volume(points) {
                    return Err(bad("the points span no volume (coplanar or repeated)"));
                }
                let pts: Vec<PVec> = points.iter().map(|p| PVec::new(p.x, p.y, p.z)).collect();
                let hull = ConvexPolyhedron::from_convex_hull(&pts)
                    .ok_or_else(|| bad("the points span no volume (coplanar or repeated)"))?;
                let r = shape.bounding_radius();
                (
                    SharedShape::new(hull),
                    None,
                    Core::Hull,
                    vec![(Vector3::zeros(), r)],
                )
            }
        };
        Ok(Self {
            shape: shape.clone(),
            parry,
            parry_offset,
            bound_radius: shape.bounding_radius(),
            core,
            core_exact: matches!(
                shape,
                Shape::Sphere { .. } | Shape::Capsule { .. } | Shape::Box { .. }
            ),
            cover,
        })
    }

    /// The shape it was built from.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// Radius of a sphere about the shape's origin containing it.
    pub fn bounding_radius(&self) -> f64 {
        self.bound_radius
    }

    /// The parry shape (in parry's own frame; see [`Collider::parry_pose`]).
    pub fn parry_shape(&self) -> &SharedShape {
        &self.parry
    }

    /// The parry pose of the shape placed at `pose` (nalgebra, the shape's frame).
    #[inline]
    pub fn parry_pose(&self, pose: &Pose) -> PPose {
        match &self.parry_offset {
            None => to_parry(pose),
            Some(o) => to_parry(&(pose * o)),
        }
    }

    /// Number of covering spheres.
    pub fn num_covering_spheres(&self) -> usize {
        self.cover.len()
    }
}

/// Whether the points span a volume: their extent off the best line and off the
/// best plane through them is more than 1e-9 of their diameter.
fn spans_volume(points: &[Point3<f64>]) -> bool {
    let Some(p0) = points.first() else {
        return false;
    };
    let far = |from: &Point3<f64>| {
        points
            .iter()
            .copied()
            .max_by(|a, b| (a - from).norm().total_cmp(&(b - from).norm()))
            .unwrap_or(*from)
    };
    let a = far(p0);
    let b = far(&a);
    let d = (b - a).norm();
    if d <= 0.0 {
        return false;
    }
    let tol = 1e-9 * d;
    let u = (b - a) / d;
    let Some(c) = points.iter().max_by(|x, y| {
        let ox = (*x - a) - u * (*x - a).dot(&u);
        let oy = (*y - a) - u * (*y - a).dot(&u);
        ox.norm().total_cmp(&oy.norm())
    }) else {
        return false;
    };
    let n = u.cross(&(c - a));
    if n.norm() <= tol {
        return false;
    }
    let n = n.normalize();
    points.iter().any(|p| (p - a).dot(&n).abs() > tol)
}

/// A collider's core placed in a frame, for fast tests.
#[derive(Debug, Clone, Copy)]
pub(crate) enum PlacedCore {
    Segment {
        a: Vector3<f64>,
        b: Vector3<f64>,
        radius: f64,
    },
    Obb {
        center: Vector3<f64>,
        /// Box axes in the frame (columns).
        rot: Matrix3<f64>,
        half: Vector3<f64>,
    },
    Hull {
        center: Vector3<f64>,
        radius: f64,
    },
}

impl PlacedCore {
    #[inline]
    pub(crate) fn new(c: &Collider, pose: &Pose) -> Self {
        match c.core {
            Core::Segment { a, b, radius } => PlacedCore::Segment {
                a: pose.transform_vector(&a) + pose.translation.vector,
                b: pose.transform_vector(&b) + pose.translation.vector,
                radius,
            },
            Core::Obb { half } => PlacedCore::Obb {
                center: pose.translation.vector,
                rot: pose.rotation.to_rotation_matrix().into_inner(),
                half,
            },
            Core::Hull => PlacedCore::Hull {
                center: pose.translation.vector,
                radius: c.bound_radius,
            },
        }
    }

    /// The core moved by the rigid transform `x -> m x + t`.
    #[inline]
    pub(crate) fn transformed(&self, m: &Matrix3<f64>, t: &Vector3<f64>) -> Self {
        match self {
            PlacedCore::Segment { a, b, radius } => PlacedCore::Segment {
                a: m * a + t,
                b: m * b + t,
                radius: *radius,
            },
            PlacedCore::Obb { center, rot, half } => PlacedCore::Obb {
                center: m * center + t,
                rot: m * rot,
                half: *half,
            },
            PlacedCore::Hull { center, radius } => PlacedCore::Hull {
                center: m * center + t,
                radius: *radius,
            },
        }
    }

    /// A lower bound of the distance between the sphere `(c, r)` and this core
    /// (exact for segments and boxes; negative when they overlap).
    #[inline]
    pub(crate) fn sphere_gap(&self, c: &Vector3<f64>, r: f64) -> f64 {
        match self {
            PlacedCore::Segment { a, b, radius } => point_segment_dist(c, a, b) - radius - r,
            PlacedCore::Obb { center, rot, half } => {
                let l = rot.tr_mul(&(c - center));
                box_point_dist(&l, half) - r
            }
            PlacedCore::Hull { center, radius } => (c - center).norm() - radius - r,
        }
    }
}

/// Distance from the point `l` (box frame) to the box `[-h, h]`.
#[inline]
fn box_point_dist(l: &Vector3<f64>, h: &Vector3<f64>) -> f64 {
    let dx = (l.x.abs() - h.x).max(0.0);
    let dy = (l.y.abs() - h.y).max(0.0);
    let dz = (l.z.abs() - h.z).max(0.0);
    (dx * dx + dy * dy + dz * dz).sqrt()
}

#[inline]
pub(crate) fn point_segment_dist(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// Distance between segments `p1-q1` and `p2-q2` (Ericson, Real-Time Collision
/// Detection, 5.1.9).
#[inline]
pub(crate) fn segment_segment_dist(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    const EPS: f64 = 1e-18;
    let (s, t);
    if a <= EPS && e <= EPS {
        return r.norm();
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

/// Tolerance added to every fast separation proof, covering floating-point rounding
/// in the sphere arithmetic and GJK's own tolerance (m).
pub const FAST_PATH_EPSILON: f64 = 1e-7;

/// How far inside the margin an analytic distance must be for the fast path to call a
/// pair colliding without asking parry (m): larger than GJK's distance error.
pub const COLLISION_TOLERANCE: f64 = 1e-6;

/// Whether the fast tests prove that collider `ca` at `pa` and `cb` at `pb` are more
/// than `margin` apart. `false` means "not proven", not "colliding".
pub(crate) fn proven_separated(
    ca: &Collider,
    pa: &Pose,
    cb: &Collider,
    pb: &Pose,
    margin: f64,
) -> bool {
    let a = PlacedCore::new(ca, pa);
    let b = PlacedCore::new(cb, pb);
    cores_separated(ca, &a, cb, &b, margin)
}

/// What the fast tests can tell about a pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Verdict {
    /// More than the margin apart.
    Separated,
    /// Within the margin, by an exact (analytic) distance, [`COLLISION_TOLERANCE`] to spare.
    Colliding,
    /// Ask parry.
    Unknown,
}

/// [`proven_separated`] on placed cores.
#[inline]
pub(crate) fn cores_separated(
    ca: &Collider,
    a: &PlacedCore,
    cb: &Collider,
    b: &PlacedCore,
    margin: f64,
) -> bool {
    core_verdict(ca, a, cb, b, margin) == Verdict::Separated
}

/// The fast verdict on a pair. `Colliding` only where both cores are the shapes
/// themselves and the analytic distance is below the margin by more than
/// [`COLLISION_TOLERANCE`]; `Separated` where outer bounds are apart by more than the
/// margin plus [`FAST_PATH_EPSILON`].
#[inline]
pub(crate) fn core_verdict(
    ca: &Collider,
    a: &PlacedCore,
    cb: &Collider,
    b: &PlacedCore,
    margin: f64,
) -> Verdict {
    let m = margin + FAST_PATH_EPSILON;
    let hit = margin - COLLISION_TOLERANCE;
    match (a, b) {
        (
            PlacedCore::Segment {
                a: a1,
                b: b1,
                radius: r1,
            },
            PlacedCore::Segment {
                a: a2,
                b: b2,
                radius: r2,
            },
        ) => {
            let d = segment_segment_dist(a1, b1, a2, b2) - r1 - r2;
            if d > m {
                Verdict::Separated
            } else if d < hit && ca.core_exact && cb.core_exact {
                Verdict::Colliding
            } else {
                Verdict::Unknown
            }
        }
        (_, PlacedCore::Obb { .. }) => cover_verdict(ca, a, b, m, hit),
        (PlacedCore::Obb { .. }, _) => cover_verdict(cb, b, a, m, hit),
        (_, PlacedCore::Hull { center, radius }) => sep(a.sphere_gap(center, *radius) > m),
        (PlacedCore::Hull { center, radius }, _) => sep(b.sphere_gap(center, *radius) > m),
    }
}

#[inline]
fn sep(b: bool) -> Verdict {
    if b {
        Verdict::Separated
    } else {
        Verdict::Unknown
    }
}

/// Covering spheres of `c` (placed as `core`) against the box `other`: separated when
/// every sphere is more than `m` away; colliding when `c` is exact and a point of its
/// core (a point of a capsule's axis within its radius, a box centre) is within `hit`.
#[inline]
fn cover_verdict(c: &Collider, core: &PlacedCore, other: &PlacedCore, m: f64, hit: f64) -> Verdict {
    let PlacedCore::Obb { center, rot, half } = other else {
        return sep(cover_gap_ok(c, core, other, m));
    };
    match core {
        PlacedCore::Segment { a, b, radius } => {
            let n = c.cover.len();
            let rc = c.cover.first().map_or(0.0, |x| x.1);
            let steps = (n.max(2) - 1) as f64;
            let la = rot.tr_mul(&(a - center));
            let lb = rot.tr_mul(&(b - center));
            let mut all_clear = true;
            for i in 0..n {
                let l = la + (lb - la) * (i as f64 / steps);
                let d = box_point_dist(&l, half);
                if c.core_exact && d - radius < hit {
                    return Verdict::Colliding;
                }
                all_clear &= d - rc > m;
            }
            sep(all_clear)
        }
        PlacedCore::Obb {
            center: c2,
            half: h2,
            ..
        } => {
            if h2.min() > 0.0 && box_point_dist(&rot.tr_mul(&(c2 - center)), half) < hit {
                return Verdict::Colliding;
            }
            sep(cover_gap_ok(c, core, other, m))
        }
        PlacedCore::Hull { .. } => sep(cover_gap_ok(c, core, other, m)),
    }
}

/// Whether every covering sphere of `c` (placed as `core`) is more than `m` from
/// `other`.
#[inline]
fn cover_gap_ok(c: &Collider, core: &PlacedCore, other: &PlacedCore, m: f64) -> bool {
    match core {
        PlacedCore::Segment { a, b, .. } => {
            // the covering spheres are evenly spaced along the segment, same radius
            let n = c.cover.len();
            let rc = c.cover.first().map_or(0.0, |x| x.1);
            let steps = (n.max(2) - 1) as f64;
            match other {
                PlacedCore::Obb { center, rot, half } => {
                    let la = rot.tr_mul(&(a - center));
                    let lb = rot.tr_mul(&(b - center));
                    (0..n).all(|i| {
                        let l = la + (lb - la) * (i as f64 / steps);
                        box_point_dist(&l, half) - rc > m
                    })
                }
                _ => (0..n).all(|i| {
                    let w = a + (b - a) * (i as f64 / steps);
                    other.sphere_gap(&w, rc) > m
                }),
            }
        }
        PlacedCore::Obb { center, rot, .. } => c.cover.iter().all(|(ctr, r)| {
            let w = rot * ctr + center;
            other.sphere_gap(&w, *r) > m
        }),
        PlacedCore::Hull { center, radius } => other.sphere_gap(center, *radius) > m,
    }
}

/// parry's exact answer: whether the shapes are within `margin` (intersecting when
/// `margin == 0`).
pub(crate) fn exact_within(
    ca: &Collider,
    pa: &Pose,
    cb: &Collider,
    pb: &Pose,
    margin: f64,
) -> Result<bool> {
    let (qa, qb) = (ca.parry_pose(pa), cb.parry_pose(pb));
    if margin <= 0.0 {
        parry3d_f64::query::intersection_test(&qa, ca.parry.as_ref(), &qb, cb.parry.as_ref())
            .map(|r| r.intersecting)
            .map_err(|e| Error::Unsupported(format!("{e:?}")))
    } else {
        parry3d_f64::query::distance(&qa, ca.parry.as_ref(), &qb, cb.parry.as_ref())
            .map(|r| r.distance <= margin)
            .map_err(|e| Error::Unsupported(format!("{e:?}")))
    }
}

/// Fast-then-exact test: `Ok(true)` when the shapes are within `margin`.
#[inline]
pub(crate) fn within(
    ca: &Collider,
    pa: &Pose,
    cb: &Collider,
    pb: &Pose,
    margin: f64,
) -> Result<bool> {
    let d2 = (pa.translation.vector - pb.translation.vector).norm_squared();
    let reach = ca.bound_radius + cb.bound_radius + margin + FAST_PATH_EPSILON;
    if d2 > reach * reach || proven_separated(ca, pa, cb, pb, margin) {
        return Ok(false);
    }
    exact_within(ca, pa, cb, pb, margin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn covers_contain_their_shapes() {
        // every point of the shape's support (sampled on its surface) is in a sphere
        let shapes = [
            Shape::Capsule {
                half_length: 0.2,
                radius: 0.05,
            },
            Shape::Box {
                half_extents: Vector3::new(0.3, 0.05, 0.02),
            },
            Shape::Cylinder {
                half_length: 0.1,
                radius: 0.07,
            },
        ];
        for s in &shapes {
            let c = Collider::new("s", s).expect("valid");
            let mut worst: f64 = -1.0;
            for i in 0..40 {
                for j in 0..40 {
                    let th = i as f64 / 40.0 * std::f64::consts::TAU;
                    let ph = j as f64 / 39.0 * std::f64::consts::PI;
                    let dir = Vector3::new(ph.sin() * th.cos(), ph.sin() * th.sin(), ph.cos());
                    // support point of the exact shape
                    let p = c
                        .parry
                        .as_support_map()
                        .expect("support map")
                        .local_support_point(c.parry_offset.map_or(
                            PVec::new(dir.x, dir.y, dir.z),
                            |o| {
                                let d = o.inverse_transform_vector(&dir);
                                PVec::new(d.x, d.y, d.z)
                            },
                        ));
                    let p = c.parry_offset.map_or(vector_from_parry(p), |o| {
                        o.transform_vector(&vector_from_parry(p))
                    });
                    let inside = c
                        .cover
                        .iter()
                        .map(|(ctr, r)| (p - ctr).norm() - r)
                        .fold(f64::INFINITY, f64::min);
                    worst = worst.max(inside);
                }
            }
            assert!(
                worst <= 1e-12,
                "{s:?}: a surface point lies {worst} outside"
            );
        }
    }

    #[test]
    fn segment_distance_matches_brute_force() {
        let segs = [
            (Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0)),
            (Vector3::new(0.5, 1.0, 0.3), Vector3::new(0.2, -1.0, 0.3)),
            (Vector3::new(2.0, 0.0, 0.0), Vector3::new(3.0, 0.5, 0.1)),
            (Vector3::new(0.1, 0.1, 0.1), Vector3::new(0.1, 0.1, 0.1)),
        ];
        for (p1, q1) in &segs {
            for (p2, q2) in &segs {
                let d = segment_segment_dist(p1, q1, p2, q2);
                let mut best = f64::INFINITY;
                for i in 0..=200 {
                    for j in 0..=200 {
                        let a = p1 + (q1 - p1) * (i as f64 / 200.0);
                        let b = p2 + (q2 - p2) * (j as f64 / 200.0);
                        best = best.min((a - b).norm());
                    }
                }
                assert!(d <= best + 1e-12 && d >= best - 1e-2, "{d} vs {best}");
            }
        }
    }

    #[test]
    fn degenerate_shapes_are_typed_errors() {
        for s in [
            Shape::Sphere { radius: -1.0 },
            Shape::Box {
                half_extents: Vector3::new(0.1, 0.0, 0.1),
            },
            Shape::Capsule {
                half_length: 0.1,
                radius: f64::NAN,
            },
            Shape::Convex {
                points: vec![Point3::origin(); 4],
            },
            Shape::Convex {
                points: vec![
                    Point3::new(0.0, 0.0, 0.0),
                    Point3::new(1.0, 0.0, 0.0),
                    Point3::new(0.0, 1.0, 0.0),
                    Point3::new(1.0, 1.0, 0.0),
                ],
            },
        ] {
            assert!(
                matches!(Collider::new("x", &s), Err(Error::InvalidShape { .. })),
                "{s:?}"
            );
        }
    }
}
