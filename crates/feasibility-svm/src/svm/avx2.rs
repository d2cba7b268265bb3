//! The inner loops written with AVX2 + FMA instructions (x86-64-v3, through pulp's
//! safe wrappers): fused multiply-adds for the exponent, the polynomial and the
//! sums, and `2^n` put into the exponent bits (`n` converted to an integer beside
//! the polynomial, shifted, added). The compiler does not fuse the portable loops'
//! multiply-adds by itself. Fused operations round less, so the error bounds of
//! [`super::FastRbf`] hold for both.

use super::LANES;
use super::exp2::EXP2_C;
use super::portable::{GroupKernel, group_sums, refined_sums};
use pulp::x86::V3;
use std::arch::x86_64::{__m256, __m256d, _MM_FROUND_NO_EXC, _MM_FROUND_TO_NEAREST_INT};

/// Vectors of 8 f32 lanes in a block of [`LANES`].
const VECS: usize = LANES / 8;
/// Blocks whose exponents [`sums`] computes before their `2^t`.
const STAGE: usize = 16;
/// Vectors of 4 f64 lanes in a block of [`LANES`].
const VECS64: usize = LANES / 4;

/// The CPU's AVX2 + FMA token, if it has them (checked once).
pub(super) fn v3() -> Option<V3> {
    static V: std::sync::LazyLock<Option<V3>> = std::sync::LazyLock::new(V3::try_new);
    *V
}

/// The AVX2 + FMA kernel (only built from [`v3`]'s token).
#[derive(Clone, Copy)]
pub(super) struct Kernel(pub(super) V3);

impl GroupKernel for Kernel {
    #[inline(always)]
    fn sums(self, sv: &[f32], coef: &[f32], u2: &[f32]) -> [f32; LANES] {
        by_dim!(
            u2.len(),
            sums(self.0, sv, coef, u2),
            group_sums(sv, coef, u2)
        )
    }

    #[inline(always)]
    fn refined_sums(self, sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3] {
        by_dim!(
            z2.len(),
            refined(self.0, sv64, coef64, zz, z2),
            refined_sums(sv64, coef64, zz, z2)
        )
    }
}

/// `2^t` lane by lane for `-125 <= t <= 126`: `n = round(t)`, `f = t - n` (exact),
/// the fast path's polynomial for `2^f` by fused multiply-adds, and `n` (converted
/// to an integer beside the polynomial) added to the exponent field.
#[inline(always)]
pub(super) fn exp2(simd: V3, t: __m256) -> __m256 {
    let (a, f, i) = (simd.avx, simd.fma, simd.avx2);
    let n = a._mm256_round_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(t);
    let r = a._mm256_sub_ps(t, n);
    let mut p = a._mm256_set1_ps(EXP2_C[5]);
    for c in EXP2_C[..5].iter().rev() {
        p = f._mm256_fmadd_ps(p, r, a._mm256_set1_ps(*c));
    }
    let bits = i._mm256_add_epi32(
        a._mm256_castps_si256(p),
        i._mm256_slli_epi32::<23>(a._mm256_cvtps_epi32(n)),
    );
    a._mm256_castsi256_ps(bits)
}

/// [`group_sums`] for inputs of `D` columns, in two stages per
/// [`STAGE`] blocks: the exponents `2 u.d` of every vector into a buffer, then
/// their `2^t` and the sums. Each stage's loop has short independent chains that
/// the out-of-order core overlaps; one fused loop is bound by the latency of its
/// chain (dot product, polynomial, sum).
#[inline(always)]
fn sums<const D: usize>(simd: V3, sv: &[f32], coef: &[f32], u2: &[f32]) -> [f32; LANES] {
    let (a, f) = (simd.avx, simd.fma);
    let ub: [__m256; D] = std::array::from_fn(|k| a._mm256_set1_ps(u2[k]));
    let (rows, _) = sv.as_chunks::<8>();
    let (coefs, _) = coef.as_chunks::<8>();
    let mut acc = [a._mm256_setzero_ps(); VECS];
    let mut t = [[a._mm256_setzero_ps(); VECS]; STAGE];
    for (rows, coefs) in rows
        .chunks(STAGE * D * VECS)
        .zip(coefs.chunks(STAGE * VECS))
    {
        for (block, t) in rows.chunks_exact(D * VECS).zip(t.iter_mut()) {
            for v in 0..VECS {
                let mut x = a._mm256_mul_ps(pulp::cast(block[v]), ub[0]);
                for k in 1..D {
                    x = f._mm256_fmadd_ps(pulp::cast(block[k * VECS + v]), ub[k], x);
                }
                t[v] = x;
            }
        }
        for (c, t) in coefs.chunks_exact(VECS).zip(&t) {
            for v in 0..VECS {
                acc[v] = f._mm256_fmadd_ps(pulp::cast(c[v]), exp2(simd, t[v]), acc[v]);
            }
        }
    }
    let out: [[f32; 8]; VECS] = acc.map(pulp::cast);
    std::array::from_fn(|l| out[l / 8][l % 8])
}

