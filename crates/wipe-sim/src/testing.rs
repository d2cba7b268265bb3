//! Test doubles with closed-form dynamics.

use nalgebra::{DMatrix, DVector, Matrix6xX, Translation3, UnitQuaternion, Vector3};
use tamp_core::error::check_vector;
use tamp_core::{Dynamics, JointLimits, Kinematics, Pose};

/// A Cartesian gantry: prismatic joints along fixed unit axes, stage `i` (mass
/// `masses[i]`) moved by joints `0..=i`, the pad frame on the last stage. `M` is
/// constant, `C qd = 0`, `g` constant: `M_ij = sum_{k >= max(i,j)} m_k a_i . a_j`,
/// `g_i = -sum_{k >= i} m_k a_i . g`.
///
/// Links: `base`, `stage0`, ..., `stage{n-1}`, `pad`; the pad frame is rotated by
/// `pad_rotation` (default: +z pointing down, the wiping convention).
///
/// [`Gantry::pressed_mass`] is the 1-DoF pressed mass: a vertical slider.
///
/// ```
/// use tamp_core::{Dynamics, nalgebra::DVector};
/// use wipe_sim::testing::Gantry;
/// let g = Gantry::pressed_mass(2.0);
/// let mut tau = DVector::zeros(1);
/// g.inverse_dynamics(&[0.0], &[0.0], &[0.0], &mut tau).unwrap();
/// assert!((tau[0] - 2.0 * 9.81).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Gantry {
    axes: Vec<Vector3<f64>>,
    masses: Vec<f64>,
    gravity: Vector3<f64>,
    /// Position of the base frame (root axes).
    pub base: Vector3<f64>,
    /// Orientation of the pad frame.
    pub pad_rotation: UnitQuaternion<f64>,
    names: Vec<String>,
    links: Vec<String>,
    limits: Vec<JointLimits>,
}

impl Gantry {
    /// A gantry with the given axes (normalised) and stage masses, gravity `[0, 0, -9.81]`.
    pub fn new(axes: &[Vector3<f64>], masses: &[f64]) -> Self {
        let n = axes.len().min(masses.len());
        let mut links = vec!["base".to_string()];
        links.extend((0..n).map(|i| format!("stage{i}")));
        links.push("pad".into());
        Self {
            axes: axes[..n].iter().map(|a| a.normalize()).collect(),
            masses: masses[..n].to_vec(),
            gravity: Vector3::new(0.0, 0.0, -9.81),
            base: Vector3::zeros(),
            pad_rotation: UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
            names: (0..n).map(|i| format!("axis{i}")).collect(),
            links,
            limits: vec![JointLimits::new(-10.0, 10.0); n],
        }
    }

    /// The 1-DoF pressed mass: a slider of mass `m` along world z.
    pub fn pressed_mass(m: f64) -> Self {
        Self::new(&[Vector3::z()], &[m])
    }

    /// An x-y-z gantry with the given stage masses.
    pub fn xyz(masses: [f64; 3]) -> Self {
        Self::new(&[Vector3::x(), Vector3::y(), Vector3::z()], &masses)
    }

    /// The pad link's index.
    pub fn pad_link(&self) -> usize {
        self.links.len() - 1
    }

    fn stage_of(&self, link: usize) -> Option<usize> {
        // base -> none; stage i (link i+1) -> i; pad -> last
        match link {
            0 => None,
            l if l <= self.axes.len() => Some(l - 1),
            _ => Some(self.axes.len() - 1),
        }
    }
}

impl Kinematics for Gantry {
    fn dof(&self) -> usize {
        self.axes.len()
    }
    fn joint_names(&self) -> &[String] {
        &self.names
    }
    fn joint_limits(&self) -> &[JointLimits] {
        &self.limits
    }
    fn link_names(&self) -> &[String] {
        &self.links
    }
    fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> tamp_core::Result<()> {
        check_vector("q", q, self.dof())?;
        if poses.len() != self.links.len() {
            return Err(tamp_core::Error::DimensionMismatch {
                what: "poses",
                expected: self.links.len(),
                got: poses.len(),
            });
        }
        let mut p = self.base;
        poses[0] = Pose::from_parts(Translation3::from(p), UnitQuaternion::identity());
        for (i, a) in self.axes.iter().enumerate() {
            p += a * q[i];
            poses[i + 1] = Pose::from_parts(Translation3::from(p), UnitQuaternion::identity());
        }
        let last = self.links.len() - 1;
        poses[last] = Pose::from_parts(Translation3::from(p), self.pad_rotation);
        Ok(())
    }
    fn jacobian(&self, q: &[f64], link: usize, jac: &mut Matrix6xX<f64>) -> tamp_core::Result<()> {
        check_vector("q", q, self.dof())?;
        if link >= self.links.len() {
            return Err(tamp_core::Error::IndexOutOfRange {
                what: "link",
                index: link,
                len: self.links.len(),
            });
        }
        if jac.ncols() != self.dof() {
            *jac = Matrix6xX::zeros(self.dof());
        }
        jac.fill(0.0);
        if let Some(s) = self.stage_of(link) {
            for j in 0..=s {
                jac.fixed_view_mut::<3, 1>(0, j).copy_from(&self.axes[j]);
            }
        }
        Ok(())
    }
}

impl Dynamics for Gantry {
    fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }
    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) -> tamp_core::Result<()> {
        let n = self.dof();
        check_vector("q", q, n)?;
        if m.shape() != (n, n) {
            *m = DMatrix::zeros(n, n);
        }
        for i in 0..n {
            for j in 0..n {
                let tail: f64 = self.masses[i.max(j)..].iter().sum();
                m[(i, j)] = tail * self.axes[i].dot(&self.axes[j]);
            }
        }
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
        check_vector("q", q, n)?;
        check_vector("qd", qd, n)?;
        check_vector("qdd", qdd, n)?;
        if tau.len() != n {
            *tau = DVector::zeros(n);
        }
        for i in 0..n {
            let mut s = 0.0;
            for (j, a) in qdd.iter().enumerate() {
                let tail: f64 = self.masses[i.max(j)..].iter().sum();
                s += tail * self.axes[i].dot(&self.axes[j]) * a;
            }
            let tail: f64 = self.masses[i..].iter().sum();
            tau[i] = s - tail * self.axes[i].dot(&self.gravity);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tamp_core::testing::{check_dynamics_identities, check_jacobian_fd};

    #[test]
    fn gantry_passes_the_tamp_core_model_checks() {
        let g = Gantry::new(
            &[Vector3::x(), Vector3::new(0.2, 1.0, 0.0), Vector3::z()],
            &[3.0, 2.0, 1.0],
        );
        for link in 0..g.num_links() {
            let r = check_jacobian_fd(&g, &[0.1, -0.2, 0.3], link, 1e-6).unwrap();
            assert!(r.max_error() < 1e-8, "{r:?}");
        }
        let r = check_dynamics_identities(
            &g,
            &[0.1, -0.2, 0.3],
            &[0.5, 0.1, -0.3],
            &[1.0, 2.0, 0.5],
            1e-6,
        )
        .unwrap();
        assert!(
            r.rnea_residual < 1e-12 && r.forward_residual < 1e-9 && r.mass_min_eigenvalue > 0.0
        );
    }
}
