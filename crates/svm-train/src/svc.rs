//! C-SVC training ([`train`]) and the trained model ([`SvcModel`]).

use crate::error::{Error, Result};
use crate::params::SvcValidParams;
use crate::smo::{SvcQ, solve};
use feasibility_svm::RbfSvm;

/// A trained binary C-SVC with an RBF kernel (labels: `true` = positive = feasible).
#[derive(Debug, Clone, PartialEq)]
pub struct SvcModel {
    dim: usize,
    gamma: f64,
    support_vectors: Vec<f64>,
    sv_indices: Vec<usize>,
    coef: Vec<f64>,
    rho: f64,
    alpha: Vec<f64>,
    obj: f64,
    iterations: u64,
    hit_max_iter: bool,
}

impl SvcModel {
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
    /// Support vectors (row-major).
    pub fn support_vectors(&self) -> &[f64] {
        &self.support_vectors
    }
    /// Indices of the support vectors in the training set.
    pub fn sv_indices(&self) -> &[usize] {
        &self.sv_indices
    }
    /// `alpha_i y_i` of the support vectors.
    pub fn coef(&self) -> &[f64] {
        &self.coef
    }
    /// libsvm's `rho`: decision = `sum coef_i K(s_i, x) - rho`.
    pub fn rho(&self) -> f64 {
        self.rho
    }
    /// Every dual variable, in training-set order.
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }
    /// Dual objective `1/2 a^T Q a - e^T a` reached.
    pub fn objective(&self) -> f64 {
        self.obj
    }
    /// SMO iterations.
    pub fn iterations(&self) -> u64 {
        self.iterations
    }
    /// Whether the iteration cap ended training before the tolerance was met.
    pub fn hit_max_iter(&self) -> bool {
        self.hit_max_iter
    }

    /// Decision value of `x` (same scaling as the training data), f64.
    pub fn decision(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (sv, c) in self.support_vectors.chunks_exact(self.dim).zip(&self.coef) {
            let d2: f64 = sv.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum();
            s += c * (-self.gamma * d2).exp();
        }
        s - self.rho
    }

    /// Predicted label of `x`.
    pub fn predict(&self, x: &[f64]) -> bool {
        self.decision(x) > 0.0
    }

    /// The model as feasibility-svm's reference SVM (bias `-rho`).
    pub fn to_rbf_svm(&self) -> Result<RbfSvm> {
        Ok(RbfSvm::new(
            self.dim,
            self.gamma,
            self.support_vectors.clone(),
            self.coef.clone(),
            -self.rho,
        )?)
    }
}

/// Checks a training set: sizes, finiteness, both classes present.
pub(crate) fn check_data(x: &[f64], dim: usize, labels: &[bool]) -> Result<()> {
    if dim == 0 || x.len() != labels.len() * dim {
        return Err(Error::DimensionMismatch {
            what: "features (samples x dim)",
            expected: labels.len() * dim.max(1),
            got: x.len(),
        });
    }
    if let Some(p) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            sample: p / dim,
            column: p % dim,
        });
    }
    let positives = labels.iter().filter(|&&b| b).count();
    let negatives = labels.len() - positives;
    if positives == 0 || negatives == 0 {
        return Err(Error::OneClass {
            positives,
            negatives,
        });
    }
    Ok(())
}

/// Trains a C-SVC on row-major `x` (`dim` columns, already scaled) with labels
/// (`true` = positive).
///
/// ```
/// use svm_train::{SvcParams, train};
/// // XOR-like points: not linearly separable, separable with an RBF kernel.
/// let x = [0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 0.0];
/// let y = [true, true, false, false];
/// let params = SvcParams::new(100.0, 2.0).check()?;
/// let m = train(&x, 2, &y, &params)?;
/// for (row, label) in x.chunks(2).zip(y) {
///     assert_eq!(m.predict(row), label);
/// }
/// # Ok::<(), svm_train::Error>(())
/// ```
pub fn train(x: &[f64], dim: usize, labels: &[bool], params: &SvcValidParams) -> Result<SvcModel> {
    check_data(x, dim, labels)?;
    let l = labels.len();
    let y: Vec<f64> = labels.iter().map(|&b| if b { 1.0 } else { -1.0 }).collect();
    let cache_bytes = (params.cache_mb() * 1024.0 * 1024.0) as usize;
    let q = SvcQ::new(x, dim, &y, params.gamma(), cache_bytes);
    let [wn, wp] = params.class_weights();
    let out = solve(
        q,
        &y,
        params.c() * wp,
        params.c() * wn,
        params.eps(),
        params.shrinking(),
        params.max_iter(l),
    );
    let mut support_vectors = Vec::new();
    let mut sv_indices = Vec::new();
    let mut coef = Vec::new();
    for (i, &a) in out.alpha.iter().enumerate() {
        if a > 0.0 {
            sv_indices.push(i);
            coef.push(a * y[i]);
            support_vectors.extend_from_slice(&x[i * dim..(i + 1) * dim]);
        }
    }
    Ok(SvcModel {
        dim,
        gamma: params.gamma(),
        support_vectors,
        sv_indices,
        coef,
        rho: out.rho,
        alpha: out.alpha,
        obj: out.obj,
        iterations: out.iterations,
        hit_max_iter: out.hit_max_iter,
    })
}