/// `2^t` in f64 lanes: `t` clamped at -125 (as the portable loops do), the fast
/// path's polynomial (its f32 coefficients) evaluated in f64 by fused multiply-adds,
/// and `n = round(t)` (by `1.5 2^52`, which leaves it in the low mantissa bits)
/// added to the exponent field (`k << 52` is `n << 52`: the rest shifts out).
#[inline(always)]
pub(super) fn exp2_64(simd: V3, t: __m256d) -> __m256d {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    let (a, f, i) = (simd.avx, simd.fma, simd.avx2);
    let t = a._mm256_max_pd(t, a._mm256_set1_pd(-125.0));
    let k = a._mm256_add_pd(t, a._mm256_set1_pd(MAGIC));
    let n = a._mm256_sub_pd(k, a._mm256_set1_pd(MAGIC));
    let r = a._mm256_sub_pd(t, n);
    let mut p = a._mm256_set1_pd(f64::from(EXP2_C[5]));
    for c in EXP2_C[..5].iter().rev() {
        p = f._mm256_fmadd_pd(p, r, a._mm256_set1_pd(f64::from(*c)));
    }
    let bits = i._mm256_add_epi64(
        a._mm256_castpd_si256(p),
        i._mm256_slli_epi64::<52>(a._mm256_castpd_si256(k)),
    );
    a._mm256_castsi256_pd(bits)
}

/// [`refined_sums`] for inputs of `D` columns, with the exponential in f64
/// ([`exp2_64`]: the exponent is not rounded to f32, so the refined path's bound,
/// which counts that rounding, holds with room).
#[inline(always)]
fn refined<const D: usize>(
    simd: V3,
    sv64: &[f64],
    coef64: &[f64],
    zz: f64,
    z2: &[f64],
) -> [f64; 3] {
    let (a, f) = (simd.avx, simd.fma);
    let zzv = a._mm256_set1_pd(zz);
    let zb: [__m256d; D] = std::array::from_fn(|k| a._mm256_set1_pd(z2[k]));
    let abs = a._mm256_castsi256_pd(a._mm256_set1_epi64x(i64::MAX));
    let zero = a._mm256_setzero_pd();
    let (mut total, mut abs_total, mut abs_t) = (zero, zero, zero);
    let (rows, _) = sv64.as_chunks::<4>();
    let (coefs, _) = coef64.as_chunks::<4>();
    for (block, c) in rows
        .chunks_exact((D + 1) * VECS64)
        .zip(coefs.chunks_exact(VECS64))
    {
        for q in 0..VECS64 {
            let mut t = a._mm256_sub_pd(pulp::cast(block[D * VECS64 + q]), zzv);
            for k in 0..D {
                t = f._mm256_fmadd_pd(pulp::cast(block[k * VECS64 + q]), zb[k], t);
            }
            let v = a._mm256_mul_pd(pulp::cast(c[q]), exp2_64(simd, t));
            let v_abs = a._mm256_and_pd(v, abs);
            total = a._mm256_add_pd(total, v);
            abs_total = a._mm256_add_pd(abs_total, v_abs);
            abs_t = f._mm256_fmadd_pd(v_abs, a._mm256_and_pd(t, abs), abs_t);
        }
    }
    [total, abs_total, abs_t].map(|v| {
        let a: [f64; 4] = pulp::cast(v);
        a.iter().sum()
    })
}
