//! Runs one operation N times on the Panda, for `perf stat -e task-clock` (CPU time of
//! this process only, so a loaded machine does not inflate it the way wall-clock
//! benches are inflated): `cpu_time <op> <n>` with op one of fk7, fk9, jac7, jac9,
//! rnea7, rnea9, crba7, crba9, fd7, gravity7, ik7. Subtract a run with n = 0.

use kin_urdf::{IkConfig, IkSolver, RobotModel};
use nalgebra::{DMatrix, DVector, Matrix6xX};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use std::hint::black_box;
use tamp_core::{Dynamics, InverseKinematics, Kinematics, Pose};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let op = args.get(1).map(String::as_str).unwrap_or("fk9");
    let n: usize = args
        .get(2)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(1_000_000);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/robots/panda/panda.urdf");
    let full = RobotModel::from_urdf_file(path)?;
    let arm =
        full.with_locked_joints(&[("panda_finger_joint1", 0.04), ("panda_finger_joint2", 0.04)])?;
    let m = if op.ends_with('9') { &full } else { &arm };
    let dof = m.dof();
    let tcp = m.link_id("panda_hand_tcp")?;
    let mut rng = Pcg64::seed_from_u64(1);
    let qs: Vec<Vec<f64>> = (0..64)
        .map(|_| {
            m.joint_limits()
                .iter()
                .map(|l| rng.random_range(l.lower..l.upper))
                .collect()
        })
        .collect();
    let qd: Vec<f64> = (0..dof).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut poses = vec![Pose::identity(); m.num_links()];
    let mut jac = Matrix6xX::zeros(dof);
    let mut mm = DMatrix::zeros(dof, dof);
    let mut tau = DVector::zeros(dof);
    let targets: Vec<Pose> = qs
        .iter()
        .map(|q| m.link_pose(q, tcp))
        .collect::<Result<_, _>>()?;
    let ik = IkSolver::new(arm.clone(), "panda_hand_tcp", IkConfig::default())?;
    let mut acc = 0.0;
    for i in 0..n {
        let q = black_box(&qs[i % 64]);
        match op {
            "fk7" | "fk9" => {
                m.link_poses(q, &mut poses)?;
                acc += poses[tcp].translation.x;
            }
            "jac7" | "jac9" => {
                m.jacobian(q, tcp, &mut jac)?;
                acc += jac[(0, 0)];
            }
            "rnea7" | "rnea9" => {
                m.inverse_dynamics(q, &qd, &qd, &mut tau)?;
                acc += tau[0];
            }
            "gravity7" | "gravity9" => {
                m.gravity(q, &mut tau)?;
                acc += tau[0];
            }
            "crba7" | "crba9" => {
                m.mass_matrix(q, &mut mm)?;
                acc += mm[(0, 0)];
            }
            "fd7" | "fd9" => {
                m.forward_dynamics(q, &qd, &qd, &mut tau)?;
                acc += tau[0];
            }
            "ik7" => {
                if let Ok(s) = ik.solve(&targets[i % 64], None, &mut rng) {
                    acc += s.q[0];
                }
            }
            _ => return Err(format!("unknown op {op}").into()),
        }
    }
    println!("{op} {n} {acc}");
    Ok(())
}
