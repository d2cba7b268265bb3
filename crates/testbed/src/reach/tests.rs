//! Tests of the labelling and training pipeline.

use super::data::*;
use super::label::*;
use super::options::*;
use super::train::*;
use super::*;
use feasibility_svm::FeatureMap;
use kin_urdf::RobotModel;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use svm_train::{GridPoint, SvcParams};
use tamp_core::planning::uniform01;
use tamp_core::{Kinematics, Pose};

/// Feasible when the tool is within 0.8 m of the origin.
struct BallLabeller;
impl Labeller for BallLabeller {
    fn label(&self, p: &Pose, _rng: &mut Pcg64) -> bool {
        p.translation.vector.norm() < 0.8
    }
}

#[test]
fn labelling_resumes_without_relabelling_and_is_deterministic() -> Result<()> {
    let dir = std::env::temp_dir().join(format!("train-svm-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let path = dir.join("labels.csv");
    let _ = std::fs::remove_file(&path);
    let c = Vector3::zeros();
    let first = label_range(
        "t",
        &SamplingBall {
            centre: c,
            radius: 1.2,
        },
        &BallLabeller,
        3,
        0..300,
        &path,
        &crate::NoProgress,
    )?;
    let again = label_range(
        "t",
        &SamplingBall {
            centre: c,
            radius: 1.2,
        },
        &BallLabeller,
        3,
        0..500,
        &path,
        &crate::NoProgress,
    )?;
    assert_eq!(again.len(), 500);
    for (a, b) in again[..300].iter().zip(&first) {
        assert_eq!(a.feasible, b.feasible);
        assert!((a.pose.translation.vector - b.pose.translation.vector).norm() < 1e-15);
        assert!(a.pose.rotation.angle_to(&b.pose.rotation) < 1e-12);
    }
    let lines = std::fs::read_to_string(&path)?.lines().count();
    assert_eq!(lines, 501, "header + 500 samples, none labelled twice");
    let fresh = dir.join("fresh.csv");
    let _ = std::fs::remove_file(&fresh);
    let direct = label_range(
        "t",
        &SamplingBall {
            centre: c,
            radius: 1.2,
        },
        &BallLabeller,
        3,
        0..500,
        &fresh,
        &crate::NoProgress,
    )?;
    for (a, b) in direct.iter().zip(&again) {
        assert_eq!(a.feasible, b.feasible);
        assert!((a.pose.translation.vector - b.pose.translation.vector).norm() < 1e-12);
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// Tool poses of random collision-free configurations are reachable: the
/// labeller must call (nearly) all of them feasible.
#[test]
fn labeller_accepts_poses_of_valid_configurations() -> Result<()> {
    use tamp_core::StateValidator;
    let root = crate::repo_root();
    let scene = Scene::from_file(root.join("assets/scenes/testbed.toml"))?;
    let args = TrainOptions {
        robot: "indy7".into(),
        samples: 0,
        test: 0,
        extra_samples: 0,
        seed: 1,
        out: None,
        models: None,
        json: None,
        data_dir: None,
        test_only: false,
        cv_subsample: 0,
        folds: 3,
        azimuth_weights: vec![1.0],
        fine_subsample: usize::MAX,
        max_log2_c: 10.0,
        encodings: Encoding::ALL.to_vec(),
        plan_timeout_ms: 200,
        ik_tries: Some(4),
        label_passes: 1,
        spin: Spin::Fixed,
        relabel_check: 0,
        label_only: false,
        edit: true,
        fine_candidates: 2,
        edit_gamma_factor: 1.0,
        holdout: 0,
        holdout_fit: 0,
        holdout_gamma_absolute: false,
        holdout_log2_gamma: vec![0.0],
        holdout_log2_c: vec![0.0],
        max_sv: 2200,
    };
    for name in ["indy7", "panda"] {
        let setup = setup_robot(name, &scene, &root, &args)?;
        let lab = &setup.labeller;
        let model = lab.ik.model();
        let tool = lab.ik.tool();
        let mut rng = Pcg64::seed_from_u64(11);
        let (mut n, mut ok) = (0, 0);
        let mut q = vec![0.0; model.dof()];
        while n < 400 {
            for (v, l) in q.iter_mut().zip(&lab.limits) {
                *v = l.lower + uniform01(&mut rng) * l.span();
            }
            if !lab.checker.is_valid(&q) {
                continue;
            }
            n += 1;
            let pose = model.link_pose(&q, tool)?;
            if lab.label(&pose, &mut rng) {
                ok += 1;
            }
        }
        eprintln!("{name}: {ok} of {n} reachable poses labelled feasible");
        assert!(
            ok * 100 >= n * 97,
            "{name}: {ok} of {n} reachable poses labelled feasible"
        );
    }
    Ok(())
}

/// A toy IK that reaches a pose only when the tool's x axis points up (z > 0.05):
/// the given pose (x axis horizontal) is reachable only at another angle of the
/// last joint, whose axis is the tool's y axis through a point 0.1 m along z.
/// `free` labels it feasible, `fixed` infeasible; spun targets keep the last
/// joint's position and the features; labels and draws repeat for a seed.
#[test]
fn free_spin_labels_poses_reachable_at_another_angle_of_the_last_joint() -> Result<()> {
    let tool_to_last = Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.1),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
    );
    let map = FeatureMap::new(
        Vector3::zeros(),
        Vector3::z(),
        Vector3::x(),
        tool_to_last,
        Vector3::z(),
    )?;
    let spin = LastAxisSpin::new(&map);
    let up = |p: &Pose| (p.rotation * Vector3::x()).z > 0.05;
    let given = Pose::translation(0.5, 0.1, 0.3);
    let upright = Pose::from_parts(
        Translation3::new(0.5, 0.1, 0.3),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -1.0),
    );
    assert!(!up(&given) && up(&upright));
    let last = map.last_joint_pose(&given).translation.vector;
    let f0 = map.features(&given).to_array();
    // Label with the toy IK, recording every target it was asked for.
    let label = |pose: &Pose, spin: Option<&LastAxisSpin>, seed: u64| {
        let mut targets: Vec<Pose> = Vec::new();
        let mut rng = sample_rng(seed, 0);
        let ok = label_by_planning(
            pose,
            3,
            8,
            spin,
            &mut rng,
            |t, _home, _rng| {
                targets.push(*t);
                up(t).then(Vec::new)
            },
            |_q, _rng| true,
        );
        (ok, targets)
    };
    for seed in 0..50 {
        let (free, targets) = label(&given, Some(&spin), seed);
        assert!(free, "seed {seed}: reachable at another spin");
        assert!(targets.len() >= 2, "the first try takes the pose as given");
        assert!(targets[0].translation.vector == given.translation.vector);
        assert!(targets[0].rotation.angle_to(&given.rotation) < 1e-12);
        for t in &targets {
            let p = map.last_joint_pose(t).translation.vector;
            assert!(
                (p - last).norm() < 1e-12,
                "spun about the last joint's origin"
            );
            for (a, b) in map.features(t).to_array().iter().zip(f0) {
                assert!((a - b).abs() < 1e-9, "the features do not see the spin");
            }
        }
        assert!(
            targets[1..]
                .iter()
                .any(|t| t.rotation.angle_to(&given.rotation) > 1e-3),
            "further tries are spun"
        );
        let (fixed, targets) = label(&given, None, seed);
        assert!(!fixed, "seed {seed}: not reachable as given");
        assert_eq!(
            targets.len(),
            24,
            "3 passes x 8 tries, all at the given pose"
        );
        assert!(
            targets
                .iter()
                .all(|t| t.rotation.angle_to(&given.rotation) < 1e-12)
        );
        // A pose reachable as given: one IK call under both definitions.
        assert_eq!(label(&upright, Some(&spin), seed).1.len(), 1);
        assert_eq!(label(&upright, None, seed).1.len(), 1);
        // Deterministic for a seed: the same label from the same draws.
        let (again, targets_again) = label(&given, Some(&spin), seed);
        let (_, targets) = label(&given, Some(&spin), seed);
        assert!(again);
        assert_eq!(targets, targets_again);
    }
    // A spin by 2 pi is the identity, by pi/2 turns the tool's x axis up.
    let full = spin.spun(&given, std::f64::consts::TAU);
    assert!(full.rotation.angle_to(&given.rotation) < 1e-9);
    assert!(
        up(&spin.spun(&given, std::f64::consts::FRAC_PI_2))
            != up(&spin.spun(&given, -std::f64::consts::FRAC_PI_2))
    );
    Ok(())
}

#[test]
fn passes_stop_at_the_first_success_and_name_their_files() {
    for (passes, succeed_at, want, calls) in [
        (3, 2, true, 2),
        (3, 9, false, 3),
        (0, 1, true, 1),
        (0, 2, false, 1),
    ] {
        let mut n = 0;
        let got = any_pass(passes, || {
            n += 1;
            n == succeed_at
        });
        assert_eq!(
            (got, n),
            (want, calls),
            "passes {passes}, success at {succeed_at}"
        );
    }
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: TrainOptions,
    }
    let mut args = <Cli as clap::Parser>::parse_from(["train-svm", "--seed", "4"]).args;
    assert_eq!(args.label_passes, 3);
    let dir = Path::new("d");
    assert_eq!(
        labels_file(dir, "panda", "labels", &args),
        dir.join("panda-labels-s4-p3-spin.csv")
    );
    let fixed = <Cli as clap::Parser>::parse_from(["train-svm", "--spin", "fixed"]).args;
    assert_eq!(
        labels_file(dir, "panda", "labels", &fixed),
        dir.join("panda-labels-s1-p3.csv")
    );
    args.label_passes = 1;
    assert_eq!(args.spin, Spin::Free);
    assert_eq!(args.ik_tries(), 8);
    assert_eq!(
        labels_file(dir, "panda", "labels", &args),
        dir.join("panda-labels-s4-spin.csv")
    );
    args.ik_tries = Some(4);
    assert_eq!(
        labels_file(dir, "panda", "labels", &args),
        dir.join("panda-labels-s4-t4-spin.csv")
    );
    // Fixed spin with 4 tries: the names the old labels have.
    args.spin = Spin::Fixed;
    assert_eq!(
        labels_file(dir, "panda", "labels", &args),
        dir.join("panda-labels-s4.csv")
    );
    args.ik_tries = None;
    assert_eq!(args.ik_tries(), 4);
    args.label_passes = 3;
    assert_eq!(
        labels_file(dir, "panda", "labels-test", &args),
        dir.join("panda-labels-test-s4-p3.csv")
    );
}

