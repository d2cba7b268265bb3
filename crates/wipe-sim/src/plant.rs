//! The arm plant: rigid-body dynamics through [`Dynamics`], joint friction, torque
//! limits and the wiper pad's compliant contact with the surface, integrated by
//! semi-implicit Euler at a fixed substep.

use crate::{Error, Result};
use nalgebra::{DMatrix, DVector, Matrix6xX, Point3, Vector3, Vector6};
use tamp_core::linalg::{cholesky_in_place, cholesky_solve};
use tamp_core::{Dynamics, Plant, Pose};

/// Joint friction the controller's model does not have: `tau_f = -b qd - c tanh(qd / v_c)`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFriction {
    /// Viscous coefficients `b` (N m s / rad).
    pub viscous: Vec<f64>,
    /// Coulomb levels `c` (N m).
    pub coulomb: Vec<f64>,
    /// Velocity scale `v_c` of the tanh regularisation (rad/s).
    pub coulomb_velocity: f64,
}

impl JointFriction {
    /// No friction on `dof` joints.
    pub fn none(dof: usize) -> Self {
        Self {
            viscous: vec![0.0; dof],
            coulomb: vec![0.0; dof],
            coulomb_velocity: 0.01,
        }
    }
    /// The prototype's values for a 6-DoF arm (`b = [1, 1, 1, 0.3, 0.3, 0.3]`,
    /// `c = [0.5, 0.5, 0.5, 0.2, 0.2, 0.2]`); other joint counts repeat the last entry.
    pub fn typical(dof: usize) -> Self {
        let b = [1.0, 1.0, 1.0, 0.3, 0.3, 0.3];
        let c = [0.5, 0.5, 0.5, 0.2, 0.2, 0.2];
        Self {
            viscous: (0..dof).map(|i| b[i.min(5)]).collect(),
            coulomb: (0..dof).map(|i| c[i.min(5)]).collect(),
            coulomb_velocity: 0.01,
        }
    }
}

/// A flat surface: the plane through `origin` with unit `normal` (out of the surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// A point on the surface (world).
    pub origin: Point3<f64>,
    /// Unit normal pointing away from the surface.
    pub normal: Vector3<f64>,
}

impl Surface {
    /// The horizontal plane `z = height`, normal `+z`.
    pub fn horizontal(height: f64) -> Self {
        Self {
            origin: Point3::new(0.0, 0.0, height),
            normal: Vector3::z(),
        }
    }
    /// Penetration depth of `p` (positive below the surface).
    pub fn depth(&self, p: &Point3<f64>) -> f64 {
        -(p - self.origin).dot(&self.normal)
    }
}

/// The wiper pad as a compliant contact: points on the pad's contact face, each a
/// Kelvin-Voigt spring-damper `f_n = max(0, k d + b d_dot)` with regularised Coulomb
/// friction `f_t = -mu f_n v_t / sqrt(|v_t|^2 + eps^2)`. The totals `stiffness` and
/// `damping` are shared equally among the points.
#[derive(Debug, Clone, PartialEq)]
pub struct PadContact {
    /// Link carrying the pad frame (contact face centre, +z out of the face).
    pub link: usize,
    /// Contact points in the pad frame.
    pub points: Vec<Vector3<f64>>,
    /// Half extents of the face along the pad's x and y (m), for the powder map.
    pub half_extents: [f64; 2],
    /// Total normal stiffness (N/m); 5 kN/m is a sponge.
    pub stiffness: f64,
    /// Total normal damping (N s/m).
    pub damping: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Velocity scale of the friction regularisation (m/s).
    pub slip_velocity: f64,
}

