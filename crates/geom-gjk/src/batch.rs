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

use crate::checker::{ArmChecker, group_pairs};
use crate::clearance::{Clearance, Counts, MIN_PIECE, travel_coefficients};
use crate::collider::{FAST_PATH_EPSILON, spaced_cover};
use crate::{Error, Result};
use std::cell::RefCell;
use std::sync::Arc;
use tamp_core::{Kinematics, MotionCheck, MotionValidator, Pose, Shape, StateValidator, TreeJoint};

/// Configurations evaluated at once.
pub const LANES: usize = 8;

/// Margin covering the f32 rounding of the batched forward kinematics and distances
/// (m): lower bounds are lowered, upper bounds raised by it.
pub const BATCH_EPSILON: f64 = 5e-5;

type V = [f32; LANES];

/// A lane vector from a function of the lane (a plain loop: no closure calls survive
/// inlining, unlike `std::array::from_fn`).
#[inline(always)]
fn lanes(f: impl Fn(usize) -> f32) -> V {
    let mut o = [0f32; LANES];
    for (i, x) in o.iter_mut().enumerate() {
        *x = f(i);
    }
    o
}
/// Three values from a function of the index.
#[inline(always)]
fn arr3<T>(f: impl Fn(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}
/// Nine values from a function of the index.
#[inline(always)]
fn arr9<T>(f: impl Fn(usize) -> T) -> [T; 9] {
    [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8)]
}
#[inline(always)]
fn splat(x: f32) -> V {
    [x; LANES]
}
/// Whether every lane of `a` is at least `b`.
#[inline(always)]
fn all_ge(a: V, b: V) -> bool {
    let mut ok = true;
    for i in 0..LANES {
        ok &= a[i] >= b[i];
    }
    ok
}

/// The lane operations of the batch: [`Portable`] lane loops, or AVX2 + FMA
/// instructions ([`Avx2Ops`]) where the CPU has them. The compiler vectorises the
/// portable loops, but not always across the lanes: across matrix entries it
/// gathers, shuffles and stalls on what it just stored. The AVX2 operations fuse
/// multiply-adds (rounding less), so [`BATCH_EPSILON`] covers both.
trait Ops: Copy {
    fn add(self, a: V, b: V) -> V;
    fn sub(self, a: V, b: V) -> V;
    fn mul(self, a: V, b: V) -> V;
    /// `a * b + c`.
    fn mad(self, a: V, b: V, c: V) -> V;
    fn muls(self, a: V, s: f32) -> V;
    fn vmin(self, a: V, b: V) -> V;
    fn vmax(self, a: V, b: V) -> V;
    fn vabs(self, a: V) -> V;
    fn vsqrt(self, a: V) -> V;
    /// See [`sin_cos`].
    fn sin_cos(self, x: V) -> (V, V);
}

/// The portable lane loops.
#[derive(Clone, Copy)]
struct Portable;

impl Ops for Portable {
    #[inline(always)]
    fn add(self, a: V, b: V) -> V {
        lanes(|i| a[i] + b[i])
    }
    #[inline(always)]
    fn sub(self, a: V, b: V) -> V {
        lanes(|i| a[i] - b[i])
    }
    #[inline(always)]
    fn mul(self, a: V, b: V) -> V {
        lanes(|i| a[i] * b[i])
    }
    #[inline(always)]
    fn mad(self, a: V, b: V, c: V) -> V {
        lanes(|i| a[i] * b[i] + c[i])
    }
    #[inline(always)]
    fn muls(self, a: V, s: f32) -> V {
        lanes(|i| a[i] * s)
    }
    #[inline(always)]
    fn vmin(self, a: V, b: V) -> V {
        lanes(|i| if a[i] < b[i] { a[i] } else { b[i] })
    }
    #[inline(always)]
    fn vmax(self, a: V, b: V) -> V {
        lanes(|i| if a[i] > b[i] { a[i] } else { b[i] })
    }
    #[inline(always)]
    fn vabs(self, a: V) -> V {
        lanes(|i| a[i].abs())
    }
    #[inline(always)]
    fn vsqrt(self, a: V) -> V {
        lanes(|i| a[i].sqrt())
    }
    #[inline(always)]
    fn sin_cos(self, x: V) -> (V, V) {
        sin_cos(x)
    }
}

/// AVX2 + FMA lane operations (pulp's safe wrappers; the token is checked once per
/// checker).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx2Ops(pulp::x86::V3);

#[cfg(target_arch = "x86_64")]
impl Ops for Avx2Ops {
    #[inline(always)]
    fn add(self, a: V, b: V) -> V {
        pulp::cast(self.0.avx._mm256_add_ps(pulp::cast(a), pulp::cast(b)))
    }
    #[inline(always)]
    fn sub(self, a: V, b: V) -> V {
        pulp::cast(self.0.avx._mm256_sub_ps(pulp::cast(a), pulp::cast(b)))
    }
    #[inline(always)]
    fn mul(self, a: V, b: V) -> V {
        pulp::cast(self.0.avx._mm256_mul_ps(pulp::cast(a), pulp::cast(b)))
    }
    #[inline(always)]
    fn mad(self, a: V, b: V, c: V) -> V {
        pulp::cast(
            self.0
                .fma
                ._mm256_fmadd_ps(pulp::cast(a), pulp::cast(b), pulp::cast(c)),
        )
    }
    #[inline(always)]
    fn muls(self, a: V, s: f32) -> V {
        self.mul(a, splat(s))
    }
    #[inline(always)]
    fn vmin(self, a: V, b: V) -> V {
        // `a < b ? a : b`, as the portable loop
        pulp::cast(self.0.avx._mm256_min_ps(pulp::cast(a), pulp::cast(b)))
    }
    #[inline(always)]
    fn vmax(self, a: V, b: V) -> V {
        pulp::cast(self.0.avx._mm256_max_ps(pulp::cast(a), pulp::cast(b)))
    }
    #[inline(always)]
    fn vabs(self, a: V) -> V {
        let mask = self
            .0
            .avx
            ._mm256_castsi256_ps(self.0.avx._mm256_set1_epi32(i32::MAX));
        pulp::cast(self.0.avx._mm256_and_ps(pulp::cast(a), mask))
    }
    #[inline(always)]
    fn vsqrt(self, a: V) -> V {
        pulp::cast(self.0.avx._mm256_sqrt_ps(pulp::cast(a)))
    }
    #[inline(always)]
    fn sin_cos(self, x: V) -> (V, V) {
        let (s, c) = sin_cos_avx2(self.0, pulp::cast(x));
        (pulp::cast(s), pulp::cast(c))
    }
}

type V3 = [V; 3];

#[inline(always)]
fn sub3<O: Ops>(o: O, a: &V3, b: &V3) -> V3 {
    [o.sub(a[0], b[0]), o.sub(a[1], b[1]), o.sub(a[2], b[2])]
}
#[inline(always)]
fn sub3s<O: Ops>(o: O, a: &V3, b: &[f32; 3]) -> V3 {
    [
        o.sub(a[0], splat(b[0])),
        o.sub(a[1], splat(b[1])),
        o.sub(a[2], splat(b[2])),
    ]
}
#[inline(always)]
fn dot3<O: Ops>(o: O, a: &V3, b: &V3) -> V {
    o.mad(a[0], b[0], o.mad(a[1], b[1], o.mul(a[2], b[2])))
}
#[inline(always)]
fn dot3s<O: Ops>(o: O, a: &V3, b: &[f32; 3]) -> V {
    o.mad(
        a[0],
        splat(b[0]),
        o.mad(a[1], splat(b[1]), o.muls(a[2], b[2])),
    )
}
#[inline(always)]
fn norm3<O: Ops>(o: O, a: &V3) -> V {
    o.vsqrt(dot3(o, a, a))
}

