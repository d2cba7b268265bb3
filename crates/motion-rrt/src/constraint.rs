//! The wiping constraint: the tool point on a straight line on the surface and the tool
//! axis along the surface normal, as an implicit `F(q) = 0` over any [`Kinematics`];
//! Newton projection onto any [`Constraint`]; damped-least-squares pose tracking.

use crate::{Error, Result};
use nalgebra::{DMatrix, DVector, Matrix6, Matrix6xX, UnitQuaternion, Vector3, Vector6};
use std::sync::{Arc, Mutex};
use tamp_core::{Constraint, Kinematics, Pose};

/// Reused buffers for kinematics queries.
#[derive(Debug, Clone)]
pub(crate) struct KinScratch {
    pub(crate) poses: Vec<Pose>,
    pub(crate) jac: Matrix6xX<f64>,
}

impl KinScratch {
    pub(crate) fn new(links: usize, dof: usize) -> Self {
        Self {
            poses: vec![Pose::identity(); links],
            jac: Matrix6xX::zeros(dof),
        }
    }
}

/// Tool point `p` on the line through `line_point` along `line_direction`, and tool axis
/// (the z axis of the tool frame) along `axis`, for the tool frame `tool` fixed to link
/// `link` of a [`Kinematics`] model.
///
/// `F(q)` has four rows: the two components of `p - line_point` across the line (m), and
/// the two components of the tool axis across `axis`, scaled so that a residual of
/// `position_tolerance` in those rows means an axis tilt of `angle_tolerance / sqrt 2`.
/// Hence `|F|_inf <= position_tolerance` bounds the distance to the line by
/// `sqrt 2 * position_tolerance` and the tilt by `angle_tolerance`.
/// [`Constraint::is_satisfied`] also requires the axis not to be flipped.
/// The rotation about the axis and the position along the line are free.
pub struct ToolLineConstraint<K: ?Sized + Kinematics> {
    model: Arc<K>,
    link: usize,
    tool: Pose,
    line_point: Vector3<f64>,
    line_dir: Vector3<f64>,
    axis: Vector3<f64>,
    across: [Vector3<f64>; 2],
    axis_across: [Vector3<f64>; 2],
    position_tolerance: f64,
    angle_tolerance: f64,
    angle_scale: f64,
    scratch: Mutex<KinScratch>,
}

impl<K: ?Sized + Kinematics> std::fmt::Debug for ToolLineConstraint<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ToolLineConstraint")
            .field("link", &self.link)
            .field("line_point", &self.line_point)
            .field("line_dir", &self.line_dir)
            .field("axis", &self.axis)
            .field("position_tolerance", &self.position_tolerance)
            .field("angle_tolerance", &self.angle_tolerance)
            .finish_non_exhaustive()
    }
}

/// Two unit vectors completing `d` (unit) to an orthonormal basis.
fn complete_basis(d: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let helper = if d.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = d.cross(&helper).normalize();
    let w = d.cross(&u);
    [u, w]
}