impl PadContact {
    /// A `nx` x `ny` grid of points over a face of half extents `hx`, `hy` on `link`,
    /// with the default sponge: 5 kN/m, 30 N s/m, mu 0.3, 2 mm/s.
    pub fn grid(link: usize, hx: f64, hy: f64, nx: usize, ny: usize) -> Self {
        let coord = |i: usize, n: usize, h: f64| {
            if n <= 1 {
                0.0
            } else {
                -h + 2.0 * h * i as f64 / (n - 1) as f64
            }
        };
        let mut points = Vec::with_capacity(nx * ny);
        for i in 0..nx.max(1) {
            for j in 0..ny.max(1) {
                points.push(Vector3::new(coord(i, nx, hx), coord(j, ny, hy), 0.0));
            }
        }
        Self {
            link,
            points,
            half_extents: [hx, hy],
            stiffness: 5000.0,
            damping: 30.0,
            friction: 0.3,
            slip_velocity: 2e-3,
        }
    }
}

fn validate_pad(p: &PadContact, num_links: usize) -> Result<()> {
    if p.link >= num_links {
        return Err(Error::InvalidConfig(format!(
            "pad link {} out of range",
            p.link
        )));
    }
    if p.points.is_empty()
        || p.points.iter().any(|v| !v.iter().all(|x| x.is_finite()))
        || !(p.stiffness >= 0.0 && p.damping >= 0.0 && p.friction >= 0.0 && p.slip_velocity > 0.0)
    {
        return Err(Error::InvalidConfig(
            "pad needs finite points and non-negative stiffness, damping, friction".into(),
        ));
    }
    Ok(())
}

/// Plant settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantConfig {
    /// Largest integration substep (s); a `step(dt)` is split into equal substeps no
    /// longer than this. Default 2e-4 (5 kHz).
    pub max_substep: f64,
    /// Rotor armature added to `M`'s diagonal (kg m^2), on top of what the model has.
    pub armature: Vec<f64>,
    /// Joint friction.
    pub friction: JointFriction,
    /// Torque limits (N m); commands are clipped.
    pub tau_max: Vec<f64>,
    /// Divergence bound on the kinetic energy (J).
    pub max_kinetic_energy: f64,
    /// Divergence bound on any joint velocity (rad/s or m/s).
    pub max_joint_velocity: f64,
    /// Bound on `h sqrt(K / m_eff)` for the contact (semi-implicit Euler is stable
    /// below 2; default 0.5).
    pub max_omega_h: f64,
    /// Substeps between evaluations of the rigid-body terms `M` (with its Cholesky
    /// factor) and `C qd + g` and of the pad's pose and Jacobian; contact forces,
    /// friction and integration run every substep, with the pad pose advanced in
    /// between by the held Jacobian (`p = p0 + J (q - q0)`, error O(|q - q0|^2)).
    /// Default 1 (everything every substep); `k` evaluates them at `1/k` of the
    /// substep rate (a multirate integrator: with 5 substeps per 1 kHz tick, once per
    /// tick), which is what makes a 6-DoF arm run at over 100x real time.
    pub dynamics_every: usize,
}

impl PlantConfig {
    /// Defaults for `dof` joints: 5 kHz, no extra armature, no friction, no torque
    /// limit, 1 kJ and 50 rad/s divergence bounds.
    pub fn new(dof: usize) -> Self {
        Self {
            max_substep: 2e-4,
            armature: vec![0.0; dof],
            friction: JointFriction::none(dof),
            tau_max: vec![f64::INFINITY; dof],
            max_kinetic_energy: 1e3,
            max_joint_velocity: 50.0,
            max_omega_h: 0.5,
            dynamics_every: 1,
        }
    }
}

/// The contact state after the last substep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactState {
    /// Force the surface exerts on the robot, world axes (N).
    pub force: Vector3<f64>,
    /// Moment of the contact forces about the pad frame origin, world axes (N m).
    pub moment: Vector3<f64>,
    /// Total normal force (N), `>= 0`.
    pub normal_force: f64,
    /// Number of pad points touching.
    pub points_in_contact: usize,
    /// Pad frame pose (world).
    pub pad_pose: Pose,
    /// Linear velocity of the pad origin (world, m/s).
    pub pad_velocity: Vector3<f64>,
}

