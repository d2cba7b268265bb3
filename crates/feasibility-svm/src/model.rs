//! The versioned model file and the [`ReachPredictor`].

use crate::error::{Error, Result, check_finite};
use crate::features::{Encoding, FEATURE_VERSION, FeatureMap, FeatureMapSpec, MAX_ENCODED_DIM};
use crate::svm::{Backend, FastRbf, RbfSvm, Scaler};
use serde::{Deserialize, Serialize};
use tamp_core::{FeasibilityPredictor, Pose, Prediction};

/// The `format` string of a model file.
pub const MODEL_FORMAT: &str = "clear-and-wipe/reach-svm";
/// The model file version this build writes and reads.
pub const MODEL_FORMAT_VERSION: u32 = 1;

/// Kernel parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Kernel {
    /// `exp(-gamma |a - b|^2)` on scaled inputs.
    Rbf {
        /// Kernel width.
        gamma: f64,
    },
}

/// Accuracies of a model on one labelled set.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Accuracies {
    /// Fraction of feasible samples predicted feasible.
    pub feasible_acc: f64,
    /// Fraction of infeasible samples predicted infeasible.
    pub infeasible_acc: f64,
    /// Fraction of all samples predicted right.
    pub all_acc: f64,
    /// Number of samples.
    pub n: usize,
}

/// Cross-validated accuracy of one encoding (the record of the encoding choice).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EncodingScore {
    /// Encoding name.
    pub encoding: Encoding,
    /// Best cross-validated accuracy reached with it.
    pub cv_accuracy: f64,
    /// The C of that best point.
    pub c: f64,
    /// The gamma of that best point.
    pub gamma: f64,
    /// Weight of the encoding's azimuth columns ([`Encoding::azimuth_columns`]) in
    /// the scaler; 1 (no weighting) in files written before weights were tried.
    #[serde(default = "one")]
    pub azimuth_weight: f64,
}

fn one() -> f64 {
    1.0
}

/// How the model was trained and what it reached.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrainingInfo {
    /// Hash of the training set (`fnv1a64:` + hex).
    pub set_hash: String,
    /// Training samples.
    pub n_train: usize,
    /// Regularisation constant.
    pub c: f64,
    /// Class weights `[infeasible, feasible]` multiplying C.
    pub class_weights: [f64; 2],
    /// Cross-validated accuracy at the chosen parameters.
    pub cv_accuracy: Option<f64>,
    /// Accuracy on the training set.
    pub train: Option<Accuracies>,
    /// Accuracy on the held-out test set.
    pub test: Option<Accuracies>,
    /// Cross-validated accuracy of every encoding tried.
    #[serde(default)]
    pub encoding_scores: Vec<EncodingScore>,
    /// Training wall time (s) of the final model.
    pub train_s: Option<f64>,
    /// Free-form notes (labeller, sampler, seeds).
    #[serde(default)]
    pub notes: String,
}

/// The model file (JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelFile {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// Always [`MODEL_FORMAT_VERSION`].
    pub format_version: u32,
    /// Robot name.
    pub robot: String,
    /// [`FEATURE_VERSION`] at training time.
    pub feature_version: u32,
    /// Input encoding.
    pub encoding: Encoding,
    /// The feature map (tool pose -> raw features).
    pub feature_map: FeatureMapSpec,
    /// Input standardisation (of the encoded columns).
    pub scaler: Scaler,
    /// Kernel.
    pub kernel: Kernel,
    /// Support vectors (scaled inputs), one row each.
    pub support_vectors: Vec<Vec<f64>>,
    /// `alpha_i y_i`, `y = +1` for feasible.
    pub coefficients: Vec<f64>,
    /// Bias (`-rho`).
    pub bias: f64,
    /// Default decision threshold: feasible when the decision value exceeds it. A
    /// positive threshold trades false "feasible" answers for false "infeasible" ones.
    pub threshold: f64,
    /// Training record.
    pub training: TrainingInfo,
}

impl ModelFile {
    /// Parses and validates a model file.
    pub fn from_json(s: &str) -> Result<Self> {
        let m: ModelFile = serde_json::from_str(s)?;
        m.validate()?;
        Ok(m)
    }

