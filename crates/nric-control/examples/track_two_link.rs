//! nric-control on its own (no simulator crate): NRIC joint tracking of a planar
//! two-link arm (tamp-core's `TwoLinkArm` double, gravity along -y). The plant is the
//! same arm with heavier links, integrated here by semi-implicit Euler at 5 kHz from its
//! forward dynamics; the controller runs at 1 kHz on the nominal (lighter) model and
//! follows a 1 s minimum-jerk move of both joints. Printed per plant mass: tracking
//! error, the nominal-real gap the compensator closes, and the peak torque; the last
//! run adds the optional `M_n qdd_d` feed-forward (`NricConfig::feedforward`).
//!
//! `cargo run -p nric-control --example track_two_link`

use nalgebra::{DVector, Vector3};
use nric_control::{NricConfig, NricController};
use tamp_core::testing::TwoLinkArm;
use tamp_core::{Controller, Dynamics, Measurement, Reference};

const DT: f64 = 1e-3;
const SUBSTEPS: usize = 5;

/// Minimum-jerk blend on [0, 1]: value, first and second derivative in `s`.
fn min_jerk(s: f64) -> (f64, f64, f64) {
    let s = s.clamp(0.0, 1.0);
    (
        s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
        30.0 * s * s * (1.0 - s) * (1.0 - s),
        60.0 * s * (1.0 - s) * (1.0 - 2.0 * s),
    )
}

struct Run {
    rms: f64,
    max: f64,
    final_err: f64,
    nominal_gap: f64,
    tau_peak: f64,
}

fn run(mass_scale: f64, feedforward: bool) -> Result<Run, Box<dyn std::error::Error>> {
    let nominal = TwoLinkArm::default();
    let plant = TwoLinkArm::new([1.0, 1.0], [mass_scale, mass_scale], 9.81);
    let (q0, q1) = ([-0.5, 0.8], [0.6, -0.4]);
    let duration = 1.0;
    let mut cfg = NricConfig::for_model(&nominal, &q0, 3)?; // link 3 = tip
    cfg.feedforward = feedforward;
    let mut ctrl = NricController::new(nominal, cfg)?;
    let (mut q, mut qd) = (q0.to_vec(), vec![0.0; 2]);
    ctrl.reset(&q, &qd)?;
    let mut tau = [0.0; 2];
    let mut qdd = DVector::zeros(2);
    let (mut se, mut n, mut max, mut gap, mut tau_peak) = (0.0, 0, 0.0f64, 0.0f64, 0.0f64);
    let ticks = (1.5 / DT) as usize; // the move, then 0.5 s holding the goal
    for k in 0..ticks {
        let t = k as f64 * DT;
        let (s, sd, sdd) = min_jerk(t / duration);
        let r: Vec<[f64; 3]> = (0..2)
            .map(|i| {
                let d = q1[i] - q0[i];
                [q0[i] + d * s, d * sd / duration, d * sdd / duration.powi(2)]
            })
            .collect();
        let (rq, rqd, rqdd) = ([r[0][0], r[1][0]], [r[0][1], r[1][1]], [r[0][2], r[1][2]]);
        let meas = Measurement {
            t,
            q: &q,
            qd: &qd,
            force: Vector3::zeros(),
        };
        let reference = Reference {
            q: &rq,
            qd: &rqd,
            qdd: &rqdd,
            force: None,
        };
        ctrl.step(DT, &meas, &reference, &mut tau)?;
        let info = ctrl.info();
        gap = gap.max(info.nominal_error);
        tau_peak = tau.iter().fold(tau_peak, |m, x| m.max(x.abs()));
        // the plant: semi-implicit Euler on its own (heavier) dynamics
        for _ in 0..SUBSTEPS {
            plant.forward_dynamics(&q, &qd, &tau, &mut qdd)?;
            let h = DT / SUBSTEPS as f64;
            for i in 0..2 {
                qd[i] += qdd[i] * h;
                q[i] += qd[i] * h;
            }
        }
        let t_next = t + DT;
        let (s, _, _) = min_jerk(t_next / duration);
        let e = (0..2)
            .map(|i| (q[i] - (q0[i] + (q1[i] - q0[i]) * s)).abs())
            .fold(0.0, f64::max);
        se += e * e;
        n += 1;
        max = max.max(e);
    }
    let final_err = (0..2).map(|i| (q[i] - q1[i]).abs()).fold(0.0, f64::max);
    Ok(Run {
        rms: (se / n as f64).sqrt(),
        max,
        final_err,
        nominal_gap: gap,
        tau_peak,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("1.1 rad / 1.2 rad minimum-jerk move in 1 s, NRIC at 1 kHz (documented gains)");
    for (scale, ff) in [(1.0, false), (1.3, false), (0.7, false), (1.3, true)] {
        let r = run(scale, ff)?;
        println!(
            "  plant masses x{scale:.1}{}: tracking error RMS {:.2} mrad, max {:.2} mrad, at rest {:.3} mrad; nominal-real gap max {:.2} mrad; peak torque {:.1} N m",
            if ff { " + feed-forward" } else { "" },
            1e3 * r.rms,
            1e3 * r.max,
            1e3 * r.final_err,
            1e3 * r.nominal_gap,
            r.tau_peak
        );
    }
    Ok(())
}
