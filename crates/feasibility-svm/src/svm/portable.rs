//! The portable lane loops (vectorised by the compiler for whichever target the
//! caller is compiled for) and the interface of the inner loops.

use super::LANES;
use super::exp2::exp2_lanes;

/// The inner loops of the fast path and of the refined path.
pub(super) trait GroupKernel: Copy {
    /// One cluster's lane sums (see [`group_sums`]).
    fn sums(self, sv: &[f32], coef: &[f32], u2: &[f32]) -> [f32; LANES];

    /// The refined path's sums over all blocks (see [`refined_sums`]).
    fn refined_sums(self, sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3];
}

/// The portable lane loops ([`group_sums`], [`refined_sums`]).
#[derive(Clone, Copy)]
pub(super) struct Portable;

impl GroupKernel for Portable {
    #[inline(always)]
    fn sums(self, sv: &[f32], coef: &[f32], u2: &[f32]) -> [f32; LANES] {
        group_sums(sv, coef, u2)
    }

    #[inline(always)]
    fn refined_sums(self, sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3] {
        refined_sums(sv64, coef64, zz, z2)
    }
}

/// The sum of the lanes by halving (vector adds, a fixed order).
#[inline(always)]
pub(super) fn tree_sum(mut v: [f64; LANES]) -> f64 {
    let mut w = LANES / 2;
    while w > 0 {
        for l in 0..w {
            v[l] += v[l + w];
        }
        w /= 2;
    }
    v[0]
}

/// The sum of f32 lanes in f64.
#[inline(always)]
pub(super) fn lane_sum(acc: &[f32; LANES]) -> f64 {
    let mut v = [0.0f64; LANES];
    for l in 0..LANES {
        v[l] = f64::from(acc[l]);
    }
    tree_sum(v)
}

/// A slice of exactly `LANES` values as an array (the chunking guarantees the length).
#[inline(always)]
fn as_lanes(s: &[f32]) -> &[f32; LANES] {
    s.try_into().unwrap_or(&[0.0; LANES])
}

/// One cluster's lane sums `sum_blocks coef * 2^t`, `t = 2 u.d` (`u2 = 2 u`; `sv`:
/// its blocks of `u2.len()` columns of offsets `d`, `coef`: their folded
/// coefficients).
#[inline(always)]
pub(super) fn group_sums(sv: &[f32], coef: &[f32], u2: &[f32]) -> [f32; LANES] {
    let stride = u2.len() * LANES;
    let mut acc = [0.0f32; LANES];
    for (block, coef) in sv.chunks_exact(stride).zip(coef.chunks_exact(LANES)) {
        // (seeded from the first column: starting from zeros, the compiler keeps
        // the lanes in scalar registers across the column loop)
        let (first, cols) = block.split_at(LANES);
        let mut t = *as_lanes(first);
        for l in 0..LANES {
            t[l] *= u2[0];
        }
        for (col, &uk) in cols.chunks_exact(LANES).zip(&u2[1..]) {
            let col = as_lanes(col);
            for l in 0..LANES {
                t[l] += col[l] * uk;
            }
        }
        let e = exp2_lanes(&t);
        let coef = as_lanes(coef);
        for l in 0..LANES {
            acc[l] += coef[l] * e[l];
        }
    }
    // (An opaque copy: keeps the lane sums out of the loop's vectorisation,
    // which otherwise falls apart into scalar lanes.)
    std::hint::black_box(acc)
}

/// The refined path's sums `[sum v, sum |v|, sum |v| |t|]` over all support
/// vectors, `v = coef 2^t` with the f64 exponent `t = -|s'|^2 - |z'|^2 + 2 z'.s'`
/// rounded to f32 for [`exp2_lanes`].
#[inline(always)]
pub(super) fn refined_sums(sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3] {
    let dim = z2.len();
    let stride = (dim + 1) * LANES;
    let mut total = [0.0f64; LANES];
    let mut abs_total = [0.0f64; LANES];
    let mut abs_t = [0.0f64; LANES];
    for (block, coef) in sv64.chunks_exact(stride).zip(coef64.chunks_exact(LANES)) {
        let (cols, w) = block.split_at(dim * LANES);
        let mut t = [0.0f64; LANES];
        for l in 0..LANES {
            t[l] = w[l] - zz;
        }
        for (col, &zk) in cols.chunks_exact(LANES).zip(z2) {
            for l in 0..LANES {
                t[l] += col[l] * zk;
            }
        }
        let mut t32 = [0.0f32; LANES];
        for l in 0..LANES {
            t32[l] = t[l] as f32;
        }
        let e = exp2_lanes(&t32);
        for l in 0..LANES {
            let v = coef[l] * f64::from(e[l]);
            total[l] += v;
            abs_total[l] += v.abs();
            abs_t[l] += v.abs() * t[l].abs();
        }
    }
    [tree_sum(total), tree_sum(abs_total), tree_sum(abs_t)]
}
