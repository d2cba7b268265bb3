//! RBF-kernel SVM inference: an f64 reference path and a fast f32 path.
//!
//! Both evaluate the decision value
//! `f(z) = sum_i coef_i exp(-gamma |z - s_i|^2) + bias` of a scaled input `z`
//! (see [`Scaler`]); `coef_i = alpha_i y_i` with `y = +1` for "feasible".
//!
//! The fast path ([`FastRbf`]) folds the scaler and `gamma * log2(e)` into the
//! support vectors, so that one kernel is `2^(-|z' - s'_i|^2)`, and groups them in
//! spatial clusters: relative to its cluster's centre `c`, with `u = z' - c` and
//! `d_i = s'_i - c`, a kernel is `2^(-|u|^2) 2^(2 u.d_i) 2^(-|d_i|^2)`; the first
//! factor is one per cluster and query, the last is folded into the coefficient, so
//! that one kernel costs a `dim`-long dot product and one polynomial `2^t`.
//! Support vectors are stored column by column (struct of arrays) in blocks of
//! [`LANES`]; the inner loops exist three times, for the instruction sets that
//! force it (module `portable`: lane loops the compiler vectorises; `avx2` and
//! `avx512`: pulp's safe wrappers of the intrinsics), and share the layout, the
//! bound and one dispatch ([`Backend`]).
//!
//! Module map: `exp2` (the polynomial `2^t` and rounding constants), `cluster`
//! (the build-time bisection into clusters), `fast` ([`FastRbf`]: layout, error
//! bounds, dispatch), `portable`, `avx2`, `avx512` (the inner loops).

// Lane loops are written index by index on purpose: fixed-length loops over arrays
// that the compiler turns into vector instructions.
#![allow(clippy::needless_range_loop)]

use crate::error::{Error, Result, check_finite};
use serde::{Deserialize, Serialize};

/// `f::<D>(args)` for the input width `D = len` (1 to [`crate::MAX_ENCODED_DIM`]),
/// `fallback` otherwise: the explicit kernels' loops with the width known.
#[cfg(target_arch = "x86_64")]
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

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod cluster;
mod exp2;
mod fast;
mod portable;
#[cfg(test)]
mod tests;

pub use exp2::{EXP2_REL_ERROR, exp2_lanes, exp2_neg_lanes};
pub use fast::{Backend, FastRbf};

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
