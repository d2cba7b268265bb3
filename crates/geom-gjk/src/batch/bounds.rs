//! The arm primitives and environment items, and the distance bounds between them.

use super::ops::*;
use crate::collider::spaced_cover;
use tamp_core::{Pose, Shape};

/// A box of the arm (link frame): axes as the columns of `rot` (row-major), centre,
/// half extents.
#[derive(Debug, Clone)]
pub(super) struct ArmBox {
    pub(super) rot: [f32; 9],
    pub(super) c: [f32; 3],
    pub(super) h: [f32; 3],
}

/// One primitive of the arm: its spheres or its box, and a sphere around it.
#[derive(Debug, Clone)]
pub(super) struct Part {
    pub(super) center: [f32; 3],
    pub(super) radius: f32,
    pub(super) s0: usize,
    pub(super) s1: usize,
    pub(super) boxed: Option<usize>,
    /// Spheres, capsules and cylinders: the core segment (link frame) and radius, and
    /// whether the primitive is exactly that capsule (a cylinder is inside it).
    pub(super) seg: Option<([f32; 3], [f32; 3], f32, bool)>,
}

/// One link's primitives with a sphere around them.
#[derive(Debug, Clone)]
pub(super) struct Link {
    pub(super) link: usize,
    pub(super) center: [f32; 3],
    pub(super) radius: f32,
    pub(super) p0: usize,
    pub(super) p1: usize,
    pub(super) moving: bool,
}

/// An environment item, exact where it can be.
#[derive(Debug, Clone, Copy)]
pub(super) enum Env {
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
pub(super) struct Obb {
    pub(super) c: [f32; 3],
    pub(super) rot: [f32; 9],
    pub(super) h: [f32; 3],
}

impl Env {
    pub(super) fn new(shape: &Shape, pose: &Pose) -> Env {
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
    pub(super) fn dist<O: Ops>(&self, o: O, p: &V3) -> V {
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
    pub(super) fn exact(&self) -> bool {
        !matches!(self, Env::Sphere { exact: false, .. })
    }
}

/// Signed distance from `p` to the box (centre `c`, rotation `rot`, half extents `h`).
#[inline(always)]
pub(super) fn point_box<O: Ops>(o: O, p: &V3, c: &[f32; 3], rot: &[f32; 9], h: &[f32; 3]) -> V {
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
pub(super) fn box_sd<O: Ops>(o: O, l: &V3, h: &[f32; 3]) -> V {
    let q: V3 = arr3(|k| o.sub(o.vabs(l[k]), splat(h[k])));
    let out: V3 = arr3(|k| o.vmax(q[k], splat(0.0)));
    let inside = o.vmin(o.vmax(q[0], o.vmax(q[1], q[2])), splat(0.0));
    o.add(norm3(o, &out), inside)
}

/// A box of the arm placed in every lane: centre, axes (row-major per lane), halves.
pub(super) struct PlacedBox {
    pub(super) c: V3,
    pub(super) rot: M3,
    pub(super) h: [f32; 3],
}

/// Signed distance from `p` to a placed arm box.
#[inline(always)]
pub(super) fn point_placed_box<O: Ops>(o: O, p: &V3, b: &PlacedBox) -> V {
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
pub(super) fn sat<O: Ops>(o: O, a: &PlacedBox, c: &V3, axes: &[V3; 3], hb: &[f32; 3]) -> V {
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
pub(super) fn segment_segment<O: Ops>(o: O, p1: &V3, q1: &V3, p2: &V3, q2: &V3) -> V {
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
pub(super) fn box_env<O: Ops>(o: O, b: &PlacedBox, e: &Env) -> (V, V) {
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

/// Covering spheres `(centre, outer radius, inner radius)` of an arm primitive in its
/// own frame (`None` for a box, which is kept whole).
pub(super) fn arm_cover(shape: &Shape) -> Option<Vec<(nalgebra::Vector3<f64>, f64, f64)>> {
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