/// `--holdout` takes negative offsets, refuses to hold out everything, trains
/// on `--holdout-fit` rows and scores every candidate (the fine pick plus the
/// offsets), the wide kernel worse on the synthetic shell.
#[test]
fn holdout_stage_scores_the_offsets() -> Result<()> {
    #[derive(clap::Parser)]
    struct Cli {
        #[command(flatten)]
        args: TrainOptions,
    }
    let mut args = <Cli as clap::Parser>::parse_from([
        "train-svm",
        "--holdout",
        "400",
        "--holdout-log2-gamma",
        "-8,0",
        "--holdout-log2-c",
        "-1,0",
    ])
    .args;
    assert_eq!(args.holdout_log2_gamma, vec![-8.0, 0.0]);
    let data = svm_train::synthetic::reach_shell(1200, 5);
    let enc = Encoding::AxisVector;
    let x = data.encode(enc);
    let fine = GridPoint {
        log2_c: 6.0,
        log2_gamma: 0.0,
        cv_accuracy: 0.9,
    };
    let base = SvcParams::new(1.0, 1.0).check()?;
    let r = holdout_stage("t", enc, 1.0, &x, &data.labels, &fine, &base, &args)?;
    let got: Vec<(f64, f64)> = r
        .evaluated
        .iter()
        .map(|p| (p.log2_c, p.log2_gamma))
        .collect();
    assert_eq!(got, vec![(5.0, -8.0), (5.0, 0.0), (6.0, -8.0), (6.0, 0.0)]);
    assert_eq!(
        r.best().log2_gamma,
        0.0,
        "gamma 2^-8 is far too wide for the shell"
    );
    assert!(r.evaluated.iter().all(|p| p.accuracy.n == 400));
    assert_eq!(holdout_fit_size(1200, &args)?, 800);
    args.holdout_gamma_absolute = true;
    let fine_wide = GridPoint {
        log2_gamma: -5.0,
        ..fine
    };
    let r = holdout_stage("t", enc, 1.0, &x, &data.labels, &fine_wide, &base, &args)?;
    let got: Vec<f64> = r.evaluated.iter().map(|p| p.log2_gamma).collect();
    assert_eq!(got, vec![-8.0, 0.0, -8.0, 0.0], "absolute, not offsets");
    args.holdout_fit = 300;
    assert_eq!(holdout_fit_size(1200, &args)?, 300);
    args.holdout = 1200;
    assert!(holdout_stage("t", enc, 1.0, &x, &data.labels, &fine, &base, &args).is_err());
    Ok(())
}

