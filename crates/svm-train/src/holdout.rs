//! Hyperparameters chosen for the size actually trained: each candidate `(C, gamma)`
//! is trained on one part of the training set (edited, when asked, as the final
//! model will be) and scored on a held-out slice of it, and the best within a
//! support-vector budget wins.
//!
//! Cross-validation on a subsample of a large set favours wide kernels: a kernel
//! that is best for 25k samples underfits 150k. A held-out slice of the full set
//! scores the candidates at (nearly) the size of the final training.

use crate::edit::train_edited;
use crate::error::{Error, Result};
use crate::metrics::Confusion;
use crate::params::SvcValidParams;
use crate::svc::{SvcModel, check_data, train};
use feasibility_svm::Accuracies;
use rayon::prelude::*;

/// One scored candidate of [`HoldoutSearch::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct HoldoutPoint {
    /// log2 of C.
    pub log2_c: f64,
    /// log2 of gamma (of the first model, when edited; the second is trained at
    /// gamma x `edit_gamma_factor`).
    pub log2_gamma: f64,
    /// Accuracies of the (edited) model on the held-out slice.
    pub accuracy: Accuracies,
    /// Support vectors of the (edited) model.
    pub n_sv: usize,
}

/// What [`HoldoutSearch::run`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldoutResult {
    /// Index into `evaluated` of the chosen point.
    pub best: usize,
    /// Every candidate, in the order given.
    pub evaluated: Vec<HoldoutPoint>,
}

impl HoldoutResult {
    /// The chosen point.
    pub fn best(&self) -> &HoldoutPoint {
        &self.evaluated[self.best]
    }
}

/// A held-out selection: candidates trained on part of a set, scored on a held-out slice ([`HoldoutSearch::run`]).
#[derive(Debug, Clone, PartialEq)]
pub struct HoldoutSearch {
    /// Candidates `(log2 C, log2 gamma)`.
    pub candidates: Vec<(f64, f64)>,
    /// When `Some(f)`, each candidate is trained as [`train_edited`] trains: the
    /// samples the first model misclassifies are dropped and the second model is
    /// trained at gamma x f; the second model is scored.
    pub edit_gamma_factor: Option<f64>,
    /// Candidates with more support vectors than this are chosen only when none
    /// is within it (then the one with the fewest wins).
    pub max_sv: usize,
}

/// Trains one candidate on `(x, labels)` as `search` asks.
fn fit(
    search: &HoldoutSearch,
    x: &[f64],
    dim: usize,
    labels: &[bool],
    params: &SvcValidParams,
) -> Result<SvcModel> {
    match search.edit_gamma_factor {
        Some(f) => {
            let second = params.with_c_gamma(params.c(), params.gamma() * f)?;
            Ok(train_edited(x, dim, labels, params, &second)?.model)
        }
        None => train(x, dim, labels, params),
    }
}

impl HoldoutSearch {
    /// Trains every candidate on `(x_fit, y_fit)` (two at a time or more, as rayon
    /// has threads; each training is single-threaded), scores it on
    /// `(x_val, y_val)` and picks the highest held-out accuracy among those within
    /// `max_sv` (ties: fewer support vectors, then the earlier candidate).
    /// `base` gives every parameter but C and gamma.
    ///
    /// ```
    /// use svm_train::{HoldoutSearch, SvcParams, synthetic};
    /// use feasibility_svm::Encoding;
    /// let fit = synthetic::reach_shell(600, 1);
    /// let val = synthetic::reach_shell(300, 2);
    /// let enc = Encoding::AxisVector;
    /// let search = HoldoutSearch {
    ///     candidates: vec![(4.0, -3.0), (4.0, 0.0)],
    ///     edit_gamma_factor: None,
    ///     max_sv: usize::MAX,
    /// };
    /// let base = SvcParams::new(1.0, 1.0).check()?;
    /// let r = search.run(&fit.encode(enc), &fit.labels, &val.encode(enc), &val.labels, enc.dim(), &base)?;
    /// assert_eq!(r.evaluated.len(), 2);
    /// assert!(r.best().accuracy.all_acc > 0.8);
    /// # Ok::<(), svm_train::Error>(())
    /// ```
    pub fn run(
        &self,
        x_fit: &[f64],
        y_fit: &[bool],
        x_val: &[f64],
        y_val: &[bool],
        dim: usize,
        base: &SvcValidParams,
    ) -> Result<HoldoutResult> {
        check_data(x_fit, dim, y_fit)?;
        if x_val.len() != y_val.len() * dim {
            return Err(Error::DimensionMismatch {
                what: "held-out features (rows x dim)",
                expected: y_val.len() * dim,
                got: x_val.len(),
            });
        }
        if self.candidates.is_empty() {
            return Err(Error::InvalidParam {
                name: "holdout candidates",
                value: 0.0,
                why: "at least one candidate is needed",
            });
        }
        let evaluated: Vec<HoldoutPoint> = self
            .candidates
            .par_iter()
            .with_max_len(1)
            .map(|&(log2_c, log2_gamma)| {
                let params = base.with_c_gamma(log2_c.exp2(), log2_gamma.exp2())?;
                let m = fit(self, x_fit, dim, y_fit, &params)?;
                let pred: Vec<bool> = x_val.chunks(dim).map(|r| m.predict(r)).collect();
                Ok(HoldoutPoint {
                    log2_c,
                    log2_gamma,
                    accuracy: Confusion::from_labels(y_val, &pred).accuracies(),
                    n_sv: m.n_sv(),
                })
            })
            .collect::<Result<_>>()?;
        Ok(HoldoutResult {
            best: pick_best(&evaluated, self.max_sv),
            evaluated,
        })
    }
}