    /// Serialises the model file (pretty JSON).
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string_pretty(self)?)
    }

    /// Checks format, versions and sizes.
    pub fn validate(&self) -> Result<()> {
        if self.format != MODEL_FORMAT {
            return Err(Error::Unsupported {
                what: "format",
                found: self.format.clone(),
                supported: MODEL_FORMAT.into(),
            });
        }
        if self.format_version != MODEL_FORMAT_VERSION {
            return Err(Error::Unsupported {
                what: "format_version",
                found: self.format_version.to_string(),
                supported: MODEL_FORMAT_VERSION.to_string(),
            });
        }
        if self.feature_version != FEATURE_VERSION {
            return Err(Error::Unsupported {
                what: "feature_version",
                found: self.feature_version.to_string(),
                supported: FEATURE_VERSION.to_string(),
            });
        }
        check_finite("threshold", self.threshold, false)?;
        let dim = self.encoding.dim();
        if self.scaler.dim() != dim {
            return Err(Error::DimensionMismatch {
                what: "scaler",
                expected: dim,
                got: self.scaler.dim(),
            });
        }
        Scaler::new(self.scaler.mean.clone(), self.scaler.scale.clone())?;
        if let Some(row) = self.support_vectors.iter().find(|r| r.len() != dim) {
            return Err(Error::DimensionMismatch {
                what: "support vector",
                expected: dim,
                got: row.len(),
            });
        }
        self.svm()?;
        FeatureMap::from_spec(self.feature_map.clone())?;
        Ok(())
    }

    /// The reference SVM of this file.
    pub fn svm(&self) -> Result<RbfSvm> {
        let Kernel::Rbf { gamma } = self.kernel;
        RbfSvm::new(
            self.encoding.dim(),
            gamma,
            self.support_vectors.concat(),
            self.coefficients.clone(),
            self.bias,
        )
    }
}

/// The reachability predictor: feature map, encoding and the fast SVM path, with a
/// threshold on the decision value. Implements [`FeasibilityPredictor`].
///
/// The f64 reference path stays available ([`ReachPredictor::decision_reference`]).
#[derive(Debug, Clone)]
pub struct ReachPredictor {
    map: FeatureMap,
    encoding: Encoding,
    scaler: Scaler,
    svm: RbfSvm,
    fast: FastRbf,
    threshold: f64,
    file: ModelFile,
}

impl ReachPredictor {
    /// A predictor from a validated model file.
    pub fn from_model(file: ModelFile) -> Result<Self> {
        file.validate()?;
        let map = FeatureMap::from_spec(file.feature_map.clone())?;
        let svm = file.svm()?;
        let fast = FastRbf::new(&svm, &file.scaler)?;
        Ok(Self {
            map,
            encoding: file.encoding,
            scaler: file.scaler.clone(),
            svm,
            fast,
            threshold: file.threshold,
            file,
        })
    }

    /// A predictor from model-file JSON.
    pub fn from_json(s: &str) -> Result<Self> {
        Self::from_model(ModelFile::from_json(s)?)
    }

    /// The same predictor with another decision threshold (feasible when the decision
    /// value exceeds it; raise it to make false "feasible" answers rarer).
    pub fn with_threshold(mut self, threshold: f64) -> Result<Self> {
        check_finite("threshold", threshold, false)?;
        self.threshold = threshold;
        Ok(self)
    }

    /// The decision threshold.
    pub fn threshold(&self) -> f64 {
        self.threshold
    }
    /// The feature map.
    pub fn feature_map(&self) -> &FeatureMap {
        &self.map
    }
    /// The encoding.
    pub fn encoding(&self) -> Encoding {
        self.encoding
    }
    /// The model file it was built from.
    pub fn model(&self) -> &ModelFile {
        &self.file
    }
    /// Number of support vectors.
    pub fn n_sv(&self) -> usize {
        self.svm.n_sv()
    }

    /// Encoded (unscaled) input of a tool pose.
    pub fn encode_pose(&self, tool_pose: &Pose) -> [f64; MAX_ENCODED_DIM] {
        let mut x = [0.0; MAX_ENCODED_DIM];
        self.map.encode(tool_pose, self.encoding, &mut x);
        x
    }

    /// Fast-path decision value of an encoded (unscaled) input.
    pub fn decision_encoded(&self, x: &[f64]) -> f64 {
        self.fast.decision(x)
    }

