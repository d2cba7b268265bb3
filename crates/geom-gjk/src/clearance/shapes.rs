//! The environment items' exact point distances and the covering spheres of arm
//! primitives (f64).

use crate::collider::{box_grid, point_segment_dist, segment_segment_dist, spaced_cover};
use nalgebra::{Matrix3, Vector3};
use tamp_core::{Pose, Shape};

/// An environment item with an exact point distance.
#[derive(Debug, Clone, Copy)]
pub(super) enum EnvShape {
    Sphere {
        c: Vector3<f64>,
        r: f64,
    },
    /// Box: centre, rotation (columns = box axes), half extents.
    Box {
        c: Vector3<f64>,
        rot: Matrix3<f64>,
        half: Vector3<f64>,
    },
    Capsule {
        a: Vector3<f64>,
        b: Vector3<f64>,
        r: f64,
    },
    /// Cylinder: centre, unit axis, radius, half length.
    Cylinder {
        c: Vector3<f64>,
        axis: Vector3<f64>,
        r: f64,
        h: f64,
    },
}

impl EnvShape {
    /// Squared distance from the point `p` to the shape's core (the shape less its
    /// [`EnvShape::inflation`]; 0 inside).
    #[inline(always)]
    pub(super) fn core_dist2(&self, p: &Vector3<f64>) -> f64 {
        match self {
            EnvShape::Sphere { c, .. } => (p - c).norm_squared(),
            EnvShape::Box { c, rot, half } => {
                let l = rot.tr_mul(&(p - c));
                let dx = (l.x.abs() - half.x).max(0.0);
                let dy = (l.y.abs() - half.y).max(0.0);
                let dz = (l.z.abs() - half.z).max(0.0);
                dx * dx + dy * dy + dz * dz
            }
            EnvShape::Capsule { a, b, .. } => {
                let d = point_segment_dist(p, a, b);
                d * d
            }
            EnvShape::Cylinder { c, axis, r, h } => {
                let d = p - c;
                let z = d.dot(axis);
                let rho = (d.norm_squared() - z * z).max(0.0).sqrt();
                let dr = (rho - r).max(0.0);
                let dz = (z.abs() - h).max(0.0);
                dr * dr + dz * dz
            }
        }
    }

    /// Squared distance from the segment `a`-`b` to the shape's core, where it has a
    /// closed form (not for cylinders).
    #[inline(always)]
    pub(super) fn segment_core_dist2(&self, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<f64> {
        match self {
            EnvShape::Sphere { c, .. } => {
                let d = point_segment_dist(c, a, b);
                Some(d * d)
            }
            EnvShape::Box { c, rot, half } => Some(segment_box_dist2(
                &rot.tr_mul(&(a - c)),
                &rot.tr_mul(&(b - c)),
                half,
            )),
            EnvShape::Capsule { a: p, b: q, .. } => {
                let d = segment_segment_dist(a, b, p, q);
                Some(d * d)
            }
            EnvShape::Cylinder { .. } => None,
        }
    }

    /// How far the shape extends beyond its core.
    #[inline]
    pub(super) fn inflation(&self) -> f64 {
        match self {
            EnvShape::Sphere { r, .. } | EnvShape::Capsule { r, .. } => *r,
            EnvShape::Box { .. } | EnvShape::Cylinder { .. } => 0.0,
        }
    }

    /// Distance from the point `p` to the shape (negative inside spheres and capsules,
    /// 0 inside boxes and cylinders: a lower bound of the distance in every case).
    #[cfg(test)]
    pub(super) fn point_dist(&self, p: &Vector3<f64>) -> f64 {
        self.core_dist2(p).sqrt() - self.inflation()
    }
}

/// Squared distance between the segment `p`-`q` and the box `[-h, h]` (box frame).
///
/// The squared distance along the segment, `f(t) = sum_i max(|x_i(t)| - h_i, 0)^2`,
/// is convex and a quadratic between the (at most six) parameters where a coordinate
/// crosses a face plane; the minimum is the least of the pieces' minima.
pub(super) fn segment_box_dist2(p: &Vector3<f64>, q: &Vector3<f64>, h: &Vector3<f64>) -> f64 {
    let d = q - p;
    let mut ts = [0.0f64; 8];
    let mut n = 0;
    ts[n] = 0.0;
    n += 1;
    ts[n] = 1.0;
    n += 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for face in [-h[i], h[i]] {
                let t = (face - p[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    ts[n] = t;
                    n += 1;
                }
            }
        }
    }
    let ts = &mut ts[..n];
    ts.sort_unstable_by(f64::total_cmp);
    let f = |t: f64| -> f64 {
        (0..3)
            .map(|i| {
                let e = ((p[i] + t * d[i]).abs() - h[i]).max(0.0);
                e * e
            })
            .sum()
    };
    let mut best = f(0.0).min(f(1.0));
    for w in ts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        if t1 <= t0 {
            continue;
        }
        let tm = 0.5 * (t0 + t1);
        // on this piece each coordinate is inside its slab or beyond one fixed face
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..3 {
            let x = p[i] + tm * d[i];
            let face = if x > h[i] {
                h[i]
            } else if x < -h[i] {
                -h[i]
            } else {
                continue;
            };
            num -= (p[i] - face) * d[i];
            den += d[i] * d[i];
        }
        if den > 0.0 {
            best = best.min(f((num / den).clamp(t0, t1)));
        } else {
            best = best.min(f(tm));
        }
    }
    best
}

