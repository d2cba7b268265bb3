//! Controller and plant interfaces for torque-controlled arms.

use nalgebra::Vector3;

/// What a controller measures each tick.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Time (s).
    pub t: f64,
    /// Joint positions.
    pub q: &'a [f64],
    /// Joint velocities.
    pub qd: &'a [f64],
    /// Force the environment exerts on the robot at the tool, world axes (N), from the
    /// F/T sensor (already filtered); zero when the arm has no sensor.
    pub force: Vector3<f64>,
}

/// A force task on a contact normal: priority 1 of the hierarchical controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceTask {
    /// Unit surface normal, world axes (pointing away from the surface).
    pub normal: Vector3<f64>,
    /// Desired normal force (N), pressing into the surface.
    pub force: f64,
}

/// What the controller should track this tick.
#[derive(Debug, Clone, Copy)]
pub struct Reference<'a> {
    /// Desired joint positions.
    pub q: &'a [f64],
    /// Desired joint velocities.
    pub qd: &'a [f64],
    /// Desired joint accelerations.
    pub qdd: &'a [f64],
    /// Force task, if the arm is to press on a surface.
    pub force: Option<ForceTask>,
}

/// A joint-torque controller, run at a fixed period.
pub trait Controller {
    /// Error type of the controller.
    type Error: std::error::Error;
    /// Resets internal state (nominal model, integrators) to the measured state.
    fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<(), Self::Error>;
    /// One tick of period `dt`: writes the joint torques into `tau`.
    fn step(
        &mut self,
        dt: f64,
        measured: &Measurement<'_>,
        reference: &Reference<'_>,
        tau: &mut [f64],
    ) -> Result<(), Self::Error>;
}

/// A simulated plant driven by joint torques.
pub trait Plant {
    /// Error type of the plant (e.g. a diverging simulation).
    type Error: std::error::Error;
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Current joint positions.
    fn q(&self) -> &[f64];
    /// Current joint velocities.
    fn qd(&self) -> &[f64];
    /// Advances the plant by `dt` holding `tau` constant.
    fn step(&mut self, dt: f64, tau: &[f64]) -> Result<(), Self::Error>;
}
