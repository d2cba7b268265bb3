//! [`FastRbf`]: the fast f32 path's layout, its error bounds and the one dispatch to
//! the inner loops.

use super::cluster::{self, MAX_RADIUS};
use super::exp2::{EXP2_REL_ERROR, U32, gamma_n};
use super::portable::{GroupKernel, Portable, lane_sum};
use super::{BoundedDecision, LANES, RbfSvm, Scaler};
use crate::MAX_ENCODED_DIM;
use crate::error::{Error, Result};
use std::f64::consts::LN_2;

/// Largest `2 |u| r` (query distance from a cluster's centre times the cluster's
/// radius) of a cluster that is evaluated: its exponents `2 u.d_i` then lie within
/// `+/- T_MAX` (so `2^t` needs no clamp and the f32 terms stay normal). Beyond it the
/// cluster is at least `|u| - r > T_MAX / (2 MAX_RADIUS) - MAX_RADIUS` from the
/// query, and its terms, at most `sum |coef| 2^-(|u| - r)^2 < 2^-179 sum |coef|`, are
/// counted in the error bound instead.
const T_MAX: f64 = 100.0;
const _: () = assert!(T_MAX / (2.0 * MAX_RADIUS) - MAX_RADIUS > 13.0);

/// Largest `|u|^2` of an evaluated cluster (the f64 factor `2^(-|u|^2)` stays normal).
const UU_MAX: f64 = 900.0;

/// One cluster of support vectors of one sign (see [`FastRbf`]).
#[derive(Debug, Clone, PartialEq)]
struct Cluster {
    /// First block and end block.
    first: usize,
    end: usize,
    /// Centre `c` (kernel units, f64; the same number enters `u` and `d`).
    centre: [f64; MAX_ENCODED_DIM],
    /// `max_i |d_i|` of the stored f32 offsets, rounded up.
    radius: f64,
    /// Bound on `|d_i - (s'_i - c)|`: the f32 rounding of the offsets and the f64
    /// rounding of `s'_i`.
    d_err: f64,
    /// `sum |coef_i|` (f64) of its support vectors.
    l1: f64,
    /// `gamma_(blocks + 2)`: the folded coefficients' rounding, the products and
    /// the f32 lane sums.
    g_acc: f64,
}

