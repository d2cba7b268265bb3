//! The NRIC controller: nominal model with joint PD (eq. 1), the force / null-space
//! hierarchy (eqs. 2-6) and the internal-loop compensator, per docs/control.md.

use crate::hierarchy::combine_in_place;
use crate::linalg::cholesky_in_place;
use crate::{Error, NricConfig, Result};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};
use tamp_core::{Controller, Dynamics, Measurement, Reference};

/// Where the controller is in a press-and-wipe cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// No force task: joint tracking only (eq. 1).
    Free,
    /// A force task is requested but the tool has not touched down yet: joint tracking,
    /// force integrator held at zero.
    Approach,
    /// In contact: the force reference ramps to the target and the hierarchy is blended in.
    Contact,
    /// The force task was withdrawn: the reference ramps to zero, then the hierarchy is
    /// blended out and the controller returns to [`Mode::Free`].
    LiftOff,
}

/// What the last tick did, for logging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Mode after the tick.
    pub mode: Mode,
    /// Force reference in effect (N), after the ramp.
    pub force_ref: f64,
    /// Measured normal force `n . F_meas` (N).
    pub force_normal: f64,
    /// Blend weight of the hierarchy in `[0, 1]`.
    pub alpha: f64,
    /// Largest `|q_n - q|` (rad).
    pub nominal_error: f64,
    /// Largest `|tau_aux|` (N m).
    pub tau_aux_max: f64,
    /// Whether a torque limit clipped the command.
    pub saturated: bool,
}

/// NRIC joint tracking with the hierarchical force controller, over a nominal model `D`.
///
/// Allocates only in [`NricController::new`]; [`Controller::step`] works on
/// preallocated buffers.
#[derive(Debug, Clone)]
pub struct NricController<D: Dynamics> {
    model: D,
    cfg: NricConfig,
    dof: usize,
    // state
    qn: DVector<f64>,
    qdn: DVector<f64>,
    icc_int: DVector<f64>,
    force_int: f64,
    force_ref: f64,
    force_ref_rate: f64,
    ramp: Ramp,
    alpha: f64,
    normal: Vector3<f64>,
    mode: Mode,
    started: bool,
    info: StepInfo,
    // scratch
    mass: DMatrix<f64>,
    chol: DMatrix<f64>,
    jac_n: Matrix6xX<f64>,
    jac_r: Matrix6xX<f64>,
    bias: DVector<f64>,
    grav_q: DVector<f64>,
    tau_ext: DVector<f64>,
    qdd: DVector<f64>,
    j1: DVector<f64>,
    scratch: DVector<f64>,
    tau_c: DVector<f64>,
}

