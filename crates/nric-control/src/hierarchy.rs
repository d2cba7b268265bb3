//! The two-level hierarchy of eq. (6): a one-dimensional force task on the contact
//! normal (priority 1) and joint tracking in its inertia-weighted null space (priority 2).
//!
//! With `J1 = n^T J_v` (1 x dof) and the nominal mass matrix `M`:
//! `J1^M = M^-1 J1^T (J1 M^-1 J1^T)^-1` (the dynamically consistent pseudo-inverse) and
//! `N = I - J1^M J1`, which equals `Z2^T Jbar2` with `Jbar2 = (Z2 M Z2^T)^-1 Z2 M` for any
//! basis `Z2` (rows) of the null space of `J1`. The combined acceleration is
//! `qdd' = J1^M pdd1 + N qdd`. `N M^-1 J1^T = 0`: a force along the normal cannot
//! disturb the joint task.
//!
//! The functions here allocate and are meant for analysis and tests; the controller's
//! per-tick path uses [`combine_in_place`] on preallocated buffers.

use crate::linalg::{cholesky_in_place, cholesky_solve};
use crate::{Error, Result};
use nalgebra::{DMatrix, DVector};

fn factor(m: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let mut l = m.clone();
    if m.nrows() != m.ncols() || !cholesky_in_place(&mut l) {
        return Err(Error::MassMatrixNotPositiveDefinite);
    }
    Ok(l)
}

/// The inertia-weighted pseudo-inverse `J1^M = M^-1 J1^T (J1 M^-1 J1^T)^-1` of the row
/// `j1` (given as a column vector of length dof).
pub fn inertia_weighted_pinv(m: &DMatrix<f64>, j1: &DVector<f64>) -> Result<DVector<f64>> {
    let l = factor(m)?;
    let mut x = j1.clone();
    cholesky_solve(&l, &mut x);
    let s = j1.dot(&x);
    if s.is_nan() || s.abs() <= 1e-12 {
        return Err(Error::SingularContactJacobian { value: s });
    }
    Ok(x / s)
}

/// The null-space projector `N = I - J1^M J1` (dof x dof).
pub fn null_space_projector(m: &DMatrix<f64>, j1: &DVector<f64>) -> Result<DMatrix<f64>> {
    let pinv = inertia_weighted_pinv(m, j1)?;
    let n = m.nrows();
    Ok(DMatrix::identity(n, n) - &pinv * j1.transpose())
}

/// The same projector built from an explicit null-space basis: `Z2^T (Z2 M Z2^T)^-1 Z2 M`,
/// `z2` with `dof - 1` rows spanning the null space of `J1`.
pub fn null_space_projector_from_basis(
    m: &DMatrix<f64>,
    z2: &DMatrix<f64>,
) -> Result<DMatrix<f64>> {
    let zmz = z2 * m * z2.transpose();
    let l = factor(&zmz)?;
    let zm = z2 * m;
    let mut jbar2 = DMatrix::zeros(zm.nrows(), zm.ncols());
    for c in 0..zm.ncols() {
        let mut col = zm.column(c).into_owned();
        cholesky_solve(&l, &mut col);
        jbar2.set_column(c, &col);
    }
    Ok(z2.transpose() * jbar2)
}

