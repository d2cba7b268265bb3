//! The closed loop: sensor, controller at the control rate with zero-order hold,
//! plant, powder map.

use crate::plant::ArmPlant;
use crate::powder::{Footprint, PowderMap};
use crate::sensor::FtSensor;
use crate::{Error, Result};
use nalgebra::Vector3;
use tamp_core::{Controller, Dynamics, Measurement, Plant, Pose, Reference};

/// What one control tick did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Time at the end of the tick (s).
    pub t: f64,
    /// True contact force on the robot at the end of the tick (world, N).
    pub force: Vector3<f64>,
    /// True total normal force at the end of the tick (N).
    pub normal_force: f64,
    /// The sensor reading the controller used this tick (world, N).
    pub measured_force: Vector3<f64>,
    /// Pad pose at the end of the tick.
    pub pad_pose: Pose,
    /// Sliding speed of the pad in the surface plane (m/s).
    pub slide_speed: f64,
}

/// An arm plant with its F/T sensor and (optionally) the powder map of the region it
/// wipes, stepped together with a controller.
#[derive(Debug, Clone)]
pub struct ArmRig<D: Dynamics> {
    /// The plant.
    pub plant: ArmPlant<D>,
    /// The wrist sensor.
    pub sensor: FtSensor,
    /// The powder map, if cleaning is scored.
    pub powder: Option<PowderMap>,
    tau: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
}

impl<D: Dynamics> ArmRig<D> {
    /// A rig of `plant`, `sensor` and `powder`.
    pub fn new(plant: ArmPlant<D>, sensor: FtSensor, powder: Option<PowderMap>) -> Self {
        let n = plant.dof();
        Self {
            plant,
            sensor,
            powder,
            tau: vec![0.0; n],
            q: vec![0.0; n],
            qd: vec![0.0; n],
        }
    }

    /// The last torque command.
    pub fn torque(&self) -> &[f64] {
        &self.tau
    }

    /// One control tick of period `dt`: sense, `controller.step`, hold the torque over
    /// the plant's substeps, score the powder map.
    pub fn tick<C: Controller>(
        &mut self,
        controller: &mut C,
        reference: &Reference<'_>,
        dt: f64,
    ) -> Result<TickRecord> {
        let t0 = self.plant.time();
        let measured_force = self.sensor.measure(&self.plant.contact().force, dt);
        self.q.copy_from_slice(self.plant.q());
        self.qd.copy_from_slice(self.plant.qd());
        let meas = Measurement {
            t: t0,
            q: &self.q,
            qd: &self.qd,
            force: measured_force,
        };
        controller
            .step(dt, &meas, reference, &mut self.tau)
            .map_err(|e| Error::Controller(e.to_string()))?;
        self.plant.step(dt, &self.tau)?;
        let c = *self.plant.contact();
        let n = self.plant.surface().normal;
        let v = c.pad_velocity - n * c.pad_velocity.dot(&n);
        let slide_speed = v.norm();
        if let (Some(map), Some(pad)) = (self.powder.as_mut(), self.plant.pad()) {
            let fp = Footprint::of_pose(&c.pad_pose, pad.half_extents);
            map.update(&fp, c.normal_force, slide_speed, dt);
        }
        Ok(TickRecord {
            t: self.plant.time(),
            force: c.force,
            normal_force: c.normal_force,
            measured_force,
            pad_pose: c.pad_pose,
            slide_speed,
        })
    }
}
