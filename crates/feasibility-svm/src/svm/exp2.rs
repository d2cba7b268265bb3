//! `2^t` by a polynomial on the float's bits, and the rounding constants of the
//! error bounds.

use super::LANES;

/// Coefficients of a degree-5 polynomial for `2^f` on `[-0.5, 0.5]` (least squares
/// in the relative error on Chebyshev nodes; relative error below 1e-7 in exact
/// arithmetic, below 2e-7 in f32).
pub(super) const EXP2_C: [f32; 6] = [
    1.000_000_1,
    0.693_146_94,
    0.240_221_22,
    0.055_507_425,
    0.009_675_46,
    0.001_326_697,
];

/// `2^t` for `t <= 126` lane by lane, branch-free: `t` clamped at -125 (so the result
/// is at least 2^-125, a normal float, never 0), rounded to an integer `n` by the
/// magic-number trick, a degree-5 polynomial for the fraction, `n` added to the
/// exponent bits. Each step is its own loop over the lanes so that each compiles to
/// one vector instruction.
#[inline(always)]
pub fn exp2_lanes(t: &[f32; LANES]) -> [f32; LANES] {
    const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23: adding it rounds to an integer
    let mut c = [0.0f32; LANES];
    let mut k = [0.0f32; LANES];
    let mut f = [0.0f32; LANES];
    for l in 0..LANES {
        c[l] = if t[l] < -125.0 { -125.0 } else { t[l] };
    }
    for l in 0..LANES {
        k[l] = c[l] + MAGIC;
    }
    for l in 0..LANES {
        f[l] = c[l] - (k[l] - MAGIC);
    }
    let mut p = [EXP2_C[5]; LANES];
    for coef in EXP2_C[..5].iter().rev() {
        for l in 0..LANES {
            p[l] = p[l] * f[l] + coef;
        }
    }
    let mut out = [0.0f32; LANES];
    for l in 0..LANES {
        let shift = (k[l].to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
        out[l] = f32::from_bits((p[l].to_bits() as i32).wrapping_add(shift << 23) as u32);
    }
    out
}

/// `2^(-d2)` for `d2 >= 0`, lane by lane (see [`exp2_lanes`]; at least 2^-125).
#[inline(always)]
pub fn exp2_neg_lanes(d2: &[f32; LANES]) -> [f32; LANES] {
    let mut t = [0.0f32; LANES];
    for l in 0..LANES {
        t[l] = -d2[l];
    }
    exp2_lanes(&t)
}

/// Bound on the relative error of [`exp2_lanes`] for `-125 <= t <= 126`, and of the
/// AVX2 and AVX-512 kernels' `2^t` (the same polynomial by fused multiply-adds),
/// rounding of the evaluation included: the polynomial's own error on the fraction
/// `t - round(t)` is below 1e-7, and the scaling by `2^round(t)` is exact for normal
/// results (the tests measure below 3e-7 over the range).
pub const EXP2_REL_ERROR: f64 = 4e-7;
const _: () = assert!(3e-7 < EXP2_REL_ERROR);

/// Unit roundoff of f32 (`2^-24`).
pub(super) const U32: f64 = 5.960_464_477_539_063e-8;

/// `gamma_n = n u / (1 - n u)`: the classic bound on the relative error of `n`
/// rounded f32 operations in a row.
pub(super) fn gamma_n(n: usize) -> f64 {
    let nu = n as f64 * U32;
    nu / (1.0 - nu)
}
