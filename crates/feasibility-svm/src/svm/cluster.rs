//! The build-time grouping of support vectors into spatial clusters.

use super::LANES;

/// Most support vectors in one cluster (16 blocks of [`LANES`]): the f32 lane sums
/// of a cluster round with the number of blocks in it.
pub(super) const MAX_CLUSTER: usize = 16 * LANES;

/// Largest radius of a cluster (about its centroid, in the kernel's units `z'`):
/// keeps the folded coefficients `coef 2^(-|d|^2)` far from f32's underflow and the
/// exponents `2 u.d` of the queries that are evaluated within `+/- 100` (see
/// `fast::T_MAX`).
pub(super) const MAX_RADIUS: f64 = 3.0;

/// The centroid of the rows `idx` of `pts` and their largest distance from it.
pub(super) fn centroid(pts: &[Vec<f64>], idx: &[usize], dim: usize) -> (Vec<f64>, f64) {
    let mut c = vec![0.0; dim];
    for &i in idx {
        for (ck, v) in c.iter_mut().zip(&pts[i]) {
            *ck += v;
        }
    }
    let n = idx.len().max(1) as f64;
    c.iter_mut().for_each(|ck| *ck /= n);
    let r2 = idx
        .iter()
        .map(|&i| {
            pts[i]
                .iter()
                .zip(&c)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        })
        .fold(0.0, f64::max);
    (c, r2.sqrt())
}

/// Splits the rows `idx` of `pts` (points of `dim` coordinates) into clusters of at
/// most [`MAX_CLUSTER`] points and radius at most [`MAX_RADIUS`] (a single point
/// always ends a split), by halving along the widest coordinate at the median:
/// deterministic (ties by index), and every cluster but the last of a split holds a
/// whole number of blocks of [`LANES`] when it is larger than one block.
pub(super) fn bisect(pts: &[Vec<f64>], mut idx: Vec<usize>, dim: usize, out: &mut Vec<Vec<usize>>) {
    let n = idx.len();
    if n == 0 {
        return;
    }
    let (_, radius) = centroid(pts, &idx, dim);
    if n == 1 || (n <= MAX_CLUSTER && radius <= MAX_RADIUS) {
        out.push(idx);
        return;
    }
    let spread = |k: usize| {
        let (lo, hi) = idx
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &i| {
                (lo.min(pts[i][k]), hi.max(pts[i][k]))
            });
        hi - lo
    };
    let widest = (0..dim)
        .map(|k| (k, spread(k)))
        .fold((0, f64::NEG_INFINITY), |best, (k, s)| {
            if s > best.1 { (k, s) } else { best }
        });
    let k = widest.0;
    idx.sort_by(|&a, &b| pts[a][k].total_cmp(&pts[b][k]).then(a.cmp(&b)));
    let half = if n > LANES {
        (n / 2).div_ceil(LANES) * LANES
    } else {
        n / 2
    };
    let right = idx.split_off(half);
    bisect(pts, idx, dim, out);
    bisect(pts, right, dim, out);
}
