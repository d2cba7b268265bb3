//! The inner loops written with AVX-512 instructions (through pulp's safe wrappers):
//! fused multiply-adds for the exponent, the polynomial and the sums, and `2^n`
//! applied by `vscalefps`, so no clamp and no integer work. The compiler does not
//! fuse the portable loops' multiply-adds by itself. Fused operations round less,
//! so the error bounds of [`super::FastRbf`] hold for both.

use super::LANES;
use super::exp2::EXP2_C;
use super::portable::{GroupKernel, group_sums, refined_sums};
use pulp::x86::V4;
use std::arch::x86_64::{__m512, __m512d, _MM_FROUND_NO_EXC, _MM_FROUND_TO_NEAREST_INT};

/// Vectors of 16 f32 lanes in a block of [`LANES`].
const HALVES: usize = LANES / 16;
/// Blocks whose exponents [`sums`] computes before their `2^t`.
const STAGE: usize = 16;
/// Vectors of 8 f64 lanes in a block of [`LANES`].
const QUARTERS: usize = LANES / 8;

/// The CPU's AVX-512 token, if it has AVX-512 (checked once).
pub(super) fn v4() -> Option<V4> {
    static V: std::sync::LazyLock<Option<V4>> = std::sync::LazyLock::new(V4::try_new);
    *V
}

/// The AVX-512 kernel (only built from [`v4`]'s token).
#[derive(Clone, Copy)]
pub(super) struct Kernel(pub(super) V4);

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

/// `2^t` lane by lane: `n = round(t)`, `f = t - n` (exact), the fast path's
/// polynomial for `2^f` by fused multiply-adds, times `2^n` (exact; far below
/// 2^-126 it flushes towards 0, never to garbage).
#[inline(always)]
pub(super) fn exp2(simd: V4, t: __m512) -> __m512 {
    let f = simd.avx512f;
    let n = f._mm512_roundscale_ps::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(t);
    let r = f._mm512_sub_ps(t, n);
    let mut p = f._mm512_set1_ps(EXP2_C[5]);
    for c in EXP2_C[..5].iter().rev() {
        p = f._mm512_fmadd_ps(p, r, f._mm512_set1_ps(*c));
    }
    f._mm512_scalef_ps(p, n)
}

/// [`exp2`] in f64 lanes: the same polynomial (its f32 coefficients), evaluated
/// in f64, so within [`super::EXP2_REL_ERROR`] of `2^t` too.
#[inline(always)]
pub(super) fn exp2_64(simd: V4, t: __m512d) -> __m512d {
    let f = simd.avx512f;
    let n = f._mm512_roundscale_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(t);
    let r = f._mm512_sub_pd(t, n);
    let mut p = f._mm512_set1_pd(f64::from(EXP2_C[5]));
    for c in EXP2_C[..5].iter().rev() {
        p = f._mm512_fmadd_pd(p, r, f._mm512_set1_pd(f64::from(*c)));
    }
    f._mm512_scalef_pd(p, n)
}

/// [`group_sums`] for inputs of `D` columns, in two stages per [`STAGE`] blocks
/// (as the AVX2 kernel): the exponents `2 u.d` of every vector into a buffer, then
/// their `2^t` and the sums, so that each stage's short independent chains overlap.
#[inline(always)]
fn sums<const D: usize>(simd: V4, sv: &[f32], coef: &[f32], u2: &[f32]) -> [f32; LANES] {
    let f = simd.avx512f;
    let ub: [__m512; D] = std::array::from_fn(|k| f._mm512_set1_ps(u2[k]));
    let (rows, _) = sv.as_chunks::<16>();
    let (coefs, _) = coef.as_chunks::<16>();
    let mut acc = [f._mm512_setzero_ps(); HALVES];
    let mut t = [[f._mm512_setzero_ps(); HALVES]; STAGE];
    for (rows, coefs) in rows
        .chunks(STAGE * D * HALVES)
        .zip(coefs.chunks(STAGE * HALVES))
    {
        for (block, t) in rows.chunks_exact(D * HALVES).zip(t.iter_mut()) {
            for h in 0..HALVES {
                let mut x = f._mm512_mul_ps(pulp::cast(block[h]), ub[0]);
                for k in 1..D {
                    x = f._mm512_fmadd_ps(pulp::cast(block[k * HALVES + h]), ub[k], x);
                }
                t[h] = x;
            }
        }
        for (c, t) in coefs.chunks_exact(HALVES).zip(&t) {
            for h in 0..HALVES {
                acc[h] = f._mm512_fmadd_ps(pulp::cast(c[h]), exp2(simd, t[h]), acc[h]);
            }
        }
    }
    let out: [[f32; 16]; HALVES] = acc.map(pulp::cast);
    std::array::from_fn(|l| out[l / 16][l % 16])
}

/// [`refined_sums`] for inputs of `D` columns, with the exponential in f64
/// ([`exp2_64`]: the exponent is not rounded to f32, so the refined path's bound,
/// which counts that rounding, holds with room).
#[inline(always)]
fn refined<const D: usize>(
    simd: V4,
    sv64: &[f64],
    coef64: &[f64],
    zz: f64,
    z2: &[f64],
) -> [f64; 3] {
    let f = simd.avx512f;
    let zzv = f._mm512_set1_pd(zz);
    let zb: [__m512d; D] = std::array::from_fn(|k| f._mm512_set1_pd(z2[k]));
    let zero = f._mm512_setzero_pd();
    let (mut total, mut abs_total, mut abs_t) = (zero, zero, zero);
    let (rows, _) = sv64.as_chunks::<8>();
    let (coefs, _) = coef64.as_chunks::<8>();
    for (block, c) in rows
        .chunks_exact((D + 1) * QUARTERS)
        .zip(coefs.chunks_exact(QUARTERS))
    {
        for q in 0..QUARTERS {
            let mut t = f._mm512_sub_pd(pulp::cast(block[D * QUARTERS + q]), zzv);
            for k in 0..D {
                t = f._mm512_fmadd_pd(pulp::cast(block[k * QUARTERS + q]), zb[k], t);
            }
            let v = f._mm512_mul_pd(pulp::cast(c[q]), exp2_64(simd, t));
            let v_abs = f._mm512_abs_pd(v);
            total = f._mm512_add_pd(total, v);
            abs_total = f._mm512_add_pd(abs_total, v_abs);
            abs_t = f._mm512_fmadd_pd(v_abs, f._mm512_abs_pd(t), abs_t);
        }
    }
    [total, abs_total, abs_t].map(|v| {
        let a: [f64; 8] = pulp::cast(v);
        a.iter().sum()
    })
}