/// The fast f32 path: scaler, `gamma` and support vectors folded together, grouped
/// in spatial clusters and stored struct-of-arrays in blocks of [`LANES`], with a
/// rigorous bound on its distance from the f64 reference so that a caller can tell
/// when the sign is certain.
///
/// With `z' = sqrt(gamma log2 e) (x - mean) / scale` and `s'_i` scaled the same way,
/// `exp(-gamma |z - s_i|^2) = 2^(-|z' - s'_i|^2)`. Support vectors are split by the
/// sign of their coefficient, then by halving along the widest coordinate into
/// clusters of at most 512 of radius at most 3. Relative to a cluster's centre `c`,
/// with `u = z' - c` and `d_i = s'_i - c` (stored in f32),
/// `2^(-|u - d_i|^2) = 2^(-|u|^2) 2^(2 u.d_i) 2^(-|d_i|^2)`: the last factor is
/// folded into the stored f32 coefficient, the first is one f64 factor per cluster,
/// so one kernel is a `dim`-long dot product (`2 u` broadcast) and one `2^t`.
///
/// Error bound, per cluster (all of its terms share a sign, so its computed sum's
/// magnitude is its computed `sum |coef_i| k_i`): the f32 exponent `2 u.d_i` is a
/// sum of `dim` products, within `gamma_dim 2 |u| r` of the exact one (`r`: the
/// cluster's radius); the rounding of `u` and `d_i` to f32 moves `|u - d_i|^2` by at
/// most `e (2 (|u| + r) + e)` with `e` their rounding; an exponent error `dt` is a
/// relative error `2^dt - 1` of the kernel; with the polynomial's [`EXP2_REL_ERROR`],
/// the folded coefficient's rounding and the f32 lane sums (`gamma_(blocks + 2)`),
/// the cluster's error is a known fraction of its sum. Near the query `|u|` and `r`
/// are small, so the bound is tightest where the terms are largest. Clusters too far
/// from the query to be evaluated safely in f32 (`2 |u| r > 100`) are skipped and
/// bounded by `sum |coef_i| 2^-(|u| - r)^2` (below `2^-179 sum |coef_i|`).
#[derive(Debug, Clone, PartialEq)]
pub struct FastRbf {
    dim: usize,
    blocks: usize,
    /// Per block `dim * LANES` offsets `d = s' - c` (f32): column k, lane l at
    /// `k * LANES + l`.
    sv: Vec<f32>,
    /// `blocks * LANES` folded coefficients `coef_i 2^(-|d_i|^2)`, 0 in the padding.
    coef: Vec<f32>,
    clusters: Vec<Cluster>,
    bias: f64,
    /// `sqrt(gamma log2 e) / scale_k` and `mean_k` (f64).
    in_scale64: Vec<f64>,
    in_mean64: Vec<f64>,
    /// [`FastRbf::decision_refined`]'s support vectors in the same block order, not
    /// centred (f64): per block `(dim + 1) * LANES` values, column k, lane l at
    /// `k * LANES + l`, then `-|s'|^2` of each lane; and the f64 coefficients.
    sv64: Vec<f64>,
    coef64: Vec<f64>,
    /// `sum |coef_i|` of the f64 coefficients.
    l1_64: f64,
    /// The largest `|s'_i|` (f64).
    max_norm64: f64,
}

