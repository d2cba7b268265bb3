//! Rigid-body dynamics on the folded body tree (Featherstone's algorithms in body
//! coordinates): RNEA for inverse dynamics, gravity and bias forces, CRBA for the mass
//! matrix, and forward dynamics by an in-place Cholesky solve of `M qdd = tau - b`.
//!
//! Spatial vectors are pairs of 3-vectors (angular, linear); per-body temporaries live
//! in a thread-local scratch that grows once, so no call allocates after the first.

#![allow(clippy::needless_range_loop)] // index loops mirror the textbook algorithms

use crate::model::{RobotModel, SpatialInertia};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::cell::RefCell;
use tamp_core::error::check_vector;

/// Per-thread temporaries of the dynamics algorithms.
#[derive(Default)]
pub(crate) struct Scratch {
    rot: Vec<Matrix3<f64>>,
    pos: Vec<Vector3<f64>>,
    w: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    aw: Vec<Vector3<f64>>,
    av: Vec<Vector3<f64>>,
    fnn: Vec<Vector3<f64>>,
    ff: Vec<Vector3<f64>>,
    ic: Vec<SpatialInertia>,
    mat: Vec<f64>,
    vec: Vec<f64>,
}

impl Scratch {
    fn ensure(&mut self, nb: usize) {
        if self.rot.len() < nb {
            self.rot.resize(nb, Matrix3::identity());
            self.pos.resize(nb, Vector3::zeros());
            self.w.resize(nb, Vector3::zeros());
            self.v.resize(nb, Vector3::zeros());
            self.aw.resize(nb, Vector3::zeros());
            self.av.resize(nb, Vector3::zeros());
            self.fnn.resize(nb, Vector3::zeros());
            self.ff.resize(nb, Vector3::zeros());
            self.ic.resize(nb, SpatialInertia::zero());
        }
        let n = nb.saturating_sub(1);
        if self.mat.len() < n * n {
            self.mat.resize(n * n, 0.0);
        }
        if self.vec.len() < n {
            self.vec.resize(n, 0.0);
        }
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

fn with_scratch<R>(nb: usize, f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with(|s| match s.try_borrow_mut() {
        Ok(mut s) => {
            s.ensure(nb);
            f(&mut s)
        }
        // Re-entrant use (cannot happen through this crate's API): use a fresh one.
        Err(_) => {
            let mut s = Scratch::default();
            s.ensure(nb);
            f(&mut s)
        }
    })
}

/// What RNEA includes.
#[derive(Clone, Copy)]
pub(crate) struct RneaTerms<'a> {
    pub qd: Option<&'a [f64]>,
    pub qdd: Option<&'a [f64]>,
    pub gravity: bool,
}

impl RobotModel {
    /// Joint transforms of all bodies (rotation of the body frame in its parent's, and
    /// its origin there).
    #[inline(always)]
    fn body_transforms(&self, q: &[f64], rot: &mut [Matrix3<f64>], pos: &mut [Vector3<f64>]) {
        for k in 1..self.bodies.len() {
            let b = &self.bodies[k];
            let x = q[k - 1];
            if b.prismatic {
                rot[k] = b.r0;
                pos[k] = b.t0 + b.dir * x;
            } else {
                let (s, c) = crate::math::sin_cos(x);
                rot[k] = if b.z_axis {
                    let (c0, c1) = (b.r0.column(0), b.r0.column(1));
                    Matrix3::from_columns(&[
                        c0 * c + c1 * s,
                        c1 * c - c0 * s,
                        b.r0.column(2).into(),
                    ])
                } else {
                    b.r0 + b.b1 * s + b.b2 * (1.0 - c)
                };
                pos[k] = b.t0;
            }
        }
    }

    /// RNEA into `out` (length dof), sizes already checked.
    pub(crate) fn rnea_into(&self, s: &mut Scratch, q: &[f64], t: RneaTerms<'_>, out: &mut [f64]) {
        // One monomorphised copy per combination of terms: no per-body branches.
        match (t.qd.is_some(), t.qdd.is_some()) {
            (true, true) => self.rnea_impl::<true, true>(s, q, t, out),
            (true, false) => self.rnea_impl::<true, false>(s, q, t, out),
            (false, true) => self.rnea_impl::<false, true>(s, q, t, out),
            (false, false) => self.rnea_impl::<false, false>(s, q, t, out),
        }
    }

