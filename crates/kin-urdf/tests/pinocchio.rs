//! Cross-check against Pinocchio: fixtures made once by
//! `/work/shared/reference/pin_check.py` (no Python needed here). Every quantity must
//! match to 1e-9.

mod common;

use kin_urdf::RobotModel;
use nalgebra::{DMatrix, DVector, Matrix6xX};
use serde_json::Value;
use std::path::Path;
use tamp_core::{Dynamics, Kinematics};

const TOL: f64 = 1e-9;

fn vec_of(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn mat_of(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().expect("rows").iter().map(vec_of).collect()
}

fn close(what: &str, got: f64, want: f64, worst: &mut f64) {
    let err = (got - want).abs() / want.abs().max(1.0);
    *worst = worst.max(err);
    assert!(
        err <= TOL,
        "{what}: got {got}, Pinocchio {want} (err {err:e})"
    );
}

/// Checks every sample of `fixture` against `model`; returns the largest error seen.
fn check_fixture(model: &RobotModel, fixture: &Path) -> f64 {
    let text = std::fs::read_to_string(fixture).expect("fixture readable");
    let f: Value = serde_json::from_str(&text).expect("fixture is JSON");
    let names: Vec<String> = f["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|x| x.as_str().expect("name").to_owned())
        .collect();
    let n = model.dof();
    assert_eq!(names.len(), n, "joint count");
    // perm[i]: our index of Pinocchio's joint i.
    let perm: Vec<usize> = names
        .iter()
        .map(|nm| model.joint_index(nm).expect("joint exists"))
        .collect();
    assert_eq!(
        model.joint_names(),
        names.as_slice(),
        "joint order differs from Pinocchio's"
    );
    let gv = vec_of(&f["gravity"]);
    let model = model
        .with_gravity(nalgebra::Vector3::new(gv[0], gv[1], gv[2]))
        .expect("gravity");
    let frame = model
        .link_index(f["frame"].as_str().expect("frame"))
        .expect("frame is a link");
    let to_ours = |v: &[f64]| {
        let mut o = vec![0.0; n];
        for (i, &p) in perm.iter().enumerate() {
            o[p] = v[i];
        }
        o
    };
    let mut worst = 0.0f64;
    let samples = f["samples"].as_array().expect("samples");
    assert!(!samples.is_empty());
    for (si, s) in samples.iter().enumerate() {
        let q = to_ours(&vec_of(&s["q"]));
        let v = to_ours(&vec_of(&s["v"]));
        let a = to_ours(&vec_of(&s["a"]));
        let mut m = DMatrix::zeros(n, n);
        model.mass_matrix(&q, &mut m).expect("M");
        let m_ref = mat_of(&s["M"]);
        for i in 0..n {
            for j in 0..n {
                close(
                    &format!("#{si} M[{i}][{j}]"),
                    m[(perm[i], perm[j])],
                    m_ref[i][j],
                    &mut worst,
                );
            }
        }
        let mut out = DVector::zeros(n);
        for (key, what) in [("g", 0), ("Cv", 1), ("tau_rnea", 2), ("qdd_aba", 3)] {
            match what {
                0 => model.gravity(&q, &mut out).expect("g"),
                1 => model.coriolis(&q, &v, &mut out).expect("Cv"),
                2 => model.inverse_dynamics(&q, &v, &a, &mut out).expect("rnea"),
                _ => {
                    let tau = to_ours(&vec_of(&s["tau_rnea"]));
                    model.forward_dynamics(&q, &v, &tau, &mut out).expect("fd")
                }
            }
            let r = vec_of(&s[key]);
            for i in 0..n {
                close(&format!("#{si} {key}[{i}]"), out[perm[i]], r[i], &mut worst);
            }
        }
        let pose = model.link_pose(&q, frame).expect("pose");
        let p_ref = vec_of(&s["frame_pose"]["p"]);
        let r_ref = mat_of(&s["frame_pose"]["R"]);
        let rot = pose.rotation.to_rotation_matrix();
        for i in 0..3 {
            close(
                &format!("#{si} p[{i}]"),
                pose.translation.vector[i],
                p_ref[i],
                &mut worst,
            );
            for j in 0..3 {
                close(
                    &format!("#{si} R[{i}][{j}]"),
                    rot[(i, j)],
                    r_ref[i][j],
                    &mut worst,
                );
            }
        }
        let mut jac = Matrix6xX::zeros(n);
        model.jacobian(&q, frame, &mut jac).expect("J");
        let j_ref = mat_of(&s["J_world_aligned"]);
        for r in 0..6 {
            for i in 0..n {
                close(
                    &format!("#{si} J[{r}][{i}]"),
                    jac[(r, perm[i])],
                    j_ref[r][i],
                    &mut worst,
                );
            }
        }
    }
    worst
}

#[test]
fn wiper_arm6_matches_pinocchio() {
    let worst = check_fixture(
        &common::wiper_arm(),
        &common::fixtures().join("wiper_arm6.json"),
    );
    eprintln!("wiper_arm6: worst relative error {worst:e}");
}

fn asset_fixture(robot: &str) {
    let fixture = common::fixtures().join(format!("{robot}.json"));
    assert!(fixture.is_file(), "{} is missing", fixture.display());
    let model = common::asset_model(robot);
    let worst = check_fixture(&model, &fixture);
    eprintln!("{robot}: worst relative error {worst:e}");
}

#[test]
fn panda_matches_pinocchio() {
    asset_fixture("panda");
}

#[test]
fn indy7_matches_pinocchio() {
    asset_fixture("indy7");
}
