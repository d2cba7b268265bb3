//! RBF-kernel SVM inference: an f64 reference path and a fast f32 path.
//!
//! Both evaluate the decision value
//! `f(z) = sum_i coef_i exp(-gamma |z - s_i|^2) + bias` of a scaled input `z`
//! (see [`Scaler`]); `coef_i = alpha_i y_i` with `y = +1` for "feasible".
//!
//! The fast path folds the scaler and `gamma * log2(e)` into the support vectors, so
//! that one kernel is `2^(-|z' - s'_i|^2)`; support vectors are stored column by
//! column (struct of arrays) in blocks of [`LANES`], and the exponential is a
//! polynomial on the float's bits, so that the inner loop has no branches and no
//! library calls and the compiler vectorises it.

// Lane loops are written index by index on purpose: fixed-length loops over arrays
// that the compiler turns into vector instructions.
#![allow(clippy::needless_range_loop)]

use crate::error::{Error, Result, check_finite};
use serde::{Deserialize, Serialize};

/// Per-column standardisation `z = (x - mean) / scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scaler {
    /// Column means.
    pub mean: Vec<f64>,
    /// Column scales (standard deviations; strictly positive).
    pub scale: Vec<f64>,
}

impl Scaler {
    /// A scaler; every entry finite, every scale positive.
    pub fn new(mean: Vec<f64>, scale: Vec<f64>) -> Result<Self> {
        if mean.len() != scale.len() {
            return Err(Error::DimensionMismatch {
                what: "scaler scale",
                expected: mean.len(),
                got: scale.len(),
            });
        }
        for &m in &mean {
            check_finite("scaler mean", m, false)?;
        }
        for &s in &scale {
            check_finite("scaler scale", s, true)?;
        }
        Ok(Self { mean, scale })
    }

    /// The scaler that standardises the rows of `x` (row-major, `dim` columns):
    /// mean and population standard deviation of each column (1 where a column is
    /// constant).
    pub fn fit(x: &[f64], dim: usize) -> Result<Self> {
        if dim == 0 || x.is_empty() || !x.len().is_multiple_of(dim) {
            return Err(Error::DimensionMismatch {
                what: "scaler data (rows x dim)",
                expected: dim.max(1),
                got: x.len(),
            });
        }
        let n = (x.len() / dim) as f64;
        let mut mean = vec![0.0; dim];
        for row in x.chunks_exact(dim) {
            for (m, v) in mean.iter_mut().zip(row) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut var = vec![0.0; dim];
        for row in x.chunks_exact(dim) {
            for ((s, v), m) in var.iter_mut().zip(row).zip(&mean) {
                *s += (v - m) * (v - m);
            }
        }
        let scale = var
            .into_iter()
            .map(|s| {
                let sd = (s / n).sqrt();
                if sd > 1e-12 { sd } else { 1.0 }
            })
            .collect();
        Self::new(mean, scale)
    }

    /// This scaler with column `k` multiplied by `weights[k]` after standardising
    /// (its scale divided by the weight): a per-column kernel width for an RBF
    /// kernel, stored in the ordinary scaler fields so model files keep their form.
    /// Every weight must be finite and positive, one per column.
    ///
    /// ```
    /// use feasibility_svm::Scaler;
    /// let s = Scaler::new(vec![1.0, 0.0], vec![2.0, 1.0])?.weighted(&[0.5, 1.0])?;
    /// let mut x = [5.0, 3.0];
    /// s.apply(&mut x);
    /// assert_eq!(x, [1.0, 3.0]); // (5 - 1) / 2 * 0.5
    /// # Ok::<(), feasibility_svm::Error>(())
    /// ```
    pub fn weighted(&self, weights: &[f64]) -> Result<Self> {
        if weights.len() != self.dim() {
            return Err(Error::DimensionMismatch {
                what: "column weights",
                expected: self.dim(),
                got: weights.len(),
            });
        }
        for &w in weights {
            check_finite("column weight", w, true)?;
        }
        let scale = self.scale.iter().zip(weights).map(|(s, w)| s / w).collect();
        Self::new(self.mean.clone(), scale)
    }

    /// Number of columns.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Scales `x` in place.
    pub fn apply(&self, x: &mut [f64]) {
        for ((v, m), s) in x.iter_mut().zip(&self.mean).zip(&self.scale) {
            *v = (*v - m) / s;
        }
    }
}

/// An RBF-kernel SVM in f64: the reference path.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfSvm {
    dim: usize,
    gamma: f64,
    support_vectors: Vec<f64>,
    coef: Vec<f64>,
    bias: f64,
}

