//! Cross-validation and the coarse-to-fine grid search over `C` and `gamma`,
//! parallel with rayon and deterministic: folds come from a seeded shuffle, every
//! (grid point, fold) training is independent, and results are reduced in a fixed
//! order.

use crate::error::Result;
use crate::params::SvcValidParams;
use crate::svc::{check_data, train};
use rayon::prelude::*;

/// A small deterministic generator (SplitMix64) for fold assignment.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator with the given seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// A uniform f64 in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// A uniform index in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_u64() as u128 * n as u128) >> 64) as usize
    }
    /// Shuffles `v` in place (Fisher-Yates).
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}

/// Stratified fold index of each sample: each class shuffled with `seed` and dealt
/// round-robin to `folds` folds.
pub fn stratified_folds(labels: &[bool], folds: usize, seed: u64) -> Vec<usize> {
    let folds = folds.max(1);
    let mut rng = SplitMix64::new(seed);
    let mut out = vec![0; labels.len()];
    for class in [true, false] {
        let mut idx: Vec<usize> = (0..labels.len()).filter(|&i| labels[i] == class).collect();
        rng.shuffle(&mut idx);
        for (k, i) in idx.into_iter().enumerate() {
            out[i] = k % folds;
        }
    }
    out
}

fn fold_correct(
    x: &[f64],
    dim: usize,
    labels: &[bool],
    fold_of: &[usize],
    fold: usize,
    params: &SvcValidParams,
) -> Result<usize> {
    let mut xt = Vec::new();
    let mut yt = Vec::new();
    for (i, &f) in fold_of.iter().enumerate() {
        if f != fold {
            xt.extend_from_slice(&x[i * dim..(i + 1) * dim]);
            yt.push(labels[i]);
        }
    }
    let m = train(&xt, dim, &yt, params)?;
    Ok(fold_of
        .iter()
        .enumerate()
        .filter(|&(i, &f)| f == fold && m.predict(&x[i * dim..(i + 1) * dim]) == labels[i])
        .count())
}

/// `folds`-fold stratified cross-validated accuracy of `params` (folds in parallel).
pub fn cross_validate(
    x: &[f64],
    dim: usize,
    labels: &[bool],
    params: &SvcValidParams,
    folds: usize,
    seed: u64,
) -> Result<f64> {
    check_data(x, dim, labels)?;
    let fold_of = stratified_folds(labels, folds, seed);
    let correct: Vec<usize> = (0..folds.max(1))
        .into_par_iter()
        .map(|f| fold_correct(x, dim, labels, &fold_of, f, params))
        .collect::<Result<_>>()?;
    Ok(correct.iter().sum::<usize>() as f64 / labels.len() as f64)
}

/// One evaluated grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridPoint {
    /// log2 of C.
    pub log2_c: f64,
    /// log2 of gamma.
    pub log2_gamma: f64,
    /// Cross-validated accuracy.
    pub cv_accuracy: f64,
}

impl GridPoint {
    /// C.
    pub fn c(&self) -> f64 {
        self.log2_c.exp2()
    }
    /// gamma.
    pub fn gamma(&self) -> f64 {
        self.log2_gamma.exp2()
    }
}

/// What a grid search found.
#[derive(Debug, Clone, PartialEq)]
pub struct GridResult {
    /// The best point (highest accuracy; ties to smaller C, then smaller gamma).
    pub best: GridPoint,
    /// Every point evaluated, in evaluation order.
    pub evaluated: Vec<GridPoint>,
}

/// A coarse-to-fine grid search: the coarse grid, then `refine_rounds` rounds of
/// the 8 neighbours of the best point at `refine_step` (halved each round), in log2
/// units.
///
/// ```
/// use svm_train::{GridSearch, SvcParams, synthetic};
/// let data = synthetic::reach_shell(300, 1);
/// let x = data.encode(feasibility_svm::Encoding::SinCos);
/// let grid = GridSearch {
///     log2_c: vec![0.0, 4.0],
///     log2_gamma: vec![-2.0, 0.0],
///     folds: 3,
///     refine_rounds: 1,
///     refine_step: 1.0,
///     seed: 7,
/// };
/// let base = SvcParams::new(1.0, 1.0).check()?;
/// let r = grid.run(&x, 7, &data.labels, &base)?;
/// assert_eq!(r.evaluated.len(), 4 + 8);
/// assert!(r.best.cv_accuracy > 0.7);
/// # Ok::<(), svm_train::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct GridSearch {
    /// Coarse values of log2 C.
    pub log2_c: Vec<f64>,
    /// Coarse values of log2 gamma.
    pub log2_gamma: Vec<f64>,
    /// Cross-validation folds.
    pub folds: usize,
    /// Refinement rounds after the coarse grid.
    pub refine_rounds: usize,
    /// First refinement step (log2 units).
    pub refine_step: f64,
    /// Fold-assignment seed.
    pub seed: u64,
}

