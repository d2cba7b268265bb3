//! The plant/model mismatch knob: a model whose masses and inertias are scaled.

use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};
use tamp_core::{Dynamics, JointLimits, Kinematics, Pose};

/// `D` with every mass and inertia (rotor armature included) multiplied by `scale`:
/// `M`, `C qd` and `g` all scale linearly, kinematics is unchanged. Give the plant a
/// `MassScaled` copy of the controller's model (e.g. `scale = 1.1` for a nominal model
/// 10 % too light) so that the controller never runs on its own plant.
///
/// ```
/// use tamp_core::{Dynamics, testing::TwoLinkArm, nalgebra::DMatrix};
/// use wipe_sim::MassScaled;
/// let heavy = MassScaled::new(TwoLinkArm::default(), 1.3);
/// let mut m = DMatrix::zeros(2, 2);
/// heavy.mass_matrix(&[0.0, 0.0], &mut m).unwrap();
/// assert!((m[(1, 1)] - 1.3).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct MassScaled<D> {
    inner: D,
    scale: f64,
}

impl<D> MassScaled<D> {
    /// `inner` with masses and inertias scaled by `scale` (> 0).
    pub fn new(inner: D, scale: f64) -> Self {
        Self { inner, scale }
    }
    /// The scale factor.
    pub fn scale(&self) -> f64 {
        self.scale
    }
    /// The unscaled model.
    pub fn inner(&self) -> &D {
        &self.inner
    }
}

impl<D: Kinematics> Kinematics for MassScaled<D> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn joint_names(&self) -> &[String] {
        self.inner.joint_names()
    }
    fn joint_limits(&self) -> &[JointLimits] {
        self.inner.joint_limits()
    }
    fn link_names(&self) -> &[String] {
        self.inner.link_names()
    }
    fn num_links(&self) -> usize {
        self.inner.num_links()
    }
    fn link_index(&self, name: &str) -> Option<usize> {
        self.inner.link_index(name)
    }
    fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> tamp_core::Result<()> {
        self.inner.link_poses(q, poses)
    }
    fn link_pose(&self, q: &[f64], link: usize) -> tamp_core::Result<Pose> {
        self.inner.link_pose(q, link)
    }
    fn jacobian(&self, q: &[f64], link: usize, jac: &mut Matrix6xX<f64>) -> tamp_core::Result<()> {
        self.inner.jacobian(q, link, jac)
    }
}

impl<D: Dynamics> Dynamics for MassScaled<D> {
    fn gravity_vector(&self) -> Vector3<f64> {
        self.inner.gravity_vector()
    }
    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) -> tamp_core::Result<()> {
        self.inner.mass_matrix(q, m)?;
        *m *= self.scale;
        Ok(())
    }
    fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut DVector<f64>,
    ) -> tamp_core::Result<()> {
        self.inner.inverse_dynamics(q, qd, qdd, tau)?;
        *tau *= self.scale;
        Ok(())
    }
    fn gravity(&self, q: &[f64], g: &mut DVector<f64>) -> tamp_core::Result<()> {
        self.inner.gravity(q, g)?;
        *g *= self.scale;
        Ok(())
    }
    fn bias_forces(&self, q: &[f64], qd: &[f64], b: &mut DVector<f64>) -> tamp_core::Result<()> {
        self.inner.bias_forces(q, qd, b)?;
        *b *= self.scale;
        Ok(())
    }
    fn coriolis(&self, q: &[f64], qd: &[f64], c: &mut DVector<f64>) -> tamp_core::Result<()> {
        self.inner.coriolis(q, qd, c)?;
        *c *= self.scale;
        Ok(())
    }
}