impl RbfSvm {
    /// A model from support vectors (row-major, `dim` columns, already scaled),
    /// their coefficients `alpha_i y_i`, the bias (`-rho` in libsvm's terms) and the
    /// kernel width `gamma > 0`.
    pub fn new(
        dim: usize,
        gamma: f64,
        support_vectors: Vec<f64>,
        coef: Vec<f64>,
        bias: f64,
    ) -> Result<Self> {
        check_finite("gamma", gamma, true)?;
        check_finite("bias", bias, false)?;
        if dim == 0 || support_vectors.len() != coef.len() * dim {
            return Err(Error::DimensionMismatch {
                what: "support vectors (n_sv x dim)",
                expected: coef.len() * dim.max(1),
                got: support_vectors.len(),
            });
        }
        for &v in support_vectors.iter().chain(&coef) {
            check_finite("support vector or coefficient", v, false)?;
        }
        Ok(Self {
            dim,
            gamma,
            support_vectors,
            coef,
            bias,
        })
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Kernel width.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
    /// Number of support vectors.
    pub fn n_sv(&self) -> usize {
        self.coef.len()
    }
    /// Support vectors, row-major.
    pub fn support_vectors(&self) -> &[f64] {
        &self.support_vectors
    }
    /// Coefficients `alpha_i y_i`.
    pub fn coef(&self) -> &[f64] {
        &self.coef
    }
    /// Bias.
    pub fn bias(&self) -> f64 {
        self.bias
    }

    /// Decision value of a scaled input `z` (length `dim`).
    ///
    /// # Panics
    /// When `z` is shorter than `dim`.
    pub fn decision(&self, z: &[f64]) -> f64 {
        let z = &z[..self.dim];
        let mut sum = 0.0;
        for (sv, c) in self.support_vectors.chunks_exact(self.dim).zip(&self.coef) {
            let d2: f64 = sv.iter().zip(z).map(|(a, b)| (a - b) * (a - b)).sum();
            sum += c * (-self.gamma * d2).exp();
        }
        sum + self.bias
    }
}

/// Lanes of one block of the fast path.
pub const LANES: usize = 32;

/// Coefficients of a degree-5 polynomial for `2^f` on `[-0.5, 0.5]` (least squares
/// in the relative error on Chebyshev nodes; relative error below 1e-7 in exact
/// arithmetic, below 2e-7 in f32).
const EXP2_C: [f32; 6] = [
    1.000_000_1,
    0.693_146_94,
    0.240_221_22,
    0.055_507_425,
    0.009_675_46,
    0.001_326_697,
];

/// `2^t` for `t <= ~0` lane by lane, branch-free: `t` clamped at -125 (so the result
/// is at least 2^-125, a normal float, never 0), rounded to an integer `n` by the
/// magic-number trick, a degree-5 polynomial for the fraction, `n` added to the
/// exponent bits. Each step is its own loop over the lanes so that each compiles to
/// one vector instruction.
#[inline(always)]
pub fn exp2_lanes(t: &[f32; LANES]) -> [f32; LANES] {
    exp2_lanes_impl(t)
}

#[inline(always)]
fn exp2_lanes_impl(t: &[f32; LANES]) -> [f32; LANES] {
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

/// Bound on the relative error of [`exp2_lanes`] for
/// `-125 <= t <= 0`, rounding of the evaluation included (the polynomial's own error
/// is below 1e-7; the tests measure below 3e-7 over the range).
pub const EXP2_REL_ERROR: f64 = 4e-7;
const _: () = assert!(3e-7 < EXP2_REL_ERROR);

/// Unit roundoff of f32 (`2^-24`).
const U32: f64 = 5.960_464_477_539_063e-8;

/// `gamma_n = n u / (1 - n u)`: the classic bound on the relative error of `n`
/// rounded f32 operations in a row.
fn gamma_n(n: usize) -> f64 {
    let nu = n as f64 * U32;
    nu / (1.0 - nu)
}

/// Blocks of [`LANES`] support vectors summed in f32 before the partial sums are
/// added to the f64 total: the f32 rounding of a lane's sum grows with the number of
/// terms in it, and the error bound is accumulated per group of this many blocks.
const FLUSH_BLOCKS: usize = 8;

/// A fast-path decision value and a bound on its distance from the f64 reference
/// ([`RbfSvm::decision`]) of the same model and input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundedDecision {
    /// The fast path's decision value.
    pub value: f64,
    /// `|value - reference| <= error_bound` (infinite when nothing can be promised,
    /// e.g. for a non-finite input).
    pub error_bound: f64,
}

impl BoundedDecision {
    /// Whether `value > threshold` is certain to be the reference's answer too.
    ///
    /// ```
    /// use feasibility_svm::BoundedDecision;
    /// let d = BoundedDecision { value: 0.5, error_bound: 0.1 };
    /// assert!(d.decides(0.0) && !d.decides(0.45));
    /// ```
    pub fn decides(&self, threshold: f64) -> bool {
        (self.value - threshold).abs() > self.error_bound
    }
}

/// The fast f32 path: scaler, `gamma` and support vectors folded together, stored
/// struct-of-arrays in blocks of [`LANES`], with a rigorous bound on its distance
/// from the f64 reference so that a caller can tell when the sign is certain.
///
/// With `z' = sqrt(gamma log2 e) (x - mean) / scale` and `s'_i` scaled the same way,
/// `exp(-gamma |z - s_i|^2) = 2^(2 z'.s'_i - |s'_i|^2 - |z'|^2)`: per support vector
/// one dot product (`dim` multiply-adds) and one exponential.
///
/// Error bound: the exponent `t_i` is a sum of `dim + 2` f32 terms whose magnitudes
/// are bounded by `(|z'| + |s'_i|)^2`, so its absolute error is at most
/// `gamma_{dim+4} (|z'| + S)^2` plus the rounding of `z'` and `s'` (`S`: the largest
/// `|s'_i|` of a group of support vectors, which are sorted by norm so that a group's
/// `S` is tight). An absolute error `dt` in the exponent is a relative error
/// `2^dt - 1` of the kernel; with the polynomial's [`EXP2_REL_ERROR`] and the f32
/// rounding of the products and lane sums, each term's error is a known fraction of
/// `|coef_i| k_i`, and `sum |coef_i| k_i` is summed beside the decision value.
#[derive(Debug, Clone, PartialEq)]
pub struct FastRbf {
    dim: usize,
    blocks: usize,
    /// Per block `(dim + 1) * LANES` values: column k, lane l at `k * LANES + l`,
    /// then `-|s'|^2` of each lane.
    sv: Vec<f32>,
    /// `blocks * LANES` coefficients, 0 in the padding.
    coef: Vec<f32>,
    bias: f64,
    /// `sqrt(gamma log2 e) / scale_k`.
    in_scale: Vec<f32>,
    /// `mean_k`.
    in_mean: Vec<f32>,
    /// Groups of up to [`FLUSH_BLOCKS`] blocks whose coefficients share a sign:
    /// first block, end block, and the largest `|s'_i|` in it (rounded up).
    groups: Vec<(usize, usize, f64)>,
    /// `sum |coef_i|` (f32 coefficients).
    l1: f64,
    /// [`FastRbf::decision_refined`]'s copies in f64: `sv`, `coef`, `in_scale`,
    /// `in_mean`, and `sum |coef_i|` of the f64 coefficients.
    sv64: Vec<f64>,
    coef64: Vec<f64>,
    in_scale64: Vec<f64>,
    in_mean64: Vec<f64>,
    l1_64: f64,
    /// The largest `|s'_i|` (f64).
    max_norm64: f64,
}

impl FastRbf {
    /// The fast path of `svm` with inputs scaled by `scaler` (unscaled inputs are
    /// passed to [`FastRbf::decision`]).
    pub fn new(svm: &RbfSvm, scaler: &Scaler) -> Result<Self> {
        let dim = svm.dim();
        if scaler.dim() != dim || dim > crate::MAX_ENCODED_DIM {
            return Err(Error::DimensionMismatch {
                what: "scaler",
                expected: dim,
                got: scaler.dim(),
            });
        }
        let s = (svm.gamma() * std::f64::consts::LOG2_E).sqrt();
        let n = svm.n_sv();
        // Scaled f32 support vectors, sorted by norm (ties by index: deterministic).
        let rows: Vec<(Vec<f32>, f64, f32)> = svm
            .support_vectors()
            .chunks_exact(dim)
            .zip(svm.coef())
            .map(|(row, c)| {
                let scaled: Vec<f32> = row.iter().map(|v| (v * s) as f32).collect();
                let sq: f64 = scaled.iter().map(|v| f64::from(*v) * f64::from(*v)).sum();
                (scaled, sq, *c as f32)
            })
            .collect();
        let rows64: Vec<Vec<f64>> = svm
            .support_vectors()
            .chunks_exact(dim)
            .map(|row| row.iter().map(|v| v * s).collect())
            .collect();
        // Positive coefficients first, then negative ones, each sorted by norm
        // (ties by index: deterministic); the negative ones start a new group, so
        // that every group's terms share a sign and |lane sum| = sum of |terms|.
        let by_norm = |v: &mut Vec<usize>| {
            v.sort_by(|&a, &b| rows[a].1.total_cmp(&rows[b].1).then(a.cmp(&b)));
        };
        let (mut pos, mut neg): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| rows[i].2 >= 0.0);
        by_norm(&mut pos);
        by_norm(&mut neg);
        // Each sign's support vectors fill whole blocks; its blocks form groups of
        // up to FLUSH_BLOCKS.
        let (pos_blocks, neg_blocks) = (pos.len().div_ceil(LANES), neg.len().div_ceil(LANES));
        let neg_start = pos_blocks * LANES;
        let blocks = (pos_blocks + neg_blocks).max(1);
        let mut groups: Vec<(usize, usize, f64)> = Vec::new();
        for (first, count) in [(0, pos_blocks), (pos_blocks, neg_blocks)] {
            for g in (first..first + count).step_by(FLUSH_BLOCKS) {
                groups.push((g, (g + FLUSH_BLOCKS).min(first + count), 0.0));
            }
        }
        let stride = (dim + 1) * LANES;
        let mut sv = vec![0.0f32; blocks * stride];
        let mut coef = vec![0.0f32; blocks * LANES];
        let mut sv64 = vec![0.0f64; blocks * stride];
        let mut coef64 = vec![0.0f64; blocks * LANES];
        let placed = pos
            .iter()
            .enumerate()
            .chain(neg.iter().enumerate().map(|(k, i)| (neg_start + k, i)));
        for (i, &src) in placed {
            let (row, sq, c) = &rows[src];
            let (b, l) = (i / LANES, i % LANES);
            for (k, v) in row.iter().enumerate() {
                sv[b * stride + k * LANES + l] = *v;
            }
            sv[b * stride + dim * LANES + l] = -*sq as f32;
            coef[i] = *c;
            for (k, v) in rows64[src].iter().enumerate() {
                sv64[b * stride + k * LANES + l] = *v;
            }
            sv64[b * stride + dim * LANES + l] = -rows64[src].iter().map(|v| v * v).sum::<f64>();
            coef64[i] = svm.coef()[src];
            if let Some(g) = groups.iter_mut().find(|g| g.0 <= b && b < g.1) {
                g.2 = g.2.max(sq.sqrt() * (1.0 + 1e-12));
            }
        }
        let l1 = coef.iter().map(|c| f64::from(c.abs())).sum();
        let l1_64 = coef64.iter().map(|c| c.abs()).sum();
        Ok(Self {
            sv64,
            coef64,
            in_scale64: scaler.scale.iter().map(|sc| s / sc).collect(),
            in_mean64: scaler.mean.clone(),
            l1_64,
            max_norm64: rows64
                .iter()
                .map(|r| r.iter().map(|v| v * v).sum::<f64>().sqrt() * (1.0 + 1e-12))
                .fold(0.0, f64::max),
            dim,
            blocks,
            sv,
            coef,
            bias: svm.bias(),
            in_scale: scaler.scale.iter().map(|sc| (s / sc) as f32).collect(),
            in_mean: scaler.mean.iter().map(|m| *m as f32).collect(),
            groups,
            l1,
        })
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of blocks of [`LANES`] support vectors (the last one padded).
    pub fn blocks(&self) -> usize {
        self.blocks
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
    /// on its distance from the f64 reference path on the same input.
    ///
    /// Where the CPU has AVX-512 (checked once), an explicit AVX-512 kernel runs the
    /// inner loop with fused multiply-adds and `vscalefps`. Elsewhere the portable
    /// lane loops run, compiled for the widest vector instructions the CPU reports
    /// (AVX2 on x86-64, chosen once by [`pulp::Arch`]) or for the baseline target
    /// ([`FastRbf::decision_baseline`]). Fused operations round less than the
    /// portable loops' separate ones, so the error bound holds for each; their
    /// values differ in the last bits.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_bounded(&self, x: &[f64]) -> BoundedDecision {
        self.dispatch(x, false)
    }