/// `sin` and `cos` of every lane (Cody-Waite reduction to `[-pi/4, pi/4]`, Cephes'
/// minimax polynomials; absolute error about 1e-7 for |x| up to a few thousand).
#[inline(always)]
fn sin_cos(x: V) -> (V, V) {
    const TWO_OVER_PI: f32 = std::f32::consts::FRAC_2_PI;
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23: adding it rounds to an integer
    const P1: f32 = 1.570_312_5; // pi/2 split into exactly representable parts
    const P2: f32 = 4.837_512_8e-4;
    const P3: f32 = 7.549_79e-8;
    let k = lanes(|i| (x[i] * TWO_OVER_PI + MAGIC) - MAGIC);
    let r = lanes(|i| ((x[i] - k[i] * P1) - k[i] * P2) - k[i] * P3);
    let r2 = Portable.mul(r, r);
    let sr = lanes(|i| {
        let z = r2[i];
        r[i] + r[i] * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4))
    });
    let cr = lanes(|i| {
        let z = r2[i];
        1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5))
    });
    // the quadrant k mod 4: odd quadrants swap sin and cos; signs from bits 1 of k
    // and k + 1
    let kq: [i32; LANES] = {
        let mut o = [0i32; LANES];
        for (o, k) in o.iter_mut().zip(k) {
            *o = k as i32;
        }
        o
    };
    let s = lanes(|i| {
        let v = if kq[i] & 1 == 0 { sr[i] } else { cr[i] };
        if kq[i] & 2 == 0 { v } else { -v }
    });
    let c = lanes(|i| {
        let v = if kq[i] & 1 == 0 { cr[i] } else { sr[i] };
        if (kq[i] + 1) & 2 == 0 { v } else { -v }
    });
    (s, c)
}

/// A 3x3 matrix per lane, row-major.
type M3 = [V; 9];

#[inline(always)]
fn mat_vec<O: Ops>(o: O, m: &M3, v: &[f32; 3]) -> V3 {
    [
        o.mad(
            m[0],
            splat(v[0]),
            o.mad(m[1], splat(v[1]), o.muls(m[2], v[2])),
        ),
        o.mad(
            m[3],
            splat(v[0]),
            o.mad(m[4], splat(v[1]), o.muls(m[5], v[2])),
        ),
        o.mad(
            m[6],
            splat(v[0]),
            o.mad(m[7], splat(v[1]), o.muls(m[8], v[2])),
        ),
    ]
}
#[inline(always)]
fn mat_mat<O: Ops>(o: O, a: &M3, b: &M3) -> M3 {
    arr9(|k| {
        let (i, j) = (k / 3, k % 3);
        o.mad(
            a[3 * i],
            b[j],
            o.mad(a[3 * i + 1], b[3 + j], o.mul(a[3 * i + 2], b[6 + j])),
        )
    })
}
#[inline(always)]
fn mat_mat_s<O: Ops>(o: O, a: &M3, b: &[f32; 9]) -> M3 {
    arr9(|k| {
        let (i, j) = (k / 3, k % 3);
        o.mad(
            a[3 * i],
            splat(b[j]),
            o.mad(
                a[3 * i + 1],
                splat(b[3 + j]),
                o.muls(a[3 * i + 2], b[6 + j]),
            ),
        )
    })
}

fn f32x9(m: &nalgebra::Matrix3<f64>) -> [f32; 9] {
    arr9(|k| m[(k / 3, k % 3)] as f32)
}
fn f32x3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// One compiled link of the kinematic tree.
#[derive(Debug, Clone)]
struct FkLink {
    parent: usize,
    /// Joint-frame rotation (row-major) and the Rodrigues terms `r0 [a]x`, `r0 [a]x^2`.
    r0: [f32; 9],
    b1: [f32; 9],
    b2: [f32; 9],
    t0: [f32; 3],
    /// `r0 a`: the prismatic direction in the parent frame.
    dir: [f32; 3],
    joint: Joint,
    /// Whether `r0` is the identity (a fixed link then only translates).
    ident: bool,
    /// Whether it or a link below it carries a primitive (else it is not computed).
    needed: bool,
}

#[derive(Debug, Clone, Copy)]
enum Joint {
    Fixed,
    Revolute(usize),
    Prismatic(usize),
}

/// A box of the arm (link frame): axes as the columns of `rot` (row-major), centre,
/// half extents.
#[derive(Debug, Clone)]
struct ArmBox {
    rot: [f32; 9],
    c: [f32; 3],
    h: [f32; 3],
}

/// One primitive of the arm: its spheres or its box, and a sphere around it.
#[derive(Debug, Clone)]
struct Part {
    center: [f32; 3],
    radius: f32,
    s0: usize,
    s1: usize,
    boxed: Option<usize>,
    /// Spheres, capsules and cylinders: the core segment (link frame) and radius, and
    /// whether the primitive is exactly that capsule (a cylinder is inside it).
    seg: Option<([f32; 3], [f32; 3], f32, bool)>,
}

/// One link's primitives with a sphere around them.
#[derive(Debug, Clone)]
struct Link {
    link: usize,
    center: [f32; 3],
    radius: f32,
    p0: usize,
    p1: usize,
    moving: bool,
}

/// An environment item, exact where it can be.
#[derive(Debug, Clone, Copy)]
enum Env {
    /// `exact: false` for a hull's bounding sphere (lower bounds only).
    Sphere { c: [f32; 3], r: f32, exact: bool },
    /// Box: centre, rotation (row-major, columns = box axes), half extents.
    Box {
        c: [f32; 3],
        rot: [f32; 9],
        h: [f32; 3],
    },
    Capsule {
        a: [f32; 3],
        d: [f32; 3],
        inv_len2: f32,
        r: f32,
        obb: Obb,
    },
    Cylinder {
        c: [f32; 3],
        axis: [f32; 3],
        r: f32,
        h: f32,
        obb: Obb,
    },
}

/// An oriented bounding box (centre, row-major rotation, half extents).
#[derive(Debug, Clone, Copy)]
struct Obb {
    c: [f32; 3],
    rot: [f32; 9],
    h: [f32; 3],
}

impl Env {
    fn new(shape: &Shape, pose: &Pose) -> Env {
        let c = pose.translation.vector;
        let rot = pose.rotation.to_rotation_matrix().into_inner();
        let z = rot.column(2).into_owned();
        let obb = |h: [f64; 3]| Obb {
            c: f32x3(&c),
            rot: f32x9(&rot),
            h: h.map(|x| x as f32),
        };
        match shape {
            Shape::Sphere { radius } => Env::Sphere {
                c: f32x3(&c),
                r: *radius as f32,
                exact: true,
            },
            Shape::Box { half_extents: h } => Env::Box {
                c: f32x3(&c),
                rot: f32x9(&rot),
                h: f32x3(h),
            },
            Shape::Capsule {
                half_length,
                radius,
            } => {
                let a = c - z * *half_length;
                let d = z * (2.0 * half_length);
                Env::Capsule {
                    a: f32x3(&a),
                    d: f32x3(&d),
                    inv_len2: if *half_length > 0.0 {
                        (1.0 / d.norm_squared()) as f32
                    } else {
                        0.0
                    },
                    r: *radius as f32,
                    obb: obb([*radius, *radius, half_length + radius]),
                }
            }
            Shape::Cylinder {
                half_length,
                radius,
            } => Env::Cylinder {
                c: f32x3(&c),
                axis: f32x3(&z),
                r: *radius as f32,
                h: *half_length as f32,
                obb: obb([*radius, *radius, *half_length]),
            },
            Shape::Convex { .. } => Env::Sphere {
                c: f32x3(&c),
                r: shape.bounding_radius() as f32,
                exact: false,
            },
        }
    }

