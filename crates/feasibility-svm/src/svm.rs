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
pub const LANES: usize = 8;

/// Taylor coefficients of `2^f = e^(f ln 2)` to degree 6 (`ln2^k / k!`).
const EXP2_C: [f32; 7] = [
    1.0,
    std::f32::consts::LN_2,
    0.240_226_5,
    0.055_504_11,
    0.009_618_129,
    0.001_333_355_8,
    0.000_154_035_3,
];

/// A slice of exactly `LANES` values as an array (the chunking guarantees it).
#[inline(always)]
fn as_lanes(s: &[f32]) -> &[f32; LANES] {
    s.try_into().unwrap_or(&[0.0; LANES])
}

#[inline(always)]
fn accumulate_sq_diff(d2: &mut [f32; LANES], col: &[f32; LANES], zk: f32) {
    for l in 0..LANES {
        let d = col[l] - zk;
        d2[l] += d * d;
    }
}

/// `2^(-d2)` for `d2 >= 0`, branch-free: round to an integer `n` by the magic-number
/// trick, a degree-6 polynomial for the fraction, `n` added to the exponent bits
/// (relative error below 3e-7 for `d2 <= 125`, 0 beyond). Lane by lane, each step as its own loop over the
/// lanes so that every step is one vector instruction.
#[inline(always)]
pub fn exp2_neg_lanes(d2: &[f32; LANES]) -> [f32; LANES] {
    const MAGIC: f32 = 12_582_912.0;
    let mut t = [0.0f32; LANES];
    let mut k = [0.0f32; LANES];
    let mut f = [0.0f32; LANES];
    for l in 0..LANES {
        let x = -d2[l];
        t[l] = if x < -125.0 { -125.0 } else { x };
    }
    for l in 0..LANES {
        k[l] = t[l] + MAGIC;
    }
    for l in 0..LANES {
        f[l] = t[l] - (k[l] - MAGIC);
    }
    let mut p = [EXP2_C[6]; LANES];
    for c in EXP2_C[..6].iter().rev() {
        for l in 0..LANES {
            p[l] = p[l] * f[l] + c;
        }
    }
    let mut out = [0.0f32; LANES];
    for l in 0..LANES {
        let shift = (k[l].to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
        let bits = (p[l].to_bits() as i32).wrapping_add(shift << 23);
        let v = f32::from_bits(bits as u32);
        out[l] = if t[l] > -125.0 { v } else { 0.0 };
    }
    out
}

#[inline(always)]
fn accumulate_kernels(acc: &mut [f64; LANES], coef: &[f32; LANES], d2: &[f32; LANES]) {
    let e = exp2_neg_lanes(d2);
    for l in 0..LANES {
        acc[l] += f64::from(coef[l] * e[l]);
    }
}

/// The fast f32 path: scaler, `gamma` and support vectors folded together, stored
/// struct-of-arrays in blocks of [`LANES`].
#[derive(Debug, Clone, PartialEq)]
pub struct FastRbf {
    dim: usize,
    blocks: usize,
    /// `dim * blocks * LANES` values: block b, column k, lane l at
    /// `(b * dim + k) * LANES + l`.
    sv: Vec<f32>,
    /// `blocks * LANES` coefficients, 0 in the padding.
    coef: Vec<f32>,
    bias: f64,
    /// `sqrt(gamma log2 e) / scale_k`.
    in_scale: Vec<f32>,
    /// `mean_k`.
    in_mean: Vec<f32>,
}

impl FastRbf {
    /// The fast path of `svm` with inputs scaled by `scaler` (unscaled inputs are
    /// passed to [`FastRbf::decision`]).
    pub fn new(svm: &RbfSvm, scaler: &Scaler) -> Result<Self> {
        let dim = svm.dim();
        if scaler.dim() != dim {
            return Err(Error::DimensionMismatch {
                what: "scaler",
                expected: dim,
                got: scaler.dim(),
            });
        }
        let s = (svm.gamma() * std::f64::consts::LOG2_E).sqrt();
        let n = svm.n_sv();
        let blocks = n.div_ceil(LANES).max(1);
        let mut sv = vec![0.0f32; dim * blocks * LANES];
        let mut coef = vec![0.0f32; blocks * LANES];
        for (i, (row, c)) in svm
            .support_vectors()
            .chunks_exact(dim)
            .zip(svm.coef())
            .enumerate()
        {
            let (b, l) = (i / LANES, i % LANES);
            for (k, v) in row.iter().enumerate() {
                sv[(b * dim + k) * LANES + l] = (v * s) as f32;
            }
            coef[i] = *c as f32;
        }
        Ok(Self {
            dim,
            blocks,
            sv,
            coef,
            bias: svm.bias(),
            in_scale: scaler.scale.iter().map(|sc| (s / sc) as f32).collect(),
            in_mean: scaler.mean.iter().map(|m| *m as f32).collect(),
        })
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Decision value of an *unscaled* encoded input `x` (length `dim`). Kernel
    /// terms in f32, the sum over support vectors in f64 lanes.
    ///
    /// # Panics
    /// When `x` is shorter than `dim`.
    pub fn decision(&self, x: &[f64]) -> f64 {
        let mut z = [0.0f32; crate::MAX_ENCODED_DIM];
        let dim = self.dim;
        for k in 0..dim {
            z[k] = ((x[k] as f32) - self.in_mean[k]) * self.in_scale[k];
        }
        let mut acc = [0.0f64; LANES];
        for (block, coef) in self
            .sv
            .chunks_exact(dim * LANES)
            .zip(self.coef.chunks_exact(LANES))
        {
            let mut d2 = [0.0f32; LANES];
            for (col, &zk) in block.chunks_exact(LANES).zip(&z[..dim]) {
                accumulate_sq_diff(&mut d2, as_lanes(col), zk);
            }
            accumulate_kernels(&mut acc, as_lanes(coef), &d2);
        }
        debug_assert_eq!(self.coef.len(), self.blocks * LANES);
        acc.iter().sum::<f64>() + self.bias
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp2_matches_std_to_f32_precision() {
        let mut worst = 0.0f64;
        for i in 0..25_000 {
            let d2: [f32; LANES] = std::array::from_fn(|l| (i * LANES + l) as f32 * 6e-4);
            let got = exp2_neg_lanes(&d2);
            for l in 0..LANES {
                let want = 2f64.powf(-f64::from(d2[l]));
                worst = worst.max(((f64::from(got[l]) - want) / want).abs());
            }
        }
        assert!(worst < 3e-7, "worst relative error {worst}");
        let e = exp2_neg_lanes(&[0.0, 200.0, 1.0, 0.5, 3.0, 1e30, f32::INFINITY, 2.0]);
        assert_eq!(e[0], 1.0);
        assert_eq!(e[1], 0.0);
        assert_eq!(e[2], 0.5);
        assert_eq!(e[5], 0.0);
        assert_eq!(e[6], 0.0);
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
        assert!(Scaler::fit(&x, 4).is_err());
    }

    #[test]
    fn fast_path_matches_reference() {
        // 37 pseudo-random support vectors in 3-D (not a multiple of LANES).
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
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
        }
    }

    #[test]
    fn invalid_models_are_errors() {
        assert!(RbfSvm::new(2, 0.0, vec![0.0; 2], vec![1.0], 0.0).is_err());
        assert!(RbfSvm::new(2, 1.0, vec![0.0; 3], vec![1.0], 0.0).is_err());
        assert!(RbfSvm::new(2, 1.0, vec![0.0, f64::NAN], vec![1.0], 0.0).is_err());
    }
}