    /// The fast (or, with `refined`, the refined) path on the CPU's best lanes: the
    /// AVX-512 kernel where the CPU has it, else the portable loops through pulp's
    /// run-time choice (each checked once).
    fn dispatch(&self, x: &[f64], refined: bool) -> BoundedDecision {
        #[cfg(target_arch = "x86_64")]
        if let Some(simd) = avx512::v4() {
            let kernel = avx512::Kernel(simd);
            let lanes = if refined {
                Lanes::RefinedAvx512(kernel)
            } else {
                Lanes::Avx512(kernel)
            };
            return pulp::Simd::vectorize(
                simd,
                Decide {
                    rbf: self,
                    x,
                    lanes,
                },
            );
        }
        static ARCH: std::sync::LazyLock<pulp::Arch> = std::sync::LazyLock::new(pulp::Arch::new);
        let lanes = if refined {
            Lanes::Refined
        } else {
            Lanes::Portable
        };
        ARCH.dispatch(Decide {
            rbf: self,
            x,
            lanes,
        })
    }

    /// [`FastRbf::decision_bounded`] on the baseline target only (no run-time
    /// choice of vector instructions): for comparing the two.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_baseline(&self, x: &[f64]) -> BoundedDecision {
        self.decision_lanes(x, Portable)
    }

