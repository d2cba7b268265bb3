//! Gains and limits, with the documented defaults (docs/control.md).

use crate::{Error, Result};
use nalgebra::DMatrix;
use tamp_core::Dynamics;

/// Nominal joint PD of eq. (1): `K_p (q_d - q_n) + K_v (qd_d - qd_n)`, per joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointGains {
    /// Stiffness `K_p` (N m / rad).
    pub kp: Vec<f64>,
    /// Damping `K_v` (N m s / rad).
    pub kv: Vec<f64>,
}

impl JointGains {
    /// The documented rule `K_p,i = w^2 M_ii`, `K_v,i = 2 zeta w M_ii` from the diagonal
    /// of the mass matrix (bandwidth `w` rad/s, damping ratio `zeta`).
    pub fn from_inertia(m_diag: &[f64], w: f64, zeta: f64) -> Self {
        Self {
            kp: m_diag.iter().map(|m| w * w * m).collect(),
            kv: m_diag.iter().map(|m| 2.0 * zeta * w * m).collect(),
        }
    }

    /// [`JointGains::from_inertia`] with `M(q0)` of `model`.
    pub fn for_model<D: Dynamics + ?Sized>(
        model: &D,
        q0: &[f64],
        w: f64,
        zeta: f64,
    ) -> Result<Self> {
        let n = model.dof();
        let mut m = DMatrix::zeros(n, n);
        model.mass_matrix(q0, &mut m)?;
        let diag: Vec<f64> = (0..n).map(|i| m[(i, i)]).collect();
        Ok(Self::from_inertia(&diag, w, zeta))
    }
}

/// Force loop of eq. (5) on the contact normal, with its ramp and anti-windup.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceGains {
    /// Proportional gain `k_P` ((m/s^2) / N).
    pub kp: f64,
    /// Integral gain `k_I` ((m/s^2) / (N s)).
    pub ki: f64,
    /// Damping `d_f` on the normal velocity (1/s); stands for `K_d de_f` on a spring contact.
    pub damping: f64,
    /// Peak rate of the force reference (N/s) on its raised-cosine ramps: from the
    /// contact force to the target on touch-down, between targets, and back to zero at
    /// lift-off (10 N takes `pi/2 x 10 / ramp_rate` s, 0.47 s at the default).
    pub ramp_rate: f64,
    /// Anti-windup: bound on `|k_I E_f|` (m/s^2).
    pub integral_limit: f64,
    /// Normal force (N) at which an approach counts as touching down.
    pub contact_threshold: f64,
    /// Time (s) over which the hierarchy is blended in at touch-down and out at lift-off.
    pub blend_time: f64,
    /// Contact stiffness the loop is designed for (N/m); with it the damping acts on
    /// `pd_1 + dF_ref/dt / K_env`, so that a ramping reference is followed without the
    /// lag of a type-1 loop (`K_d de_f` with `de_f` including the reference's rate).
    /// 0 leaves the damping on `pd_1` alone.
    pub k_env: f64,
}

impl ForceGains {
    /// The documented design: a triple pole at `w_f` rad/s on a contact of stiffness
    /// `k_env` N/m: `k_P = 3 w_f^2 / K_env`, `k_I = w_f^3 / K_env`, `d_f = 3 w_f`.
    /// Ramp 10 N in 0.3 s, anti-windup 5 m/s^2, touch-down at 1 N, 50 ms blend.
    pub fn triple_pole(w_f: f64, k_env: f64) -> Self {
        Self {
            kp: 3.0 * w_f * w_f / k_env,
            ki: w_f * w_f * w_f / k_env,
            damping: 3.0 * w_f,
            ramp_rate: 10.0 / 0.3,
            integral_limit: 5.0,
            contact_threshold: 1.0,
            blend_time: 0.05,
            k_env,
        }
    }
}

impl Default for ForceGains {
    /// `triple_pole(30 rad/s, 5 kN/m)`: `k_P = 0.54`, `k_I = 5.4`, `d_f = 90`.
    fn default() -> Self {
        Self::triple_pole(30.0, 5000.0)
    }
}

