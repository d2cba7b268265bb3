//! `cargo xtask kin`: inspect a robot model. Prints one JSON object with the joint
//! names, the pose of one frame, its world-aligned Jacobian, the mass matrix, gravity
//! and Coriolis torques at the given `q` (and `qd`, zero when not given), so that anyone
//! can cross-check kin-urdf against another library (Pinocchio's `pin_check.py`).
//! Gravity is -9.81 m/s^2 along the root's z; no armature.

use anyhow::{Context, Result, bail};
use kin_urdf::RobotModel;
use nalgebra::{DMatrix, DVector, Matrix6xX};
use serde_json::{Value, json};
use std::path::PathBuf;
use tamp_core::{Dynamics, Kinematics};

/// Arguments of `cargo xtask kin`.
#[derive(clap::Args)]
pub struct Args {
    /// The URDF file.
    pub urdf: PathBuf,
    /// The link whose frame is reported.
    #[arg(long)]
    pub frame: String,
    /// Joint positions, comma-separated.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub q: Vec<f64>,
    /// Joint velocities, comma-separated (zero when not given).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub qd: Vec<f64>,
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let report = compute(&args)?;
    outln!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// The JSON report for `args`.
pub fn compute(args: &Args) -> Result<Value> {
    let model = RobotModel::from_urdf_file(&args.urdf)
        .with_context(|| format!("loading `{}`", args.urdf.display()))?;
    let n = model.dof();
    let link = model.link_index(&args.frame).with_context(|| {
        format!(
            "`{}` is not a link of `{}`; links: {}",
            args.frame,
            args.urdf.display(),
            model.link_names().join(", ")
        )
    })?;
    if args.q.len() != n {
        bail!(
            "--q has {} values but the model has {n} joints ({})",
            args.q.len(),
            model.joint_names().join(", ")
        );
    }
    let qd = if args.qd.is_empty() {
        vec![0.0; n]
    } else {
        args.qd.clone()
    };
    if qd.len() != n {
        bail!("--qd has {} values but the model has {n} joints", qd.len());
    }
    if let Some(i) = args.q.iter().chain(&qd).position(|x| !x.is_finite()) {
        bail!("value {} of --q/--qd is not a finite number", i + 1);
    }
    let pose = model.link_pose(&args.q, link)?;
    let mut jac = Matrix6xX::zeros(n);
    model.jacobian(&args.q, link, &mut jac)?;
    let mut m = DMatrix::zeros(n, n);
    model.mass_matrix(&args.q, &mut m)?;
    let mut g = DVector::zeros(n);
    model.gravity(&args.q, &mut g)?;
    let mut c = DVector::zeros(n);
    model.coriolis(&args.q, &qd, &mut c)?;
    let r = pose.rotation.to_rotation_matrix();
    let rot: Vec<Vec<f64>> = (0..3)
        .map(|i| (0..3).map(|j| r[(i, j)]).collect())
        .collect();
    let jrows: Vec<Vec<f64>> = (0..6)
        .map(|r| jac.row(r).iter().copied().collect())
        .collect();
    Ok(json!({
        "joint_names": model.joint_names(),
        "frame": args.frame,
        "frame_pose": {
            "p": pose.translation.vector.iter().copied().collect::<Vec<f64>>(),
            "R": rot,
        },
        "jacobian": jrows,
        "mass_matrix": rows(&m),
        "gravity": g.iter().copied().collect::<Vec<f64>>(),
        "coriolis": c.iter().copied().collect::<Vec<f64>>(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wiper() -> PathBuf {
        crate::repo_root().join("crates/kin-urdf/tests/fixtures/wiper_arm6.urdf")
    }

    fn args(urdf: PathBuf, frame: &str, q: Vec<f64>, qd: Vec<f64>) -> Args {
        Args {
            urdf,
            frame: frame.into(),
            q,
            qd,
        }
    }

    #[test]
    fn report_matches_the_pinocchio_fixture() {
        let fixture: Value = serde_json::from_str(
            &std::fs::read_to_string(
                crate::repo_root().join("crates/kin-urdf/tests/fixtures/wiper_arm6.json"),
            )
            .expect("fixture"),
        )
        .expect("json");
        let s = &fixture["samples"][0];
        let vec = |v: &Value| -> Vec<f64> {
            v.as_array()
                .expect("array")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        };
        let q = vec(&s["q"]);
        let qd = vec(&s["v"]);
        let out = compute(&args(wiper(), "wiper_pad", q, qd)).expect("report");
        assert_eq!(out["joint_names"].as_array().expect("names").len(), 6);
        let close = |a: &Value, b: &Value| {
            let (a, b) = (vec(a), vec(b));
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-9, "{x} vs {y}");
            }
        };
        close(&out["gravity"], &s["g"]);
        close(&out["coriolis"], &s["Cv"]);
        close(&out["frame_pose"]["p"], &s["frame_pose"]["p"]);
        for r in 0..6 {
            close(&out["jacobian"][r], &s["J_world_aligned"][r]);
            close(&out["mass_matrix"][r], &s["M"][r]);
        }
        for r in 0..3 {
            close(&out["frame_pose"]["R"][r], &s["frame_pose"]["R"][r]);
        }
        // qd defaults to zero: no Coriolis torque.
        let out = compute(&args(wiper(), "link3", vec(&s["q"]), vec![])).expect("report");
        assert!(vec(&out["coriolis"]).iter().all(|x| *x == 0.0));
    }

    #[test]
    fn bad_arguments_are_clear_errors() {
        let e = compute(&args(wiper(), "wiper_pad", vec![0.0; 5], vec![])).expect_err("q");
        assert!(e.to_string().contains("--q has 5 values"), "{e}");
        let e = compute(&args(wiper(), "nope", vec![0.0; 6], vec![])).expect_err("frame");
        assert!(e.to_string().contains("not a link"), "{e}");
        let e = compute(&args(wiper(), "wiper_pad", vec![0.0; 6], vec![1.0])).expect_err("qd");
        assert!(e.to_string().contains("--qd"), "{e}");
        let e = compute(&args(
            wiper(),
            "wiper_pad",
            vec![0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0],
            vec![],
        ))
        .expect_err("nan");
        assert!(e.to_string().contains("finite"), "{e}");
        let e = compute(&args("/no/such.urdf".into(), "a", vec![], vec![])).expect_err("file");
        assert!(format!("{e:#}").contains("/no/such.urdf"), "{e:#}");
    }
}