    #[inline(always)]
    fn rnea_impl<const VEL: bool, const ACC: bool>(
        &self,
        s: &mut Scratch,
        q: &[f64],
        t: RneaTerms<'_>,
        out: &mut [f64],
    ) {
        let nb = self.bodies.len();
        let qd = t.qd.unwrap_or(q);
        let qdd = t.qdd.unwrap_or(q);
        self.body_transforms(q, &mut s.rot, &mut s.pos);
        // Base: zero velocity, acceleration -g (gravity as a fictitious base acceleration).
        s.w[0] = Vector3::zeros();
        s.v[0] = Vector3::zeros();
        s.aw[0] = Vector3::zeros();
        s.av[0] = if t.gravity {
            -self.gravity
        } else {
            Vector3::zeros()
        };
        for k in 1..nb {
            let b = &self.bodies[k];
            let p = b.parent;
            let r = &s.rot[k];
            let rp = s.pos[k];
            let (wp, vp, awp, avp) = (s.w[p], s.v[p], s.aw[p], s.av[p]);
            let mut w = r.tr_mul(&wp);
            let mut v = r.tr_mul(&(vp + wp.cross(&rp)));
            let mut aw = r.tr_mul(&awp);
            let mut av = r.tr_mul(&(avp + awp.cross(&rp)));
            if VEL {
                let sd = b.axis * qd[k - 1];
                if b.prismatic {
                    v += sd;
                    av += w.cross(&sd);
                } else {
                    w += sd;
                    aw += w.cross(&sd);
                    // (w, v) x (sd, 0) linear part: v x sd.
                    av += v.cross(&sd);
                }
            }
            if ACC {
                let sa = b.axis * qdd[k - 1];
                if b.prismatic {
                    av += sa;
                } else {
                    aw += sa;
                }
            }
            let i = &b.inertia;
            // f = I a + v x* (I v)
            let mut fnn = i.ibar * aw + i.h.cross(&av);
            let mut ff = i.m * av - i.h.cross(&aw);
            if VEL {
                let ln = i.ibar * w + i.h.cross(&v);
                let lf = i.m * v - i.h.cross(&w);
                fnn += w.cross(&ln) + v.cross(&lf);
                ff += w.cross(&lf);
            }
            s.w[k] = w;
            s.v[k] = v;
            s.aw[k] = aw;
            s.av[k] = av;
            s.fnn[k] = fnn;
            s.ff[k] = ff;
        }
        for k in (1..nb).rev() {
            let b = &self.bodies[k];
            let (fnn, ff) = (s.fnn[k], s.ff[k]);
            let mut tau = if b.prismatic {
                b.axis.dot(&ff)
            } else {
                b.axis.dot(&fnn)
            };
            if ACC {
                tau += self.armature[k - 1] * qdd[k - 1];
            }
            out[k - 1] = tau;
            let p = b.parent;
            if p != 0 {
                let r = &s.rot[k];
                let fp = r * ff;
                let np = r * fnn + s.pos[k].cross(&fp);
                s.ff[p] += fp;
                s.fnn[p] += np;
            }
        }
    }

    /// CRBA into `m` (column-major n x n slice), sizes already checked.
    pub(crate) fn crba_into(&self, s: &mut Scratch, q: &[f64], m: &mut [f64]) {
        let nb = self.bodies.len();
        let n = nb - 1;
        // Entries of joints on different branches stay zero.
        m.fill(0.0);
        self.body_transforms(q, &mut s.rot, &mut s.pos);
        for k in 1..nb {
            s.ic[k] = self.bodies[k].inertia;
        }
        for k in (1..nb).rev() {
            let p = self.bodies[k].parent;
            if p == 0 {
                continue;
            }
            let c = s.ic[k];
            let r = &s.rot[k];
            let rp = s.pos[k];
            let h = r * c.h;
            let rh = rp.dot(&h);
            let rr = rp.norm_squared();
            let mut ibar = r * c.ibar * r.transpose();
            // - m [r]x[r]x - [r]x[h]x - [h]x[r]x
            ibar += Matrix3::identity() * (c.m * rr + 2.0 * rh)
                - rp * rp.transpose() * c.m
                - h * rp.transpose()
                - rp * h.transpose();
            let pi = &mut s.ic[p];
            pi.m += c.m;
            pi.h += h + rp * c.m;
            pi.ibar += ibar;
        }
        for k in 1..nb {
            let b = &self.bodies[k];
            let c = &s.ic[k];
            // F = Ic S
            let (mut fnn, mut ff) = if b.prismatic {
                (c.h.cross(&b.axis), b.axis * c.m)
            } else {
                (c.ibar * b.axis, -c.h.cross(&b.axis))
            };
            let sf = |bb: &crate::model::Body, fnn: &Vector3<f64>, ff: &Vector3<f64>| {
                if bb.prismatic {
                    bb.axis.dot(ff)
                } else {
                    bb.axis.dot(fnn)
                }
            };
            let i = k - 1;
            m[i * n + i] = sf(b, &fnn, &ff) + self.armature[i];
            let mut j = k;
            while self.bodies[j].parent != 0 {
                let r = &s.rot[j];
                let fp = r * ff;
                fnn = r * fnn + s.pos[j].cross(&fp);
                ff = fp;
                j = self.bodies[j].parent;
                let v = sf(&self.bodies[j], &fnn, &ff);
                m[i * n + (j - 1)] = v;
                m[(j - 1) * n + i] = v;
            }
        }
    }