impl Default for GridSearch {
    /// libsvm's `grid.py` ranges at step 2: C = 2^-1 .. 2^13, gamma = 2^-7 .. 2^3;
    /// then two refinement rounds at steps 1 and 0.5; 5 folds.
    fn default() -> Self {
        Self {
            log2_c: (0..8).map(|k| -1.0 + 2.0 * k as f64).collect(),
            log2_gamma: (0..6).map(|k| -7.0 + 2.0 * k as f64).collect(),
            folds: 5,
            refine_rounds: 2,
            refine_step: 1.0,
            seed: 0,
        }
    }
}

fn better(a: &GridPoint, b: &GridPoint) -> bool {
    // Strictly better accuracy, or equal and simpler (smaller C, then gamma).
    if a.cv_accuracy != b.cv_accuracy {
        return a.cv_accuracy > b.cv_accuracy;
    }
    (a.log2_c, a.log2_gamma) < (b.log2_c, b.log2_gamma)
}

impl GridSearch {
    /// Evaluates `points` (log2 C, log2 gamma), every (point, fold) pair in parallel.
    fn evaluate(
        &self,
        x: &[f64],
        dim: usize,
        labels: &[bool],
        fold_of: &[usize],
        base: &SvcValidParams,
        points: &[(f64, f64)],
    ) -> Result<Vec<GridPoint>> {
        let folds = self.folds.max(1);
        let tasks: Vec<(usize, usize)> = (0..points.len())
            .flat_map(|p| (0..folds).map(move |f| (p, f)))
            .collect();
        let correct: Vec<usize> = tasks
            .par_iter()
            .map(|&(p, f)| {
                let (lc, lg) = points[p];
                let params = base.with_c_gamma(lc.exp2(), lg.exp2())?;
                fold_correct(x, dim, labels, fold_of, f, &params)
            })
            .collect::<Result<_>>()?;
        Ok(points
            .iter()
            .enumerate()
            .map(|(p, &(lc, lg))| GridPoint {
                log2_c: lc,
                log2_gamma: lg,
                cv_accuracy: correct[p * folds..(p + 1) * folds].iter().sum::<usize>() as f64
                    / labels.len() as f64,
            })
            .collect())
    }

    /// Runs the search on row-major `x` (`dim` columns, scaled) with `labels`;
    /// `base` gives every parameter but C and gamma.
    pub fn run(
        &self,
        x: &[f64],
        dim: usize,
        labels: &[bool],
        base: &SvcValidParams,
    ) -> Result<GridResult> {
        check_data(x, dim, labels)?;
        let fold_of = stratified_folds(labels, self.folds, self.seed);
        let coarse: Vec<(f64, f64)> = self
            .log2_c
            .iter()
            .flat_map(|&c| self.log2_gamma.iter().map(move |&g| (c, g)))
            .collect();
        let mut evaluated = self.evaluate(x, dim, labels, &fold_of, base, &coarse)?;
        let pick = |pts: &[GridPoint]| {
            pts.iter()
                .copied()
                .reduce(|a, b| if better(&b, &a) { b } else { a })
        };
        let Some(mut best) = pick(&evaluated) else {
            return Err(crate::Error::InvalidParam {
                name: "grid",
                value: 0.0,
                why: "the coarse grid is empty",
            });
        };
        let mut step = self.refine_step;
        for _ in 0..self.refine_rounds {
            let mut next = Vec::new();
            for dc in [-1.0, 0.0, 1.0] {
                for dg in [-1.0, 0.0, 1.0] {
                    let p = (best.log2_c + dc * step, best.log2_gamma + dg * step);
                    let seen = evaluated.iter().any(|e| (e.log2_c, e.log2_gamma) == p)
                        || next.contains(&p);
                    if !seen {
                        next.push(p);
                    }
                }
            }
            let new = self.evaluate(x, dim, labels, &fold_of, base, &next)?;
            evaluated.extend_from_slice(&new);
            if let Some(b) = pick(&evaluated) {
                best = b;
            }
            step /= 2.0;
        }
        Ok(GridResult { best, evaluated })
    }
}
