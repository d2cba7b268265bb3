//! The lane vectors and their operations: portable lane loops and AVX2 + FMA.

use super::LANES;

pub(super) type V = [f32; LANES];

/// A lane vector from a function of the lane (a plain loop: no closure calls survive
/// inlining, unlike `std::array::from_fn`).
#[inline(always)]
pub(super) fn lanes(f: impl Fn(usize) -> f32) -> V {
    let mut o = [0f32; LANES];
    for (i, x) in o.iter_mut().enumerate() {
        *x = f(i);
    }
    o
}
/// Three values from a function of the index.
#[inline(always)]
pub(super) fn arr3<T>(f: impl Fn(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}
/// Nine values from a function of the index.
#[inline(always)]
pub(super) fn arr9<T>(f: impl Fn(usize) -> T) -> [T; 9] {
    [f(0), f(1), f(2), f(3), f(4), f(5), f(6), f(7), f(8)]
}
#[inline(always)]
pub(super) fn splat(x: f32) -> V {
    [x; LANES]
}
/// Whether every lane of `a` is at least `b`.
#[inline(always)]
pub(super) fn all_ge(a: V, b: V) -> bool {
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
pub(super) trait Ops: Copy {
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
pub(super) struct Portable;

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
pub(super) struct Avx2Ops(pub(super) pulp::x86::V3);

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

pub(super) type V3 = [V; 3];

#[inline(always)]
pub(super) fn sub3<O: Ops>(o: O, a: &V3, b: &V3) -> V3 {
    [o.sub(a[0], b[0]), o.sub(a[1], b[1]), o.sub(a[2], b[2])]
}
#[inline(always)]
pub(super) fn sub3s<O: Ops>(o: O, a: &V3, b: &[f32; 3]) -> V3 {
    [
        o.sub(a[0], splat(b[0])),
        o.sub(a[1], splat(b[1])),
        o.sub(a[2], splat(b[2])),
    ]
}
#[inline(always)]
pub(super) fn dot3<O: Ops>(o: O, a: &V3, b: &V3) -> V {
    o.mad(a[0], b[0], o.mad(a[1], b[1], o.mul(a[2], b[2])))
}
#[inline(always)]
pub(super) fn dot3s<O: Ops>(o: O, a: &V3, b: &[f32; 3]) -> V {
    o.mad(
        a[0],
        splat(b[0]),
        o.mad(a[1], splat(b[1]), o.muls(a[2], b[2])),
    )
}
#[inline(always)]
pub(super) fn norm3<O: Ops>(o: O, a: &V3) -> V {
    o.vsqrt(dot3(o, a, a))
}

/// `sin` and `cos` of every lane (Cody-Waite reduction to `[-pi/4, pi/4]`, Cephes'
/// minimax polynomials; absolute error about 1e-7 for |x| up to a few thousand).
#[inline(always)]
pub(super) fn sin_cos(x: V) -> (V, V) {
    pub(super) const TWO_OVER_PI: f32 = std::f32::consts::FRAC_2_PI;
    pub(super) const MAGIC: f32 = 12_582_912.0; // 1.5 * 2^23: adding it rounds to an integer
    pub(super) const P1: f32 = 1.570_312_5; // pi/2 split into exactly representable parts
    pub(super) const P2: f32 = 4.837_512_8e-4;
    pub(super) const P3: f32 = 7.549_79e-8;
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
pub(super) type M3 = [V; 9];

#[inline(always)]
pub(super) fn mat_vec<O: Ops>(o: O, m: &M3, v: &[f32; 3]) -> V3 {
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
pub(super) fn mat_mat<O: Ops>(o: O, a: &M3, b: &M3) -> M3 {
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
pub(super) fn mat_mat_s<O: Ops>(o: O, a: &M3, b: &[f32; 9]) -> M3 {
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

pub(super) fn f32x9(m: &nalgebra::Matrix3<f64>) -> [f32; 9] {
    arr9(|k| m[(k / 3, k % 3)] as f32)
}
pub(super) fn f32x3(v: &nalgebra::Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

#[inline(always)]
pub(super) fn v3s(c: &[f32; 3]) -> V3 {
    [splat(c[0]), splat(c[1]), splat(c[2])]
}
#[inline(always)]
pub(super) fn axes_of(rot: &[f32; 9]) -> [V3; 3] {
    arr3(|j| [splat(rot[j]), splat(rot[3 + j]), splat(rot[6 + j])])
}

/// Whether bit `k` of the bit set `words` is set.
#[inline(always)]
pub(super) fn bit(words: &[u64], k: usize) -> bool {
    words[k / 64] >> (k % 64) & 1 == 1
}

/// [`sin_cos`] in AVX2 lanes (the reduction by fused multiply-adds).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(super) fn sin_cos_avx2(
    simd: pulp::x86::V3,
    x: std::arch::x86_64::__m256,
) -> (std::arch::x86_64::__m256, std::arch::x86_64::__m256) {
    let (a, f) = (simd.avx, simd.fma);
    let c = |v: f32| a._mm256_set1_ps(v);
    pub(super) const MAGIC: f32 = 12_582_912.0;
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