impl<K: ?Sized + Kinematics> ToolLineConstraint<K> {
    /// The constraint for tool frame `tool` on link `link`, line through `line_point`
    /// along `line_direction`, tool axis along `axis` (all in the model's root frame).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: Arc<K>,
        link: usize,
        tool: Pose,
        line_point: Vector3<f64>,
        line_direction: Vector3<f64>,
        axis: Vector3<f64>,
        position_tolerance: f64,
        angle_tolerance: f64,
    ) -> Result<Self> {
        if link >= model.num_links() {
            return Err(Error::BadInput(format!(
                "link {link} out of range ({} links)",
                model.num_links()
            )));
        }
        let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !finite(&line_point) || !finite(&line_direction) || !finite(&axis) {
            return Err(Error::BadInput("non-finite line or axis".into()));
        }
        if line_direction.norm() < 1e-12 || axis.norm() < 1e-12 {
            return Err(Error::BadInput("zero line direction or axis".into()));
        }
        if !(position_tolerance > 0.0 && position_tolerance.is_finite()) {
            return Err(Error::BadInput(
                "position tolerance must be positive".into(),
            ));
        }
        if !(angle_tolerance > 0.0 && angle_tolerance < std::f64::consts::FRAC_PI_2) {
            return Err(Error::BadInput(
                "angle tolerance must lie in (0, pi/2)".into(),
            ));
        }
        let line_dir = line_direction.normalize();
        let axis = axis.normalize();
        let scratch = Mutex::new(KinScratch::new(model.num_links(), model.dof()));
        Ok(Self {
            link,
            tool,
            line_point,
            across: complete_basis(&line_dir),
            axis_across: complete_basis(&axis),
            line_dir,
            axis,
            position_tolerance,
            angle_tolerance,
            angle_scale: position_tolerance / (angle_tolerance.sin() / std::f64::consts::SQRT_2),
            scratch,
            model,
        })
    }

    /// The model.
    pub fn model(&self) -> &Arc<K> {
        &self.model
    }
    /// The tool link index.
    pub fn link(&self) -> usize {
        self.link
    }
    /// The tool frame in the link frame.
    pub fn tool(&self) -> &Pose {
        &self.tool
    }
    /// A point of the line.
    pub fn line_point(&self) -> Vector3<f64> {
        self.line_point
    }
    /// The unit line direction.
    pub fn line_direction(&self) -> Vector3<f64> {
        self.line_dir
    }
    /// The unit tool axis direction wanted.
    pub fn axis(&self) -> Vector3<f64> {
        self.axis
    }
    /// The angle tolerance (rad).
    pub fn angle_tolerance(&self) -> f64 {
        self.angle_tolerance
    }

    /// Tool pose (root frame) at `q`.
    pub fn tool_pose(&self, q: &[f64]) -> Result<Pose> {
        let mut s = self.lock();
        self.tool_pose_with(q, &mut s)
    }

    pub(crate) fn tool_pose_with(&self, q: &[f64], s: &mut KinScratch) -> Result<Pose> {
        self.model.link_poses(q, &mut s.poses)?;
        Ok(s.poses[self.link] * self.tool)
    }

    /// The position of the tool point along the line (m from `line_point`) at `q`.
    pub fn along(&self, q: &[f64]) -> Result<f64> {
        let p = self.tool_pose(q)?.translation.vector;
        Ok((p - self.line_point).dot(&self.line_dir))
    }

    /// Tool pose and the 6 x n Jacobian of the tool frame (linear rows: the tool
    /// point's velocity; angular rows: the angular velocity, root axes).
    pub(crate) fn tool_jacobian_with(&self, q: &[f64], s: &mut KinScratch) -> Result<Pose> {
        let pose = self.tool_pose_with(q, s)?;
        self.model.jacobian(q, self.link, &mut s.jac)?;
        let r = pose.translation.vector - s.poses[self.link].translation.vector;
        for j in 0..s.jac.ncols() {
            let w = Vector3::new(s.jac[(3, j)], s.jac[(4, j)], s.jac[(5, j)]);
            let c = w.cross(&r);
            for k in 0..3 {
                s.jac[(k, j)] += c[k];
            }
        }
        Ok(pose)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, KinScratch> {
        self.scratch.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl<K: ?Sized + Kinematics> Constraint for ToolLineConstraint<K> {
    fn ambient_dim(&self) -> usize {
        self.model.dof()
    }
    fn co_dim(&self) -> usize {
        4
    }
    fn residual(&self, q: &[f64], out: &mut [f64]) {
        let mut s = self.lock();
        let Ok(pose) = self.tool_pose_with(q, &mut s) else {
            out.iter_mut().for_each(|x| *x = f64::INFINITY);
            return;
        };
        let e = pose.translation.vector - self.line_point;
        let z = pose.rotation * Vector3::z();
        out[0] = self.across[0].dot(&e);
        out[1] = self.across[1].dot(&e);
        out[2] = self.angle_scale * self.axis_across[0].dot(&z);
        out[3] = self.angle_scale * self.axis_across[1].dot(&z);
    }
    fn jacobian(&self, q: &[f64], out: &mut DMatrix<f64>) {
        let n = self.model.dof();
        if out.shape() != (4, n) {
            *out = DMatrix::zeros(4, n);
        }
        let mut s = self.lock();
        let Ok(pose) = self.tool_jacobian_with(q, &mut s) else {
            out.fill(f64::NAN);
            return;
        };
        let z = pose.rotation * Vector3::z();
        for j in 0..n {
            let v = Vector3::new(s.jac[(0, j)], s.jac[(1, j)], s.jac[(2, j)]);
            let w = Vector3::new(s.jac[(3, j)], s.jac[(4, j)], s.jac[(5, j)]);
            let zd = w.cross(&z);
            out[(0, j)] = self.across[0].dot(&v);
            out[(1, j)] = self.across[1].dot(&v);
            out[(2, j)] = self.angle_scale * self.axis_across[0].dot(&zd);
            out[(3, j)] = self.angle_scale * self.axis_across[1].dot(&zd);
        }
    }
    fn tolerance(&self) -> f64 {
        self.position_tolerance
    }
    fn is_satisfied(&self, q: &[f64]) -> bool {
        let mut f = [0.0; 4];
        self.residual(q, &mut f);
        if !f.iter().all(|x| x.abs() <= self.position_tolerance) {
            return false;
        }
        self.tool_pose(q)
            .is_ok_and(|p| (p.rotation * Vector3::z()).dot(&self.axis) > 0.0)
    }
}

/// Buffers for [`project`].
#[derive(Debug, Clone)]
pub struct ProjectScratch {
    f: Vec<f64>,
    jac: DMatrix<f64>,
    jjt: DMatrix<f64>,
    y: DVector<f64>,
}

impl ProjectScratch {
    /// Buffers for a constraint of co-dimension `k` in dimension `n`.
    pub fn new(k: usize, n: usize) -> Self {
        Self {
            f: vec![0.0; k],
            jac: DMatrix::zeros(k, n),
            jjt: DMatrix::zeros(k, k),
            y: DVector::zeros(k),
        }
    }
}

/// Largest absolute entry.
pub(crate) fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Newton projection of `q` onto `F(q) = 0`: `q <- q - J^T (J J^T)^-1 F(q)` (the
/// minimum-norm step), clamped into `limits` (`(lower, upper)` per joint) after each
/// step, until `|F|_inf <= tolerance() / 2` or `max_iters` steps. Returns whether it
/// converged. Allocation-free given `scratch`.
pub fn project<C: ?Sized + Constraint>(
    c: &C,
    q: &mut [f64],
    limits: &[(f64, f64)],
    max_iters: usize,
    scratch: &mut ProjectScratch,
) -> bool {
    let k = c.co_dim();
    let n = c.ambient_dim();
    if scratch.f.len() != k || scratch.jac.shape() != (k, n) {
        *scratch = ProjectScratch::new(k, n);
    }
    let goal = 0.5 * c.tolerance();
    for _ in 0..=max_iters {
        c.residual(q, &mut scratch.f);
        let r = inf_norm(&scratch.f);
        if !r.is_finite() {
            return false;
        }
        if r <= goal {
            return true;
        }
        c.jacobian(q, &mut scratch.jac);
        // J J^T plus a tiny damping that keeps a rank-deficient J solvable; no
        // temporaries (the transpose is not formed).
        for r in 0..k {
            for col in r..k {
                let mut v = 0.0;
                for j in 0..n {
                    v += scratch.jac[(r, j)] * scratch.jac[(col, j)];
                }
                scratch.jjt[(r, col)] = v;
                scratch.jjt[(col, r)] = v;
            }
            scratch.jjt[(r, r)] += 1e-12;
            scratch.y[r] = scratch.f[r];
        }
        if !cholesky_solve_in_place(&mut scratch.jjt, &mut scratch.y) {
            return false;
        }
        for (j, qj) in q.iter_mut().enumerate() {
            let mut d = 0.0;
            for i in 0..k {
                d += scratch.jac[(i, j)] * scratch.y[i];
            }
            *qj -= d;
            if let Some(&(lo, hi)) = limits.get(j) {
                *qj = qj.clamp(lo, hi);
            }
        }
    }
    c.residual(q, &mut scratch.f);
    inf_norm(&scratch.f) <= goal
}

/// Solves `A y = b` for symmetric positive definite `A` (k x k) in place: `A` is
/// overwritten by its Cholesky factor, `y` holds `b` on entry and the solution on exit.
/// No allocation. Returns false when `A` is not positive definite.
fn cholesky_solve_in_place(a: &mut DMatrix<f64>, y: &mut DVector<f64>) -> bool {
    if !tamp_core::linalg::cholesky_in_place(a) {
        return false;
    }
    tamp_core::linalg::cholesky_solve(a, y);
    true
}

/// Rotation vector of `r` (angle times unit axis), accurate near zero.
pub(crate) fn rotation_log(r: &UnitQuaternion<f64>) -> Vector3<f64> {
    let w = r.w;
    let v = if w < 0.0 { -r.imag() } else { r.imag() };
    let s = v.norm();
    if s < 1e-300 {
        return 2.0 * v;
    }
    v * (2.0 * s.atan2(w.abs()) / s)
}

/// Damped-least-squares tracking of a full tool pose: moves `q` toward a configuration
/// at which the tool frame of `c` equals `target`. Returns the final position and
/// orientation errors (m, rad). Allocation-free given `s`.
pub(crate) fn track_pose<K: ?Sized + Kinematics>(
    c: &ToolLineConstraint<K>,
    s: &mut KinScratch,
    q: &mut [f64],
    target: &Pose,
    limits: &[(f64, f64)],
    max_iters: usize,
    tol: (f64, f64),
) -> Result<(f64, f64)> {
    let mut err = (f64::INFINITY, f64::INFINITY);
    for it in 0..=max_iters {
        let pose = c.tool_jacobian_with(q, s)?;
        let ep = target.translation.vector - pose.translation.vector;
        let er = rotation_log(&(target.rotation * pose.rotation.inverse()));
        err = (ep.norm(), er.norm());
        if (err.0 <= tol.0 && err.1 <= tol.1) || it == max_iters {
            break;
        }
        let e = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
        let jac = &s.jac;
        let mut a: Matrix6<f64> = Matrix6::zeros();
        for r in 0..6 {
            for col in r..6 {
                let mut v = 0.0;
                for j in 0..jac.ncols() {
                    v += jac[(r, j)] * jac[(col, j)];
                }
                a[(r, col)] = v;
                a[(col, r)] = v;
            }
        }
        for i in 0..6 {
            a[(i, i)] += 1e-8;
        }
        let Some(ch) = a.cholesky() else {
            return Err(Error::StripFailed("singular tool Jacobian".into()));
        };
        let y = ch.solve(&e);
        for (j, qj) in q.iter_mut().enumerate() {
            let mut d = 0.0;
            for i in 0..6 {
                d += jac[(i, j)] * y[i];
            }
            *qj += d;
            if let Some(&(lo, hi)) = limits.get(j) {
                *qj = qj.clamp(lo, hi);
            }
        }
    }
    Ok(err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tamp_core::testing::{TwoLinkArm, check_constraint_jacobian};

    fn arm_constraint() -> ToolLineConstraint<TwoLinkArm> {
        // Tip of the planar arm on the line y = 0.5 (direction x), tool axis (the tip
        // frame's z) along world z: a planar arm keeps its z axis, so the orientation
        // rows vanish identically.
        ToolLineConstraint::new(
            Arc::new(TwoLinkArm::default()),
            3,
            Pose::identity(),
            Vector3::new(0.0, 0.5, 0.0),
            Vector3::x(),
            Vector3::z(),
            1e-6,
            0.05,
        )
        .expect("valid constraint")
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let c = arm_constraint();
        let q = [0.4, 0.9];
        let worst = check_constraint_jacobian(&c, &q, 1e-6).expect("sizes and values");
        assert!(worst < 1e-7, "largest Jacobian error {worst:e}");
    }

    #[test]
    fn tool_offset_jacobian_matches_finite_differences() {
        // A tool 0.3 m along the tip frame's x and tilted, line along a slanted direction.
        let tool = Pose::new(Vector3::new(0.3, 0.1, 0.0), Vector3::new(0.2, -0.4, 0.3));
        let c = ToolLineConstraint::new(
            Arc::new(TwoLinkArm::default()),
            3,
            tool,
            Vector3::new(0.1, 0.5, 0.0),
            Vector3::new(1.0, 0.3, 0.2),
            Vector3::new(0.1, 0.2, 1.0),
            1e-4,
            0.1,
        )
        .expect("valid");
        let q = [0.7, -1.2];
        let worst = check_constraint_jacobian(&c, &q, 1e-6).expect("sizes and values");
        assert!(worst < 1e-6, "largest Jacobian error {worst:e}");
    }

    #[test]
    fn projection_lands_on_the_line() {
        let c = arm_constraint();
        let mut q = [0.3, 1.0];
        let lim = [(-3.0, 3.0); 2];
        let mut s = ProjectScratch::new(4, 2);
        assert!(project(&c, &mut q, &lim, 20, &mut s));
        assert!(c.is_satisfied(&q));
        let p = c.tool_pose(&q).expect("fk").translation.vector;
        assert!((p.y - 0.5).abs() < 1e-6, "{p}");
    }

    #[test]
    fn in_place_cholesky_solves_a_spd_system() {
        let m = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let b = DVector::from_vec(vec![1.0, -2.0, 0.5]);
        let mut a = m.clone();
        let mut y = b.clone();
        assert!(cholesky_solve_in_place(&mut a, &mut y));
        assert!((&m * &y - &b).norm() < 1e-12);
        let mut bad = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert!(!cholesky_solve_in_place(&mut bad, &mut DVector::zeros(2)));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let m = Arc::new(TwoLinkArm::default());
        let z = Vector3::z();
        let mk = |link, dir: Vector3<f64>, tol| {
            ToolLineConstraint::new(m.clone(), link, Pose::identity(), z, dir, z, tol, 0.1)
        };
        assert!(mk(9, Vector3::x(), 1e-3).is_err());
        assert!(mk(3, Vector3::zeros(), 1e-3).is_err());
        assert!(mk(3, Vector3::x(), -1.0).is_err());
        assert!(mk(3, Vector3::new(f64::NAN, 0.0, 0.0), 1e-3).is_err());
    }
}