#[test]
fn extra_samples_train_and_leave_the_test_set_alone() {
    let poses: Vec<LabelledPose> = (0..10)
        .map(|i| LabelledPose {
            pose: Pose::translation(f64::from(i), 0.0, 0.0),
            feasible: i % 2 == 0,
        })
        .collect();
    let x = |p: &[LabelledPose]| -> Vec<f64> {
        p.iter().map(|l| l.pose.translation.vector.x).collect()
    };
    let (train, test) = split_poses(&poses, 4, 2);
    assert_eq!(x(&train), vec![0.0, 1.0, 2.0, 3.0, 6.0, 7.0, 8.0, 9.0]);
    assert_eq!(x(test), vec![4.0, 5.0]);
    let (train, test) = split_poses(&poses[..6], 4, 2);
    assert_eq!(x(&train), vec![0.0, 1.0, 2.0, 3.0]);
    assert_eq!(x(test), vec![4.0, 5.0]);
    let (train, test) = split_poses(&poses[..3], 4, 2);
    assert_eq!((train.len(), test.len()), (3, 0));
}

#[test]
fn sampled_poses_fill_the_ball() {
    let mut rng = sample_rng(1, 0);
    let c = Vector3::new(0.0, 0.0, 0.3);
    let mut inside_half = 0;
    for _ in 0..4000 {
        let p = sample_pose(
            &SamplingBall {
                centre: c,
                radius: 1.0,
            },
            &mut rng,
        );
        let d = (p.translation.vector - c).norm();
        assert!(d <= 1.0 + 1e-12);
        assert!((p.rotation.norm() - 1.0).abs() < 1e-12);
        if d < 0.5 {
            inside_half += 1;
        }
    }
    // Uniform in volume: 1/8 of the samples within half the radius.
    assert!(
        (inside_half as f64 / 4000.0 - 0.125).abs() < 0.03,
        "{inside_half}"
    );
}