    /// Reference (f64) decision value of an encoded (unscaled) input.
    pub fn decision_reference_encoded(&self, x: &[f64]) -> f64 {
        let mut z = [0.0; MAX_ENCODED_DIM];
        let d = self.encoding.dim();
        z[..d].copy_from_slice(&x[..d]);
        self.scaler.apply(&mut z[..d]);
        self.svm.decision(&z[..d])
    }

    /// Fast-path decision value of a tool pose.
    pub fn decision(&self, tool_pose: &Pose) -> f64 {
        self.fast.decision(&self.encode_pose(tool_pose))
    }

    /// Reference (f64) decision value of a tool pose.
    pub fn decision_reference(&self, tool_pose: &Pose) -> f64 {
        self.decision_reference_encoded(&self.encode_pose(tool_pose))
    }
}

impl FeasibilityPredictor for ReachPredictor {
    fn predict(&self, tool_pose: &Pose) -> Prediction {
        self.predict_certified(tool_pose).0
    }
}

/// Which path gave an answer of [`ReachPredictor::predict_certified`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AnswerPath {
    /// The fast f32 path, whose error bound could not change the sign.
    Fast,
    /// The fast path with f64 exponents ([`crate::FastRbf::decision_refined`]),
    /// whose tighter bound could not change the sign where the fast path's could.
    Refined,
    /// The f64 reference path (both bounds straddled the threshold).
    Reference,
}

impl ReachPredictor {
    /// The answer and margin for an encoded (unscaled) input, with the same label
    /// as the f64 reference path on every input: the fast path answers when its
    /// error bound ([`crate::FastRbf::decision_bounded`]) cannot change the side
    /// of the threshold, else the refined path when its bound
    /// ([`crate::FastRbf::decision_refined`]) cannot, the reference path otherwise.
    pub fn predict_encoded(&self, x: &[f64]) -> (Prediction, AnswerPath) {
        self.certify(x, |x, refined| {
            Some(if refined {
                self.fast.decision_refined(x)
            } else {
                self.fast.decision_bounded(x)
            })
        })
    }

    /// [`ReachPredictor::predict_encoded`] with the fast and the refined paths on
    /// the given inner loops (for comparing them); `None` where the CPU lacks them.
    pub fn predict_encoded_on(
        &self,
        x: &[f64],
        backend: Backend,
    ) -> Option<(Prediction, AnswerPath)> {
        backend.is_available().then(|| {
            self.certify(x, |x, refined| {
                if refined {
                    self.fast.decision_refined_on(x, backend)
                } else {
                    self.fast.decision_bounded_on(x, backend)
                }
            })
        })
    }

    /// The certified answer from the fast and refined paths of `path(x, refined)`
    /// (none: not certain), else the reference's.
    #[inline(always)]
    fn certify(
        &self,
        x: &[f64],
        path: impl Fn(&[f64], bool) -> Option<crate::BoundedDecision>,
    ) -> (Prediction, AnswerPath) {
        let answer = |d: crate::BoundedDecision| {
            let margin = d.value - self.threshold;
            Prediction {
                feasible: margin > 0.0,
                margin,
            }
        };
        if let Some(fast) = path(x, false).filter(|d| d.decides(self.threshold)) {
            return (answer(fast), AnswerPath::Fast);
        }
        if let Some(refined) = path(x, true).filter(|d| d.decides(self.threshold)) {
            return (answer(refined), AnswerPath::Refined);
        }
        let reference = crate::BoundedDecision {
            value: self.decision_reference_encoded(x),
            error_bound: 0.0,
        };
        (answer(reference), AnswerPath::Reference)
    }

    /// [`ReachPredictor::predict_certified`] with the fast and the refined paths on
    /// the given inner loops (for comparing them); `None` where the CPU lacks them.
    pub fn predict_certified_on(
        &self,
        tool_pose: &Pose,
        backend: Backend,
    ) -> Option<(Prediction, AnswerPath)> {
        self.predict_encoded_on(&self.encode_pose(tool_pose), backend)
    }

    /// [`FeasibilityPredictor::predict`] and which path answered: the label is
    /// always the f64 reference path's, the time mostly the fast path's.
    pub fn predict_certified(&self, tool_pose: &Pose) -> (Prediction, AnswerPath) {
        self.predict_encoded(&self.encode_pose(tool_pose))
    }
}