impl FastRbf {
    /// The fast path of `svm` with inputs scaled by `scaler` (unscaled inputs are
    /// passed to [`FastRbf::decision`]).
    pub fn new(svm: &RbfSvm, scaler: &Scaler) -> Result<Self> {
        let dim = svm.dim();
        if scaler.dim() != dim || dim > MAX_ENCODED_DIM {
            return Err(Error::DimensionMismatch {
                what: "scaler",
                expected: dim,
                got: scaler.dim(),
            });
        }
        let s = (svm.gamma() * std::f64::consts::LOG2_E).sqrt();
        let pts: Vec<Vec<f64>> = svm
            .support_vectors()
            .chunks_exact(dim)
            .map(|row| row.iter().map(|v| v * s).collect())
            .collect();
        let coef_in = svm.coef();
        let norm = |p: &[f64]| p.iter().map(|v| v * v).sum::<f64>().sqrt();
        // Each sign's support vectors in their own clusters.
        let (pos, neg): (Vec<usize>, Vec<usize>) =
            (0..svm.n_sv()).partition(|&i| coef_in[i] >= 0.0);
        let mut members = Vec::new();
        cluster::bisect(&pts, pos, dim, &mut members);
        cluster::bisect(&pts, neg, dim, &mut members);
        let blocks: usize = members.iter().map(|m| m.len().div_ceil(LANES)).sum();
        let (stride, stride64) = (dim * LANES, (dim + 1) * LANES);
        let mut sv = vec![0.0f32; blocks * stride];
        let mut coef = vec![0.0f32; blocks * LANES];
        let mut sv64 = vec![0.0f64; blocks * stride64];
        let mut coef64 = vec![0.0f64; blocks * LANES];
        let mut clusters = Vec::with_capacity(members.len());
        let mut first = 0;
        for idx in &members {
            let (c, _) = cluster::centroid(&pts, idx, dim);
            let (mut radius, mut max_norm, mut l1) = (0.0f64, 0.0f64, 0.0f64);
            for (j, &i) in idx.iter().enumerate() {
                let (b, l) = (first + j / LANES, j % LANES);
                let mut dd = 0.0f64;
                for k in 0..dim {
                    let d = (pts[i][k] - c[k]) as f32;
                    sv[b * stride + k * LANES + l] = d;
                    dd += f64::from(d) * f64::from(d);
                    sv64[b * stride64 + k * LANES + l] = pts[i][k];
                }
                sv64[b * stride64 + dim * LANES + l] = -pts[i].iter().map(|v| v * v).sum::<f64>();
                coef[b * LANES + l] = (coef_in[i] * (-dd).exp2()) as f32;
                coef64[b * LANES + l] = coef_in[i];
                radius = radius.max(dd.sqrt());
                max_norm = max_norm.max(norm(&pts[i]));
                l1 += coef_in[i].abs();
            }
            let radius = radius * (1.0 + 1e-12);
            let mut centre = [0.0; MAX_ENCODED_DIM];
            centre[..dim].copy_from_slice(&c);
            let end = first + idx.len().div_ceil(LANES);
            clusters.push(Cluster {
                first,
                end,
                centre,
                radius,
                d_err: U32 * 1.0001 * radius + 1e-15 * (max_norm + radius) + 1e-38,
                l1,
                g_acc: gamma_n(end - first + 2),
            });
            first = end;
        }
        Ok(Self {
            dim,
            blocks,
            sv,
            coef,
            clusters,
            bias: svm.bias(),
            in_scale64: scaler.scale.iter().map(|sc| s / sc).collect(),
            in_mean64: scaler.mean.clone(),
            l1_64: coef64.iter().map(|c| c.abs()).sum(),
            max_norm64: pts
                .iter()
                .map(|p| norm(p) * (1.0 + 1e-12))
                .fold(0.0, f64::max),
            sv64,
            coef64,
        })
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of blocks of [`LANES`] support vectors (each cluster's last one
    /// padded).
    pub fn blocks(&self) -> usize {
        self.blocks
    }

    /// Number of clusters the support vectors are grouped in.
    pub fn clusters(&self) -> usize {
        self.clusters.len()
    }

    /// Decision value of an *unscaled* encoded input `x` (length `dim`). Kernel
    /// terms and short sums in f32, the total in f64 (see
    /// [`FastRbf::decision_bounded`] for its error bound).
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision(&self, x: &[f64]) -> f64 {
        self.decision_bounded(x).value
    }

    /// Decision value of an *unscaled* encoded input `x` (length `dim`) and a bound
    /// on its distance from the f64 reference path on the same input, on the CPU's
    /// best inner loops ([`Backend::Auto`]): the AVX-512 kernel, else the AVX2 + FMA
    /// kernel, else the portable lane loops (chosen once). Fused operations round
    /// less than the portable loops' separate ones, so the error bound holds for
    /// each; their values differ in the last bits.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_bounded(&self, x: &[f64]) -> BoundedDecision {
        self.run(x, false, Backend::best())
    }

    /// [`FastRbf::decision_bounded`] on the given inner loops; `None` where the CPU
    /// lacks their instructions.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_bounded_on(&self, x: &[f64], backend: Backend) -> Option<BoundedDecision> {
        backend.is_available().then(|| self.run(x, false, backend))
    }