/// The combined acceleration, in place: `qdd <- qdd + alpha J1^M (pdd1 - J1 qdd)`, which
/// for `alpha = 1` is `J1^M pdd1 + N qdd`; `alpha` in `[0, 1]` blends from free motion
/// (0) to the full hierarchy (1) without a jump.
///
/// `l` is the Cholesky factor of `M` (lower), `scratch` a buffer of length dof. Returns
/// `J1 M^-1 J1^T`.
pub fn combine_in_place(
    l: &DMatrix<f64>,
    j1: &DVector<f64>,
    pdd1: f64,
    alpha: f64,
    scratch: &mut DVector<f64>,
    qdd: &mut DVector<f64>,
) -> Result<f64> {
    scratch.copy_from(j1);
    cholesky_solve(l, scratch);
    let s = j1.dot(scratch);
    if s.is_nan() || s.abs() <= 1e-12 {
        return Err(Error::SingularContactJacobian { value: s });
    }
    let gain = alpha * (pdd1 - j1.dot(qdd)) / s;
    qdd.axpy(gain, scratch, 1.0);
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SymmetricEigen;
    use tamp_core::{Dynamics, Kinematics, testing::TwoLinkArm};

    /// A well-conditioned SPD 4x4 mass matrix and a contact row.
    fn system() -> (DMatrix<f64>, DVector<f64>) {
        let a = DMatrix::from_fn(4, 4, |i, j| {
            ((i * 7 + j * 3) % 5) as f64 * 0.1 + if i == j { 1.0 } else { 0.0 }
        });
        let m = &a * a.transpose() + DMatrix::identity(4, 4) * 0.5;
        let j1 = DVector::from_column_slice(&[0.3, -1.2, 0.7, 0.05]);
        (m, j1)
    }

    /// Rows spanning the null space of `j1`: the eigenvectors of `I - j j^T / |j|^2`
    /// with eigenvalue 1, optionally mixed by an invertible matrix.
    fn basis(j1: &DVector<f64>, mix: Option<&DMatrix<f64>>) -> DMatrix<f64> {
        let n = j1.len();
        let p = DMatrix::identity(n, n) - j1 * j1.transpose() / j1.norm_squared();
        let eig = SymmetricEigen::new(p);
        let mut z = DMatrix::zeros(n - 1, n);
        let mut r = 0;
        for k in 0..n {
            if eig.eigenvalues[k] > 0.5 {
                z.set_row(r, &eig.eigenvectors.column(k).transpose());
                r += 1;
            }
        }
        match mix {
            Some(a) => a * z,
            None => z,
        }
    }

    #[test]
    fn pinv_is_a_right_inverse_of_j1() {
        let (m, j1) = system();
        let p = inertia_weighted_pinv(&m, &j1).unwrap();
        assert!((j1.dot(&p) - 1.0).abs() < 1e-13);
    }

    #[test]
    fn contact_force_cannot_enter_the_null_space() {
        let (m, j1) = system();
        let n = null_space_projector(&m, &j1).unwrap();
        let minv_j = m.clone().try_inverse().unwrap() * &j1;
        assert!((&n * minv_j).amax() < 1e-13);
        // and N annihilates nothing the joint task needs: J1 N = 0, N N = N
        assert!((j1.transpose() * &n).amax() < 1e-13);
        assert!((&n * &n - &n).amax() < 1e-12);
    }

    #[test]
    fn projector_is_independent_of_the_null_space_basis() {
        let (m, j1) = system();
        let n_direct = null_space_projector(&m, &j1).unwrap();
        let z_a = basis(&j1, None);
        let mix = DMatrix::from_row_slice(3, 3, &[2.0, 0.3, -1.0, 0.1, 1.5, 0.4, -0.7, 0.2, 0.9]);
        let z_b = basis(&j1, Some(&mix));
        assert!((&z_b * &j1).amax() < 1e-12);
        let n_a = null_space_projector_from_basis(&m, &z_a).unwrap();
        let n_b = null_space_projector_from_basis(&m, &z_b).unwrap();
        assert!((&n_a - &n_direct).amax() < 1e-12, "{n_a} vs {n_direct}");
        assert!((&n_b - &n_direct).amax() < 1e-12);
    }

    #[test]
    fn in_place_combination_matches_the_projector_form() {
        let arm = TwoLinkArm::new([0.7, 0.5], [2.0, 1.5], 9.81);
        let q = [0.4, 0.9];
        let mut m = DMatrix::zeros(2, 2);
        arm.mass_matrix(&q, &mut m).unwrap();
        let mut jac = nalgebra::Matrix6xX::zeros(2);
        arm.jacobian(&q, 3, &mut jac).unwrap();
        let normal = nalgebra::Vector3::new(0.0, 1.0, 0.0);
        let j1 =
            DVector::from_iterator(2, (0..2).map(|c| normal.dot(&jac.fixed_view::<3, 1>(0, c))));
        let qdd0 = DVector::from_column_slice(&[0.8, -1.7]);
        let pdd1 = -0.35;
        let expected = inertia_weighted_pinv(&m, &j1).unwrap() * pdd1
            + null_space_projector(&m, &j1).unwrap() * &qdd0;
        let mut l = m.clone();
        assert!(cholesky_in_place(&mut l));
        let mut qdd = qdd0.clone();
        let mut scratch = DVector::zeros(2);
        combine_in_place(&l, &j1, pdd1, 1.0, &mut scratch, &mut qdd).unwrap();
        assert!((&qdd - &expected).amax() < 1e-12);
        // the task acceleration is met exactly
        assert!((j1.dot(&qdd) - pdd1).abs() < 1e-12);
        // alpha = 0 leaves free motion untouched
        let mut free = qdd0.clone();
        combine_in_place(&l, &j1, pdd1, 0.0, &mut scratch, &mut free).unwrap();
        assert_eq!(free, qdd0);
    }

    #[test]
    fn a_vanishing_contact_row_is_a_typed_error() {
        let (m, _) = system();
        let z = DVector::zeros(4);
        assert!(matches!(
            inertia_weighted_pinv(&m, &z),
            Err(Error::SingularContactJacobian { .. })
        ));
    }
}