    /// [`FastRbf::decision_refined`] by the portable lane loops on the baseline
    /// target only: for comparing the two.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_refined_baseline(&self, x: &[f64]) -> BoundedDecision {
        self.refined_lanes(x, Portable)
    }

    /// The decision value with exponents in f64 and the kernel by the f32 polynomial
    /// of the fast path, and a bound on its distance from the f64 reference: slower
    /// than [`FastRbf::decision_bounded`] (f64 lanes) but with a bound one or two
    /// orders of magnitude tighter, for the inputs whose sign the fast path cannot
    /// certify (dispatched like it).
    ///
    /// Where the CPU has AVX-512 the exponential is evaluated in f64 lanes by the
    /// same polynomial (no rounding of `t_i` to f32, which the bound still counts).
    ///
    /// Bound: the f64 exponent `t_i` is within `1e-13 (1 + (|z'| + |s'_i|)^2)` of the
    /// exact one (a few f64 roundings of terms of that size), rounding it to f32 adds
    /// `|t_i| 2^-24`, and [`exp2_lanes`] adds its [`EXP2_REL_ERROR`]; so each term is
    /// within a known fraction of `|coef_i| k_i` of the reference's term, and the f64
    /// sums and the reference's own rounding stay far below `1e-9 sum |coef_i| k_i`.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision_refined(&self, x: &[f64]) -> BoundedDecision {
        self.dispatch(x, true)
    }

    #[inline(always)]
    fn refined_lanes<K: GroupKernel>(&self, x: &[f64], kernel: K) -> BoundedDecision {
        let dim = self.dim;
        let mut z2 = [0.0f64; crate::MAX_ENCODED_DIM];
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
        let ln2 = std::f64::consts::LN_2;
        let (a, b) = (1.05 * ln2 * U32, 1.05 * ln2 * d0 + 1.03 * EXP2_REL_ERROR);
        let [total, abs_total, abs_t] = kernel.refined_sums(&self.sv64, &self.coef64, zz, z2);
        let err = a * abs_t + b * abs_total;
        // |t| <= 126 where the linearised bound is used: y <= ln 2 (126 2^-24 + d0)
        let ok = ln2 * (126.0 * U32 + d0) <= 0.01 && zz.is_finite();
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

    /// The body of [`FastRbf::decision_bounded`], inlined into whichever target it
    /// is compiled for.
    #[inline(always)]
    fn decision_lanes<K: GroupKernel>(&self, x: &[f64], kernel: K) -> BoundedDecision {
        let dim = self.dim;
        let mut z2 = [0.0f32; crate::MAX_ENCODED_DIM];
        let mut zz = 0.0f32;
        // |z'|^2 and the squared bound on the rounding of z' (f64, exact enough).
        let (mut zn2, mut dz2) = (0.0f64, 0.0f64);
        for (k, xk) in x[..dim].iter().enumerate() {
            let z = ((*xk as f32) - self.in_mean[k]) * self.in_scale[k];
            zz += z * z;
            z2[k] = 2.0 * z;
            let za = f64::from(z.abs());
            zn2 += za * za;
            // x, mean and scale rounded to f32, then a subtraction and a product.
            let dz = U32
                * (3.01 * za
                    + 1.01
                        * (xk.abs() + f64::from(self.in_mean[k].abs()))
                        * f64::from(self.in_scale[k].abs()));
            dz2 += dz * dz;
        }
        let z2 = &z2[..dim];
        let (zn, dz, zzf) = (zn2.sqrt(), dz2.sqrt(), f64::from(zz));
        let (g_sum, g_zz, g_acc) = (gamma_n(dim + 4), gamma_n(dim), gamma_n(FLUSH_BLOCKS + 1));
        // Per-lane f64 sums (vector adds; one tree reduction at the end): the
        // decision value, sum |coef| e, and its error-weighted version.
        let mut total = [0.0f64; LANES];
        let mut abs_total = [0.0f64; LANES];
        let mut err = [0.0f64; LANES];
        let stride = (dim + 1) * LANES;
        for &(first, end, s) in &self.groups {
            let group_sv = &self.sv[first * stride..end * stride];
            let group_coef = &self.coef[first * LANES..end * LANES];
            let acc = kernel.sums(group_sv, group_coef, zz, z2);
            // Absolute error of the exponents of this group (see the type's docs).
            let ds = dz + U32 * s;
            let dt = g_sum * (s * s + zzf + 2.0 * zn * s)
                + U32 * s * s
                + g_zz * zzf
                + (2.0 * (zn + s) + ds) * ds;
            // 2^dt (1 + eps) - 1 <= y (1 + y) (1 + eps) + eps for y = dt ln 2 <= 0.1.
            let y = dt * std::f64::consts::LN_2;
            let rel = if y <= 0.1 {
                y * (1.0 + y) * (1.0 + EXP2_REL_ERROR) + EXP2_REL_ERROR
            } else {
                f64::INFINITY
            };
            // Relative to the computed terms (k <= e / (1 - rel)), plus the products'
            // and the lane sums' rounding.
            let factor = rel / (1.0 - rel) + g_acc;
            // Every term of a group has the sign of its coefficients, so |lane sum|
            // is the lane's sum of |coef| e.
            for l in 0..LANES {
                let v = f64::from(acc[l]);
                total[l] += v;
                abs_total[l] += v.abs();
                err[l] += v.abs() * factor;
            }
        }
        let (total, err, abs_total) = (tree_sum(total), tree_sum(err), tree_sum(abs_total));
        // The f32 sum of |coef| e undercounts by at most g_acc (+ margin); clamped
        // exponents (t < -125) are off by at most 2^-124 |coef|; the reference's own
        // f64 rounding is far below 1e-9 of the sum.
        let error_bound = err * (1.0 + 2.0 * g_acc) + 1e-9 * abs_total + self.l1 * 2f64.powi(-123);
        let value = total + self.bias;
        BoundedDecision {
            value,
            error_bound: if value.is_finite() && error_bound.is_finite() && zzf.is_finite() {
                error_bound + 1e-15 * self.bias.abs()
            } else {
                f64::INFINITY
            },
        }
    }
}

