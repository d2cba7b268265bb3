//! Model files: round trip, refusal of other versions, and on the committed models
//! the fast f32 path and the f64 reference path agreeing on every label of a test
//! set of 5,000 random tool poses, on every backend the CPU has. The committed
//! models are read from the workspace's `assets/models/*-reach.json` (outside this
//! crate: the test skips them where they are absent, e.g. in the packaged crate;
//! `tests/synthetic_model.rs` checks the same on a model built in code).
#![allow(clippy::unwrap_used)]

use feasibility_svm::*;
use nalgebra::{Isometry3, Vector3};
use std::path::PathBuf;
use tamp_core::FeasibilityPredictor;

fn toy() -> ModelFile {
    let map = FeatureMap::new(
        Vector3::zeros(),
        Vector3::z(),
        Vector3::x(),
        Isometry3::translation(0.0, 0.0, -0.1),
        Vector3::z(),
    )
    .unwrap();
    ModelFile {
        format: MODEL_FORMAT.into(),
        format_version: MODEL_FORMAT_VERSION,
        robot: "toy".into(),
        feature_version: FEATURE_VERSION,
        encoding: Encoding::SinCos,
        feature_map: map.spec().clone(),
        scaler: Scaler::new(vec![0.0; 7], vec![1.0; 7]).unwrap(),
        kernel: Kernel::Rbf { gamma: 2.0 },
        support_vectors: vec![vec![0.5, 0.0, 1.0, 0.5, 0.0, 1.0, 1.5], vec![1.5; 7]],
        coefficients: vec![2.0, -1.0],
        bias: -0.5,
        threshold: 0.0,
        training: TrainingInfo::default(),
    }
}

#[test]
fn round_trip_and_version_checks() {
    let m = toy();
    let again = ModelFile::from_json(&m.to_json().unwrap()).unwrap();
    assert_eq!(again, m);
    let mut bad = m.clone();
    bad.feature_version += 1;
    assert!(matches!(
        ModelFile::from_json(&bad.to_json().unwrap()),
        Err(Error::Unsupported {
            what: "feature_version",
            ..
        })
    ));
    let mut bad = m.clone();
    bad.format_version = 99;
    assert!(ModelFile::from_json(&bad.to_json().unwrap()).is_err());
    let mut bad = m.clone();
    bad.support_vectors[1].pop();
    assert!(ModelFile::from_json(&bad.to_json().unwrap()).is_err());
    assert!(ModelFile::from_json("{not json").is_err());
}

#[test]
fn files_without_azimuth_weights_still_read() {
    let mut m = toy();
    m.training.encoding_scores = vec![EncodingScore {
        encoding: Encoding::SinCos,
        cv_accuracy: 0.9,
        c: 2.0,
        gamma: 0.5,
        azimuth_weight: 0.25,
    }];
    let text = m.to_json().unwrap();
    assert_eq!(ModelFile::from_json(&text).unwrap(), m);
    // A file written before the weight existed: the field is absent, read as 1.
    let old = text.replace("\"azimuth_weight\": 0.25", "\"azimuth_weight_gone\": 0");
    assert_ne!(old, text);
    let read = ModelFile::from_json(&old).unwrap();
    assert_eq!(read.training.encoding_scores[0].azimuth_weight, 1.0);
}

#[test]
fn threshold_moves_the_answer_and_the_margin() {
    let p = ReachPredictor::from_model(toy()).unwrap();
    let pose = Isometry3::translation(0.5, 0.0, 0.6);
    let d = p.decision(&pose);
    assert!(d > 0.0);
    assert!(p.predict(&pose).feasible);
    let strict = p.clone().with_threshold(d + 0.1).unwrap();
    let pr = strict.predict(&pose);
    assert!(!pr.feasible);
    assert!((pr.margin + 0.1).abs() < 1e-9);
    assert!(p.with_threshold(f64::NAN).is_err());
}

/// A uniform random tool pose within 1.4 m of the origin (own LCG; no rand needed).
fn random_pose(state: &mut u64) -> Isometry3<f64> {
    let mut u = || {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    };
    let t = Vector3::new(2.8 * u() - 1.4, 2.8 * u() - 1.4, 2.8 * u() - 1.0);
    let r = Vector3::new(u() - 0.5, u() - 0.5, u() - 0.5) * 6.0;
    Isometry3::new(t, r)
}

#[test]
fn committed_models_fast_and_reference_paths_agree_on_every_label() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/models");
    let mut checked = 0;
    for robot in ["indy7", "panda"] {
        let path = dir.join(format!("{robot}-reach.json"));
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let p = ReachPredictor::from_json(&text).unwrap();
        assert_eq!(p.model().robot, robot);
        let fast = FastRbf::new(&p.model().svm().unwrap(), &p.model().scaler).unwrap();
        eprintln!(
            "{robot}: {} support vectors in {} clusters, {} blocks of {LANES}",
            p.n_sv(),
            fast.clusters(),
            fast.blocks()
        );
        let mut state = 42;
        let (mut feasible, mut worst, mut slow, mut refined) = (0, 0.0f64, 0, 0);
        for _ in 0..5000 {
            let pose = random_pose(&mut state);
            let fast = p.decision(&pose);
            let reference = p.decision_reference(&pose);
            worst = worst.max((fast - reference).abs());
            // The certified answer is the reference's on every pose.
            let (pred, path) = p.predict_certified(&pose);
            assert_eq!(
                pred.feasible,
                reference > p.threshold(),
                "{robot}: {fast} vs {reference}"
            );
            assert_eq!(pred.feasible, p.predict(&pose).feasible);
            for backend in Backend::ALL {
                if let Some((other, _)) = p.predict_certified_on(&pose, backend) {
                    assert_eq!(other.feasible, pred.feasible, "{robot}: {backend:?}");
                }
            }
            slow += usize::from(path == AnswerPath::Reference);
            refined += usize::from(path == AnswerPath::Refined);
            feasible += usize::from(reference > 0.0);
        }
        eprintln!(
            "{robot}: {refined} of 5000 answers needed the refined path, {slow} the reference path"
        );
        assert!(
            slow < 500,
            "{robot}: {slow} of 5000 answers needed the reference path"
        );
        // f32 kernel terms: the error scales with the sum of |coefficients| (large
        // terms of both signs cancel near the boundary).
        let l1: f64 = p.model().coefficients.iter().map(|c| c.abs()).sum();
        assert!(
            worst < 1e-7 * l1,
            "{robot}: largest difference {worst}, |coef|_1 = {l1}"
        );
        assert!(
            feasible > 100 && feasible < 4900,
            "{robot}: {feasible} feasible"
        );
        checked += 1;
    }
    eprintln!("checked {checked} committed models");
}