    /// Signed distance from `p` to the item (a lower bound; exact unless a hull).
    #[inline(always)]
    fn dist<O: Ops>(&self, o: O, p: &V3) -> V {
        match self {
            Env::Sphere { c, r, .. } => o.sub(norm3(o, &sub3s(o, p, c)), splat(*r)),
            Env::Box { c, rot, h } => point_box(o, p, c, rot, h),
            Env::Capsule {
                a, d, inv_len2, r, ..
            } => {
                let w = sub3s(o, p, a);
                let t = o.muls(dot3s(o, &w, d), *inv_len2);
                let t = o.vmin(o.vmax(t, splat(0.0)), splat(1.0));
                let e = [
                    o.sub(w[0], o.muls(t, d[0])),
                    o.sub(w[1], o.muls(t, d[1])),
                    o.sub(w[2], o.muls(t, d[2])),
                ];
                o.sub(norm3(o, &e), splat(*r))
            }
            Env::Cylinder { c, axis, r, h, .. } => {
                let w = sub3s(o, p, c);
                let z = dot3s(o, &w, axis);
                let rho = o.vsqrt(o.vmax(o.sub(dot3(o, &w, &w), o.mul(z, z)), splat(0.0)));
                let dr = o.sub(rho, splat(*r));
                let dz = o.sub(o.vabs(z), splat(*h));
                let (or, oz) = (o.vmax(dr, splat(0.0)), o.vmax(dz, splat(0.0)));
                o.add(
                    o.vsqrt(o.mad(or, or, o.mul(oz, oz))),
                    o.vmin(o.vmax(dr, dz), splat(0.0)),
                )
            }
        }
    }

    /// Whether [`Env::dist`] is exact (it then also gives upper bounds).
    #[inline(always)]
    fn exact(&self) -> bool {
        !matches!(self, Env::Sphere { exact: false, .. })
    }
}

/// Signed distance from `p` to the box (centre `c`, rotation `rot`, half extents `h`).
#[inline(always)]
fn point_box<O: Ops>(o: O, p: &V3, c: &[f32; 3], rot: &[f32; 9], h: &[f32; 3]) -> V {
    let w = sub3s(o, p, c);
    // local coordinates: rot^T w (columns of rot are the axes)
    let l: V3 = arr3(|k| {
        o.mad(
            w[0],
            splat(rot[k]),
            o.mad(w[1], splat(rot[3 + k]), o.muls(w[2], rot[6 + k])),
        )
    });
    box_sd(o, &l, h)
}

/// Signed distance from the local point `l` to the box `[-h, h]`.
#[inline(always)]
fn box_sd<O: Ops>(o: O, l: &V3, h: &[f32; 3]) -> V {
    let q: V3 = arr3(|k| o.sub(o.vabs(l[k]), splat(h[k])));
    let out: V3 = arr3(|k| o.vmax(q[k], splat(0.0)));
    let inside = o.vmin(o.vmax(q[0], o.vmax(q[1], q[2])), splat(0.0));
    o.add(norm3(o, &out), inside)
}

/// A box of the arm placed in every lane: centre, axes (row-major per lane), halves.
struct PlacedBox {
    c: V3,
    rot: M3,
    h: [f32; 3],
}

/// Signed distance from `p` to a placed arm box.
#[inline(always)]
fn point_placed_box<O: Ops>(o: O, p: &V3, b: &PlacedBox) -> V {
    let w = sub3(o, p, &b.c);
    let l: V3 = arr3(|k| {
        o.mad(
            w[0],
            b.rot[k],
            o.mad(w[1], b.rot[3 + k], o.mul(w[2], b.rot[6 + k])),
        )
    });
    box_sd(o, &l, &b.h)
}

/// Separating-axis lower bound of the distance between a placed arm box `a` and the
/// box with centre `c`, axes `axes[j]` (per lane) and half extents `hb`: the largest
/// gap along the fifteen axes (face normals and edge cross products; a cross product
/// of nearly parallel edges is skipped).
#[inline(always)]
fn sat<O: Ops>(o: O, a: &PlacedBox, c: &V3, axes: &[V3; 3], hb: &[f32; 3]) -> V {
    let d = sub3(o, c, &a.c);
    let ax: [V3; 3] = arr3(|i| [a.rot[i], a.rot[3 + i], a.rot[6 + i]]);
    // rs[i][j] = a_i . b_j, r = |rs|, t = d in a's axes
    let mut rs = [[splat(0.0); 3]; 3];
    let mut r = [[splat(0.0); 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            rs[i][j] = dot3(o, &ax[i], &axes[j]);
            r[i][j] = o.vabs(rs[i][j]);
        }
    }
    let t: V3 = arr3(|i| dot3(o, &d, &ax[i]));
    let mut best = splat(f32::NEG_INFINITY);
    for i in 0..3 {
        let rb = o.mad(
            r[i][0],
            splat(hb[0]),
            o.mad(r[i][1], splat(hb[1]), o.muls(r[i][2], hb[2])),
        );
        best = o.vmax(best, o.sub(o.sub(o.vabs(t[i]), splat(a.h[i])), rb));
    }
    for j in 0..3 {
        let proj = o.vabs(dot3(o, &d, &axes[j]));
        let ra = o.mad(
            r[0][j],
            splat(a.h[0]),
            o.mad(r[1][j], splat(a.h[1]), o.muls(r[2][j], a.h[2])),
        );
        best = o.vmax(best, o.sub(o.sub(proj, splat(hb[j])), ra));
    }
    // axes a_i x b_j, in a's frame: |n . d| = |t_{i2} rs_{i1 j} - t_{i1} rs_{i2 j}|
    for i in 0..3 {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        for j in 0..3 {
            let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
            let proj = o.vabs(o.sub(o.mul(t[i2], rs[i1][j]), o.mul(t[i1], rs[i2][j])));
            let ra = o.mad(splat(a.h[i1]), r[i2][j], o.muls(r[i1][j], a.h[i2]));
            let rb = o.mad(splat(hb[j1]), r[i][j2], o.muls(r[i][j1], hb[j2]));
            let n2 = o.sub(splat(1.0), o.mul(rs[i][j], rs[i][j]));
            let gap = lanes(|k| {
                let g = (proj[k] - ra[k] - rb[k]) / n2[k].max(1e-3).sqrt();
                if n2[k] > 1e-3 { g } else { f32::NEG_INFINITY }
            });
            best = o.vmax(best, gap);
        }
    }
    best
}

/// Distance between the segments `p1`-`q1` and `p2`-`q2` (closest points as in
/// Ericson, "Real-Time Collision Detection" 5.1.9, without branches).
#[inline(always)]
fn segment_segment<O: Ops>(o: O, p1: &V3, q1: &V3, p2: &V3, q2: &V3) -> V {
    let d1 = sub3(o, q1, p1);
    let d2 = sub3(o, q2, p2);
    let r = sub3(o, p1, p2);
    let a = dot3(o, &d1, &d1);
    let e = dot3(o, &d2, &d2);
    let f = dot3(o, &d2, &r);
    let c = dot3(o, &d1, &r);
    let b = dot3(o, &d1, &d2);
    let denom = o.sub(o.mul(a, e), o.mul(b, b));
    let s1 = lanes(|i| {
        let x = (b[i] * f[i] - c[i] * e[i]) / denom[i];
        if denom[i] > 1e-12 {
            x.clamp(0.0, 1.0)
        } else {
            0.0
        }
    });
    let t1 = lanes(|i| {
        let x = (b[i] * s1[i] + f[i]) / e[i];
        if e[i] > 1e-12 { x } else { 0.0 }
    });
    let t = lanes(|i| t1[i].clamp(0.0, 1.0));
    let s2 = lanes(|i| {
        let x = ((b[i] * t[i] - c[i]) / a[i]).clamp(0.0, 1.0);
        if t[i] != t1[i] && a[i] > 1e-12 {
            x
        } else {
            s1[i]
        }
    });
    let w = arr3(|k| o.sub(o.mad(d1[k], s2, r[k]), o.mul(d2[k], t)));
    norm3(o, &w)
}