/// [`FastRbf::decision_bounded`] (or, with `refined`, [`FastRbf::decision_refined`])
/// as a [`pulp::WithSimd`] operation: a plain struct with an always-inlined body, so
/// that the whole lane loop is compiled inside pulp's target-feature functions (a
/// closure would stay a call to baseline code).
struct Decide<'a> {
    rbf: &'a FastRbf,
    x: &'a [f64],
    lanes: Lanes,
}

/// Which lane loops a [`Decide`] runs.
#[derive(Clone, Copy)]
enum Lanes {
    /// The fast path's portable loops.
    Portable,
    /// The fast path's AVX-512 kernel (dispatched by its own token).
    #[cfg(target_arch = "x86_64")]
    Avx512(avx512::Kernel),
    /// [`FastRbf::decision_refined`]'s portable loops.
    Refined,
    /// [`FastRbf::decision_refined`] by the AVX-512 kernel.
    #[cfg(target_arch = "x86_64")]
    RefinedAvx512(avx512::Kernel),
}

impl pulp::WithSimd for Decide<'_> {
    type Output = BoundedDecision;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> BoundedDecision {
        match self.lanes {
            Lanes::Portable => self.rbf.decision_lanes(self.x, Portable),
            #[cfg(target_arch = "x86_64")]
            Lanes::Avx512(kernel) => self.rbf.decision_lanes(self.x, kernel),
            Lanes::Refined => self.rbf.refined_lanes(self.x, Portable),
            #[cfg(target_arch = "x86_64")]
            Lanes::RefinedAvx512(kernel) => self.rbf.refined_lanes(self.x, kernel),
        }
    }
}

/// The sum of the lanes by halving (vector adds, a fixed order).
#[inline(always)]
fn tree_sum(mut v: [f64; LANES]) -> f64 {
    let mut w = LANES / 2;
    while w > 0 {
        for l in 0..w {
            v[l] += v[l + w];
        }
        w /= 2;
    }
    v[0]
}

/// A slice of exactly `LANES` values as an array (the chunking guarantees the length).
#[inline(always)]
fn as_lanes(s: &[f32]) -> &[f32; LANES] {
    s.try_into().unwrap_or(&[0.0; LANES])
}