/// Covering spheres of `shape` in its own frame.
pub(super) fn cover(shape: &Shape) -> Vec<(Vector3<f64>, f64)> {
    // centres along z from -l to l spaced at most r/2: radius sqrt(r^2 + (s/2)^2)
    let along = |l: f64, r: f64, ends_inside: bool| -> Vec<(Vector3<f64>, f64)> {
        if l <= 0.0 {
            return vec![(Vector3::zeros(), r)];
        }
        if ends_inside {
            // a cylinder: n slabs of thickness s, a sphere at each slab's centre
            let n = ((2.0 * l / (0.5 * r)).ceil() as usize).max(1);
            let s = 2.0 * l / n as f64;
            let rr = (r * r + 0.25 * s * s).sqrt();
            (0..n)
                .map(|i| (Vector3::new(0.0, 0.0, -l + (i as f64 + 0.5) * s), rr))
                .collect()
        } else {
            // a capsule: centres on the segment's end points and between
            let z = Vector3::z() * l;
            spaced_cover(-z, z, r, 0.5, usize::MAX - 1)
        }
    };
    match shape {
        Shape::Sphere { radius } => vec![(Vector3::zeros(), *radius)],
        Shape::Capsule {
            half_length,
            radius,
        } => along(*half_length, *radius, false),
        Shape::Cylinder {
            half_length,
            radius,
        } => along(*half_length, *radius, true),
        Shape::Box { half_extents: h } => {
            // near-cubic cells no larger than the smallest half extent, at most 6 a side
            let m = h.min();
            box_grid(h, &h.map(|x| ((2.0 * x / m).ceil() as usize).clamp(1, 6)))
        }
        Shape::Convex { .. } => vec![(Vector3::zeros(), shape.bounding_radius())],
    }
}

pub(super) fn env_shape(shape: &Shape, pose: &Pose) -> EnvShape {
    let c = pose.translation.vector;
    let z = pose.rotation * Vector3::z();
    match shape {
        Shape::Sphere { radius } => EnvShape::Sphere { c, r: *radius },
        Shape::Box { half_extents } => EnvShape::Box {
            c,
            rot: pose.rotation.to_rotation_matrix().into_inner(),
            half: *half_extents,
        },
        Shape::Capsule {
            half_length,
            radius,
        } => EnvShape::Capsule {
            a: c - z * *half_length,
            b: c + z * *half_length,
            r: *radius,
        },
        Shape::Cylinder {
            half_length,
            radius,
        } => EnvShape::Cylinder {
            c,
            axis: z,
            r: *radius,
            h: *half_length,
        },
        Shape::Convex { .. } => EnvShape::Sphere {
            c,
            r: shape.bounding_radius(),
        },
    }
}