/// Lower bound of the distance between a placed arm box and an environment item, and
/// an upper bound where there is one (`+inf` otherwise).
#[inline(always)]
fn box_env<O: Ops>(o: O, b: &PlacedBox, e: &Env) -> (V, V) {
    let inf = splat(f32::INFINITY);
    match e {
        Env::Sphere { c, r, exact } => {
            let p = [splat(c[0]), splat(c[1]), splat(c[2])];
            let d = o.sub(point_placed_box(o, &p, b), splat(*r));
            (d, if *exact { d } else { inf })
        }
        Env::Box { c, rot, h } => (sat(o, b, &v3s(c), &axes_of(rot), h), inf),
        Env::Capsule { obb, r, .. } | Env::Cylinder { obb, r, .. } => {
            // inside its bounding box, and inside the capsule around its axis segment
            // (a cylinder's segment reaches its end faces)
            let half = match e {
                Env::Cylinder { h, .. } => *h,
                _ => obb.h[2] - r,
            };
            let (c, axes) = (v3s(&obb.c), axes_of(&obb.rot));
            let around = sat(o, b, &c, &axes, &obb.h);
            let axis = o.sub(sat(o, b, &c, &axes, &[0.0, 0.0, half]), splat(*r));
            (o.vmax(around, axis), inf)
        }
    }
}

#[inline(always)]
fn v3s(c: &[f32; 3]) -> V3 {
    [splat(c[0]), splat(c[1]), splat(c[2])]
}
#[inline(always)]
fn axes_of(rot: &[f32; 9]) -> [V3; 3] {
    arr3(|j| [splat(rot[j]), splat(rot[3 + j]), splat(rot[6 + j])])
}