/// One group's lane sums `sum_blocks coef * 2^t`, `t = -|s'|^2 - |z'|^2 + 2 z'.s'`
/// (the portable lane loops; vectorised by the compiler for whichever target the
/// caller is compiled for).
#[inline(always)]
fn group_sums(group_sv: &[f32], group_coef: &[f32], zz: f32, z2: &[f32]) -> [f32; LANES] {
    let dim = z2.len();
    let stride = (dim + 1) * LANES;
    let mut acc = [0.0f32; LANES];
    for (block, coef) in group_sv
        .chunks_exact(stride)
        .zip(group_coef.chunks_exact(LANES))
    {
        let (cols, w) = block.split_at(dim * LANES);
        let mut t = *as_lanes(w);
        for l in 0..LANES {
            t[l] -= zz;
        }
        for (col, &zk) in cols.chunks_exact(LANES).zip(z2) {
            let col = as_lanes(col);
            for l in 0..LANES {
                t[l] += col[l] * zk;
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

/// The inner loops of the fast path and of the refined path.
trait GroupKernel: Copy {
    /// One group's lane sums (see [`group_sums`]).
    fn sums(self, group_sv: &[f32], group_coef: &[f32], zz: f32, z2: &[f32]) -> [f32; LANES];

    /// The refined path's sums over all blocks (see [`refined_sums`]).
    fn refined_sums(self, sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3];
}

/// The portable lane loops ([`group_sums`]).
#[derive(Clone, Copy)]
struct Portable;

impl GroupKernel for Portable {
    #[inline(always)]
    fn sums(self, group_sv: &[f32], group_coef: &[f32], zz: f32, z2: &[f32]) -> [f32; LANES] {
        group_sums(group_sv, group_coef, zz, z2)
    }

    #[inline(always)]
    fn refined_sums(self, sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3] {
        refined_sums(sv64, coef64, zz, z2)
    }
}

/// The refined path's sums `[sum v, sum |v|, sum |v| |t|]` over all support
/// vectors, `v = coef 2^t` with the f64 exponent `t = -|s'|^2 - |z'|^2 + 2 z'.s'`
/// rounded to f32 for [`exp2_lanes`] (the portable lane loops).
#[inline(always)]
fn refined_sums(sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3] {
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

/// The fast path's inner loop written with AVX-512 instructions (through pulp's
/// safe wrappers): fused multiply-adds for the exponent, the polynomial and the
/// sums, and `2^n` applied by `vscalefps`, so no clamp and no integer work. The
/// compiler does not fuse the portable loops' multiply-adds by itself. Fused
/// operations round less, so the error bound of [`FastRbf`] holds for both.
#[cfg(target_arch = "x86_64")]
mod avx512 {
    use super::{EXP2_C, GroupKernel, LANES, group_sums};
    use pulp::x86::V4;
    use std::arch::x86_64::{__m512, __m512d, _MM_FROUND_NO_EXC, _MM_FROUND_TO_NEAREST_INT};

    /// Vectors of 16 lanes in a block of [`LANES`].
    const HALVES: usize = LANES / 16;

    /// The CPU's AVX-512 token, if it has AVX-512 (checked once).
    pub(super) fn v4() -> Option<V4> {
        static V: std::sync::LazyLock<Option<V4>> = std::sync::LazyLock::new(V4::try_new);
        *V
    }

    /// `f::<D>(args)` for the input width `D = len` (1 to [`crate::MAX_ENCODED_DIM`]),
    /// `fallback` otherwise.
    macro_rules! by_dim {
        ($len:expr, $f:ident($($arg:expr),*), $fallback:expr) => {
            match $len {
                1 => $f::<1>($($arg),*),
                2 => $f::<2>($($arg),*),
                3 => $f::<3>($($arg),*),
                4 => $f::<4>($($arg),*),
                5 => $f::<5>($($arg),*),
                6 => $f::<6>($($arg),*),
                7 => $f::<7>($($arg),*),
                _ => $fallback,
            }
        };
    }
    const _: () = assert!(crate::MAX_ENCODED_DIM == 7);

    /// The AVX-512 kernel (only built from [`v4`]'s token).
    #[derive(Clone, Copy)]
    pub(super) struct Kernel(pub(super) V4);

    impl GroupKernel for Kernel {
        #[inline(always)]
        fn sums(self, group_sv: &[f32], group_coef: &[f32], zz: f32, z2: &[f32]) -> [f32; LANES] {
            by_dim!(
                z2.len(),
                sums(self.0, group_sv, group_coef, zz, z2),
                group_sums(group_sv, group_coef, zz, z2)
            )
        }

        #[inline(always)]
        fn refined_sums(self, sv64: &[f64], coef64: &[f64], zz: f64, z2: &[f64]) -> [f64; 3] {
            by_dim!(
                z2.len(),
                refined(self.0, sv64, coef64, zz, z2),
                super::refined_sums(sv64, coef64, zz, z2)
            )
        }
    }

    /// 16 floats from `s[at..]` as a vector (`s` long enough: the callers' offsets
    /// lie inside their blocks).
    #[inline(always)]
    fn load(s: &[f32], at: usize) -> __m512 {
        let a: [f32; 16] = s[at..at + 16].try_into().unwrap_or([0.0; 16]);
        pulp::cast(a)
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

    /// 8 doubles from `s[at..]` as a vector (see [`load`]).
    #[inline(always)]
    fn load64(s: &[f64], at: usize) -> __m512d {
        let a: [f64; 8] = s[at..at + 8].try_into().unwrap_or([0.0; 8]);
        pulp::cast(a)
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

    /// [`super::refined_sums`] for inputs of `D` columns, with the exponential in
    /// f64 ([`exp2_64`]: the exponent is not rounded to f32, so the refined
    /// path's bound, which counts that rounding, holds with room).
    #[inline(always)]
    fn refined<const D: usize>(
        simd: V4,
        sv64: &[f64],
        coef64: &[f64],
        zz: f64,
        z2: &[f64],
    ) -> [f64; 3] {
        const QUARTERS: usize = LANES / 8;
        let f = simd.avx512f;
        let stride = (D + 1) * LANES;
        let zzv = f._mm512_set1_pd(zz);
        let zb: [__m512d; D] = std::array::from_fn(|k| f._mm512_set1_pd(z2[k]));
        let zero = f._mm512_setzero_pd();
        let (mut total, mut abs_total, mut abs_t) = (zero, zero, zero);
        for (block, coef) in sv64.chunks_exact(stride).zip(coef64.chunks_exact(LANES)) {
            for q in 0..QUARTERS {
                let lane = 8 * q;
                let mut t = f._mm512_sub_pd(load64(block, D * LANES + lane), zzv);
                for (k, zk) in zb.iter().enumerate() {
                    t = f._mm512_fmadd_pd(load64(block, k * LANES + lane), *zk, t);
                }
                let v = f._mm512_mul_pd(load64(coef, lane), exp2_64(simd, t));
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

    /// [`super::group_sums`] for inputs of `D` columns.
    #[inline(always)]
    fn sums<const D: usize>(
        simd: V4,
        group_sv: &[f32],
        group_coef: &[f32],
        zz: f32,
        z2: &[f32],
    ) -> [f32; LANES] {
        let f = simd.avx512f;
        let stride = (D + 1) * LANES;
        let zzv = f._mm512_set1_ps(zz);
        let zb: [__m512; D] = std::array::from_fn(|k| f._mm512_set1_ps(z2[k]));
        let mut acc = [f._mm512_setzero_ps(); HALVES];
        for (block, coef) in group_sv
            .chunks_exact(stride)
            .zip(group_coef.chunks_exact(LANES))
        {
            for (h, acc) in acc.iter_mut().enumerate() {
                let lane = 16 * h;
                let mut t = f._mm512_sub_ps(load(block, D * LANES + lane), zzv);
                for (k, zk) in zb.iter().enumerate() {
                    t = f._mm512_fmadd_ps(load(block, k * LANES + lane), *zk, t);
                }
                *acc = f._mm512_fmadd_ps(load(coef, lane), exp2(simd, t), *acc);
            }
        }
        let halves: [[f32; 16]; HALVES] = acc.map(pulp::cast);
        std::array::from_fn(|l| halves[l / 16][l % 16])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp2_matches_std_to_f32_precision() {
        let mut worst = 0.0f64;
        for i in 0..2_000_000 / LANES {
            // -125 .. 0.
            let t: [f32; LANES] = std::array::from_fn(|l| -((i * LANES + l) as f32) * 6.25e-5);
            let got = exp2_lanes(&t);
            for l in 0..LANES {
                let want = 2f64.powf(f64::from(t[l]));
                worst = worst.max(((f64::from(got[l]) - want) / want).abs());
            }
        }
        assert!(worst < 3e-7, "worst relative error {worst}");
        let mut d2 = [2.0f32; LANES];
        d2[..7].copy_from_slice(&[0.0, 200.0, 1.0, 0.5, 3.0, 1e30, f32::INFINITY]);
        let e = exp2_neg_lanes(&d2);
        assert!((e[0] - 1.0).abs() < 2e-7);
        assert!((e[2] - 0.5).abs() < 1e-7);
        // Far away: clamped to 2^-125, never 0, never garbage.
        for v in [e[1], e[5], e[6]] {
            assert!(v > 0.0 && v < 1e-37, "{v}");
        }
    }

    /// The AVX-512 kernel's `2^t` (f32 and f64 lanes) is as accurate as the
    /// portable one, and far below 2^-126 gives tiny values, not garbage. (Skipped
    /// on CPUs without AVX-512.)
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx512_exp2_matches_std() {
        let Some(simd) = avx512::v4() else {
            eprintln!("no AVX-512 on this CPU: nothing to check");
            return;
        };
        let (mut worst32, mut worst64) = (0.0f64, 0.0f64);
        for i in 0..2_000_000 / 16 {
            let t: [f32; 16] = std::array::from_fn(|l| -((i * 16 + l) as f32) * 6.25e-5);
            let got: [f32; 16] = pulp::cast(avx512::exp2(simd, pulp::cast(t)));
            let t64: [f64; 8] = std::array::from_fn(|l| f64::from(t[2 * l]) - 1e-6);
            let got64: [f64; 8] = pulp::cast(avx512::exp2_64(simd, pulp::cast(t64)));
            for l in 0..16 {
                let want = 2f64.powf(f64::from(t[l]));
                worst32 = worst32.max(((f64::from(got[l]) - want) / want).abs());
            }
            for l in 0..8 {
                let want = 2f64.powf(t64[l]);
                worst64 = worst64.max(((got64[l] - want) / want).abs());
            }
        }
        assert!(worst32 < 3e-7, "f32: worst relative error {worst32}");
        assert!(worst64 < 1.5e-7, "f64: worst relative error {worst64}");
        let mut far = [-200.0f32; 16];
        far[1] = -1e30;
        far[2] = -126.5;
        let e: [f32; 16] = pulp::cast(avx512::exp2(simd, pulp::cast(far)));
        let e64: [f64; 8] = pulp::cast(avx512::exp2_64(simd, pulp::cast([-2000.0f64; 8])));
        for v in e.iter().copied().map(f64::from).chain(e64) {
            assert!((0.0..1e-37).contains(&v), "{v}");
        }
    }

    #[test]
    fn scaler_standardises() {
        let x = [1.0, 10.0, 3.0, 10.0, 5.0, 10.0];
        let s = Scaler::fit(&x, 2).unwrap();
        assert!((s.mean[0] - 3.0).abs() < 1e-12);
        assert!((s.scale[0] - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(s.scale[1], 1.0);
        let mut r = [5.0, 10.0];
        s.apply(&mut r);
        assert!((r[0] - 2.0 / (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!(r[1], 0.0);
        assert!(Scaler::new(vec![0.0], vec![0.0]).is_err());
        let w = s.weighted(&[0.25, 2.0]).unwrap();
        let mut r = [5.0, 12.0];
        w.apply(&mut r);
        assert!((r[0] - 0.25 * 2.0 / (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!((r[1] - 4.0).abs() < 1e-12);
        assert!(s.weighted(&[1.0]).is_err());
        assert!(s.weighted(&[1.0, 0.0]).is_err());
        assert!(s.weighted(&[1.0, f64::NAN]).is_err());
        assert!(Scaler::fit(&x, 4).is_err());
    }

    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn fast_path_matches_reference() {
        // 37 pseudo-random support vectors in 3-D (not a multiple of LANES).
        let mut state = 12345u64;
        let mut next = || lcg(&mut state);
        let sv: Vec<f64> = (0..37 * 3).map(|_| next()).collect();
        let coef: Vec<f64> = (0..37).map(|_| 5.0 * next()).collect();
        let svm = RbfSvm::new(3, 0.7, sv, coef, 0.25).unwrap();
        let scaler = Scaler::new(vec![0.1, -0.2, 0.3], vec![2.0, 0.5, 1.0]).unwrap();
        let fast = FastRbf::new(&svm, &scaler).unwrap();
        for _ in 0..1000 {
            let x = [next() * 3.0, next(), next() * 2.0];
            let mut z = x;
            scaler.apply(&mut z);
            let want = svm.decision(&z);
            let got = fast.decision(&x);
            assert!(
                (got - want).abs() < 1e-5 * (1.0 + want.abs()),
                "{got} vs {want}"
            );
            // The run-time-dispatched vector code and the baseline agree closely
            // (they differ only where a multiply-add is fused).
            let base = fast.decision_baseline(&x).value;
            assert!(
                (got - base).abs() < 1e-6 * (1.0 + want.abs()),
                "{got} vs {base}"
            );
        }
    }

    /// The error bound holds, on both compiled paths, for models whose terms
    /// cancel by six orders of magnitude (as trained reachability models do), for
    /// queries near and far from the support vectors, and it is not vacuous.
    #[test]
    fn error_bound_holds_and_is_tight_enough() {
        let mut state = 99u64;
        let dim = 7;
        for (n, gamma, c_scale) in [(300usize, 0.09, 2048.0), (1000, 0.5, 100.0), (70, 2.0, 1.0)] {
            let sv: Vec<f64> = (0..n * dim).map(|_| 2.0 * lcg(&mut state)).collect();
            let coef: Vec<f64> = (0..n)
                .map(|_| c_scale * if lcg(&mut state) > 0.0 { 1.0 } else { -1.0 })
                .collect();
            let svm = RbfSvm::new(dim, gamma, sv, coef, 3.0).unwrap();
            let mean: Vec<f64> = (0..dim).map(|_| 0.3 * lcg(&mut state)).collect();
            let scale: Vec<f64> = (0..dim).map(|_| 0.5 + lcg(&mut state).abs()).collect();
            let scaler = Scaler::new(mean, scale).unwrap();
            let fast = FastRbf::new(&svm, &scaler).unwrap();
            let (mut worst_ratio, mut decided, mut worst_rel) = (0.0f64, 0, 0.0f64);
            let (mut refined_decided, mut worst_rel_refined) = (0, 0.0f64);
            for q in 0..2000 {
                let spread = [0.5, 2.0, 6.0][q % 3];
                let x: Vec<f64> = (0..dim).map(|_| spread * lcg(&mut state)).collect();
                let mut z = x.clone();
                scaler.apply(&mut z);
                let want = svm.decision(&z);
                let refined = fast.decision_refined(&x);
                for got in [
                    fast.decision_bounded(&x),
                    fast.decision_baseline(&x),
                    refined,
                    fast.decision_refined_baseline(&x),
                ] {
                    let diff = (got.value - want).abs();
                    assert!(
                        diff <= got.error_bound,
                        "n {n}: {diff} > bound {}",
                        got.error_bound
                    );
                    worst_ratio = worst_ratio.max(diff / got.error_bound);
                    // A bound that says "certain" is never wrong about the sign.
                    if got.decides(0.0) {
                        assert_eq!(got.value > 0.0, want > 0.0);
                    }
                }
                // Not vacuous: far below the sum of the terms' magnitudes.
                let abs: f64 = svm
                    .support_vectors()
                    .chunks(dim)
                    .zip(svm.coef())
                    .map(|(s, c)| {
                        let d2: f64 = s.iter().zip(&z).map(|(a, b)| (a - b) * (a - b)).sum();
                        c.abs() * (-gamma * d2).exp()
                    })
                    .sum();
                let b = fast.decision_bounded(&x);
                // (Far from every support vector the bias's rounding dominates.)
                if spread < 6.0 && abs > 1e-6 {
                    worst_rel = worst_rel.max(b.error_bound / abs);
                    worst_rel_refined = worst_rel_refined.max(refined.error_bound / abs);
                }
                decided += usize::from(b.decides(0.0));
                refined_decided += usize::from(refined.decides(0.0));
                // the refined bound is the tighter one
                assert!(
                    refined.error_bound <= b.error_bound,
                    "n {n}: refined bound {} above the fast path's {}",
                    refined.error_bound,
                    b.error_bound
                );
            }
            eprintln!(
                "n {n}: refined bound / sum |terms| up to {worst_rel_refined:.2e}, {refined_decided} of 2000 decided"
            );
            assert!(
                worst_rel_refined < 1e-5,
                "n {n}: refined bound up to {worst_rel_refined} of the terms"
            );
            assert!(refined_decided >= decided);
            eprintln!(
                "n {n}: worst |error| / bound {worst_ratio:.3}, bound / sum |terms| up to {worst_rel:.2e}, {decided} of 2000 decided"
            );
            assert!(
                worst_rel < 1e-3,
                "n {n}: bound up to {worst_rel} of the terms"
            );
            assert!(decided > 1000, "n {n}: only {decided} decided");
        }
        // Inputs the fast path cannot vouch for: an infinite bound.
        let svm = RbfSvm::new(2, 1.0, vec![0.0, 0.0], vec![1.0], 0.0).unwrap();
        let fast = FastRbf::new(&svm, &Scaler::new(vec![0.0; 2], vec![1.0; 2]).unwrap()).unwrap();
        for x in [[f64::NAN, 0.0], [1e300, 0.0], [f64::INFINITY, 1.0]] {
            assert!(!fast.decision_bounded(&x).decides(0.0), "{x:?}");
            assert!(!fast.decision_refined(&x).decides(0.0), "{x:?}");
        }
    }

    /// Inputs far from zero but near the scaler's mean (their rounding does not
    /// shrink with the scaled input): both bounds still hold.
    #[test]
    fn bounds_hold_for_inputs_near_a_large_mean() {
        let mut state = 5u64;
        let dim = 3;
        let sv: Vec<f64> = (0..200 * dim).map(|_| 2.0 * lcg(&mut state)).collect();
        let coef: Vec<f64> = (0..200).map(|_| 50.0 * lcg(&mut state)).collect();
        let svm = RbfSvm::new(dim, 0.3, sv, coef, 0.5).unwrap();
        let mean = vec![1e6, -2e6, 5e5];
        let scaler = Scaler::new(mean.clone(), vec![1.0, 2.0, 0.5]).unwrap();
        let fast = FastRbf::new(&svm, &scaler).unwrap();
        for _ in 0..2000 {
            let x: Vec<f64> = mean.iter().map(|m| m + 2.0 * lcg(&mut state)).collect();
            let mut z = x.clone();
            scaler.apply(&mut z);
            let want = svm.decision(&z);
            for got in [
                fast.decision_bounded(&x),
                fast.decision_baseline(&x),
                fast.decision_refined(&x),
                fast.decision_refined_baseline(&x),
            ] {
                assert!(
                    (got.value - want).abs() <= got.error_bound,
                    "{} vs {want}, bound {}",
                    got.value,
                    got.error_bound
                );
            }
        }
    }

    #[test]
    fn invalid_models_are_errors() {
        assert!(RbfSvm::new(2, 0.0, vec![0.0; 2], vec![1.0], 0.0).is_err());
        assert!(RbfSvm::new(2, 1.0, vec![0.0; 3], vec![1.0], 0.0).is_err());
        assert!(RbfSvm::new(2, 1.0, vec![0.0, f64::NAN], vec![1.0], 0.0).is_err());
    }
}