impl<D: Dynamics> NricController<D> {
    /// A controller over the nominal `model` (the one the controller believes; never the
    /// plant's own). Fails when `cfg` does not fit the model.
    pub fn new(model: D, cfg: NricConfig) -> Result<Self> {
        let dof = model.dof();
        cfg.validate(dof)?;
        if cfg.tool_link >= model.num_links() {
            return Err(Error::InvalidConfig(format!(
                "tool link {} out of range ({} links)",
                cfg.tool_link,
                model.num_links()
            )));
        }
        let v = || DVector::zeros(dof);
        Ok(Self {
            model,
            cfg,
            dof,
            qn: v(),
            qdn: v(),
            icc_int: v(),
            force_int: 0.0,
            force_ref: 0.0,
            force_ref_rate: 0.0,
            ramp: Ramp {
                from: 0.0,
                to: 0.0,
                t: 0.0,
                duration: 0.0,
            },
            alpha: 0.0,
            normal: Vector3::z(),
            mode: Mode::Free,
            started: false,
            info: StepInfo {
                mode: Mode::Free,
                force_ref: 0.0,
                force_normal: 0.0,
                alpha: 0.0,
                nominal_error: 0.0,
                tau_aux_max: 0.0,
                saturated: false,
            },
            mass: DMatrix::zeros(dof, dof),
            chol: DMatrix::zeros(dof, dof),
            jac_n: Matrix6xX::zeros(dof),
            jac_r: Matrix6xX::zeros(dof),
            bias: v(),
            grav_q: v(),
            tau_ext: v(),
            qdd: v(),
            j1: v(),
            scratch: v(),
            tau_c: v(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NricConfig {
        &self.cfg
    }
    /// The nominal model.
    pub fn model(&self) -> &D {
        &self.model
    }
    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }
    /// The nominal joint positions `q_n`.
    pub fn nominal_q(&self) -> &[f64] {
        self.qn.as_slice()
    }
    /// The nominal joint velocities `qd_n`.
    pub fn nominal_qd(&self) -> &[f64] {
        self.qdn.as_slice()
    }
    /// What the last tick did.
    pub fn info(&self) -> StepInfo {
        self.info
    }

    fn check(&self, what: &'static str, v: &[f64]) -> Result<()> {
        if v.len() != self.dof {
            return Err(Error::Dimension {
                what,
                expected: self.dof,
                got: v.len(),
            });
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite { what });
        }
        Ok(())
    }

    /// Starts a smooth ramp of the force reference from its current value to `to`:
    /// `F = F0 + (F1 - F0)(1 - cos(pi s / T)) / 2`, with `T` chosen so that the peak rate
    /// is `ramp_rate`. Rate and value are continuous at both ends, so neither the
    /// reference nor its rate feed-forward steps the commanded acceleration.
    fn start_ramp(&mut self, to: f64) {
        let delta = (to - self.force_ref).abs();
        self.ramp = Ramp {
            from: self.force_ref,
            to,
            t: 0.0,
            duration: std::f64::consts::FRAC_PI_2 * delta / self.cfg.force.ramp_rate,
        };
    }

    /// Advances the ramp by `dt`: the reference and its rate.
    fn advance_ramp(&mut self, dt: f64) {
        let r = &mut self.ramp;
        r.t = (r.t + dt).min(r.duration);
        if r.duration <= 0.0 || r.t >= r.duration {
            self.force_ref = r.to;
            self.force_ref_rate = 0.0;
            return;
        }
        let x = std::f64::consts::PI * r.t / r.duration;
        self.force_ref = r.from + (r.to - r.from) * 0.5 * (1.0 - x.cos());
        self.force_ref_rate = (r.to - r.from) * 0.5 * x.sin() * std::f64::consts::PI / r.duration;
    }

    /// The mode machine: decides mode, blend weight and force reference for this tick.
    fn update_mode(&mut self, dt: f64, force_normal: f64, target: Option<f64>) {
        let fc = &self.cfg.force;
        let blend = dt / fc.blend_time;
        let threshold = fc.contact_threshold;
        match (self.mode, target) {
            (Mode::Free, Some(_)) => self.mode = Mode::Approach,
            (Mode::Approach, None) => self.mode = Mode::Free,
            (Mode::Contact, None) => {
                self.mode = Mode::LiftOff;
                self.start_ramp(0.0);
            }
            (Mode::LiftOff, Some(f)) => {
                self.mode = Mode::Contact;
                self.start_ramp(f);
            }
            (Mode::Contact, Some(f)) if f != self.ramp.to => self.start_ramp(f),
            _ => {}
        }
        match self.mode {
            Mode::Free => {
                self.alpha = 0.0;
                self.force_ref = 0.0;
                self.force_ref_rate = 0.0;
                self.force_int = 0.0;
            }
            Mode::Approach => {
                self.force_int = 0.0;
                self.force_ref_rate = 0.0;
                if force_normal >= threshold {
                    // bumpless touch-down: start the ramp at the force already felt
                    self.mode = Mode::Contact;
                    self.force_ref = force_normal;
                    self.start_ramp(target.unwrap_or(0.0));
                    self.alpha = blend.min(1.0);
                }
            }
            Mode::Contact => {
                self.advance_ramp(dt);
                self.alpha = (self.alpha + blend).min(1.0);
            }
            Mode::LiftOff => {
                self.advance_ramp(dt);
                if self.force_ref == 0.0 {
                    self.alpha = (self.alpha - blend).max(0.0);
                    if self.alpha == 0.0 {
                        self.mode = Mode::Free;
                        self.force_int = 0.0;
                    }
                }
            }
        }
    }
}

/// A smooth ramp of the force reference.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ramp {
    from: f64,
    to: f64,
    t: f64,
    duration: f64,
}

impl<D: Dynamics> Controller for NricController<D> {
    type Error = Error;

    fn reset(&mut self, q: &[f64], qd: &[f64]) -> Result<()> {
        self.check("q", q)?;
        self.check("qd", qd)?;
        self.qn.copy_from_slice(q);
        self.qdn.copy_from_slice(qd);
        self.icc_int.fill(0.0);
        self.force_int = 0.0;
        self.force_ref = 0.0;
        self.force_ref_rate = 0.0;
        self.ramp = Ramp {
            from: 0.0,
            to: 0.0,
            t: 0.0,
            duration: 0.0,
        };
        self.alpha = 0.0;
        self.mode = Mode::Free;
        self.started = true;
        Ok(())
    }