/// Covering spheres `(centre, outer radius, inner radius)` of an arm primitive in its
/// own frame (`None` for a box, which is kept whole).
fn arm_cover(shape: &Shape) -> Option<Vec<(nalgebra::Vector3<f64>, f64, f64)>> {
    use nalgebra::Vector3;
    match shape {
        Shape::Sphere { radius } => Some(vec![(Vector3::zeros(), *radius, *radius)]),
        Shape::Capsule {
            half_length,
            radius,
        } => {
            let z = Vector3::z() * *half_length;
            Some(
                spaced_cover(-z, z, *radius, 0.3, usize::MAX - 1)
                    .into_iter()
                    .map(|(c, r)| (c, r, *radius))
                    .collect(),
            )
        }
        Shape::Cylinder {
            half_length: l,
            radius: r,
        } => {
            // slabs of thickness s at most 0.3 r, a sphere at each slab's centre
            let n = ((2.0 * l / (0.3 * r)).ceil() as usize).max(1);
            let s = 2.0 * l / n as f64;
            let rr = (r * r + 0.25 * s * s).sqrt();
            Some(
                (0..n)
                    .map(|i| {
                        let z = -l + (i as f64 + 0.5) * s;
                        (Vector3::new(0.0, 0.0, z), rr, r.min(l - z.abs()))
                    })
                    .collect(),
            )
        }
        Shape::Box { .. } => None,
        // the origin need not be inside a hull: no inner ball
        Shape::Convex { .. } => Some(vec![(
            Vector3::zeros(),
            shape.bounding_radius(),
            f64::NEG_INFINITY,
        )]),
    }
}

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
        })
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

    /// Evaluates the lanes of `s.q`: lower bounds per bound into `s.lo` (at most
    /// `s.caps`), the least upper bound into `s.up`.
    fn eval(&self, s: &mut Scratch) {
        static ARCH: std::sync::LazyLock<pulp::Arch> = std::sync::LazyLock::new(pulp::Arch::new);
        ARCH.dispatch(Eval { checker: self, s });
    }

    /// Forward kinematics of every lane into `s.rot`, `s.pos` (the portable lane
    /// loops).
    #[inline(always)]
    fn forward<O: Ops>(&self, o: O, s: &mut Scratch) {
        for (i, l) in self.fk.iter().enumerate() {
            if !l.needed {
                continue;
            }
            if i > 0 && l.ident && matches!(l.joint, Joint::Fixed) {
                let (pr, pp) = (s.rot[l.parent], s.pos[l.parent]);
                s.rot[i] = pr;
                let t = mat_vec(o, &pr, &l.t0);
                s.pos[i] = arr3(|k| o.add(t[k], pp[k]));
                continue;
            }
            let (rl, tl): (M3, V3) = match l.joint {
                Joint::Fixed => (arr9(|k| splat(l.r0[k])), v3s(&l.t0)),
                Joint::Revolute(j) => {
                    let (sn, cs) = o.sin_cos(s.q[j]);
                    let omc = o.sub(splat(1.0), cs);
                    (
                        arr9(|k| {
                            o.mad(
                                sn,
                                splat(l.b1[k]),
                                o.mad(omc, splat(l.b2[k]), splat(l.r0[k])),
                            )
                        }),
                        v3s(&l.t0),
                    )
                }
                Joint::Prismatic(j) => {
                    let x = s.q[j];
                    (
                        arr9(|k| splat(l.r0[k])),
                        arr3(|k| o.mad(x, splat(l.dir[k]), splat(l.t0[k]))),
                    )
                }
            };
            if i == 0 {
                s.rot[0] = rl;
                s.pos[0] = tl;
            } else {
                let (pr, pp) = (s.rot[l.parent], s.pos[l.parent]);
                s.rot[i] = mat_mat(o, &pr, &rl);
                let m = &pr;
                s.pos[i] = arr3(|k| {
                    o.mad(
                        m[3 * k],
                        tl[0],
                        o.mad(m[3 * k + 1], tl[1], o.mad(m[3 * k + 2], tl[2], pp[k])),
                    )
                });
            }
        }
    }

    #[inline(always)]
    fn eval_impl<O: Ops>(&self, o: O, s: &mut Scratch) {
        s.generation += 1;
        let generation = s.generation;
        self.forward(o, s);
        for (li, l) in self.links.iter().enumerate() {
            let c = mat_vec(o, &s.rot[l.link], &l.center);
            s.lc[li] = arr3(|k| o.add(c[k], s.pos[l.link][k]));
        }
        let mut up = splat(f32::INFINITY);
        // the environment, link by link from the tip (where collisions are likeliest;
        // the batch stops at the first lane proven in collision)
        s.invalid = false;
        for (li, l) in self.links.iter().enumerate().rev() {
            // a sphere's bound is kept where it is beyond what the piece needs (`cap`)
            // or beyond the best so far; only closer ones are looked into
            let cap = splat(s.caps[li]);
            let mut best = splat(f32::INFINITY);
            if l.moving && bit(&s.active, li) {
                for ei in 0..self.env.len() {
                    self.link_env(o, s, li, ei, cap, &mut best, &mut up, generation);
                    if !all_ge(up, splat(s.early)) {
                        s.up = up;
                        s.invalid = true;
                        return;
                    }
                }
            }
            s.lo[li] = best;
        }
        // self pairs, link pair by link pair
        let nl = self.links.len();
        for (pi, &(la, lb, p0, p1)) in self.link_pairs.iter().enumerate() {
            let b = nl + pi;
            let cap = splat(s.caps[b]);
            if !bit(&s.active, b) {
                s.lo[b] = cap;
                continue;
            }
            let (la, lb) = (la as usize, lb as usize);
            let d = o.sub(
                norm3(o, &sub3(o, &s.lc[la], &s.lc[lb])),
                splat(self.links[la].radius + self.links[lb].radius),
            );
            let mut best = d;
            if !all_ge(d, cap) {
                best = splat(f32::INFINITY);
                for &(i, k) in &self.self_pairs[p0 as usize..p1 as usize] {
                    let (i, k) = (i as usize, k as usize);
                    let (pa, pb) = (&self.parts[i], &self.parts[k]);
                    let (lia, lib) = (
                        self.links[self.part_link[i]].link,
                        self.links[self.part_link[k]].link,
                    );
                    let ca = self.part_center(o, s, i, lia);
                    let cb = self.part_center(o, s, k, lib);
                    let d = o.sub(norm3(o, &sub3(o, &ca, &cb)), splat(pa.radius + pb.radius));
                    if all_ge(d, o.vmin(best, cap)) {
                        best = o.vmin(best, d);
                        continue;
                    }
                    let (lo, u) = match (pa.boxed, pb.boxed) {
                        (Some(x), Some(y)) => {
                            let bx = self.placed_box(o, s, x, lia);
                            let by = self.placed_box(o, s, y, lib);
                            let axes: [V3; 3] = arr3(|j| [by.rot[j], by.rot[3 + j], by.rot[6 + j]]);
                            (sat(o, &bx, &by.c, &axes, &by.h), splat(f32::INFINITY))
                        }
                        (Some(x), None) => self.box_spheres(o, s, x, lia, k, lib, generation),
                        (None, Some(y)) => self.box_spheres(o, s, y, lib, i, lia, generation),
                        (None, None) if pa.seg.is_some() && pb.seg.is_some() => {
                            let (Some((a0, a1, ra, ea)), Some((b0, b1, rb, eb))) = (pa.seg, pb.seg)
                            else {
                                unreachable!("both segments checked")
                            };
                            let (p1, q1) = self.part_segment(o, s, i, lia, &a0, &a1);
                            let (p2, q2) = self.part_segment(o, s, k, lib, &b0, &b1);
                            let d = segment_segment(o, &p1, &q1, &p2, &q2);
                            let lo = o.sub(d, splat(ra + rb));
                            (lo, if ea && eb { lo } else { splat(f32::INFINITY) })
                        }
                        (None, None) => {
                            self.place_spheres(o, s, i, lia, generation);
                            self.place_spheres(o, s, k, lib, generation);
                            let (mut lo, mut u) = (splat(f32::INFINITY), splat(f32::INFINITY));
                            for x in pa.s0..pa.s1 {
                                for y in pb.s0..pb.s1 {
                                    let d = norm3(o, &sub3(o, &s.sc[x], &s.sc[y]));
                                    lo = o.vmin(
                                        lo,
                                        o.sub(d, splat(self.sphere_r[x] + self.sphere_r[y])),
                                    );
                                    u = o.vmin(
                                        u,
                                        o.sub(d, splat(self.sphere_in[x] + self.sphere_in[y])),
                                    );
                                }
                            }
                            (lo, u)
                        }
                    };
                    best = o.vmin(best, lo);
                    up = o.vmin(up, u);
                }
            }
            s.lo[b] = best;
        }
        s.up = up;
    }

    /// Link `li` against environment item `ei`: lowers `best` (lower bounds, looked
    /// into only where below `cap` and `best`) and `up` (upper bounds).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn link_env<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        li: usize,
        ei: usize,
        cap: V,
        best: &mut V,
        up: &mut V,
        generation: u64,
    ) {
        let (l, e, (ec, er)) = (&self.links[li], &self.env[ei], &self.env_ball[ei]);
        let thr = o.vmin(*best, cap);
        let d = o.sub(norm3(o, &sub3s(o, &s.lc[li], ec)), splat(l.radius + er));
        if all_ge(d, thr) {
            *best = o.vmin(*best, d);
            return;
        }
        let d = o.sub(e.dist(o, &s.lc[li]), splat(l.radius));
        if all_ge(d, thr) {
            *best = o.vmin(*best, d);
            return;
        }
        let exact = e.exact();
        for p in l.p0..l.p1 {
            let part = &self.parts[p];
            let pc = self.part_center(o, s, p, l.link);
            let d = o.sub(e.dist(o, &pc), splat(part.radius));
            if all_ge(d, o.vmin(*best, cap)) {
                *best = o.vmin(*best, d);
                continue;
            }
            if let Some(bi) = part.boxed {
                let b = self.placed_box(o, s, bi, l.link);
                let (lo, u) = box_env(o, &b, e);
                *best = o.vmin(*best, lo);
                *up = o.vmin(*up, u);
                continue;
            }
            self.place_spheres(o, s, p, l.link, generation);
            for k in part.s0..part.s1 {
                let d = e.dist(o, &s.sc[k]);
                *best = o.vmin(*best, o.sub(d, splat(self.sphere_r[k])));
                if exact {
                    *up = o.vmin(*up, o.sub(d, splat(self.sphere_in[k])));
                }
            }
        }
    }

    /// A point of link `link`'s frame placed in every lane.
    #[inline(always)]
    fn place_point<O: Ops>(&self, o: O, s: &Scratch, link: usize, p: &[f32; 3]) -> V3 {
        let c = mat_vec(o, &s.rot[link], p);
        arr3(|k| o.add(c[k], s.pos[link][k]))
    }

    /// Part `p`'s sphere centre (on link `link`), placed once per batch.
    #[inline(always)]
    fn part_center<O: Ops>(&self, o: O, s: &mut Scratch, p: usize, link: usize) -> V3 {
        if s.pc_gen[p] != s.generation {
            s.pc_gen[p] = s.generation;
            s.pc[p] = self.place_point(o, s, link, &self.parts[p].center);
        }
        s.pc[p]
    }

    /// Part `p`'s segment end points `a`, `b` (on link `link`), placed once per batch.
    #[inline(always)]
    fn part_segment<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        p: usize,
        link: usize,
        a: &[f32; 3],
        b: &[f32; 3],
    ) -> (V3, V3) {
        if s.pseg_gen[p] != s.generation {
            s.pseg_gen[p] = s.generation;
            s.pseg[p] = (
                self.place_point(o, s, link, a),
                self.place_point(o, s, link, b),
            );
        }
        s.pseg[p]
    }

    #[inline(always)]
    fn place_spheres<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        part: usize,
        link: usize,
        generation: u64,
    ) {
        if s.placed[part] == generation {
            return;
        }
        s.placed[part] = generation;
        let p = &self.parts[part];
        for k in p.s0..p.s1 {
            s.sc[k] = self.place_point(o, s, link, &self.sphere_c[k]);
        }
    }

    #[inline(always)]
    fn placed_box<O: Ops>(&self, o: O, s: &mut Scratch, bi: usize, link: usize) -> PlacedBox {
        let b = &self.boxes[bi];
        if s.box_gen[bi] != s.generation {
            s.box_gen[bi] = s.generation;
            s.boxes[bi] = PlacedBoxStore {
                c: self.place_point(o, s, link, &b.c),
                rot: mat_mat_s(o, &s.rot[link], &b.rot),
            };
        }
        let st = s.boxes[bi];
        PlacedBox {
            c: st.c,
            rot: st.rot,
            h: b.h,
        }
    }

    /// Box `bi` (on link `bl`) against part `part`'s spheres (on link `pl`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn box_spheres<O: Ops>(
        &self,
        o: O,
        s: &mut Scratch,
        bi: usize,
        bl: usize,
        part: usize,
        pl: usize,
        generation: u64,
    ) -> (V, V) {
        let b = self.placed_box(o, s, bi, bl);
        self.place_spheres(o, s, part, pl, generation);
        let p = &self.parts[part];
        let (mut lo, mut up) = (splat(f32::INFINITY), splat(f32::INFINITY));
        for k in p.s0..p.s1 {
            let d = point_placed_box(o, &s.sc[k], &b);
            lo = o.vmin(lo, o.sub(d, splat(self.sphere_r[k])));
            up = o.vmin(up, o.sub(d, splat(self.sphere_in[k])));
        }
        (lo, up)
    }

    /// Bounds and validity of up to [`LANES`] states `a + t (b - a)` (`ts`), only for
    /// the bounds in `s.active`: appended to `s.arena` (f64, `num_bounds` each, `+inf`
    /// for the bounds not looked at; where only the exact check cleared a state, its
    /// bounds are raised to the padding, and with no padding the state is marked in
    /// `s.stepped`). Returns `false` as soon as one state is invalid.
    fn states(&self, a: &[f64], b: &[f64], ts: &[f64], s: &mut Scratch) -> bool {
        use std::sync::atomic::Ordering::Relaxed;
        debug_assert!(!ts.is_empty() && ts.len() <= LANES);
        self.prepare(s);
        for j in 0..self.dof {
            let mut v = [0f32; LANES];
            for (i, x) in v.iter_mut().enumerate() {
                let t = ts[i.min(ts.len() - 1)];
                *x = self.lane_value(j, a[j] + t * (b[j] - a[j]));
            }
            s.q[j] = v;
        }
        s.early = (self.padding - 2.0 * BATCH_EPSILON) as f32;
        self.eval(s);
        self.counts.bounded.fetch_add(ts.len() as u64, Relaxed);
        if s.invalid {
            return false;
        }
        let nb = self.num_bounds();
        let stop = self.padding + FAST_PATH_EPSILON;
        for (i, &t) in ts.iter().enumerate() {
            if f64::from(s.up[i]) + 2.0 * BATCH_EPSILON < self.padding {
                return false;
            }
            let start = s.arena.len();
            s.arena.resize(start + nb, f64::INFINITY);
            let mut clear = true;
            for (wi, &word) in s.active.iter().enumerate() {
                let mut bits = word;
                while bits != 0 {
                    let k = wi * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if k >= nb {
                        break;
                    }
                    let lo = f64::from(s.lo[k][i]) - BATCH_EPSILON;
                    clear &= lo > stop;
                    s.arena[start + k] = lo;
                }
            }
            s.ts.push(t);
            s.stepped.push(false);
            if clear {
                continue;
            }
            self.counts.exact.fetch_add(1, Relaxed);
            s.qf.clear();
            s.qf.extend(a.iter().zip(b).map(|(x, y)| x + t * (y - x)));
            if !self.exact.is_valid(&s.qf) {
                return false;
            }
            // valid with the padding in the exact model: every distance exceeds it
            if self.padding > 0.0 {
                for x in &mut s.arena[start..] {
                    *x = x.max(self.padding);
                }
            } else if let Some(last) = s.stepped.last_mut() {
                *last = true;
            }
        }
        true
    }

    fn check_motion_in(&self, a: &[f64], b: &[f64], s: &mut Scratch) -> bool {
        if self.blocked || !self.exact.in_limits(a) || !self.exact.in_limits(b) {
            return false;
        }
        let dof = self.dof;
        let nb = self.num_bounds();
        let words = nb.div_ceil(64);
        s.travel.clear();
        s.dq.clear();
        s.dq.extend(a.iter().zip(b).map(|(x, y)| (y - x).abs()));
        for row in self.coef.chunks_exact(dof) {
            let d: f64 = row.iter().zip(&s.dq).map(|(c, d)| c * d).sum();
            s.travel.push(d);
        }
        s.arena.clear();
        s.ts.clear();
        s.stepped.clear();
        s.level.clear();
        s.next.clear();
        s.masks.clear();
        // caps for pieces of width w: half their travel, above the padding
        let set_caps = |s: &mut Scratch, w: f64| {
            for k in 0..nb {
                s.caps[k] = ((0.5 * s.travel[k] * w).min(MAX_CAP).max(self.padding)
                    + 2.0 * BATCH_EPSILON
                    + FAST_PATH_EPSILON) as f32;
            }
        };
        // the first batch: LANES states evenly spaced, both ends included, every bound
        // (a batch costs the same however many of its lanes are used)
        let ts0: [f64; LANES] = std::array::from_fn(|i| i as f64 / (LANES - 1) as f64);
        self.prepare(s);
        set_caps(s, 1.0 / (LANES - 1) as f64);
        s.active.clear();
        s.active.resize(words, u64::MAX);
        if !self.states(a, b, &ts0, s) {
            return false;
        }
        // every piece starts with every bound uncertified (mask 0)
        s.masks.resize(words, u64::MAX);
        for i in 0..LANES - 1 {
            s.level.push((i, i + 1, 0));
        }
        let slack = FAST_PATH_EPSILON;
        while !s.level.is_empty() {
            s.pending.clear();
            let level = std::mem::take(&mut s.level);
            for &(i0, i1, m0) in &level {
                let (t0, t1) = (s.ts[i0], s.ts[i1]);
                let w = t1 - t0;
                if s.stepped[i0] || s.stepped[i1] {
                    // an end the bounds cannot clear (no padding): every resolution
                    // step, exactly
                    if !self.exact.piece_steps_valid(a, b, (t0, t1), &mut s.qf) {
                        return false;
                    }
                    continue;
                }
                // the bounds this piece still has to certify, and how many sub-pieces
                // their ends suggest
                let (o0, o1) = (i0 * nb, i1 * nb);
                let mut need = 1.0f64;
                let mo = s.masks.len();
                for wi in 0..words {
                    let mut left = 0u64;
                    let mut bits = s.masks[m0 + wi];
                    while bits != 0 {
                        let k = wi * 64 + bits.trailing_zeros() as usize;
                        bits &= bits - 1;
                        if k >= nb {
                            break;
                        }
                        let sum = s.arena[o0 + k] + s.arena[o1 + k];
                        let tr = s.travel[k] * w + slack;
                        if sum <= tr {
                            need = need.max(tr / sum.max(1e-9));
                            left |= 1 << (k - wi * 64);
                        }
                    }
                    s.masks.push(left);
                }
                if need <= 1.0 {
                    s.masks.truncate(mo);
                    continue;
                }
                if w < MIN_PIECE {
                    // a graze closer than the padding can tell: not certified
                    return false;
                }
                let m = (need.ceil() as usize).clamp(2, LANES);
                let first = s.ts.len() + s.pending.len();
                for k in 1..m {
                    s.pending
                        .push((t0 + w * k as f64 / m as f64, w / m as f64, mo));
                }
                // the sub-pieces, by their states' indices once evaluated
                let mut prev = i0;
                for k in 0..m - 1 {
                    s.next.push((prev, first + k, mo));
                    prev = first + k;
                }
                s.next.push((prev, i1, mo));
            }
            let pending = std::mem::take(&mut s.pending);
            let mut k = 0;
            while k < pending.len() {
                let end = (k + LANES).min(pending.len());
                let mut ts = [0.0; LANES];
                let mut w = 0.0f64;
                s.active.clear();
                s.active.resize(words, 0);
                for (x, &(t, pw, mo)) in ts.iter_mut().zip(&pending[k..end]) {
                    *x = t;
                    w = w.max(pw);
                    for wi in 0..words {
                        s.active[wi] |= s.masks[mo + wi];
                    }
                }
                set_caps(s, w);
                if !self.states(a, b, &ts[..end - k], s) {
                    s.pending = pending;
                    s.level = level;
                    return false;
                }
                k = end;
            }
            s.pending = pending;
            s.level = std::mem::take(&mut s.next);
            s.next = level;
            s.next.clear();
        }
        true
    }
}