/// A simulated arm, implementing [`Plant`]. `D` is the plant's true model: give it a
/// [`crate::MassScaled`] copy (or another model) so that the controller's nominal
/// model differs from it.
#[derive(Debug, Clone)]
pub struct ArmPlant<D: Dynamics> {
    model: D,
    cfg: PlantConfig,
    pad: Option<PadContact>,
    surface: Surface,
    dof: usize,
    t: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    contact: ContactState,
    kinetic: f64,
    // scratch
    poses: Vec<Pose>,
    jac: Matrix6xX<f64>,
    mass: DMatrix<f64>,
    rhs: DVector<f64>,
    bias: DVector<f64>,
    tau_cmd: Vec<f64>,
    /// `M` factored (lower Cholesky) at the last refresh.
    chol: DMatrix<f64>,
    substeps_since_refresh: usize,
    /// Joint positions and pad pose at the last exact kinematics evaluation.
    q_ref: Vec<f64>,
    pad_ref: Pose,
}

impl<D: Dynamics> ArmPlant<D> {
    /// A plant at rest at `q0`. With a `pad`, checks that the substep resolves the
    /// contact stiffness at `q0` ([`Error::StepTooLarge`] otherwise).
    pub fn new(
        model: D,
        cfg: PlantConfig,
        pad: Option<PadContact>,
        surface: Surface,
        q0: &[f64],
    ) -> Result<Self> {
        let dof = model.dof();
        for (what, v) in [
            ("armature", &cfg.armature),
            ("friction.viscous", &cfg.friction.viscous),
            ("friction.coulomb", &cfg.friction.coulomb),
            ("tau_max", &cfg.tau_max),
        ] {
            if v.len() != dof {
                return Err(Error::Dimension {
                    what,
                    expected: dof,
                    got: v.len(),
                });
            }
            if v.iter().any(|x| x.is_nan() || *x < 0.0) {
                return Err(Error::InvalidConfig(format!("{what} must be non-negative")));
            }
        }
        if cfg.dynamics_every == 0 {
            return Err(Error::InvalidConfig(
                "dynamics_every must be at least 1".into(),
            ));
        }
        if !(cfg.max_substep > 0.0 && cfg.max_substep.is_finite()) {
            return Err(Error::InvalidConfig("max_substep must be positive".into()));
        }
        if cfg.friction.coulomb_velocity.is_nan() || cfg.friction.coulomb_velocity <= 0.0 {
            return Err(Error::InvalidConfig(
                "friction.coulomb_velocity must be positive".into(),
            ));
        }
        if q0.len() != dof {
            return Err(Error::Dimension {
                what: "q0",
                expected: dof,
                got: q0.len(),
            });
        }
        let nn = surface.normal.norm();
        if !(nn > 1e-9 && nn.is_finite()) {
            return Err(Error::InvalidConfig(
                "surface normal must be non-zero".into(),
            ));
        }
        let surface = Surface {
            origin: surface.origin,
            normal: surface.normal / nn,
        };
        if let Some(p) = &pad {
            validate_pad(p, model.num_links())?;
        }
        let mut plant = Self {
            contact: ContactState {
                force: Vector3::zeros(),
                moment: Vector3::zeros(),
                normal_force: 0.0,
                points_in_contact: 0,
                pad_pose: Pose::identity(),
                pad_velocity: Vector3::zeros(),
            },
            kinetic: 0.0,
            poses: vec![Pose::identity(); model.num_links()],
            jac: Matrix6xX::zeros(dof),
            mass: DMatrix::zeros(dof, dof),
            rhs: DVector::zeros(dof),
            bias: DVector::zeros(dof),
            tau_cmd: vec![0.0; dof],
            chol: DMatrix::zeros(dof, dof),
            substeps_since_refresh: usize::MAX,
            q_ref: q0.to_vec(),
            pad_ref: Pose::identity(),
            model,
            cfg,
            pad,
            surface,
            dof,
            t: 0.0,
            q: q0.to_vec(),
            qd: vec![0.0; dof],
        };
        plant.set_state(q0, &vec![0.0; dof])?;
        plant.check_step()?;
        Ok(plant)
    }