/// Index of the best point, the rule of [`HoldoutSearch::run`] (also for choosing
/// across several searches, e.g. one per encoding): highest held-out accuracy
/// among the points with at most `max_sv` support vectors (ties: fewer SVs, then
/// the earlier point); when none is within the budget, the one with the fewest
/// SVs. 0 for no points.
pub fn pick_best(points: &[HoldoutPoint], max_sv: usize) -> usize {
    let within: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].n_sv <= max_sv)
        .collect();
    if within.is_empty() {
        return (0..points.len())
            .min_by_key(|&i| points[i].n_sv)
            .unwrap_or(0);
    }
    within
        .into_iter()
        .reduce(|a, b| {
            let (pa, pb) = (&points[a], &points[b]);
            let better = pb.accuracy.all_acc > pa.accuracy.all_acc
                || (pb.accuracy.all_acc == pa.accuracy.all_acc && pb.n_sv < pa.n_sv);
            if better { b } else { a }
        })
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{SvcParams, synthetic};
    use feasibility_svm::Encoding;

    fn point(acc: f64, n_sv: usize) -> HoldoutPoint {
        HoldoutPoint {
            log2_c: 0.0,
            log2_gamma: 0.0,
            accuracy: Accuracies {
                feasible_acc: acc,
                infeasible_acc: acc,
                all_acc: acc,
                n: 100,
            },
            n_sv,
        }
    }

    #[test]
    fn choice_respects_the_budget_then_accuracy_then_size() {
        let p = [
            point(0.97, 100),
            point(0.99, 900),
            point(0.98, 300),
            point(0.98, 200),
        ];
        assert_eq!(pick_best(&p, usize::MAX), 1);
        assert_eq!(pick_best(&p, 500), 3, "0.98 with fewer SVs");
        assert_eq!(pick_best(&p, 150), 0);
        assert_eq!(pick_best(&p, 50), 0, "none within: the fewest SVs");
        assert_eq!(
            pick_best(&[point(0.9, 10), point(0.9, 10)], 10),
            0,
            "earlier"
        );
    }

    /// On the synthetic shell, a kernel far too wide scores worse on the held-out
    /// slice than a reasonable one, and the scores are those of the model trained
    /// on the fit part (checked by training it again).
    #[test]
    fn holdout_prefers_the_kernel_that_generalises_and_scores_the_edited_model() {
        let fit = synthetic::reach_shell(1500, 3);
        let val = synthetic::reach_shell(1500, 4);
        let enc = Encoding::AxisVector;
        let d = enc.dim();
        let (xf, xv) = (fit.encode(enc), val.encode(enc));
        let base = SvcParams::new(1.0, 1.0).check().unwrap();
        let search = HoldoutSearch {
            candidates: vec![(6.0, -9.0), (6.0, 0.0)],
            edit_gamma_factor: Some(2.0),
            max_sv: usize::MAX,
        };
        let r = search
            .run(&xf, &fit.labels, &xv, &val.labels, d, &base)
            .unwrap();
        assert_eq!(r.best, 1, "{:?}", r.evaluated);
        assert!(r.evaluated[1].accuracy.all_acc > r.evaluated[0].accuracy.all_acc + 0.02);
        let p = base.with_c_gamma(64.0, 1.0).unwrap();
        let second = base.with_c_gamma(64.0, 2.0).unwrap();
        let m = train_edited(&xf, d, &fit.labels, &p, &second)
            .unwrap()
            .model;
        let pred: Vec<bool> = xv.chunks(d).map(|row| m.predict(row)).collect();
        let acc = Confusion::from_labels(&val.labels, &pred).accuracies();
        assert_eq!(acc, r.evaluated[1].accuracy);
        assert_eq!(m.n_sv(), r.evaluated[1].n_sv);
        // A budget below the better point's size picks the other one.
        let tight = HoldoutSearch {
            max_sv: r.evaluated[1].n_sv - 1,
            ..search
        };
        if r.evaluated[0].n_sv < r.evaluated[1].n_sv {
            let r2 = tight
                .run(&xf, &fit.labels, &xv, &val.labels, d, &base)
                .unwrap();
            assert_eq!(r2.best, 0);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let fit = synthetic::reach_shell(100, 1);
        let enc = Encoding::AxisVector;
        let x = fit.encode(enc);
        let base = SvcParams::new(1.0, 1.0).check().unwrap();
        let mut s = HoldoutSearch {
            candidates: vec![],
            edit_gamma_factor: None,
            max_sv: 10,
        };
        assert!(matches!(
            s.run(&x, &fit.labels, &x, &fit.labels, enc.dim(), &base),
            Err(Error::InvalidParam { .. })
        ));
        s.candidates = vec![(0.0, 0.0)];
        assert!(matches!(
            s.run(&x, &fit.labels, &x[1..], &fit.labels, enc.dim(), &base),
            Err(Error::DimensionMismatch { .. })
        ));
        assert!(
            s.run(&x, &fit.labels, &x, &fit.labels, enc.dim(), &base)
                .is_ok()
        );
    }
}