/// Whether bit `k` of the bit set `words` is set.
#[inline(always)]
fn bit(words: &[u64], k: usize) -> bool {
    words[k / 64] >> (k % 64) & 1 == 1
}

/// [`sin_cos`] in AVX2 lanes (the reduction by fused multiply-adds).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sin_cos_avx2(
    simd: pulp::x86::V3,
    x: std::arch::x86_64::__m256,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    let (a, f) = (simd.avx, simd.fma);
    let c = |v: f32| a._mm256_set1_ps(v);
    const MAGIC: f32 = 12_582_912.0;
    let k = a._mm256_sub_ps(
        f._mm256_fmadd_ps(x, c(std::f32::consts::FRAC_2_PI), c(MAGIC)),
        c(MAGIC),
    );
    let r = f._mm256_fnmadd_ps(k, c(1.570_312_5), x);
    let r = f._mm256_fnmadd_ps(k, c(4.837_512_8e-4), r);
    let r = f._mm256_fnmadd_ps(k, c(7.549_79e-8), r);
    let z = a._mm256_mul_ps(r, r);
    let ps = f._mm256_fmadd_ps(z, c(-1.951_529_6e-4), c(8.332_161e-3));
    let ps = f._mm256_fmadd_ps(z, ps, c(-1.666_665_5e-1));
    let sr = f._mm256_fmadd_ps(a._mm256_mul_ps(r, z), ps, r);
    let pc = f._mm256_fmadd_ps(z, c(2.443_315_7e-5), c(-1.388_731_6e-3));
    let pc = f._mm256_fmadd_ps(z, pc, c(4.166_664_6e-2));
    let cr = f._mm256_fmadd_ps(
        a._mm256_mul_ps(z, z),
        pc,
        f._mm256_fnmadd_ps(z, c(0.5), c(1.0)),
    );
    // quadrant k mod 4: odd quadrants swap sin and cos; signs from bit 1 of k
    // and of k + 1
    let ki = a._mm256_cvtps_epi32(k);
    let i2 = simd.avx2;
    let odd = i2._mm256_slli_epi32::<31>(ki);
    let odd = a._mm256_castsi256_ps(odd);
    let s0 = a._mm256_blendv_ps(sr, cr, odd);
    let c0 = a._mm256_blendv_ps(cr, sr, odd);
    let sign = |q| {
        a._mm256_castsi256_ps(
            i2._mm256_slli_epi32::<30>(i2._mm256_and_si256(q, a._mm256_set1_epi32(2))),
        )
    };
    let s_sign = sign(ki);
    let c_sign = sign(i2._mm256_add_epi32(ki, a._mm256_set1_epi32(1)));
    (a._mm256_xor_ps(s0, s_sign), a._mm256_xor_ps(c0, c_sign))
}