    /// The plant's model.
    pub fn model(&self) -> &D {
        &self.model
    }
    /// The configuration.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }
    /// The pad contact, if any.
    pub fn pad(&self) -> Option<&PadContact> {
        self.pad.as_ref()
    }
    /// The surface.
    pub fn surface(&self) -> &Surface {
        &self.surface
    }
    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The contact after the last substep (at the current state).
    pub fn contact(&self) -> &ContactState {
        &self.contact
    }
    /// Kinetic energy `qd^T M qd / 2` at the start of the last substep (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.kinetic
    }
    /// Link poses at the current state (world), evaluated on demand (e.g. for the hand
    /// link carrying an obstacle, see [`crate::Obstacles::update`]).
    pub fn link_poses(&mut self) -> Result<&[Pose]> {
        self.model.link_poses(&self.q, &mut self.poses)?;
        Ok(&self.poses)
    }

    /// Puts the plant at `(q, qd)` and refreshes the contact state.
    pub fn set_state(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        tamp_core::error::check_vector("q", q, self.dof)?;
        tamp_core::error::check_vector("qd", qd, self.dof)?;
        self.q.copy_from_slice(q);
        self.qd.copy_from_slice(qd);
        self.contact_forces()?;
        self.substeps_since_refresh = usize::MAX;
        Ok(())
    }

    /// Replaces the contact (e.g. a carried box's bottom face on the hand link while it
    /// is held, `None` once it is let go) and refreshes the contact state. Fails, leaving
    /// the old contact in place, when the new one is malformed or too stiff for the
    /// substep.
    pub fn set_pad(&mut self, pad: Option<PadContact>) -> Result<()> {
        if let Some(p) = &pad {
            validate_pad(p, self.model.num_links())?;
        }
        let old = std::mem::replace(&mut self.pad, pad);
        self.substeps_since_refresh = usize::MAX;
        if self.pad.is_none() {
            self.contact.force = Vector3::zeros();
            self.contact.moment = Vector3::zeros();
            self.contact.normal_force = 0.0;
            self.contact.points_in_contact = 0;
            return Ok(());
        }
        let ok = self.check_step().and_then(|()| self.contact_forces());
        if ok.is_err() {
            self.pad = old;
            self.substeps_since_refresh = usize::MAX;
            self.contact_forces()?;
        }
        ok
    }

    /// `h sqrt(K / m_eff)` of the contact at the current configuration, with `m_eff`
    /// the pad's effective mass along the surface normal.
    pub fn omega_h(&mut self) -> Result<f64> {
        let Some(pad) = &self.pad else { return Ok(0.0) };
        self.model.mass_matrix(&self.q, &mut self.mass)?;
        for i in 0..self.dof {
            self.mass[(i, i)] += self.cfg.armature[i];
        }
        if !cholesky_in_place(&mut self.mass) {
            return Err(Error::MassMatrix { t: self.t });
        }
        self.model.jacobian(&self.q, pad.link, &mut self.jac)?;
        for c in 0..self.dof {
            self.rhs[c] = self.surface.normal.dot(&self.jac.fixed_view::<3, 1>(0, c));
        }
        self.bias.copy_from(&self.rhs);
        cholesky_solve(&self.mass, &mut self.bias);
        let inv_m = self.rhs.dot(&self.bias);
        self.substeps_since_refresh = usize::MAX; // the mass and bias buffers were reused
        let h = self.cfg.max_substep;
        // spring: h w with w = sqrt(K / m); damper: h b / (2 m) (semi-implicit Euler
        // is stable for both below 1 with margin, at 2 in the limit)
        Ok((h * (pad.stiffness * inv_m).max(0.0).sqrt()).max(0.5 * h * pad.damping * inv_m))
    }

    fn check_step(&mut self) -> Result<()> {
        let wh = self.omega_h()?;
        if wh > self.cfg.max_omega_h {
            return Err(Error::StepTooLarge {
                step: self.cfg.max_substep,
                omega_h: wh,
                limit: self.cfg.max_omega_h,
                reason: "pad stiffness on the effective mass along the surface normal",
            });
        }
        Ok(())
    }

    /// Pad pose, Jacobian and contact wrench at the current state, exactly.
    fn contact_forces(&mut self) -> Result<()> {
        self.contact_forces_at(true)
    }

    /// Pad pose, Jacobian and contact wrench at the current state.
    ///
    /// `exact`: evaluate the pad's pose and Jacobian at `q`; otherwise advance the pose
    /// held at the last exact evaluation by the held Jacobian, `p = p0 + J_v (q - q0)`,
    /// `R = exp(J_w (q - q0)) R0` (error O(|q - q0|^2), about 1e-8 m within a 1 ms tick).
    fn contact_forces_at(&mut self, exact: bool) -> Result<()> {
        let Some(pad) = &self.pad else {
            return Ok(());
        };
        let pose = if exact {
            let pose = self.model.link_pose(&self.q, pad.link)?;
            self.model.jacobian(&self.q, pad.link, &mut self.jac)?;
            self.q_ref.copy_from_slice(&self.q);
            self.pad_ref = pose;
            pose
        } else {
            let mut d = Vector6::zeros();
            for c in 0..self.dof {
                d += self.jac.column(c) * (self.q[c] - self.q_ref[c]);
            }
            let p0 = self.pad_ref;
            let dp = d.fixed_rows::<3>(0).into_owned();
            let dw = d.fixed_rows::<3>(3).into_owned();
            Pose::from_parts(
                nalgebra::Translation3::from(p0.translation.vector + dp),
                nalgebra::UnitQuaternion::from_scaled_axis(dw) * p0.rotation,
            )
        };
        let mut twist = Vector6::zeros();
        for c in 0..self.dof {
            twist += self.jac.column(c) * self.qd[c];
        }
        let v = twist.fixed_rows::<3>(0).into_owned();
        let w = twist.fixed_rows::<3>(3).into_owned();
        let n = self.surface.normal;
        let k = pad.stiffness / pad.points.len() as f64;
        let b = pad.damping / pad.points.len() as f64;
        let rot = pose.rotation.to_rotation_matrix();
        let depth0 = self.surface.depth(&Point3::from(pose.translation.vector));
        let eps2 = pad.slip_velocity * pad.slip_velocity;
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        let mut fn_total = 0.0;
        let mut touching = 0;
        for p in &pad.points {
            let r = rot * p;
            let depth = depth0 - r.dot(&n);
            if depth <= 0.0 {
                continue;
            }
            touching += 1;
            let vp = v + w.cross(&r);
            let vn = vp.dot(&n);
            let fn_i = (k * depth - b * vn).max(0.0);
            let vt = vp - n * vn;
            let ft = vt * (-pad.friction * fn_i / (vt.norm_squared() + eps2).sqrt());
            let f = n * fn_i + ft;
            force += f;
            moment += r.cross(&f);
            fn_total += fn_i;
        }
        self.contact = ContactState {
            force,
            moment,
            normal_force: fn_total,
            points_in_contact: touching,
            pad_pose: pose,
            pad_velocity: v,
        };
        Ok(())
    }

    /// One substep of length `h` with the (already clipped) command in `tau_cmd`.
    fn substep(&mut self, h: f64) -> Result<()> {
        let refresh = self.substeps_since_refresh >= self.cfg.dynamics_every;
        // contact wrench at the current state (pose, velocity)
        self.contact_forces_at(refresh)?;
        let n = self.dof;
        let wrench = Vector6::new(
            self.contact.force.x,
            self.contact.force.y,
            self.contact.force.z,
            self.contact.moment.x,
            self.contact.moment.y,
            self.contact.moment.z,
        );
        if refresh {
            self.model.mass_matrix(&self.q, &mut self.mass)?;
            self.model.bias_forces(&self.q, &self.qd, &mut self.bias)?;
            for i in 0..n {
                self.mass[(i, i)] += self.cfg.armature[i];
            }
            self.substeps_since_refresh = 0;
        }
        self.substeps_since_refresh += 1;
        let fr = &self.cfg.friction;
        let mut ke = 0.0;
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += self.mass[(i, j)] * self.qd[j];
            }
            ke += 0.5 * self.qd[i] * s;
            let tau_f = -fr.viscous[i] * self.qd[i]
                - fr.coulomb[i] * (self.qd[i] / fr.coulomb_velocity).tanh();
            let tau_c = if self.pad.is_some() {
                self.jac.column(i).dot(&wrench)
            } else {
                0.0
            };
            self.rhs[i] = self.tau_cmd[i] + tau_f + tau_c - self.bias[i];
        }
        self.kinetic = ke;
        if refresh {
            self.chol.copy_from(&self.mass);
            if !cholesky_in_place(&mut self.chol) {
                return Err(Error::MassMatrix { t: self.t });
            }
        }
        cholesky_solve(&self.chol, &mut self.rhs);
        for i in 0..n {
            self.qd[i] += self.rhs[i] * h;
            self.q[i] += self.qd[i] * h;
        }
        self.t += h;
        if self.q.iter().chain(&self.qd).any(|x| !x.is_finite()) || !ke.is_finite() {
            return Err(Error::NonFinite {
                what: "joint state",
                t: self.t,
            });
        }
        if ke > self.cfg.max_kinetic_energy {
            return Err(Error::EnergyBlowUp {
                energy: ke,
                limit: self.cfg.max_kinetic_energy,
                t: self.t,
            });
        }
        if let Some((joint, v)) = self
            .qd
            .iter()
            .enumerate()
            .find(|(_, v)| v.abs() > self.cfg.max_joint_velocity)
        {
            return Err(Error::ExcessiveVelocity {
                joint,
                velocity: *v,
                limit: self.cfg.max_joint_velocity,
                t: self.t,
            });
        }
        Ok(())
    }
}

