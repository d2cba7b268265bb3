//! Confusion matrices, per-class accuracies and a threshold biased against false
//! "feasible" answers.

use feasibility_svm::Accuracies;
use std::fmt;

/// Counts of (truth, prediction) pairs; positive = feasible.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Confusion {
    /// Feasible, predicted feasible.
    pub true_feasible: usize,
    /// Feasible, predicted infeasible.
    pub false_infeasible: usize,
    /// Infeasible, predicted feasible (the costly mistake for a planner).
    pub false_feasible: usize,
    /// Infeasible, predicted infeasible.
    pub true_infeasible: usize,
}

impl Confusion {
    /// From truths and predictions (pairs beyond the shorter slice are ignored).
    ///
    /// ```
    /// use svm_train::Confusion;
    /// let c = Confusion::from_labels(&[true, true, false, false], &[true, false, false, true]);
    /// let a = c.accuracies();
    /// assert_eq!((a.feasible_acc, a.infeasible_acc, a.all_acc), (0.5, 0.5, 0.5));
    /// ```
    pub fn from_labels(truth: &[bool], predicted: &[bool]) -> Self {
        let mut c = Self::default();
        for (&t, &p) in truth.iter().zip(predicted) {
            match (t, p) {
                (true, true) => c.true_feasible += 1,
                (true, false) => c.false_infeasible += 1,
                (false, true) => c.false_feasible += 1,
                (false, false) => c.true_infeasible += 1,
            }
        }
        c
    }

    /// Number of samples.
    pub fn total(&self) -> usize {
        self.true_feasible + self.false_infeasible + self.false_feasible + self.true_infeasible
    }

    /// Per-class and overall accuracies (1 for an empty class).
    pub fn accuracies(&self) -> Accuracies {
        let ratio = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f64 / b as f64 };
        Accuracies {
            feasible_acc: ratio(
                self.true_feasible,
                self.true_feasible + self.false_infeasible,
            ),
            infeasible_acc: ratio(
                self.true_infeasible,
                self.true_infeasible + self.false_feasible,
            ),
            all_acc: ratio(self.true_feasible + self.true_infeasible, self.total()),
            n: self.total(),
        }
    }
}

impl fmt::Display for Confusion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "                 predicted feasible  predicted infeasible"
        )?;
        writeln!(
            f,
            "truly feasible   {:>18}  {:>20}",
            self.true_feasible, self.false_infeasible
        )?;
        write!(
            f,
            "truly infeasible {:>18}  {:>20}",
            self.false_feasible, self.true_infeasible
        )
    }
}

/// The smallest threshold `t` (among the decision values, or 0 when 0 already
/// suffices) such that at most a fraction `max_false_feasible` of the infeasible
/// samples have a decision value above `t`.
///
/// ```
/// use svm_train::threshold_for_false_feasible_rate;
/// let d = [2.0, 1.0, 0.5, -1.0, 0.3, -0.2];
/// let y = [true, true, true, false, false, false];
/// let t = threshold_for_false_feasible_rate(&d, &y, 0.0);
/// assert_eq!(t, 0.3); // the infeasible sample at 0.3 is no longer "feasible"
/// ```
pub fn threshold_for_false_feasible_rate(
    decisions: &[f64],
    labels: &[bool],
    max_false_feasible: f64,
) -> f64 {
    let mut neg: Vec<f64> = decisions
        .iter()
        .zip(labels)
        .filter(|(_, l)| !**l)
        .map(|(d, _)| *d)
        .collect();
    if neg.is_empty() {
        return 0.0;
    }
    neg.sort_by(|a, b| b.total_cmp(a));
    let allowed = (max_false_feasible.clamp(0.0, 1.0) * neg.len() as f64).floor() as usize;
    // With threshold neg[allowed], exactly the `allowed` larger ones stay above it.
    let t = if allowed >= neg.len() {
        f64::NEG_INFINITY
    } else {
        neg[allowed]
    };
    t.max(0.0)
}
