//! The fast and refined paths against the f64 reference on every backend the CPU
//! has: the polynomials, the error bounds on model families (random, cancelling,
//! spread out, far queries, tiny coefficients), the clustering.

use super::cluster::{self, MAX_CLUSTER, MAX_RADIUS};
use super::*;

#[test]
fn exp2_matches_std_to_f32_precision() {
    let mut worst = 0.0f64;
    for i in 0..2_000_000 / LANES {
        // -125 .. 0.
        let t: [f32; LANES] = std::array::from_fn(|l| -((i * LANES + l) as f32) * 6.25e-5);
        let got = exp2_lanes(&t);
        for l in 0..LANES {
            let want = 2f64.powf(f64::from(t[l]));
            worst = worst.max(((f64::from(got[l]) - want) / want).abs());
        }
    }
    // 0 .. 126 (the fast path's exponents 2 u.d may be positive).
    for i in 0..1_000_000 / LANES {
        let t: [f32; LANES] = std::array::from_fn(|l| ((i * LANES + l) as f32) * 1.26e-4);
        let got = exp2_lanes(&t);
        for l in 0..LANES {
            let want = 2f64.powf(f64::from(t[l]));
            worst = worst.max(((f64::from(got[l]) - want) / want).abs());
        }
    }
    assert!(worst < 3e-7, "worst relative error {worst}");
    let mut d2 = [2.0f32; LANES];
    d2[..7].copy_from_slice(&[0.0, 200.0, 1.0, 0.5, 3.0, 1e30, f32::INFINITY]);
    let e = exp2_neg_lanes(&d2);
    assert!((e[0] - 1.0).abs() < 2e-7);
    assert!((e[2] - 0.5).abs() < 1e-7);
    // Far away: clamped to 2^-125, never 0, never garbage.
    for v in [e[1], e[5], e[6]] {
        assert!(v > 0.0 && v < 1e-37, "{v}");
    }
}