impl<D: Dynamics> Plant for ArmPlant<D> {
    type Error = Error;

    fn dof(&self) -> usize {
        self.dof
    }
    fn q(&self) -> &[f64] {
        &self.q
    }
    fn qd(&self) -> &[f64] {
        &self.qd
    }
    /// Advances by `dt` holding `tau` (zero-order hold), clipped to the torque limits,
    /// in equal substeps no longer than `max_substep`.
    fn step(&mut self, dt: f64, tau: &[f64]) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::NonFinite {
                what: "dt",
                t: self.t,
            });
        }
        if tau.len() != self.dof {
            return Err(Error::Dimension {
                what: "tau",
                expected: self.dof,
                got: tau.len(),
            });
        }
        if tau.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                what: "torque command",
                t: self.t,
            });
        }
        for ((cmd, t), l) in self.tau_cmd.iter_mut().zip(tau).zip(&self.cfg.tau_max) {
            *cmd = t.clamp(-l, *l);
        }
        let k = (dt / self.cfg.max_substep - 1e-9).ceil().max(1.0) as usize;
        let h = dt / k as f64;
        for _ in 0..k {
            self.substep(h)?;
        }
        // contact state at the final state, for the sensor and the caller
        self.contact_forces()?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::Gantry;
    use tamp_core::testing::TwoLinkArm;

    fn pressed_mass(m: f64, k: f64) -> ArmPlant<Gantry> {
        let g = Gantry::pressed_mass(m);
        let mut pad = PadContact::grid(g.pad_link(), 0.02, 0.02, 3, 3);
        pad.stiffness = k;
        ArmPlant::new(
            g,
            PlantConfig::new(1),
            Some(pad),
            Surface::horizontal(0.0),
            &[0.001],
        )
        .unwrap()
    }

    #[test]
    fn a_body_resting_on_the_surface_presses_with_its_weight() {
        let m = 2.0;
        let mut p = pressed_mass(m, 5000.0);
        for _ in 0..3000 {
            p.step(1e-3, &[0.0]).unwrap();
        }
        let c = p.contact();
        assert_eq!(c.points_in_contact, 9);
        assert!(
            (c.normal_force - m * 9.81).abs() < 1e-6,
            "{}",
            c.normal_force
        );
        assert!((c.force.z - m * 9.81).abs() < 1e-6 && c.force.xy().norm() < 1e-12);
        // sunk by m g / K
        assert!((p.q()[0] + m * 9.81 / 5000.0).abs() < 1e-9, "{}", p.q()[0]);
    }

    #[test]
    fn energy_drifts_less_than_the_bound_without_torque_or_friction() {
        // E = T + V for the two-link arm (point masses, gravity along -y), 10 s at 5 kHz
        let arm = TwoLinkArm::new([0.6, 0.5], [2.0, 1.0], 9.81);
        let energy = |p: &ArmPlant<TwoLinkArm>| {
            let (q, qd) = (p.q(), p.qd());
            let mut m = DMatrix::zeros(2, 2);
            p.model().mass_matrix(q, &mut m).unwrap();
            let v = DVector::from_column_slice(qd);
            let y1 = 0.6 * q[0].sin();
            let y2 = y1 + 0.5 * (q[0] + q[1]).sin();
            0.5 * v.dot(&(&m * &v)) + 9.81 * (2.0 * y1 + 1.0 * y2)
        };
        let mut p = ArmPlant::new(
            arm,
            PlantConfig::new(2),
            None,
            Surface::horizontal(-10.0),
            &[0.3, 0.2],
        )
        .unwrap();
        let e0 = energy(&p);
        let mut worst: f64 = 0.0;
        let (mut first, mut last) = (0.0, 0.0);
        for k in 0..10_000 {
            p.step(1e-3, &[0.0, 0.0]).unwrap();
            let e = energy(&p);
            worst = worst.max((e - e0).abs());
            if k < 1000 {
                first += e / 1000.0;
            } else if k >= 9000 {
                last += e / 1000.0;
            }
        }
        // The swing exchanges about 2 x 9.81 x 1.1 x 3 ~ 60 J between T and V. Stated
        // bounds: the energy error stays below 0.1 J (0.2 % of the exchange; semi-implicit
        // Euler is symplectic, its error is an O(h) oscillation), and the secular drift
        // (mean of the last second minus mean of the first) below 0.01 J over 10 s.
        assert!(worst < 0.1, "energy error {worst} J");
        assert!(
            (last - first).abs() < 0.01,
            "energy drift {} J",
            last - first
        );
        assert!(p.qd().iter().any(|v| v.abs() > 1.0), "the arm did swing");
    }

    #[test]
    fn a_step_too_large_for_the_contact_is_a_typed_error() {
        let g = Gantry::pressed_mass(1.0);
        let mut pad = PadContact::grid(g.pad_link(), 0.02, 0.02, 2, 2);
        pad.stiffness = 1e9;
        let err = ArmPlant::new(
            g,
            PlantConfig::new(1),
            Some(pad),
            Surface::horizontal(0.0),
            &[0.0],
        )
        .unwrap_err();
        assert!(matches!(err, Error::StepTooLarge { .. }), "{err}");
        assert!(err.to_string().contains("too large"));
    }

    #[test]
    fn a_contact_can_be_added_and_removed_and_a_bad_one_is_refused() {
        let g = Gantry::pressed_mass(1.0);
        let link = g.pad_link();
        let mut p = ArmPlant::new(
            g,
            PlantConfig::new(1),
            None,
            Surface::horizontal(0.0),
            &[-0.001],
        )
        .unwrap();
        assert_eq!(p.contact().normal_force, 0.0);
        let mut pad = PadContact::grid(link, 0.02, 0.02, 2, 2);
        pad.stiffness = 4000.0;
        p.set_pad(Some(pad.clone())).unwrap();
        let f = p.contact().normal_force;
        assert!((f - 4.0).abs() < 1e-6, "{f}");
        let mut stiff = pad.clone();
        stiff.stiffness = 1e9;
        assert!(matches!(
            p.set_pad(Some(stiff)),
            Err(Error::StepTooLarge { .. })
        ));
        let mut bad = pad;
        bad.link = 99;
        assert!(matches!(p.set_pad(Some(bad)), Err(Error::InvalidConfig(_))));
        assert!((p.contact().normal_force - f).abs() < 1e-12);
        p.set_pad(None).unwrap();
        assert_eq!(p.contact().normal_force, 0.0);
    }

    #[test]
    fn a_runaway_torque_stops_with_an_energy_error() {
        let mut p = pressed_mass(1.0, 5000.0);
        let mut result = Ok(());
        for _ in 0..2000 {
            result = p.step(1e-3, &[5e3]);
            if result.is_err() {
                break;
            }
        }
        assert!(
            matches!(
                result,
                Err(Error::EnergyBlowUp { .. }) | Err(Error::ExcessiveVelocity { .. })
            ),
            "{result:?}"
        );
        assert!(matches!(
            p.step(1e-3, &[f64::NAN]),
            Err(Error::NonFinite { .. })
        ));
    }

    #[test]
    fn torque_limits_clip_and_friction_brakes() {
        let g = Gantry::new(&[Vector3::x()], &[1.0]);
        let mut cfg = PlantConfig::new(1);
        cfg.tau_max = vec![2.0];
        let mut p = ArmPlant::new(g.clone(), cfg, None, Surface::horizontal(-1.0), &[0.0]).unwrap();
        p.step(1.0, &[100.0]).unwrap();
        // a = 2 m/s^2 for 1 s
        assert!((p.qd()[0] - 2.0).abs() < 1e-9);
        let mut cfg = PlantConfig::new(1);
        cfg.friction = JointFriction {
            viscous: vec![0.0],
            coulomb: vec![0.5],
            coulomb_velocity: 1e-3,
        };
        let mut p = ArmPlant::new(g, cfg, None, Surface::horizontal(-1.0), &[0.0]).unwrap();
        p.set_state(&[0.0], &[1.0]).unwrap();
        p.step(1.0, &[0.0]).unwrap();
        // decelerates at 0.5 m/s^2
        assert!((p.qd()[0] - 0.5).abs() < 1e-3, "{}", p.qd()[0]);
    }

    #[test]
    fn sliding_pad_feels_coulomb_friction() {
        let g = Gantry::xyz([1.0, 1.0, 2.0]);
        let pad = PadContact::grid(g.pad_link(), 0.02, 0.02, 3, 3);
        let mut p = ArmPlant::new(
            g,
            PlantConfig::new(3),
            Some(pad),
            Surface::horizontal(0.0),
            &[0.0, 0.0, -0.002],
        )
        .unwrap();
        p.set_state(&[0.0, 0.0, -0.002], &[0.1, 0.0, 0.0]).unwrap();
        let c = *p.contact();
        assert!((c.normal_force - 10.0).abs() < 1e-9);
        // mu F_n against the motion (v >> eps)
        assert!(
            (c.force.x + 0.3 * 10.0 * 0.1 / (0.01f64 + 4e-6).sqrt()).abs() < 1e-9,
            "{}",
            c.force.x
        );
    }
}
