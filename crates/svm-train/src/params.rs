//! Hyper-parameters of C-SVC, validated once (linfa style): [`SvcParams`] is the
//! builder, [`SvcValidParams`] the checked value that training takes.

use crate::error::{Error, Result};

/// Builder of C-SVC hyper-parameters (RBF kernel).
///
/// ```
/// use svm_train::SvcParams;
/// let p = SvcParams::new(10.0, 0.5).eps(1e-3).cache_mb(64.0).check().unwrap();
/// assert_eq!(p.c(), 10.0);
/// assert!(SvcParams::new(-1.0, 0.5).check().is_err());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SvcParams {
    c: f64,
    gamma: f64,
    eps: f64,
    class_weights: [f64; 2],
    cache_mb: f64,
    shrinking: bool,
    max_iter: Option<u64>,
}

/// Checked C-SVC hyper-parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SvcValidParams(SvcParams);

impl SvcParams {
    /// Regularisation `c > 0` and RBF width `gamma > 0`; libsvm's defaults for the
    /// rest (stopping tolerance 1e-3, shrinking on, unit class weights), 100 MB of
    /// kernel cache.
    pub fn new(c: f64, gamma: f64) -> Self {
        Self {
            c,
            gamma,
            eps: 1e-3,
            class_weights: [1.0, 1.0],
            cache_mb: 100.0,
            shrinking: true,
            max_iter: None,
        }
    }
    /// Stopping tolerance on the maximal KKT violation (libsvm `-e`).
    #[must_use]
    pub fn eps(mut self, eps: f64) -> Self {
        self.eps = eps;
        self
    }
    /// Weights `[negative, positive]` multiplying C per class (libsvm `-wi`).
    #[must_use]
    pub fn class_weights(mut self, w: [f64; 2]) -> Self {
        self.class_weights = w;
        self
    }
    /// Kernel-row cache budget in MB (libsvm `-m`); at least two rows are kept.
    #[must_use]
    pub fn cache_mb(mut self, mb: f64) -> Self {
        self.cache_mb = mb;
        self
    }
    /// Whether to shrink the active set (libsvm `-h`).
    #[must_use]
    pub fn shrinking(mut self, on: bool) -> Self {
        self.shrinking = on;
        self
    }
    /// Iteration cap (default: libsvm's `max(10^7, 100 l)`).
    #[must_use]
    pub fn max_iter(mut self, n: u64) -> Self {
        self.max_iter = Some(n);
        self
    }
    /// Validates the parameters.
    pub fn check(self) -> Result<SvcValidParams> {
        let pos = |name, value: f64, why| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidParam { name, value, why })
            }
        };
        pos("c", self.c, "must be finite and > 0")?;
        pos("gamma", self.gamma, "must be finite and > 0")?;
        pos("eps", self.eps, "must be finite and > 0")?;
        pos(
            "class_weights[0]",
            self.class_weights[0],
            "must be finite and > 0",
        )?;
        pos(
            "class_weights[1]",
            self.class_weights[1],
            "must be finite and > 0",
        )?;
        pos("cache_mb", self.cache_mb, "must be finite and > 0")?;
        if self.max_iter == Some(0) {
            return Err(Error::InvalidParam {
                name: "max_iter",
                value: 0.0,
                why: "must be >= 1",
            });
        }
        Ok(SvcValidParams(self))
    }
}

impl SvcValidParams {
    /// Regularisation constant.
    pub fn c(&self) -> f64 {
        self.0.c
    }
    /// RBF width.
    pub fn gamma(&self) -> f64 {
        self.0.gamma
    }
    /// Stopping tolerance.
    pub fn eps(&self) -> f64 {
        self.0.eps
    }
    /// Class weights `[negative, positive]`.
    pub fn class_weights(&self) -> [f64; 2] {
        self.0.class_weights
    }
    /// Cache budget (MB).
    pub fn cache_mb(&self) -> f64 {
        self.0.cache_mb
    }
    /// Shrinking on or off.
    pub fn shrinking(&self) -> bool {
        self.0.shrinking
    }
    /// Iteration cap for `l` samples.
    pub fn max_iter(&self, l: usize) -> u64 {
        self.0
            .max_iter
            .unwrap_or_else(|| 10_000_000u64.max(100 * l as u64))
    }
    /// The same parameters with another C and gamma (both checked).
    pub fn with_c_gamma(&self, c: f64, gamma: f64) -> Result<SvcValidParams> {
        SvcParams {
            c,
            gamma,
            ..self.0.clone()
        }
        .check()
    }
    /// Back to a builder.
    pub fn into_params(self) -> SvcParams {
        self.0
    }
}