    fn check_q(&self, q: &[f64]) -> tamp_core::Result<()> {
        check_vector("q", q, self.dof())
    }
}

fn fit_vector(v: &mut DVector<f64>, n: usize) {
    if v.len() != n {
        *v = DVector::zeros(n);
    }
}

/// In-place Cholesky of the column-major `n x n` matrix `a` (lower factor) and solve of
/// `a x = b` into `b`. Returns false if `a` is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[k * n + j] * a[k * n + j];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[j * n + i];
            for k in 0..j {
                s -= a[k * n + i] * a[k * n + j];
            }
            a[j * n + i] = s / d;
        }
    }
    // L y = b
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    // L^T x = y
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    true
}

impl tamp_core::Dynamics for RobotModel {
    fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }

    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) -> tamp_core::Result<()> {
        self.check_q(q)?;
        let n = self.dof();
        if m.nrows() != n || m.ncols() != n {
            *m = DMatrix::zeros(n, n);
        }
        with_scratch(self.bodies.len(), |s| {
            self.crba_into(s, q, m.as_mut_slice())
        });
        Ok(())
    }

    fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut DVector<f64>,
    ) -> tamp_core::Result<()> {
        let n = self.dof();
        self.check_q(q)?;
        check_vector("qd", qd, n)?;
        check_vector("qdd", qdd, n)?;
        fit_vector(tau, n);
        let t = RneaTerms {
            qd: Some(qd),
            qdd: Some(qdd),
            gravity: true,
        };
        with_scratch(self.bodies.len(), |s| {
            self.rnea_into(s, q, t, tau.as_mut_slice())
        });
        Ok(())
    }

    fn gravity(&self, q: &[f64], g: &mut DVector<f64>) -> tamp_core::Result<()> {
        self.check_q(q)?;
        fit_vector(g, self.dof());
        let t = RneaTerms {
            qd: None,
            qdd: None,
            gravity: true,
        };
        with_scratch(self.bodies.len(), |s| {
            self.rnea_into(s, q, t, g.as_mut_slice())
        });
        Ok(())
    }

    fn bias_forces(&self, q: &[f64], qd: &[f64], b: &mut DVector<f64>) -> tamp_core::Result<()> {
        self.check_q(q)?;
        check_vector("qd", qd, self.dof())?;
        fit_vector(b, self.dof());
        let t = RneaTerms {
            qd: Some(qd),
            qdd: None,
            gravity: true,
        };
        with_scratch(self.bodies.len(), |s| {
            self.rnea_into(s, q, t, b.as_mut_slice())
        });
        Ok(())
    }

    fn coriolis(&self, q: &[f64], qd: &[f64], c: &mut DVector<f64>) -> tamp_core::Result<()> {
        self.check_q(q)?;
        check_vector("qd", qd, self.dof())?;
        fit_vector(c, self.dof());
        let t = RneaTerms {
            qd: Some(qd),
            qdd: None,
            gravity: false,
        };
        with_scratch(self.bodies.len(), |s| {
            self.rnea_into(s, q, t, c.as_mut_slice())
        });
        Ok(())
    }

    fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut DVector<f64>,
    ) -> tamp_core::Result<()> {
        let n = self.dof();
        self.check_q(q)?;
        check_vector("qd", qd, n)?;
        check_vector("tau", tau, n)?;
        fit_vector(qdd, n);
        let ok = with_scratch(self.bodies.len(), |s| {
            let mut mat = std::mem::take(&mut s.mat);
            let mut rhs = std::mem::take(&mut s.vec);
            self.crba_into(s, q, &mut mat[..n * n]);
            let t = RneaTerms {
                qd: Some(qd),
                qdd: None,
                gravity: true,
            };
            self.rnea_into(s, q, t, &mut rhs[..n]);
            for i in 0..n {
                rhs[i] = tau[i] - rhs[i];
            }
            let ok = cholesky_solve(&mut mat[..n * n], &mut rhs[..n], n);
            qdd.as_mut_slice().copy_from_slice(&rhs[..n]);
            s.mat = mat;
            s.vec = rhs;
            ok
        });
        if ok {
            Ok(())
        } else {
            Err(tamp_core::Error::Numerical(
                "mass matrix is not positive definite".into(),
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::cholesky_solve;

    #[test]
    fn cholesky_solves_a_small_system() {
        // A = [[4, 2], [2, 3]], b = [2, 1] -> x = [0.5, 0]
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        let mut b = vec![2.0, 1.0];
        assert!(cholesky_solve(&mut a, &mut b, 2));
        assert!((b[0] - 0.5).abs() < 1e-15 && b[1].abs() < 1e-15);
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        let mut b = vec![1.0, 1.0];
        assert!(!cholesky_solve(&mut a, &mut b, 2));
    }
}