    /// [`FastRbf::decision_bounded`] on the baseline target only (no run-time
    /// choice of vector instructions): for comparing the two.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_baseline(&self, x: &[f64]) -> BoundedDecision {
        self.run(x, false, Backend::Baseline)
    }

    /// The decision value with exponents in f64 and a bound on its distance from
    /// the f64 reference: slower than [`FastRbf::decision_bounded`] (f64 lanes, no
    /// clusters) but with a bound one or two orders of magnitude tighter, for the
    /// inputs whose sign the fast path cannot certify (dispatched like it). The
    /// portable loops round the exponent to f32 for the f32 polynomial; the AVX2
    /// and AVX-512 kernels evaluate the same polynomial in f64 lanes.
    ///
    /// Bound: the f64 exponent `t_i` is within `1e-13 (1 + (|z'| + |s'_i|)^2)` of the
    /// exact one (a few f64 roundings of terms of that size), rounding it to f32 adds
    /// `|t_i| 2^-24`, and the polynomial adds its [`EXP2_REL_ERROR`]; so each term is
    /// within a known fraction of `|coef_i| k_i` of the reference's term, and the f64
    /// sums and the reference's own rounding stay far below `1e-9 sum |coef_i| k_i`.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_refined(&self, x: &[f64]) -> BoundedDecision {
        self.run(x, true, Backend::best())
    }

    /// [`FastRbf::decision_refined`] on the given inner loops; `None` where the CPU
    /// lacks their instructions.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_refined_on(&self, x: &[f64], backend: Backend) -> Option<BoundedDecision> {
        backend.is_available().then(|| self.run(x, true, backend))
    }

    /// [`FastRbf::decision_refined`] by the portable lane loops on the baseline
    /// target only: for comparing the two.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_refined_baseline(&self, x: &[f64]) -> BoundedDecision {
        self.run(x, true, Backend::Baseline)
    }

    /// The one dispatch: the fast (or, with `refined`, the refined) path on the
    /// given inner loops (`backend` available; an unavailable one runs the
    /// baseline).
    fn run(&self, x: &[f64], refined: bool, backend: Backend) -> BoundedDecision {
        let portable = Decide {
            rbf: self,
            x,
            refined,
            kernel: Portable,
        };
        match backend {
            Backend::Auto => self.run(x, refined, Backend::best()),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx512 => match super::avx512::v4() {
                Some(simd) => pulp::Simd::vectorize(
                    simd,
                    Decide {
                        rbf: self,
                        x,
                        refined,
                        kernel: super::avx512::Kernel(simd),
                    },
                ),
                None => portable.run(),
            },
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => match super::avx2::v3() {
                Some(simd) => pulp::Simd::vectorize(
                    simd,
                    Decide {
                        rbf: self,
                        x,
                        refined,
                        kernel: super::avx2::Kernel(simd),
                    },
                ),
                None => portable.run(),
            },
            Backend::Portable => {
                static ARCH: std::sync::LazyLock<pulp::Arch> =
                    std::sync::LazyLock::new(pulp::Arch::new);
                ARCH.dispatch(portable)
            }
            _ => portable.run(),
        }
    }

    /// The refined path's body ([`FastRbf::decision_refined`]), inlined into
    /// whichever target it is compiled for.
    #[inline(always)]
    fn refined_lanes<K: GroupKernel>(&self, x: &[f64], kernel: K) -> BoundedDecision {
        let dim = self.dim;
        let mut z2 = [0.0f64; MAX_ENCODED_DIM];
        let mut zz = 0.0f64;
        // size of the inputs behind z' (their rounding does not shrink with z')
        let mut size = 0.0f64;
        for (k, xk) in x[..dim].iter().enumerate() {
            let z = (xk - self.in_mean64[k]) * self.in_scale64[k];
            zz += z * z;
            z2[k] = 2.0 * z;
            size += (xk.abs() + self.in_mean64[k].abs()) * self.in_scale64[k].abs();
        }
        let z2 = &z2[..dim];
        // The exponent's own f64 error, for every support vector at once
        // (|z'| + |s'_i| <= |z'| + max |s'|): the sum's rounding, and the rounding of
        // z' and s' (a few ulps of `size` and of max |s'|) times |d t / d z'| <= 2 r
        // (conservative: the reference rounds `x - mean` the same way).
        let r = zz.sqrt() + self.max_norm64;
        let d0 = 1e-13 * (1.0 + r * r) + 2e-15 * r * (size + self.max_norm64);
        // Per term: |error| <= |v| (rel / (1 - rel)) with rel = y (1 + y) (1 + E) + E,
        // y = ln 2 (|t| 2^-24 + d0); for y <= 0.01 that is at most
        // |v| (1.05 y + 1.03 E) = |v| (a |t| + b). (Exponents below -125 give terms of
        // at most 2^-124 |coef|, counted separately.)
        let (a, b) = (1.05 * LN_2 * U32, 1.05 * LN_2 * d0 + 1.03 * EXP2_REL_ERROR);
        let [total, abs_total, abs_t] = kernel.refined_sums(&self.sv64, &self.coef64, zz, z2);
        let err = a * abs_t + b * abs_total;
        // |t| <= 126 where the linearised bound is used: y <= ln 2 (126 2^-24 + d0)
        let ok = LN_2 * (126.0 * U32 + d0) <= 0.01 && zz.is_finite();
        let error_bound = err * (1.0 + 1e-6) + 1e-9 * abs_total + self.l1_64 * 2f64.powi(-123);
        let value = total + self.bias;
        BoundedDecision {
            value,
            error_bound: if ok && value.is_finite() && error_bound.is_finite() {
                error_bound + 1e-15 * self.bias.abs()
            } else {
                f64::INFINITY
            },
        }
    }

    /// The fast path's body ([`FastRbf::decision_bounded`]), inlined into whichever
    /// target it is compiled for: per cluster `u = z' - c` (f64, rounded to f32),
    /// the kernel's lane sums, the factor `2^(-|u|^2)` and the cluster's share of
    /// the error bound (see the type's docs).
    #[inline(always)]
    fn fast_lanes<K: GroupKernel>(&self, x: &[f64], kernel: K) -> BoundedDecision {
        let dim = self.dim;
        let mut z = [0.0f64; MAX_ENCODED_DIM];
        let mut zn2 = 0.0f64;
        for (k, xk) in x[..dim].iter().enumerate() {
            z[k] = (xk - self.in_mean64[k]) * self.in_scale64[k];
            zn2 += z[k] * z[k];
        }
        if !zn2.is_finite() {
            return BoundedDecision {
                value: f64::NAN,
                error_bound: f64::INFINITY,
            };
        }
        // z' is within a few f64 ulps of the exact (x - mean) sqrt(gamma log2 e) / scale
        let zn = zn2.sqrt();
        let g_dot = gamma_n(dim);
        let stride = dim * LANES;
        let (mut total, mut abs_total, mut err, mut skipped) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for c in &self.clusters {
            let mut u2 = [0.0f32; MAX_ENCODED_DIM];
            let mut uu = 0.0f64;
            for k in 0..dim {
                let u = (z[k] - c.centre[k]) as f32;
                uu += f64::from(u) * f64::from(u);
                u2[k] = 2.0 * u;
            }
            let un = uu.sqrt();
            // |(u - d_i) - (z' - s'_i)| <= e: the f32 rounding of u (and of the f64
            // difference, and z''s own f64 error), and that of d_i.
            let e = U32 * 1.0001 * un + 1e-15 * (zn + un) + 1e-38 + c.d_err;
            let r = un + c.radius;
            if !(2.0 * un * c.radius <= T_MAX && uu <= UU_MAX) {
                // Every |z' - s'_i| >= |u| - radius - e.
                let d = (un - c.radius - e).max(0.0) * (1.0 - 1e-9);
                skipped += c.l1 * (-(d * d)).exp2();
                continue;
            }
            let acc = kernel.sums(
                &self.sv[c.first * stride..c.end * stride],
                &self.coef[c.first * LANES..c.end * LANES],
                &u2[..dim],
            );
            let v = lane_sum(&acc) * (-uu).exp2();
            let dt = g_dot * 2.0 * un * c.radius + e * (2.0 * r + e) + 1e-13 * (1.0 + r * r);
            // 2^dt (1 + E) - 1 <= y (1 + y) (1 + E) + E for y = dt ln 2 <= 0.1
            let y = dt * LN_2;
            let rel = if y <= 0.1 {
                y * (1.0 + y) * (1.0 + EXP2_REL_ERROR) + EXP2_REL_ERROR
            } else {
                f64::INFINITY
            };
            // and the folded coefficient's rounding, the products and the lane sums;
            // relative to the computed sum: f / (1 - f) <= f (1 + 2 f) for f <= 1/2
            let f = (1.0 + rel) * (1.0 + c.g_acc) - 1.0;
            let f = if f <= 0.5 {
                f * (1.0 + 2.0 * f)
            } else {
                f64::INFINITY
            };
            total += v;
            abs_total += v.abs();
            err += v.abs() * f;
        }
        // The f64 sums, the factors 2^(-|u|^2) and the reference's own rounding stay
        // far below 1e-9 of the sum; f32 terms near underflow are off by at most
        // 2^-120 each.
        let error_bound = (err + 1e-9 * abs_total + skipped) * (1.0 + 1e-9)
            + self.coef.len() as f64 * 2f64.powi(-120);
        let value = total + self.bias;
        BoundedDecision {
            value,
            error_bound: if value.is_finite() && error_bound.is_finite() {
                error_bound + 1e-15 * self.bias.abs()
            } else {
                f64::INFINITY
            },
        }
    }
}

