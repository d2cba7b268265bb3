//! Per-query prediction time of the fast f32 path and the f64 reference path, for
//! synthetic models of 1,000 to 4,000 support vectors in 7 columns, and of the
//! committed models (`assets/models/*-reach.json` of the workspace, or those in
//! `$REACH_MODEL_DIR`; skipped where absent) from tool pose to answer (all poses;
//! only those the fast path answers alone; the feature encoding alone).
//!
//! `fast_f32` and `pose_to_answer` take the run-time dispatch's path (on an
//! AVX2-only CPU the AVX2 + FMA kernel, with AVX-512 that kernel); `_avx2` the AVX2
//! kernel on any CPU that has it (what an AVX2-only CPU runs); the `_portable`
//! entries the portable lane loops through pulp's dispatch (what AVX2-only CPUs
//! ran before the AVX2 kernel), `_baseline` the baseline target, side by side.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use feasibility_svm::{AnswerPath, Backend, FastRbf, RbfSvm, ReachPredictor, Scaler};
use nalgebra::{Isometry3, Vector3};
use std::hint::black_box;
use tamp_core::FeasibilityPredictor;

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn bench(c: &mut Criterion) {
    let dim = 7;
    let mut g = c.benchmark_group("rbf_decision");
    for n_sv in [1000usize, 2000, 4000] {
        let mut s = 7u64;
        let sv: Vec<f64> = (0..n_sv * dim).map(|_| 2.0 * lcg(&mut s)).collect();
        let coef: Vec<f64> = (0..n_sv).map(|_| 10.0 * lcg(&mut s)).collect();
        let svm = RbfSvm::new(dim, 0.5, sv, coef, 0.1).expect("valid model");
        let scaler = Scaler::new(vec![0.0; dim], vec![1.0; dim]).expect("valid scaler");
        let fast = FastRbf::new(&svm, &scaler).expect("valid fast path");
        let queries: Vec<Vec<f64>> = (0..256)
            .map(|_| (0..dim).map(|_| 2.0 * lcg(&mut s)).collect())
            .collect();
        let mut i = 0;
        g.bench_with_input(BenchmarkId::new("fast_f32", n_sv), &n_sv, |b, _| {
            b.iter(|| {
                i = (i + 1) % queries.len();
                black_box(fast.decision(black_box(&queries[i])))
            })
        });
        g.bench_with_input(
            BenchmarkId::new("fast_f32_portable", n_sv),
            &n_sv,
            |b, _| {
                b.iter(|| {
                    i = (i + 1) % queries.len();
                    black_box(fast.decision_bounded_on(black_box(&queries[i]), Backend::Portable))
                })
            },
        );
        g.bench_with_input(
            BenchmarkId::new("fast_f32_baseline", n_sv),
            &n_sv,
            |b, _| {
                b.iter(|| {
                    i = (i + 1) % queries.len();
                    black_box(fast.decision_baseline(black_box(&queries[i])))
                })
            },
        );
        g.bench_with_input(BenchmarkId::new("reference_f64", n_sv), &n_sv, |b, _| {
            b.iter(|| {
                i = (i + 1) % queries.len();
                black_box(svm.decision(black_box(&queries[i])))
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("reach_predict");
    eprintln!("run-time dispatch: {:?}", Backend::best());
    // REACH_MODEL_DIR: models of another directory (a candidate before it is committed).
    let dir = std::env::var_os("REACH_MODEL_DIR").map_or_else(
        || std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/models"),
        std::path::PathBuf::from,
    );
    for robot in ["indy7", "panda"] {
        let Ok(text) = std::fs::read_to_string(dir.join(format!("{robot}-reach.json"))) else {
            continue;
        };
        let p = ReachPredictor::from_json(&text).expect("committed model");
        let mut s = 11u64;
        let poses: Vec<Isometry3<f64>> = (0..256)
            .map(|_| {
                let t = Vector3::new(lcg(&mut s), lcg(&mut s), 0.5 + 0.5 * lcg(&mut s));
                Isometry3::new(t, 3.0 * Vector3::new(lcg(&mut s), lcg(&mut s), lcg(&mut s)))
            })
            .collect();
        let mut i = 0;
        let id = format!("{robot}_{}sv", p.n_sv());
        g.bench_function(BenchmarkId::new("pose_to_answer", &id), |b| {
            b.iter(|| {
                i = (i + 1) % poses.len();
                black_box(p.predict(black_box(&poses[i])))
            })
        });
        // The path an AVX2-only CPU takes, also measured where AVX-512 would win.
        if Backend::Avx2.is_available() {
            g.bench_function(BenchmarkId::new("pose_to_answer_avx2", &id), |b| {
                b.iter(|| {
                    i = (i + 1) % poses.len();
                    black_box(p.predict_certified_on(black_box(&poses[i]), Backend::Avx2))
                })
            });
        }
        g.bench_function(BenchmarkId::new("pose_to_answer_portable", &id), |b| {
            b.iter(|| {
                i = (i + 1) % poses.len();
                black_box(p.predict_certified_on(black_box(&poses[i]), Backend::Portable))
            })
        });
        // Poses the fast path answers alone (its bound decides): the time of the
        // common case, without the rare reference-path answers.
        let decided: Vec<Isometry3<f64>> = poses
            .iter()
            .copied()
            .filter(|q| p.predict_certified(q).1 == AnswerPath::Fast)
            .collect();
        g.bench_function(BenchmarkId::new("pose_to_answer_fast_only", &id), |b| {
            b.iter(|| {
                i = (i + 1) % decided.len();
                black_box(p.predict(black_box(&decided[i])))
            })
        });
        g.bench_function(BenchmarkId::new("encode_pose", &id), |b| {
            b.iter(|| {
                i = (i + 1) % poses.len();
                black_box(p.encode_pose(black_box(&poses[i])))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