#[test]
fn feature_map_of_the_indy7_puts_the_first_axis_on_base_z() -> Result<()> {
    let root = crate::repo_root();
    let loaded = RobotModel::load(root.join("assets/robots/indy7/indy7.urdf"))?;
    let model = loaded.model;
    let tool = model.link_id("wiper_pad")?;
    let q = vec![0.1; model.dof()];
    let map = feature_map_of(&model, tool, &q)?;
    let s = map.spec();
    assert!((Vector3::from(s.axis_direction) - Vector3::z()).norm() < 1e-9);
    // The last joint's frame from the tool pose equals the link pose.
    let last = model.joint_link(model.dof() - 1).context("joint")?;
    let t_tool = model.link_pose(&q, tool)?;
    let t_last = model.link_pose(&q, last)?;
    let got = map.last_joint_pose(&t_tool);
    assert!((got.translation.vector - t_last.translation.vector).norm() < 1e-9);
    // Features are unchanged by the last joint's own angle.
    let mut q2 = q.clone();
    q2[model.dof() - 1] += 1.0;
    let f1 = map.features(&t_tool);
    let f2 = map.features(&model.link_pose(&q2, tool)?);
    for (a, b) in f1.to_array().iter().zip(f2.to_array()) {
        assert!((a - b).abs() < 1e-9, "{f1:?} {f2:?}");
    }
    Ok(())
}

#[test]
fn a_test_only_run_reads_the_models_and_writes_elsewhere() -> Result<()> {
    let root = Path::new("/repo");
    let committed = root.join("assets/models");
    let train = TrainOptions::default();
    assert_eq!(
        output_folders(&train, root),
        (committed.clone(), committed.clone())
    );
    let test = TrainOptions {
        test_only: true,
        ..TrainOptions::default()
    };
    let (out, models) = output_folders(&test, root);
    assert_eq!(models, committed);
    assert_eq!(out, root.join("target/train-svm/test-only"));
    let test = TrainOptions {
        test_only: true,
        models: Some("/elsewhere/models".into()),
        out: Some("/elsewhere/table".into()),
        ..TrainOptions::default()
    };
    assert_eq!(
        output_folders(&test, root),
        ("/elsewhere/table".into(), "/elsewhere/models".into())
    );
    // --models belongs to a test: a training with it is an error, before any work
    let train = TrainOptions {
        models: Some("/elsewhere/models".into()),
        ..TrainOptions::default()
    };
    let err = run(&train, root, &crate::NoProgress).expect_err("refused");
    assert!(format!("{err:#}").contains("--models"), "{err:#}");
    Ok(())
}