/// Which inner loops run [`FastRbf`]'s fast and refined paths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Backend {
    /// The best the CPU has ([`Backend::best`]).
    Auto,
    /// The AVX-512 kernel (x86-64 with AVX-512F): fused multiply-adds, `vscalefps`.
    Avx512,
    /// The AVX2 + FMA kernel (x86-64-v3): fused multiply-adds, `2^n` by the
    /// exponent bits.
    Avx2,
    /// The portable lane loops, compiled for the widest vector instructions the CPU
    /// reports through [`pulp`]'s run-time dispatch (no fused multiply-adds).
    Portable,
    /// The portable lane loops on the baseline target.
    Baseline,
}

impl Backend {
    /// Every backend, [`Backend::Auto`] first.
    pub const ALL: [Backend; 5] = [
        Backend::Auto,
        Backend::Avx512,
        Backend::Avx2,
        Backend::Portable,
        Backend::Baseline,
    ];

    /// Whether this CPU can run it.
    pub fn is_available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Backend::Avx512 => super::avx512::v4().is_some(),
            #[cfg(target_arch = "x86_64")]
            Backend::Avx2 => super::avx2::v3().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            Backend::Avx512 | Backend::Avx2 => false,
            Backend::Auto | Backend::Portable | Backend::Baseline => true,
        }
    }

    /// What [`Backend::Auto`] runs on this CPU: AVX-512, else AVX2 + FMA, else the
    /// portable loops (checked once).
    pub fn best() -> Backend {
        static BEST: std::sync::LazyLock<Backend> = std::sync::LazyLock::new(|| {
            [Backend::Avx512, Backend::Avx2]
                .into_iter()
                .find(|b| b.is_available())
                .unwrap_or(Backend::Portable)
        });
        *BEST
    }
}

/// The fast or the refined path as a [`pulp::WithSimd`] operation: a plain struct
/// with an always-inlined body, so that the whole lane loop is compiled inside the
/// target-feature function of the dispatch (a closure would stay a call to
/// baseline code).
struct Decide<'a, K> {
    rbf: &'a FastRbf,
    x: &'a [f64],
    refined: bool,
    kernel: K,
}

impl<K: GroupKernel> Decide<'_, K> {
    #[inline(always)]
    fn run(self) -> BoundedDecision {
        if self.refined {
            self.rbf.refined_lanes(self.x, self.kernel)
        } else {
            self.rbf.fast_lanes(self.x, self.kernel)
        }
    }
}

impl<K: GroupKernel> pulp::WithSimd for Decide<'_, K> {
    type Output = BoundedDecision;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> BoundedDecision {
        self.run()
    }
}