/// The internal-loop (H-infinity PID) compensator of NRIC on the nominal-real error:
/// `tau_aux = (K + gamma^-2 I)(ed + K_P e + K_I E)`.
#[derive(Debug, Clone, PartialEq)]
pub struct IccGains {
    /// Per-joint `K`.
    pub k: Vec<f64>,
    /// `gamma^-2`.
    pub inv_gamma2: f64,
    /// `K_P` (1/s).
    pub kp: f64,
    /// `K_I` (1/s^2); the documented choice is `K_P^2 / 4` (needs `K_P^2 > 2 K_I`).
    pub ki: f64,
    /// Anti-windup: bound on each `|E_i|` (rad s).
    pub integral_limit: f64,
}

impl IccGains {
    /// The documented gains: `K = [60, 60, 40, 20, 20, 20]` (joints past the sixth get
    /// 20), `gamma^-2 = 4`, `K_P = 20`, `K_I = 100`.
    pub fn documented(dof: usize) -> Self {
        const K6: [f64; 6] = [60.0, 60.0, 40.0, 20.0, 20.0, 20.0];
        Self {
            k: (0..dof)
                .map(|i| K6.get(i).copied().unwrap_or(20.0))
                .collect(),
            inv_gamma2: 4.0,
            kp: 20.0,
            ki: 100.0,
            integral_limit: 0.05,
        }
    }

    /// Compensator gains from the inertia rule `(K_i + gamma^-2) T / M_ii = margin`
    /// (documented bound: margin < 0.5), with the documented `gamma^-2 = 4`, `K_P = 20`,
    /// `K_I = 100`; `K_i` is at least 0. A margin of 0.1-0.2 is a stiff but safe choice
    /// where the documented 6-DoF values are too soft (light axes, no armature).
    pub fn from_inertia(m_diag: &[f64], dt: f64, margin: f64) -> Self {
        let inv_gamma2 = 4.0;
        Self {
            k: m_diag
                .iter()
                .map(|m| (margin * m / dt - inv_gamma2).max(0.0))
                .collect(),
            ..Self::documented(m_diag.len())
        }
    }

    /// The discrete-time margin `max_i (K_i + gamma^-2) T / M_ii` (documented bound 0.5).
    pub fn step_margin(&self, m_diag: &[f64], dt: f64) -> f64 {
        self.k
            .iter()
            .zip(m_diag)
            .map(|(k, m)| (k + self.inv_gamma2) * dt / m)
            .fold(0.0, f64::max)
    }
}

/// Everything the [`crate::NricController`] needs besides its model.
#[derive(Debug, Clone, PartialEq)]
pub struct NricConfig {
    /// Link whose frame origin is the tool point (the pad's contact face centre).
    pub tool_link: usize,
    /// Joint PD of eq. (1).
    pub joint: JointGains,
    /// Force loop of eq. (5).
    pub force: ForceGains,
    /// NRIC compensator.
    pub icc: IccGains,
    /// Torque limits (N m), per joint; infinite for none.
    pub tau_max: Vec<f64>,
    /// Add `M_n qdd_d` to eq. (1) (off in the documented controller).
    pub feedforward: bool,
}

impl NricConfig {
    /// The documented controller for `model` around `q0`: joint PD with `w = 30 rad/s`,
    /// `zeta = 1` on `M(q0)`, [`ForceGains::default`], [`IccGains::documented`], torque
    /// limits from the model's joint efforts.
    pub fn for_model<D: Dynamics + ?Sized>(
        model: &D,
        q0: &[f64],
        tool_link: usize,
    ) -> Result<Self> {
        let dof = model.dof();
        if tool_link >= model.num_links() {
            return Err(Error::InvalidConfig(format!(
                "tool link {tool_link} out of range ({} links)",
                model.num_links()
            )));
        }
        Ok(Self {
            tool_link,
            joint: JointGains::for_model(model, q0, 30.0, 1.0)?,
            force: ForceGains::default(),
            icc: IccGains::documented(dof),
            tau_max: model.joint_limits().iter().map(|l| l.effort).collect(),
            feedforward: false,
        })
    }