/// [`BatchChecker::eval_impl`] as a [`pulp::WithSimd`] operation: the whole batch is
/// compiled inside pulp's target-feature functions (AVX2 + FMA on x86-64 where the CPU
/// has them) and chosen once at run time.
struct Eval<'a> {
    checker: &'a BatchChecker,
    s: &'a mut Scratch,
}

impl pulp::WithSimd for Eval<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = self.checker.v3 {
            return self.checker.eval_impl(Avx2Ops(simd), self.s);
        }
        self.checker.eval_impl(Portable, self.s);
    }
}

impl StateValidator for BatchChecker {
    fn dof(&self) -> usize {
        self.dof
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        if self.blocked || !self.exact.in_limits(q) {
            return false;
        }
        with_scratch(|s| {
            self.prepare(s);
            s.arena.clear();
            s.ts.clear();
            let cap = (self.padding + 2.0 * BATCH_EPSILON + 2.0 * FAST_PATH_EPSILON) as f32;
            s.caps.fill(cap);
            s.active.clear();
            s.active.resize(self.num_bounds().div_ceil(64), u64::MAX);
            s.stepped.clear();
            self.states(q, q, &[0.0], s)
        })
    }
}

impl MotionValidator for BatchChecker {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        if a.len() != self.dof || b.len() != self.dof {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        if with_scratch(|s| self.check_motion_in(a, b, s)) {
            MotionCheck::Valid
        } else {
            MotionCheck::Invalid { last_valid: 0.0 }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_is_accurate() {
        let mut worst = 0.0f64;
        for i in -20000..=20000 {
            let x = i as f64 * 1e-3;
            let (s, c) = sin_cos(splat(x as f32));
            let xf = f64::from(x as f32);
            worst = worst
                .max((f64::from(s[0]) - xf.sin()).abs())
                .max((f64::from(c[0]) - xf.cos()).abs());
        }
        assert!(worst < 3e-7, "worst error {worst:e}");
    }

    /// The AVX2 lane operations compute what the portable lane loops do, and so
    /// do the forward kinematics built on them (skipped on CPUs without AVX2 + FMA).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_operations_and_forward_kinematics_match_the_portable_ones() {
        use crate::{CheckerOptions, CollisionWorld, RobotCollider};
        let Some(simd) = pulp::x86::V3::try_new() else {
            eprintln!("no AVX2 + FMA on this CPU: nothing to check");
            return;
        };
        let avx = Avx2Ops(simd);
        let mut state = 3u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
            ((state >> 11) as f64 / (1u64 << 53) as f64) as f32 * 2.0 - 1.0
        };
        let mut v = || -> V {
            let mut x = [0.0f32; LANES];
            x.iter_mut().for_each(|x| *x = 3.0 * next());
            x
        };
        for _ in 0..1000 {
            let (a, b, c) = (v(), v(), v());
            let p = Portable;
            assert_eq!(avx.add(a, b), p.add(a, b));
            assert_eq!(avx.sub(a, b), p.sub(a, b));
            assert_eq!(avx.mul(a, b), p.mul(a, b));
            assert_eq!(avx.muls(a, b[0]), p.muls(a, b[0]));
            assert_eq!(avx.vmin(a, b), p.vmin(a, b));
            assert_eq!(avx.vmax(a, b), p.vmax(a, b));
            assert_eq!(avx.vabs(a), p.vabs(a));
            assert_eq!(avx.vsqrt(avx.vabs(a)), p.vsqrt(p.vabs(a)));
            // fused: within one rounding of the separate operations
            let (f, u) = (avx.mad(a, b, c), p.mad(a, b, c));
            for l in 0..LANES {
                assert!((f[l] - u[l]).abs() <= 1e-6 * (1.0 + (a[l] * b[l]).abs()));
            }
        }
        let mut worst = 0.0f64;
        for i in -2500..=2500 {
            let x: V = lanes(|l| (i * 8 + l as i32) as f32 * 1e-3);
            let (s, c) = avx.sin_cos(x);
            let (sp, cp) = sin_cos(x);
            for l in 0..LANES {
                let xf = f64::from(x[l]);
                worst = worst
                    .max((f64::from(s[l]) - xf.sin()).abs())
                    .max((f64::from(c[l]) - xf.cos()).abs())
                    .max((f64::from(s[l]) - f64::from(sp[l])).abs())
                    .max((f64::from(c[l]) - f64::from(cp[l])).abs());
            }
        }
        assert!(worst < 3e-7, "worst error {worst:e}");
        // revolute joints about tilted axes, a prismatic joint, a fixed link
        let urdf = r#"<robot name="arm">
  <link name="base"/>
  <link name="l1"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="l2"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="l3"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="tip"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0.2 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0" rpy="-1.5707963 0 0.3"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.2 0" rpy="0 0.4 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/></joint>
  <joint name="fixed" type="fixed"><parent link="l3"/><child link="tip"/>
    <origin xyz="0.1 0.1 0.05" rpy="0.3 -0.2 0.1"/></joint>
</robot>"#;
        let model = model_from_urdf(urdf);
        let geometry = model.geometry();
        let robot = Arc::new(RobotCollider::from_kinematics(model, &geometry).expect("robot"));
        let mut world = CollisionWorld::new();
        // obstacles of every kind near the arm
        let obstacles = [
            (
                Shape::Box {
                    half_extents: nalgebra::Vector3::new(0.1, 0.2, 0.05),
                },
                Pose::translation(0.3, 0.3, 0.5),
            ),
            (
                Shape::Cylinder {
                    half_length: 0.2,
                    radius: 0.05,
                },
                Pose::translation(-0.3, 0.2, 0.4),
            ),
            (
                Shape::Capsule {
                    half_length: 0.15,
                    radius: 0.04,
                },
                Pose::translation(0.2, -0.4, 0.3),
            ),
            (
                Shape::Sphere { radius: 0.08 },
                Pose::translation(-0.2, -0.3, 0.6),
            ),
        ];
        for (k, (shape, pose)) in obstacles.iter().enumerate() {
            world
                .add_static(&format!("o{k}"), shape, *pose)
                .expect("obstacle");
        }
        let id = world
            .add_robot("arm", robot, Pose::identity(), &[0.0; 3])
            .expect("arm");
        let c = BatchChecker::new(&world, id, CheckerOptions::default()).expect("checker");
        assert!(c.fk.iter().any(|l| matches!(l.joint, Joint::Prismatic(_))));
        // the whole checker on both: the same answers, bounds within rounding
        let mut portable = c.clone();
        portable.v3 = None;
        // (the prismatic joint within its limits)
        let mut q = || -> Vec<f64> {
            let x = v();
            vec![
                0.8 * f64::from(x[0]),
                0.8 * f64::from(x[1]),
                0.15 * f64::from(x[2]),
            ]
        };
        let (mut differ, mut valid, mut moves) = (0, 0, 0);
        for _ in 0..300 {
            let (a, b) = (q(), q());
            assert_eq!(c.is_valid(&a), portable.is_valid(&a), "{a:?}");
            valid += usize::from(c.is_valid(&a));
            moves += usize::from(c.check_motion(&a, &b).is_valid());
            let (x, y) = (
                c.clearance_bounds(&a).unwrap(),
                portable.clearance_bounds(&a).unwrap(),
            );
            assert!(
                (x.env - y.env).abs() < 1e-5 && (x.own - y.own).abs() < 1e-5,
                "{x:?} vs {y:?}"
            );
            differ += usize::from(
                c.check_motion(&a, &b).is_valid() != portable.check_motion(&a, &b).is_valid(),
            );
        }
        // (a segment certified by one rounding and refuted by the other is possible
        // only at a graze; none of these is one)
        assert_eq!(differ, 0);
        assert!(
            valid > 30 && valid < 270 && moves > 10 && moves < 270,
            "{valid} {moves}"
        );
        with_scratch(|s| {
            c.prepare(s);
            for _ in 0..200 {
                for j in 0..3 {
                    s.q[j] = v();
                }
                c.forward(Portable, s);
                let (rot, pos) = (s.rot.clone(), s.pos.clone());
                c.forward(avx, s);
                for (a, b) in rot.iter().flatten().zip(s.rot.iter().flatten()) {
                    for l in 0..LANES {
                        assert!((a[l] - b[l]).abs() < 2e-6, "{} vs {}", a[l], b[l]);
                    }
                }
                for (a, b) in pos.iter().flatten().zip(s.pos.iter().flatten()) {
                    for l in 0..LANES {
                        assert!((a[l] - b[l]).abs() < 2e-6, "{} vs {}", a[l], b[l]);
                    }
                }
            }
        });
    }