/// The AVX-512 kernel's `2^t` (f32 and f64 lanes, -125..126) is as accurate as
/// the portable one, and far below 2^-126 gives tiny values, not garbage. (Skipped
/// on CPUs without AVX-512.)
#[cfg(target_arch = "x86_64")]
#[test]
fn avx512_exp2_matches_std() {
    let Some(simd) = avx512::v4() else {
        eprintln!("no AVX-512 on this CPU: nothing to check");
        return;
    };
    let (mut worst32, mut worst64) = (0.0f64, 0.0f64);
    for i in 0..2_000_000 / 16 {
        let t: [f32; 16] = std::array::from_fn(|l| -125.0 + ((i * 16 + l) as f32) * 1.255e-4);
        let got: [f32; 16] = pulp::cast(avx512::exp2(simd, pulp::cast(t)));
        let t64: [f64; 8] = std::array::from_fn(|l| f64::from(t[2 * l]) - 1e-6);
        let got64: [f64; 8] = pulp::cast(avx512::exp2_64(simd, pulp::cast(t64)));
        for l in 0..16 {
            let want = 2f64.powf(f64::from(t[l]));
            worst32 = worst32.max(((f64::from(got[l]) - want) / want).abs());
        }
        for l in 0..8 {
            let want = 2f64.powf(t64[l]);
            worst64 = worst64.max(((got64[l] - want) / want).abs());
        }
    }
    assert!(worst32 < 3e-7, "f32: worst relative error {worst32}");
    assert!(worst64 < 1.5e-7, "f64: worst relative error {worst64}");
    let mut far = [-200.0f32; 16];
    far[1] = -1e30;
    far[2] = -126.5;
    let e: [f32; 16] = pulp::cast(avx512::exp2(simd, pulp::cast(far)));
    let e64: [f64; 8] = pulp::cast(avx512::exp2_64(simd, pulp::cast([-2000.0f64; 8])));
    for v in e.iter().copied().map(f64::from).chain(e64) {
        assert!((0.0..1e-37).contains(&v), "{v}");
    }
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
    let w = s.weighted(&[0.25, 2.0]).unwrap();
    let mut r = [5.0, 12.0];
    w.apply(&mut r);
    assert!((r[0] - 0.25 * 2.0 / (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
    assert!((r[1] - 4.0).abs() < 1e-12);
    assert!(s.weighted(&[1.0]).is_err());
    assert!(s.weighted(&[1.0, 0.0]).is_err());
    assert!(s.weighted(&[1.0, f64::NAN]).is_err());
    assert!(Scaler::fit(&x, 4).is_err());
}

/// The fast and the refined answers of every backend this CPU has.
fn answers(fast: &FastRbf, x: &[f64]) -> Vec<BoundedDecision> {
    Backend::ALL
        .iter()
        .flat_map(|&b| {
            [
                fast.decision_bounded_on(x, b),
                fast.decision_refined_on(x, b),
            ]
        })
        .flatten()
        .collect()
}

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn fast_path_matches_reference() {
    // 37 pseudo-random support vectors in 3-D (not a multiple of LANES).
    let mut state = 12345u64;
    let mut next = || lcg(&mut state);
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
        // Every backend agrees within the two bounds (they differ where a
        // multiply-add is fused).
        let bound = fast.decision_bounded(&x).error_bound;
        for b in Backend::ALL {
            if let Some(other) = fast.decision_bounded_on(&x, b) {
                assert!(
                    (got - other.value).abs() <= bound + other.error_bound,
                    "{b:?}: {got} vs {}",
                    other.value
                );
                assert!(
                    other.error_bound < 1e-4,
                    "{b:?}: bound {}",
                    other.error_bound
                );
            }
        }
    }
}

/// The error bound holds, on both compiled paths, for models whose terms
/// cancel by six orders of magnitude (as trained reachability models do), for
/// queries near and far from the support vectors, and it is not vacuous.
#[test]
fn error_bound_holds_and_is_tight_enough() {
    let mut state = 99u64;
    let dim = 7;
    for (n, gamma, c_scale) in [(300usize, 0.09, 2048.0), (1000, 0.5, 100.0), (70, 2.0, 1.0)] {
        let sv: Vec<f64> = (0..n * dim).map(|_| 2.0 * lcg(&mut state)).collect();
        let coef: Vec<f64> = (0..n)
            .map(|_| c_scale * if lcg(&mut state) > 0.0 { 1.0 } else { -1.0 })
            .collect();
        let svm = RbfSvm::new(dim, gamma, sv, coef, 3.0).unwrap();
        let mean: Vec<f64> = (0..dim).map(|_| 0.3 * lcg(&mut state)).collect();
        let scale: Vec<f64> = (0..dim).map(|_| 0.5 + lcg(&mut state).abs()).collect();
        let scaler = Scaler::new(mean, scale).unwrap();
        let fast = FastRbf::new(&svm, &scaler).unwrap();
        let (mut worst_ratio, mut decided, mut worst_rel) = (0.0f64, 0, 0.0f64);
        let (mut refined_decided, mut worst_rel_refined) = (0, 0.0f64);
        for q in 0..2000 {
            let spread = [0.5, 2.0, 6.0][q % 3];
            let x: Vec<f64> = (0..dim).map(|_| spread * lcg(&mut state)).collect();
            let mut z = x.clone();
            scaler.apply(&mut z);
            let want = svm.decision(&z);
            let refined = fast.decision_refined(&x);
            for got in answers(&fast, &x) {
                let diff = (got.value - want).abs();
                assert!(
                    diff <= got.error_bound,
                    "n {n}: {diff} > bound {}",
                    got.error_bound
                );
                worst_ratio = worst_ratio.max(diff / got.error_bound);
                // A bound that says "certain" is never wrong about the sign.
                if got.decides(0.0) {
                    assert_eq!(got.value > 0.0, want > 0.0);
                }
            }
            // Not vacuous: far below the sum of the terms' magnitudes.
            let abs: f64 = svm
                .support_vectors()
                .chunks(dim)
                .zip(svm.coef())
                .map(|(s, c)| {
                    let d2: f64 = s.iter().zip(&z).map(|(a, b)| (a - b) * (a - b)).sum();
                    c.abs() * (-gamma * d2).exp()
                })
                .sum();
            let b = fast.decision_bounded(&x);
            // (Far from every support vector the bias's rounding dominates.)
            if spread < 6.0 && abs > 1e-6 {
                worst_rel = worst_rel.max(b.error_bound / abs);
                worst_rel_refined = worst_rel_refined.max(refined.error_bound / abs);
            }
            decided += usize::from(b.decides(0.0));
            refined_decided += usize::from(refined.decides(0.0));
            // the refined bound is the tighter one
            assert!(
                refined.error_bound <= b.error_bound,
                "n {n}: refined bound {} above the fast path's {}",
                refined.error_bound,
                b.error_bound
            );
        }
        eprintln!(
            "n {n}: refined bound / sum |terms| up to {worst_rel_refined:.2e}, {refined_decided} of 2000 decided"
        );
        assert!(
            worst_rel_refined < 1e-5,
            "n {n}: refined bound up to {worst_rel_refined} of the terms"
        );
        assert!(refined_decided >= decided);
        eprintln!(
            "n {n}: worst |error| / bound {worst_ratio:.3}, bound / sum |terms| up to {worst_rel:.2e}, {decided} of 2000 decided"
        );
        assert!(
            worst_rel < 1e-3,
            "n {n}: bound up to {worst_rel} of the terms"
        );
        assert!(decided > 1000, "n {n}: only {decided} decided");
    }
    // Inputs the fast path cannot vouch for: an infinite bound.
    let svm = RbfSvm::new(2, 1.0, vec![0.0, 0.0], vec![1.0], 0.0).unwrap();
    let fast = FastRbf::new(&svm, &Scaler::new(vec![0.0; 2], vec![1.0; 2]).unwrap()).unwrap();
    for x in [[f64::NAN, 0.0], [1e300, 0.0], [f64::INFINITY, 1.0]] {
        for got in answers(&fast, &x) {
            assert!(!got.decides(0.0), "{x:?}");
        }
    }
}

/// Inputs far from zero but near the scaler's mean (their rounding does not
/// shrink with the scaled input): both bounds still hold.
#[test]
fn bounds_hold_for_inputs_near_a_large_mean() {
    let mut state = 5u64;
    let dim = 3;
    let sv: Vec<f64> = (0..200 * dim).map(|_| 2.0 * lcg(&mut state)).collect();
    let coef: Vec<f64> = (0..200).map(|_| 50.0 * lcg(&mut state)).collect();
    let svm = RbfSvm::new(dim, 0.3, sv, coef, 0.5).unwrap();
    let mean = vec![1e6, -2e6, 5e5];
    let scaler = Scaler::new(mean.clone(), vec![1.0, 2.0, 0.5]).unwrap();
    let fast = FastRbf::new(&svm, &scaler).unwrap();
    for _ in 0..2000 {
        let x: Vec<f64> = mean.iter().map(|m| m + 2.0 * lcg(&mut state)).collect();
        let mut z = x.clone();
        scaler.apply(&mut z);
        let want = svm.decision(&z);
        for got in answers(&fast, &x) {
            assert!(
                (got.value - want).abs() <= got.error_bound,
                "{} vs {want}, bound {}",
                got.value,
                got.error_bound
            );
        }
    }
}

#[test]
fn invalid_models_are_errors() {
    assert!(RbfSvm::new(2, 0.0, vec![0.0; 2], vec![1.0], 0.0).is_err());
    assert!(RbfSvm::new(2, 1.0, vec![0.0; 3], vec![1.0], 0.0).is_err());
    assert!(RbfSvm::new(2, 1.0, vec![0.0, f64::NAN], vec![1.0], 0.0).is_err());
}

/// The AVX2 kernel's `2^t` (f32 lanes on -125..126; f64 lanes, clamped at -125)
/// is as accurate as the portable one. (Skipped on CPUs without AVX2 + FMA.)
#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_exp2_matches_std() {
    let Some(simd) = avx2::v3() else {
        eprintln!("no AVX2 + FMA on this CPU: nothing to check");
        return;
    };
    let (mut worst32, mut worst64) = (0.0f64, 0.0f64);
    for i in 0..2_000_000 / 8 {
        let t: [f32; 8] = std::array::from_fn(|l| -125.0 + ((i * 8 + l) as f32) * 1.255e-4);
        let got: [f32; 8] = pulp::cast(avx2::exp2(simd, pulp::cast(t)));
        for l in 0..8 {
            let want = 2f64.powf(f64::from(t[l]));
            worst32 = worst32.max(((f64::from(got[l]) - want) / want).abs());
        }
        let t64: [f64; 4] = std::array::from_fn(|l| -((i * 4 + l) as f64) * 6.25e-5 - 1e-6);
        let got64: [f64; 4] = pulp::cast(avx2::exp2_64(simd, pulp::cast(t64)));
        for l in 0..4 {
            let want = 2f64.powf(t64[l].max(-125.0));
            worst64 = worst64.max(((got64[l] - want) / want).abs());
        }
    }
    assert!(worst32 < 3e-7, "f32: worst relative error {worst32}");
    assert!(worst64 < 1.5e-7, "f64: worst relative error {worst64}");
    // Far below: clamped at 2^-125.
    let e64: [f64; 4] = pulp::cast(avx2::exp2_64(
        simd,
        pulp::cast([-2000.0, -1e300, -126.0, -125.0]),
    ));
    for v in e64 {
        assert!(v > 0.0 && v < 1e-37, "{v}");
    }
}

/// The clusters partition the support vectors, hold at most `MAX_CLUSTER` each,
/// and have a radius of at most `MAX_RADIUS` unless they are a single point.
#[test]
fn clusters_partition_and_respect_their_limits() {
    let mut state = 3u64;
    for (n, dim, spread) in [
        (1000usize, 7usize, 1.0),
        (300, 3, 8.0),
        (40, 1, 30.0),
        (5, 2, 0.0),
    ] {
        let pts: Vec<Vec<f64>> = (0..n)
            .map(|_| (0..dim).map(|_| spread * lcg(&mut state)).collect())
            .collect();
        let mut out = Vec::new();
        cluster::bisect(&pts, (0..n).collect(), dim, &mut out);
        let mut seen = vec![false; n];
        for c in &out {
            assert!(!c.is_empty() && c.len() <= MAX_CLUSTER);
            let (_, r) = cluster::centroid(&pts, c, dim);
            assert!(c.len() == 1 || r <= MAX_RADIUS, "radius {r} of {}", c.len());
            for &i in c {
                assert!(!seen[i]);
                seen[i] = true;
            }
        }
        assert!(seen.iter().all(|&s| s));
    }
    // Padding: one partial block per cluster at most.
    let svm = RbfSvm::new(
        1,
        1.0,
        (0..100).map(f64::from).collect(),
        vec![1.0; 100],
        0.0,
    )
    .unwrap();
    let fast = FastRbf::new(&svm, &Scaler::new(vec![0.0], vec![1.0]).unwrap()).unwrap();
    assert!(fast.blocks() <= 100usize.div_ceil(LANES) + fast.clusters());
}

/// Checks every backend's bounds on `queries` and that a certain sign is the
/// reference's; returns how many fast-path answers (of the best backend) decide.
fn check_family(name: &str, svm: &RbfSvm, scaler: &Scaler, queries: &[Vec<f64>]) -> usize {
    let fast = FastRbf::new(svm, scaler).unwrap();
    let mut decided = 0;
    for x in queries {
        let mut z = x.clone();
        scaler.apply(&mut z);
        let want = svm.decision(&z);
        for got in answers(&fast, x) {
            let diff = (got.value - want).abs();
            assert!(
                diff <= got.error_bound,
                "{name}: {} vs {want}: {diff} > bound {}",
                got.value,
                got.error_bound
            );
            if got.decides(0.0) {
                assert_eq!(got.value > 0.0, want > 0.0, "{name}");
            }
        }
        decided += usize::from(fast.decision_bounded(x).decides(0.0));
    }
    decided
}

/// Adversarial model families: pairs of nearly equal support vectors with nearly
/// opposite coefficients (the terms cancel to 1e-9 of their size), support vectors
/// spread far wider than a cluster (small clusters, far queries that skip
/// clusters), coefficients from 1e-30 to 1e6, one support vector, one column,
/// queries on the support vectors and at the clusters' edges.
#[test]
fn bounds_hold_on_adversarial_families() {
    let mut state = 17u64;
    // Cancelling pairs, 5 columns.
    let dim = 5;
    let mut sv = Vec::new();
    let mut coef = Vec::new();
    for _ in 0..400 {
        let p: Vec<f64> = (0..dim).map(|_| 1.5 * lcg(&mut state)).collect();
        let c = 1000.0 * (1.0 + lcg(&mut state).abs());
        sv.extend(&p);
        sv.extend(p.iter().map(|v| v + 1e-9 * lcg(&mut state)));
        coef.extend([c, -c * (1.0 + 1e-9 * lcg(&mut state))]);
    }
    let svm = RbfSvm::new(dim, 0.3, sv.clone(), coef, 1e-7).unwrap();
    let scaler = Scaler::new(vec![0.0; dim], vec![1.0; dim]).unwrap();
    let mut queries: Vec<Vec<f64>> = (0..600)
        .map(|_| (0..dim).map(|_| 2.0 * lcg(&mut state)).collect())
        .collect();
    queries.extend(sv.chunks(dim).take(100).map(<[f64]>::to_vec));
    check_family("cancelling pairs", &svm, &scaler, &queries);

    // Spread out: coordinates up to +/- 40 (kernel units up to ~35), queries up to
    // 200 away.
    let dim = 3;
    let n = 500;
    let sv: Vec<f64> = (0..n * dim).map(|_| 40.0 * lcg(&mut state)).collect();
    let coef: Vec<f64> = (0..n).map(|_| 50.0 * lcg(&mut state)).collect();
    let svm = RbfSvm::new(dim, 0.5, sv.clone(), coef, -0.25).unwrap();
    let scaler = Scaler::new(vec![1.0, -2.0, 0.5], vec![2.0, 0.5, 1.0]).unwrap();
    let mut queries: Vec<Vec<f64>> = (0..900)
        .map(|q| {
            let spread = [5.0, 50.0, 200.0][q % 3];
            (0..dim).map(|_| spread * lcg(&mut state)).collect()
        })
        .collect();
    // on support vectors (in input units)
    queries.extend(sv.chunks(dim).take(100).map(|s| {
        s.iter()
            .zip(&scaler.mean)
            .zip(&scaler.scale)
            .map(|((v, m), sc)| v * sc + m)
            .collect()
    }));
    let decided = check_family("spread out", &svm, &scaler, &queries);
    assert!(decided > 900, "spread out: only {decided} of 1000 decided");

    // Coefficients of every size, and one sign only.
    let dim = 4;
    let n = 300;
    let sv: Vec<f64> = (0..n * dim).map(|_| lcg(&mut state)).collect();
    let coef: Vec<f64> = (0..n)
        .map(|i| 10f64.powi((i % 37) as i32 - 30) * lcg(&mut state))
        .collect();
    let queries: Vec<Vec<f64>> = (0..500)
        .map(|_| (0..dim).map(|_| 3.0 * lcg(&mut state)).collect())
        .collect();
    let scaler = Scaler::new(vec![0.0; dim], vec![1.0; dim]).unwrap();
    let svm = RbfSvm::new(dim, 1.0, sv.clone(), coef.clone(), 0.0).unwrap();
    check_family("coefficients 1e-30 .. 1e6", &svm, &scaler, &queries);
    let pos: Vec<f64> = coef.iter().map(|c| c.abs()).collect();
    let svm = RbfSvm::new(dim, 1.0, sv, pos, -1.0).unwrap();
    check_family("one sign", &svm, &scaler, &queries);

    // One support vector, one column; an empty model.
    let svm = RbfSvm::new(1, 2.0, vec![0.3], vec![-4.0], 1.0).unwrap();
    let scaler = Scaler::new(vec![0.0], vec![1.0]).unwrap();
    let queries: Vec<Vec<f64>> = (0..200).map(|i| vec![f64::from(i) * 0.01 - 1.0]).collect();
    let decided = check_family("one support vector", &svm, &scaler, &queries);
    assert!(
        decided > 180,
        "one support vector: {decided} of 200 decided"
    );
    let svm = RbfSvm::new(2, 1.0, vec![], vec![], 0.5).unwrap();
    let scaler = Scaler::new(vec![0.0; 2], vec![1.0; 2]).unwrap();
    assert_eq!(check_family("empty", &svm, &scaler, &[vec![0.0, 1.0]]), 1);
}
