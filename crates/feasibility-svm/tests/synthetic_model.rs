//! The certified label on a model built in code (no files needed): a reachability
//! model of the committed models' shape (axis-vector encoding, 7 columns, weighted
//! azimuth columns, 1,500 support vectors with coefficients up to 2048 that cancel
//! by four orders of magnitude, the bias at the median decision value), on random
//! tool poses: every backend's certified answer is the f64 reference's label.
#![allow(clippy::unwrap_used)]

use feasibility_svm::*;
use nalgebra::{Isometry3, Vector3};

fn uniform(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

fn random_pose(state: &mut u64) -> Isometry3<f64> {
    let mut u = || uniform(state);
    let t = Vector3::new(2.4 * u() - 1.2, 2.4 * u() - 1.2, 2.0 * u() - 0.6);
    let r = Vector3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 6.0;
    Isometry3::new(t, r)
}

fn synthetic_predictor() -> ReachPredictor {
    let map = FeatureMap::new(
        Vector3::new(0.0, 0.0, 0.3),
        Vector3::z(),
        Vector3::x(),
        Isometry3::translation(0.0, 0.0, -0.1),
        Vector3::z(),
    )
    .unwrap();
    let enc = Encoding::AxisVector;
    let dim = enc.dim();
    let mut state = 2026u64;
    let mut rows = Vec::new();
    for _ in 0..1500 {
        let mut x = [0.0; MAX_ENCODED_DIM];
        map.encode(&random_pose(&mut state), enc, &mut x);
        rows.extend_from_slice(&x[..dim]);
    }
    let mut weights = vec![1.0; dim];
    for &k in enc.azimuth_columns() {
        weights[k] = 0.25;
    }
    let scaler = Scaler::fit(&rows, dim).unwrap().weighted(&weights).unwrap();
    let mut support_vectors = Vec::new();
    let mut coefficients = Vec::new();
    for row in rows.chunks(dim) {
        let mut z = row.to_vec();
        scaler.apply(&mut z);
        // "reachable" inside a shell of the first column (r), like a trained model
        let y = if z[0].abs() < 0.7 { 1.0 } else { -1.0 };
        let c = 2048.0 * (0.2 + 0.8 * uniform(&mut state));
        support_vectors.push(z);
        coefficients.push(y * c);
    }
    let mut file = ModelFile {
        format: MODEL_FORMAT.into(),
        format_version: MODEL_FORMAT_VERSION,
        robot: "synthetic".into(),
        feature_version: FEATURE_VERSION,
        encoding: enc,
        feature_map: map.spec().clone(),
        scaler,
        kernel: Kernel::Rbf { gamma: 0.25 },
        support_vectors,
        coefficients,
        bias: 0.0,
        threshold: 0.0,
        training: TrainingInfo::default(),
    };
    // The bias at the median decision value of random poses: half of them
    // feasible, many near the boundary.
    let p = ReachPredictor::from_model(file.clone()).unwrap();
    let mut d: Vec<f64> = (0..2001)
        .map(|_| p.decision_reference(&random_pose(&mut state)))
        .collect();
    d.sort_by(f64::total_cmp);
    file.bias = -d[1000];
    ReachPredictor::from_model(file).unwrap()
}

#[test]
fn certified_labels_are_the_references_on_every_backend() {
    let p = synthetic_predictor();
    let mut state = 7u64;
    let (mut feasible, mut paths) = (0, [0usize; 3]);
    for _ in 0..3000 {
        let pose = random_pose(&mut state);
        let reference = p.decision_reference(&pose) > p.threshold();
        feasible += usize::from(reference);
        for backend in Backend::ALL {
            let Some((pred, path)) = p.predict_certified_on(&pose, backend) else {
                continue;
            };
            assert_eq!(pred.feasible, reference, "{backend:?} ({path:?})");
            if backend == Backend::Auto {
                paths[path as usize] += 1;
            }
        }
    }
    eprintln!("{feasible} of 3000 feasible; fast / refined / reference answers: {paths:?}");
    assert!(feasible > 1000 && feasible < 2000, "{feasible} feasible");
    assert!(paths[0] > 2500, "{paths:?}");
}
