//! Synthetic reachability-like data for tests and speed comparisons: a thick shell
//! about a "shoulder" in (r, h) whose outer radius depends on where the last joint's
//! axis points relative to the arm's azimuth, cut by a joint-limit wedge in theta.

use crate::dataset::Dataset;
use crate::grid::SplitMix64;
use feasibility_svm::RawFeatures;
use std::f64::consts::PI;

/// Whether `f` lies in the synthetic reachable set.
pub fn reach_shell_label(f: &RawFeatures) -> bool {
    let rho = f.r.hypot(f.h - 0.35);
    // Radial component of the axis (1 = pointing away from the first axis).
    let radial = f.psi.cos() * (f.lambda - f.theta).cos();
    let outer = 0.85 + 0.08 * radial - 0.06 * f.psi.sin();
    let inner = 0.22 + 0.05 * (1.0 - radial);
    let wedge = f.theta.abs() < 2.9 || f.r < 0.15;
    rho > inner && rho < outer && wedge
}

/// `n` samples drawn uniformly: r in [0, 1.3], theta and lambda in (-pi, pi], h in
/// [-0.6, 1.4], the axis direction uniform on the sphere; labelled by
/// [`reach_shell_label`].
///
/// ```
/// let d = svm_train::synthetic::reach_shell(1000, 3);
/// let frac = d.n_feasible() as f64 / d.len() as f64;
/// assert!(frac > 0.2 && frac < 0.8);
/// ```
pub fn reach_shell(n: usize, seed: u64) -> Dataset {
    let mut rng = SplitMix64::new(seed ^ 0x5eed_5e11);
    let mut features = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    for _ in 0..n {
        let f = RawFeatures {
            r: 1.3 * rng.next_f64(),
            theta: PI * (2.0 * rng.next_f64() - 1.0),
            h: -0.6 + 2.0 * rng.next_f64(),
            lambda: PI * (2.0 * rng.next_f64() - 1.0),
            psi: (2.0 * rng.next_f64() - 1.0).asin(),
        };
        labels.push(reach_shell_label(&f));
        features.push(f);
    }
    Dataset { features, labels }
}
