//! Small dense linear algebra without allocation, for the hot loops of controllers,
//! simulators and projections: Cholesky factorisation and solve in place.

use nalgebra::{DMatrix, DVector};

/// Factors the symmetric positive definite `a` (lower triangle read) into its Cholesky
/// factor `L` (lower triangle written, upper left untouched). Returns `false` when `a`
/// is not positive definite.
///
/// ```
/// use nalgebra::{DMatrix, DVector};
/// use tamp_core::linalg::{cholesky_in_place, cholesky_solve};
/// let a = DMatrix::from_row_slice(2, 2, &[4.0, 1.0, 1.0, 3.0]);
/// let mut l = a.clone();
/// assert!(cholesky_in_place(&mut l));
/// let mut x = DVector::from_column_slice(&[1.0, 2.0]);
/// cholesky_solve(&l, &mut x);
/// assert!((&a * &x - DVector::from_column_slice(&[1.0, 2.0])).norm() < 1e-12);
/// ```
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solves `L L^T x = b` in place, `l` from [`cholesky_in_place`].
pub fn cholesky_solve(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_spd_system() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let b = DVector::from_column_slice(&[1.0, -2.0, 0.5]);
        let mut l = a.clone();
        assert!(cholesky_in_place(&mut l));
        let mut x = b.clone();
        cholesky_solve(&l, &mut x);
        assert!((&a * &x - &b).norm() < 1e-13);
    }

    #[test]
    fn cholesky_rejects_an_indefinite_matrix() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_in_place(&mut a));
    }
}