    #[test]
    fn large_angles_of_wide_revolute_joints_are_wrapped() {
        use crate::{CheckerOptions, CollisionWorld, RobotCollider};
        let urdf = r#"<robot name="arm">
  <link name="base"/>
  <link name="l1"><collision><origin xyz="0.5 0 0" rpy="0 1.5707963 0"/>
    <geometry><capsule radius="0.05" length="0.8"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0.5 0 0" rpy="0 1.5707963 0"/>
    <geometry><capsule radius="0.05" length="0.8"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1e7" upper="1e7" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1e7" upper="1e7" effort="1" velocity="1"/></joint>
</robot>"#;
        let model = model_from_urdf(urdf);
        let geometry = model.geometry();
        let robot = Arc::new(RobotCollider::from_kinematics(model, &geometry).expect("robot"));
        let mut world = CollisionWorld::new();
        let post = Shape::Cylinder {
            half_length: 0.5,
            radius: 0.1,
        };
        world
            .add_static("post", &post, Pose::translation(1.5, 0.0, 0.0))
            .expect("post");
        let id = world
            .add_robot("arm", robot, Pose::identity(), &[1.5, 0.0])
            .expect("arm");
        let c = BatchChecker::new(&world, id, CheckerOptions::default()).expect("checker");
        let exact = ArmChecker::new(&world, id, CheckerOptions::default()).expect("exact");
        let turns = 1.0e5 * std::f64::consts::TAU;
        for q in [[0.0, 0.0], [1.5, 0.0], [0.12, 0.3], [-0.15, 0.2]] {
            let far = [q[0] + turns, q[1] - turns];
            assert_eq!(c.is_valid(&q), exact.is_valid(&q), "{q:?}");
            assert_eq!(c.is_valid(&far), exact.is_valid(&far), "{far:?}");
            assert_eq!(c.is_valid(&q), c.is_valid(&far), "{q:?}");
            let (a, b) = (
                c.clearance_bounds(&q).unwrap(),
                c.clearance_bounds(&far).unwrap(),
            );
            assert!((a.env - b.env).abs() < 1e-4, "{q:?}: {a:?} vs {b:?}");
        }
        assert!(!c.is_valid(&[turns, 0.0]));
    }

    /// A model from URDF text (kin-urdf is a dev-dependency only).
    fn model_from_urdf(urdf: &str) -> kin_urdf::RobotModel {
        kin_urdf::RobotModel::from_urdf_str(urdf).expect("model")
    }

    #[test]
    fn point_box_distance_is_signed_euclidean() {
        let rot = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        let h = [0.1, 0.2, 0.3];
        let cases = [
            ([0.3f32, 0.0, 0.0], 0.2f32),
            ([0.0, 0.0, 0.0], -0.1),
            ([0.2, 0.3, 0.3], (0.01f32 + 0.01).sqrt()),
            ([0.05, 0.15, 0.0], -0.05),
        ];
        for (p, want) in cases {
            let d = point_box(Portable, &v3s(&p), &[0.0; 3], &rot, &h);
            assert!((d[0] - want).abs() < 1e-6, "{p:?}: {} vs {want}", d[0]);
            #[cfg(target_arch = "x86_64")]
            if let Some(simd) = pulp::x86::V3::try_new() {
                let d = point_box(Avx2Ops(simd), &v3s(&p), &[0.0; 3], &rot, &h);
                assert!((d[0] - want).abs() < 1e-6, "{p:?}: {} vs {want}", d[0]);
            }
        }
    }
}
