//! Editing: train once, drop the training samples the model misclassifies, train
//! again on the rest.
//!
//! A C-SVC turns every training sample it cannot separate into a bounded support
//! vector (`alpha = C`). With noisy or ambiguous labels those are most of the
//! support vectors, and at a large `C` their coefficients are huge and cancel. The
//! second model, trained on the samples the first one gets right, keeps about the
//! same decision boundary with far fewer support vectors and smaller coefficients:
//! faster to evaluate, and better conditioned for the f32 fast path.

use crate::error::Result;
use crate::params::SvcValidParams;
use crate::svc::{SvcModel, check_data, train};
use rayon::prelude::*;

/// The two models of [`train_edited`] and which samples the second one saw.
#[derive(Debug, Clone)]
pub struct Edited {
    /// The model trained on every sample.
    pub first: SvcModel,
    /// The model trained on the samples `first` classifies right.
    pub model: SvcModel,
    /// Indices of the samples kept for `model`, ascending.
    pub kept: Vec<usize>,
}

/// Indices (ascending) of the samples `x` (row-major, `dim` columns) whose label
/// `model` predicts right (`y f(x) > 0`). Parallel over samples.
pub fn correctly_classified(
    model: &SvcModel,
    x: &[f64],
    dim: usize,
    labels: &[bool],
) -> Result<Vec<usize>> {
    check_data(x, dim, labels)?;
    Ok(x.par_chunks(dim)
        .zip(labels.par_iter())
        .enumerate()
        .filter(|(_, (row, y))| model.predict(row) == **y)
        .map(|(i, _)| i)
        .collect())
}

/// Trains with `first` on all samples, then with `second` on the samples that
/// model classifies right (see the module docs).
///
/// ```
/// use svm_train::{SvcParams, train_edited};
/// // 1-D: positive above 0, with two flipped labels.
/// let x: Vec<f64> = (0..60).map(|i| i as f64 / 30.0 - 1.0).collect();
/// let mut y: Vec<bool> = x.iter().map(|v| *v > 0.0).collect();
/// y[5] = true;
/// y[50] = false;
/// let p = SvcParams::new(100.0, 2.0).check()?;
/// let e = train_edited(&x, 1, &y, &p, &p)?;
/// assert_eq!(e.kept.len(), 58);
/// assert!(e.model.n_sv() < e.first.n_sv());
/// # Ok::<(), svm_train::Error>(())
/// ```
pub fn train_edited(
    x: &[f64],
    dim: usize,
    labels: &[bool],
    first: &SvcValidParams,
    second: &SvcValidParams,
) -> Result<Edited> {
    let m1 = train(x, dim, labels, first)?;
    let kept = correctly_classified(&m1, x, dim, labels)?;
    let xe: Vec<f64> = kept
        .iter()
        .flat_map(|&i| x[i * dim..(i + 1) * dim].iter().copied())
        .collect();
    let ye: Vec<bool> = kept.iter().map(|&i| labels[i]).collect();
    let model = train(&xe, dim, &ye, second)?;
    Ok(Edited {
        first: m1,
        model,
        kept,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::SplitMix64;
    use crate::{Confusion, SvcParams, synthetic};
    use feasibility_svm::Encoding;

    /// On the synthetic shell with 4 % of the labels flipped, editing removes
    /// flipped samples far above their share, and the edited model has far fewer support vectors
    /// and no worse accuracy on clean fresh samples.
    #[test]
    fn editing_drops_noise_and_support_vectors_not_accuracy() {
        let mut train_set = synthetic::reach_shell(3000, 1);
        let mut rng = SplitMix64::new(7);
        let mut flipped = vec![false; train_set.len()];
        for (y, f) in train_set.labels.iter_mut().zip(&mut flipped) {
            if rng.next_f64() < 0.04 {
                *y = !*y;
                *f = true;
            }
        }
        let test_set = synthetic::reach_shell(3000, 2);
        let enc = Encoding::AxisVector;
        let d = enc.dim();
        let x = train_set.encode(enc);
        let xt = test_set.encode(enc);
        let p = SvcParams::new(64.0, 0.5).check().unwrap();
        let e = train_edited(&x, d, &train_set.labels, &p, &p).unwrap();
        let dropped: Vec<usize> = (0..train_set.len())
            .filter(|i| e.kept.binary_search(i).is_err())
            .collect();
        let dropped_flipped = dropped.iter().filter(|&&i| flipped[i]).count();
        let n_flipped = flipped.iter().filter(|f| **f).count();
        let acc = |m: &SvcModel| {
            let pred: Vec<bool> = xt.chunks(d).map(|r| m.predict(r)).collect();
            Confusion::from_labels(&test_set.labels, &pred)
                .accuracies()
                .all_acc
        };
        let (a1, a2) = (acc(&e.first), acc(&e.model));
        eprintln!(
            "dropped {} ({dropped_flipped} flipped of {}), SVs {} -> {}, accuracy {a1:.4} -> {a2:.4}",
            dropped.len(),
            n_flipped,
            e.first.n_sv(),
            e.model.n_sv()
        );
        // Flipped labels are 4 % of the set but at least a quarter of what is
        // dropped, and most of them are caught.
        assert!(
            dropped_flipped * 4 >= dropped.len(),
            "noise is what gets dropped"
        );
        assert!(dropped_flipped * 2 >= n_flipped, "most noise is dropped");
        assert!(e.model.n_sv() * 3 < e.first.n_sv() * 2, "a third fewer SVs");
        assert!(a2 >= a1 - 0.005, "{a1} -> {a2}");
        // The kept samples are exactly those the first model gets right.
        let again = correctly_classified(&e.first, &x, d, &train_set.labels).unwrap();
        assert_eq!(again, e.kept);
    }
}
