//! Checks for `Kinematics` and `Dynamics` implementations.

use crate::{Dynamics, Kinematics, Pose, Result};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};

/// Largest deviations found by [`check_jacobian_fd`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianReport {
    /// Max |J_lin - FD| over all entries.
    pub max_linear_error: f64,
    /// Max |J_ang - FD| over all entries.
    pub max_angular_error: f64,
}

impl JacobianReport {
    /// The larger of the two errors.
    pub fn max_error(&self) -> f64 {
        self.max_linear_error.max(self.max_angular_error)
    }
}

/// Rotation vector of a unit quaternion, accurate for tiny angles (no `acos`).
fn rotation_log(r: &nalgebra::UnitQuaternion<f64>) -> Vector3<f64> {
    let w = r.w;
    let v = if w < 0.0 { -r.imag() } else { r.imag() };
    let s = v.norm();
    if s < 1e-300 {
        return 2.0 * v;
    }
    v * (2.0 * s.atan2(w.abs()) / s)
}

/// Compares the frame Jacobian of `link` at `q` with central finite differences of the
/// link pose (step `h`): linear rows against the origin's displacement, angular rows
/// against `log(R(q+h e_i) R(q-h e_i)^T) / 2h`.
pub fn check_jacobian_fd<K: Kinematics + ?Sized>(
    model: &K,
    q: &[f64],
    link: usize,
    h: f64,
) -> Result<JacobianReport> {
    let n = model.dof();
    let mut jac = Matrix6xX::zeros(n);
    model.jacobian(q, link, &mut jac)?;
    let mut poses = vec![Pose::identity(); model.num_links()];
    let mut report = JacobianReport {
        max_linear_error: 0.0,
        max_angular_error: 0.0,
    };
    let mut qp = q.to_vec();
    for i in 0..n {
        qp[i] = q[i] + h;
        model.link_poses(&qp, &mut poses)?;
        let plus = poses[link];
        qp[i] = q[i] - h;
        model.link_poses(&qp, &mut poses)?;
        let minus = poses[link];
        qp[i] = q[i];
        let dp = (plus.translation.vector - minus.translation.vector) / (2.0 * h);
        let dr = rotation_log(&(plus.rotation * minus.rotation.inverse())) / (2.0 * h);
        for r in 0..3 {
            report.max_linear_error = report.max_linear_error.max((jac[(r, i)] - dp[r]).abs());
            report.max_angular_error = report
                .max_angular_error
                .max((jac[(r + 3, i)] - dr[r]).abs());
        }
    }
    Ok(report)
}

/// Residuals of the rigid-body identities found by [`check_dynamics_identities`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsReport {
    /// Max |M - M^T|.
    pub mass_asymmetry: f64,
    /// Smallest eigenvalue of M (must be > 0).
    pub mass_min_eigenvalue: f64,
    /// Max |RNEA(q, qd, qdd) - (M qdd + C qd + g)|.
    pub rnea_residual: f64,
    /// Max |FD(q, qd, RNEA(q, qd, qdd)) - qdd|.
    pub forward_residual: f64,
    /// |qd^T (Mdot - 2C) qd|, Mdot by central differences along qd (step `h`).
    pub passivity_residual: f64,
}

/// Checks M symmetric positive definite, RNEA = M qdd + C qd + g, forward dynamics
/// inverting RNEA, and qd^T (Mdot - 2C) qd = 0 (Mdot by finite differences, step `h`).
pub fn check_dynamics_identities<D: Dynamics + ?Sized>(
    model: &D,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    h: f64,
) -> Result<DynamicsReport> {
    let n = model.dof();
    let mut m = DMatrix::zeros(n, n);
    model.mass_matrix(q, &mut m)?;
    let mass_asymmetry = (&m - m.transpose()).amax();
    let mass_min_eigenvalue = m
        .clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let mut tau = DVector::zeros(n);
    model.inverse_dynamics(q, qd, qdd, &mut tau)?;
    let mut c = DVector::zeros(n);
    model.coriolis(q, qd, &mut c)?;
    let mut g = DVector::zeros(n);
    model.gravity(q, &mut g)?;
    let qdd_v = DVector::from_column_slice(qdd);
    let rnea_residual = (&tau - (&m * &qdd_v + &c + &g)).amax();
    let mut qdd_fd = DVector::zeros(n);
    model.forward_dynamics(q, qd, tau.as_slice(), &mut qdd_fd)?;
    let forward_residual = (qdd_fd - qdd_v).amax();
    // qd^T Mdot qd with Mdot = dM/dt along qd.
    let qd_v = DVector::from_column_slice(qd);
    let qp: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + h * b).collect();
    let qm: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - h * b).collect();
    let mut mp = DMatrix::zeros(n, n);
    let mut mm = DMatrix::zeros(n, n);
    model.mass_matrix(&qp, &mut mp)?;
    model.mass_matrix(&qm, &mut mm)?;
    let mdot = (mp - mm) / (2.0 * h);
    let passivity_residual = ((qd_v.transpose() * mdot * &qd_v)[0] - 2.0 * qd_v.dot(&c)).abs();
    Ok(DynamicsReport {
        mass_asymmetry,
        mass_min_eigenvalue,
        rnea_residual,
        forward_residual,
        passivity_residual,
    })
}