    fn step(
        &mut self,
        dt: f64,
        measured: &Measurement<'_>,
        reference: &Reference<'_>,
        tau: &mut [f64],
    ) -> Result<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::NonFinite { what: "dt" });
        }
        self.check("measured q", measured.q)?;
        self.check("measured qd", measured.qd)?;
        self.check("reference q", reference.q)?;
        self.check("reference qd", reference.qd)?;
        self.check("reference qdd", reference.qdd)?;
        if tau.len() != self.dof {
            return Err(Error::Dimension {
                what: "tau",
                expected: self.dof,
                got: tau.len(),
            });
        }
        if measured.force.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                what: "measured force",
            });
        }
        if !self.started {
            self.reset(measured.q, measured.qd)?;
        }
        let target = match reference.force {
            Some(task) => {
                let nn = task.normal.norm();
                if !(nn.is_finite() && nn > 1e-9 && task.force.is_finite()) {
                    return Err(Error::BadNormal);
                }
                self.normal = task.normal / nn;
                Some(task.force)
            }
            None => None,
        };
        let n = self.dof;
        let f_meas = measured.force;
        // 0: the measured normal force; its mode decisions
        let force_normal = self.normal.dot(&f_meas);
        self.update_mode(dt, force_normal, target);

        // 1: nominal terms at (q_n, qd_n); real Jacobian and gravity at q
        let m = &self.model;
        m.mass_matrix(self.qn.as_slice(), &mut self.mass)?;
        // coriolis / gravity rather than inverse_dynamics with zero buffers: kin-urdf
        // overrides both with allocation-free partial RNEA passes
        m.coriolis(self.qn.as_slice(), self.qdn.as_slice(), &mut self.bias)?;
        m.gravity(measured.q, &mut self.grav_q)?;
        m.jacobian(measured.q, self.cfg.tool_link, &mut self.jac_r)?;
        for c in 0..n {
            self.tau_ext[c] = self.jac_r.fixed_view::<3, 1>(0, c).dot(&f_meas);
        }
        self.chol.copy_from(&self.mass);
        if !cholesky_in_place(&mut self.chol) {
            return Err(Error::MassMatrixNotPositiveDefinite);
        }

        // 2: priority 2, eq. (1), into qdd
        let jg = &self.cfg.joint;
        for i in 0..n {
            self.qdd[i] = -self.bias[i]
                + jg.kp[i] * (reference.q[i] - self.qn[i])
                + jg.kv[i] * (reference.qd[i] - self.qdn[i])
                + self.tau_ext[i];
        }
        if self.cfg.feedforward {
            for i in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += self.mass[(i, k)] * reference.qdd[k];
                }
                self.qdd[i] += s;
            }
        }
        crate::linalg::cholesky_solve(&self.chol, &mut self.qdd);

        // 3-4: priority 1, eq. (5), and the hierarchy, eq. (6)
        if self.alpha > 0.0 {
            m.jacobian(self.qn.as_slice(), self.cfg.tool_link, &mut self.jac_n)?;
            for c in 0..n {
                self.j1[c] = self.normal.dot(&self.jac_n.fixed_view::<3, 1>(0, c));
            }
            let fc = &self.cfg.force;
            let e_f = self.force_ref - force_normal;
            let pd1 = self.j1.dot(&self.qdn);
            let lim = if fc.ki > 0.0 {
                fc.integral_limit / fc.ki
            } else {
                0.0
            };
            let integ = (self.force_int + e_f * dt).clamp(-lim, lim);
            let pd1_ref = if fc.k_env > 0.0 {
                -self.force_ref_rate / fc.k_env
            } else {
                0.0
            };
            let pdd1 = -(fc.kp * e_f + fc.ki * integ) - fc.damping * (pd1 - pd1_ref);
            combine_in_place(
                &self.chol,
                &self.j1,
                pdd1,
                self.alpha,
                &mut self.scratch,
                &mut self.qdd,
            )?;
            self.force_int = integ;
        }

        // 5: nominal input tau_c = M_n qdd' + C_n qd_n - tau_ext
        self.tau_c.gemv(1.0, &self.mass, &self.qdd, 0.0);
        self.tau_c += &self.bias;
        self.tau_c -= &self.tau_ext;

        // 6-7: compensator and saturated real torque, with conditional integration
        let icc = &self.cfg.icc;
        let mut saturated = false;
        let mut nominal_error: f64 = 0.0;
        let mut aux_max: f64 = 0.0;
        #[allow(clippy::needless_range_loop)]
        for i in 0..n {
            let e = self.qn[i] - measured.q[i];
            let ed = self.qdn[i] - measured.qd[i];
            let integ = (self.icc_int[i] + e * dt).clamp(-icc.integral_limit, icc.integral_limit);
            let aux = (icc.k[i] + icc.inv_gamma2) * (ed + icc.kp * e + icc.ki * integ);
            let raw = self.grav_q[i] + self.tau_c[i] + aux;
            let lim = self.cfg.tau_max[i];
            let out = raw.clamp(-lim, lim);
            if out != raw {
                saturated = true;
            } else {
                self.icc_int[i] = integ;
            }
            tau[i] = out; // i indexes five arrays at once
            nominal_error = nominal_error.max(e.abs());
            aux_max = aux_max.max(aux.abs());
        }

        // 8: integrate the nominal robot, semi-implicit Euler
        self.qdn.axpy(dt, &self.qdd, 1.0);
        self.qn.axpy(dt, &self.qdn, 1.0);

        if tau.iter().any(|x| !x.is_finite()) {
            return Err(Error::Diverged {
                what: "torque",
                t: measured.t,
            });
        }
        if self
            .qn
            .iter()
            .chain(self.qdn.iter())
            .any(|x| !x.is_finite())
        {
            return Err(Error::Diverged {
                what: "nominal state",
                t: measured.t,
            });
        }
        self.info = StepInfo {
            mode: self.mode,
            force_ref: self.force_ref,
            force_normal,
            alpha: self.alpha,
            nominal_error,
            tau_aux_max: aux_max,
            saturated,
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tamp_core::ForceTask;
    use tamp_core::testing::TwoLinkArm;

    /// The plant: a two-link arm 15 % heavier than the nominal, semi-implicit Euler at
    /// 5 kHz, control at 1 kHz.
    struct Sim {
        arm: TwoLinkArm,
        q: Vec<f64>,
        qd: Vec<f64>,
    }

    impl Sim {
        fn step(&mut self, tau: &[f64]) {
            let h = 2e-4;
            let mut qdd = DVector::zeros(2);
            for _ in 0..5 {
                self.arm
                    .forward_dynamics(&self.q, &self.qd, tau, &mut qdd)
                    .unwrap();
                for i in 0..2 {
                    self.qd[i] += qdd[i] * h;
                    self.q[i] += self.qd[i] * h;
                }
            }
        }
    }

    fn setup(q0: &[f64]) -> (NricController<TwoLinkArm>, Sim) {
        let nominal = TwoLinkArm::new([0.6, 0.5], [3.0, 2.0], 9.81);
        let real = TwoLinkArm::new([0.6, 0.5], [3.45, 2.3], 9.81);
        let cfg = NricConfig::for_model(&nominal, q0, 3).unwrap();
        let mut c = NricController::new(nominal, cfg).unwrap();
        c.reset(q0, &[0.0, 0.0]).unwrap();
        (
            c,
            Sim {
                arm: real,
                q: q0.to_vec(),
                qd: vec![0.0; 2],
            },
        )
    }

    fn tick(
        c: &mut NricController<TwoLinkArm>,
        s: &mut Sim,
        t: f64,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) {
        let mut tau = [0.0; 2];
        let meas = Measurement {
            t,
            q: &s.q.clone(),
            qd: &s.qd.clone(),
            force: Vector3::zeros(),
        };
        let r = Reference {
            q,
            qd,
            qdd,
            force: None,
        };
        c.step(1e-3, &meas, &r, &mut tau).unwrap();
        s.step(&tau);
    }

    #[test]
    fn free_motion_converges_on_a_step() {
        let (mut c, mut s) = setup(&[0.2, 0.3]);
        let goal = [0.6, -0.2];
        for k in 0..2000 {
            tick(&mut c, &mut s, k as f64 * 1e-3, &goal, &[0.0; 2], &[0.0; 2]);
        }
        let err = (s.q[0] - goal[0]).abs().max((s.q[1] - goal[1]).abs());
        assert!(err < 1e-4, "step error {err}");
        assert!(s.qd.iter().all(|v| v.abs() < 1e-3));
        assert_eq!(c.mode(), Mode::Free);
    }

    #[test]
    fn free_motion_converges_on_a_trajectory() {
        for ff in [false, true] {
            let (mut c, mut s) = setup(&[0.2, 0.3]);
            c.cfg.feedforward = ff;
            let mut worst: f64 = 0.0;
            for k in 0..3000 {
                let t = k as f64 * 1e-3;
                let w = 2.0;
                let q = [0.2 + 0.3 * (w * t).sin(), 0.3 - 0.2 * (w * t).sin()];
                let qd = [0.3 * w * (w * t).cos(), -0.2 * w * (w * t).cos()];
                let qdd = [-0.3 * w * w * (w * t).sin(), 0.2 * w * w * (w * t).sin()];
                tick(&mut c, &mut s, t, &q, &qd, &qdd);
                if t > 2.0 {
                    let tn = t + 1e-3;
                    let qn = [0.2 + 0.3 * (w * tn).sin(), 0.3 - 0.2 * (w * tn).sin()];
                    worst = worst
                        .max((s.q[0] - qn[0]).abs())
                        .max((s.q[1] - qn[1]).abs());
                }
            }
            // PD at 30 rad/s without feed-forward lags by about |qdd_d| / w^2 = 1.3e-3 rad
            let bound = if ff { 2e-4 } else { 3e-3 };
            assert!(worst < bound, "ff {ff}: tracking error {worst}");
        }
    }

    #[test]
    fn modes_switch_in_order_and_the_reference_ramps() {
        let (mut c, mut s) = setup(&[0.3, 1.2]);
        let q = s.q.clone();
        let task = ForceTask {
            normal: Vector3::y(),
            force: 10.0,
        };
        let mut tau = [0.0; 2];
        let mut seen = vec![];
        let mut prev_ref = 0.0;
        for k in 0..1500 {
            let t = k as f64 * 1e-3;
            // a synthetic contact: the sensor reads 2 N from tick 100 on
            let force = if k >= 100 {
                Vector3::new(0.0, 2.0, 0.0)
            } else {
                Vector3::zeros()
            };
            let r = Reference {
                q: &q,
                qd: &[0.0; 2],
                qdd: &[0.0; 2],
                force: (k < 800).then_some(task),
            };
            let meas = Measurement {
                t,
                q: &s.q.clone(),
                qd: &s.qd.clone(),
                force,
            };
            c.step(1e-3, &meas, &r, &mut tau).unwrap();
            s.step(&[0.0; 2].map(|_: f64| 0.0));
            let info = c.info();
            if seen.last() != Some(&info.mode) {
                seen.push(info.mode);
            }
            // the reference never jumps by more than the slew rate
            assert!((info.force_ref - prev_ref).abs() <= 10.0 / 0.3 * 1e-3 + 1e-9 || k == 100);
            prev_ref = info.force_ref;
            if k == 99 {
                assert_eq!(info.mode, Mode::Approach);
            }
            if k == 100 {
                assert_eq!(info.force_ref, 2.0, "bumpless start at the felt force");
            }
            if k == 799 {
                assert!((info.force_ref - 10.0).abs() < 1e-9 && info.alpha == 1.0);
            }
        }
        assert_eq!(
            seen,
            vec![Mode::Approach, Mode::Contact, Mode::LiftOff, Mode::Free]
        );
    }

    #[test]
    fn bad_inputs_are_typed_errors() {
        let (mut c, _) = setup(&[0.2, 0.3]);
        let mut tau = [0.0; 2];
        let r = Reference {
            q: &[0.0; 2],
            qd: &[0.0; 2],
            qdd: &[0.0; 2],
            force: None,
        };
        let meas = Measurement {
            t: 0.0,
            q: &[f64::NAN, 0.0],
            qd: &[0.0; 2],
            force: Vector3::zeros(),
        };
        assert!(matches!(
            c.step(1e-3, &meas, &r, &mut tau),
            Err(Error::NonFinite { .. })
        ));
        let meas = Measurement {
            t: 0.0,
            q: &[0.0],
            qd: &[0.0; 2],
            force: Vector3::zeros(),
        };
        assert!(matches!(
            c.step(1e-3, &meas, &r, &mut tau),
            Err(Error::Dimension { .. })
        ));
        let meas = Measurement {
            t: 0.0,
            q: &[0.0; 2],
            qd: &[0.0; 2],
            force: Vector3::zeros(),
        };
        let bad = Reference {
            force: Some(ForceTask {
                normal: Vector3::zeros(),
                force: 1.0,
            }),
            ..r
        };
        assert!(matches!(
            c.step(1e-3, &meas, &bad, &mut tau),
            Err(Error::BadNormal)
        ));
    }
}