    /// Checks lengths, signs and the stability conditions of the force loop
    /// (`d_f k_P > k_I`) and the compensator (`K_P^2 > 2 K_I`).
    pub fn validate(&self, dof: usize) -> Result<()> {
        let bad = |s: String| Err(Error::InvalidConfig(s));
        for (name, v) in [
            ("joint.kp", &self.joint.kp),
            ("joint.kv", &self.joint.kv),
            ("icc.k", &self.icc.k),
            ("tau_max", &self.tau_max),
        ] {
            if v.len() != dof {
                return bad(format!("{name} has {} entries for {dof} joints", v.len()));
            }
            if v.iter().any(|x| x.is_nan() || *x < 0.0) {
                return bad(format!("{name} must be non-negative"));
            }
        }
        if self.tau_max.iter().any(|t| *t <= 0.0) {
            return bad("tau_max must be positive".into());
        }
        let f = &self.force;
        let scalars = [
            ("force.kp", f.kp),
            ("force.ki", f.ki),
            ("force.damping", f.damping),
            ("force.ramp_rate", f.ramp_rate),
            ("force.integral_limit", f.integral_limit),
            ("force.contact_threshold", f.contact_threshold),
            ("force.blend_time", f.blend_time),
            ("force.k_env", f.k_env),
            ("icc.inv_gamma2", self.icc.inv_gamma2),
            ("icc.kp", self.icc.kp),
            ("icc.ki", self.icc.ki),
            ("icc.integral_limit", self.icc.integral_limit),
        ];
        for (name, x) in scalars {
            if !(x.is_finite() && x >= 0.0) {
                return bad(format!("{name} = {x} must be finite and non-negative"));
            }
        }
        if f.ramp_rate <= 0.0 || f.blend_time <= 0.0 {
            return bad("force.ramp_rate and force.blend_time must be positive".into());
        }
        if f.ki > 0.0 && f.damping * f.kp <= f.ki {
            return bad(format!(
                "force loop unstable: d_f k_P = {} <= k_I = {}",
                f.damping * f.kp,
                f.ki
            ));
        }
        if self.icc.ki > 0.0 && self.icc.kp * self.icc.kp <= 2.0 * self.icc.ki {
            return bad(format!(
                "compensator needs K_P^2 > 2 K_I (K_P = {}, K_I = {})",
                self.icc.kp, self.icc.ki
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tamp_core::testing::TwoLinkArm;

    #[test]
    fn documented_force_gains() {
        let f = ForceGains::default();
        assert!((f.kp - 0.54).abs() < 1e-12);
        assert!((f.ki - 5.4).abs() < 1e-12);
        assert!((f.damping - 90.0).abs() < 1e-12);
    }

    #[test]
    fn joint_gains_follow_the_inertia_rule() {
        let arm = TwoLinkArm::default();
        let g = JointGains::for_model(&arm, &[0.0, 0.0], 30.0, 1.0).unwrap();
        // M_11(0) = m1 l1^2 + m2 (l1 + l2)^2 = 5, M_22 = 1
        assert!((g.kp[0] - 900.0 * 5.0).abs() < 1e-9);
        assert!((g.kv[1] - 60.0).abs() < 1e-9);
    }

    #[test]
    fn validation_rejects_unstable_loops() {
        let arm = TwoLinkArm::default();
        let mut c = NricConfig::for_model(&arm, &[0.0, 0.0], 3).unwrap();
        assert!(c.validate(2).is_ok());
        assert!(c.validate(3).is_err());
        c.force.ki = 100.0;
        assert!(matches!(c.validate(2), Err(Error::InvalidConfig(_))));
        let mut c = NricConfig::for_model(&arm, &[0.0, 0.0], 3).unwrap();
        c.icc.ki = 300.0;
        assert!(c.validate(2).is_err());
        assert!(NricConfig::for_model(&arm, &[0.0, 0.0], 9).is_err());
    }

    #[test]
    fn icc_gains_from_inertia_meet_their_margin() {
        let m = [5.0, 1.0];
        let g = IccGains::from_inertia(&m, 1e-3, 0.2);
        assert!((g.step_margin(&m, 1e-3) - 0.2).abs() < 1e-12);
        assert!((g.k[1] - 196.0).abs() < 1e-9);
        assert!(IccGains::documented(6).step_margin(&[1.0; 6], 1e-3) < 0.5);
    }
}
