//! NRIC controller (nric-control) on the simulated plant: pressing, wiping, robustness,
//! divergence. Small gantry setups keep the suite fast; the Indy7 runs in
//! `cargo xtask wipe-strip`.
#![allow(clippy::unwrap_used)]

use nalgebra::{Point2, Vector3};
use nric_control::{IccGains, Mode, NricConfig, NricController};
use tamp_core::{ForceTask, Reference};
use wipe_sim::testing::Gantry;
use wipe_sim::{
    ArmPlant, ArmRig, Error, FtSensor, JointFriction, MassScaled, PadContact, PlantConfig,
    PowderMap, Preston, Surface,
};

const DT: f64 = 1e-3;

fn task(force: f64) -> ForceTask {
    ForceTask {
        normal: Vector3::z(),
        force,
    }
}

#[test]
fn a_pressed_mass_under_the_force_loop_settles_at_the_analytic_steady_state() {
    // 1-DoF vertical slider, nominal 20 % light, joint friction, sensor bias 0.5 N:
    // the loop regulates the *measured* force, so the true force settles at
    // F_ref - bias = 9.5 N and the sponge at a depth of 9.5 N / K.
    let (m, k, f_ref, bias) = (2.0, 5000.0, 10.0, 0.5);
    let nominal = Gantry::pressed_mass(m / 1.2);
    let real = MassScaled::new(Gantry::pressed_mass(m / 1.2), 1.2);
    let mut pad = PadContact::grid(nominal.pad_link(), 0.02, 0.02, 3, 3);
    pad.stiffness = k;
    let mut cfg = PlantConfig::new(1);
    cfg.friction = JointFriction {
        viscous: vec![1.0],
        coulomb: vec![0.3],
        coulomb_velocity: 0.01,
    };
    let q0 = [0.005];
    let plant = ArmPlant::new(real, cfg, Some(pad), Surface::horizontal(0.0), &q0).unwrap();
    let mut sensor = FtSensor::ideal();
    sensor.bias = Vector3::new(0.0, 0.0, bias);
    let mut bed = ArmRig::new(plant, sensor, None);
    let ccfg = NricConfig::for_model(&nominal, &q0, nominal.pad_link()).unwrap();
    let mut ctrl = NricController::new(nominal, ccfg).unwrap();
    let q_d = [-f_ref / k];
    let mut last = None;
    for i in 0..4000 {
        // approach over 0.5 s from 5 mm above to the compressed height
        let s = (i as f64 * DT / 0.5).min(1.0);
        let qd = [q0[0] + (q_d[0] - q0[0]) * s];
        let r = Reference {
            q: &qd,
            qd: &[0.0],
            qdd: &[0.0],
            force: Some(task(f_ref)),
        };
        last = Some(bed.tick(&mut ctrl, &r, DT).unwrap());
    }
    let last = last.unwrap();
    assert_eq!(ctrl.mode(), Mode::Contact);
    let f_true = f_ref - bias;
    assert!(
        (last.normal_force - f_true).abs() < 1e-3,
        "force {}",
        last.normal_force
    );
    let q = tamp_core::Plant::q(&bed.plant)[0];
    assert!((q + f_true / k).abs() < 1e-6, "depth {q}");
    assert!((ctrl.nominal_q()[0] - q).abs() < 1e-5);
}

struct WipeResult {
    /// Largest change of any joint torque between two ticks (N), after the first.
    max_torque_step: f64,
    force_min: f64,
    force_rms_error: f64,
    coverage: f64,
    removal: f64,
}

/// Minimum-jerk profile on [0, 1] and its derivative.
fn smooth(x: f64) -> (f64, f64) {
    let x = x.clamp(0.0, 1.0);
    (
        x * x * x * (10.0 - 15.0 * x + 6.0 * x * x),
        30.0 * x * x * (1.0 - x) * (1.0 - x),
    )
}

/// An x-y-z gantry wipes a 10 x 20 cm strip along y at 0.1 m/s with a 14 x 5 cm pad.
fn wipe(mass_scale: f64, k_env: f64, noise: f64, seed: u64) -> Result<WipeResult, Error> {
    let f_ref = 10.0;
    let nominal = Gantry::xyz([3.0, 2.0, 1.5]);
    let real = MassScaled::new(nominal.clone(), mass_scale);
    let mut pad = PadContact::grid(nominal.pad_link(), 0.07, 0.025, 5, 3);
    pad.stiffness = k_env;
    let mut cfg = PlantConfig::new(3);
    cfg.friction = JointFriction::typical(3);
    cfg.tau_max = vec![200.0; 3];
    let (y0, y1, z_up) = (-0.15, 0.15, 0.01);
    let q0 = [0.0, y0, z_up];
    let plant = ArmPlant::new(real, cfg, Some(pad), Surface::horizontal(0.0), &q0)?;
    let pre = Preston::calibrated(f_ref, 0.14 * 0.05, 0.05, 0.97);
    let map = PowderMap::new(Point2::new(0.0, 0.0), [0.10, 0.20], 0.0, 0.002, pre)?;
    let mut bed = ArmRig::new(plant, FtSensor::new(noise, seed), Some(map));
    let ccfg = NricConfig::for_model(&nominal, &q0, nominal.pad_link()).unwrap();
    let mut ccfg = ccfg;
    // the documented 6-DoF compensator ([60, 60, 40]) is soft on a 1.5 kg axis with no
    // armature; the inertia rule at margin 0.15 gives K ~ [970, 520, 220]
    ccfg.icc = IccGains::from_inertia(&[6.5, 3.5, 1.5], DT, 0.15);
    let mut ctrl = NricController::new(nominal, ccfg).unwrap();
    let z_c = -f_ref / 5000.0; // compressed height for the design stiffness
    let (t_down, t_settle, v) = (0.5, 0.5, 0.1);
    let t_wipe = 1.875 * (y1 - y0) / v; // min-jerk peaking at v
    let t_end = t_down + t_settle + t_wipe + 1.2;
    let n = (t_end / DT) as usize;
    let (mut fmin, mut se, mut cnt) = (f64::INFINITY, 0.0, 0);
    let (mut prev_tau, mut max_dtau) = (vec![0.0; 3], 0.0f64);
    for i in 0..n {
        let t = i as f64 * DT;
        // smooth in position and velocity (a velocity step would be a torque step)
        let (mut q, mut qd) = ([0.0, y0, z_c], [0.0; 3]);
        let mut force = Some(task(f_ref));
        if t < t_down {
            let (s, ds) = smooth(t / t_down);
            q[2] = z_up + (z_c - z_up) * s;
            qd[2] = (z_c - z_up) * ds / t_down;
        } else if t < t_down + t_settle {
        } else if t < t_down + t_settle + t_wipe {
            let (s, ds) = smooth((t - t_down - t_settle) / t_wipe);
            q[1] = y0 + (y1 - y0) * s;
            qd[1] = (y1 - y0) * ds / t_wipe;
        } else if t < t_down + t_settle + t_wipe + 0.6 {
            // release: the force ramps down (0.47 s) and the hierarchy blends out while
            // the joint path rises to the bare surface, where the force is zero
            q[1] = y1;
            force = None;
            let (s, ds) = smooth((t - t_down - t_settle - t_wipe) / 0.35);
            q[2] = z_c - z_c * s;
            qd[2] = -z_c * ds / 0.35;
        } else {
            q[1] = y1;
            force = None;
            let (s, ds) = smooth((t - t_down - t_settle - t_wipe - 0.6) / 0.3);
            q[2] = 0.03 * s;
            qd[2] = 0.03 * ds / 0.3;
        }
        let r = Reference {
            q: &q,
            qd: &qd,
            qdd: &[0.0; 3],
            force,
        };
        let rec = bed.tick(&mut ctrl, &r, DT)?;
        if i > 0 {
            for (a, b) in bed.torque().iter().zip(&prev_tau) {
                max_dtau = max_dtau.max((a - b).abs());
            }
        }
        prev_tau.copy_from_slice(bed.torque());
        // between the end of the ramp (0.4 s after touch-down at the latest) and lift-off
        if t > t_down + 0.4 && t < t_down + t_settle + t_wipe {
            fmin = fmin.min(rec.normal_force);
            se += (rec.normal_force - f_ref).powi(2);

            cnt += 1;
        }
    }
    let map = bed.powder.as_ref().unwrap();
    Ok(WipeResult {
        max_torque_step: max_dtau,
        force_min: fmin,
        force_rms_error: (se / cnt as f64).sqrt(),
        coverage: map.coverage_pct(),
        removal: map.removal_pct(),
    })
}

#[test]
fn wiping_holds_the_force_and_covers_the_strip() {
    let r = wipe(1.1, 5000.0, 0.05, 1).unwrap();
    eprintln!(
        "largest torque step between ticks {:.3} N",
        r.max_torque_step
    );
    // touch-down, ramp, wipe start and lift-off without jumps: the 10 N press and the
    // 3 N of friction come and go over tens of ticks
    assert!(
        r.max_torque_step < 0.3,
        "torque jump {} N",
        r.max_torque_step
    );
    eprintln!(
        "nominal: F min {:.2} N, rms err {:.3} N, coverage {:.2} %, removal {:.2} %",
        r.force_min, r.force_rms_error, r.coverage, r.removal
    );
    assert!(r.force_rms_error < 0.1, "rms {}", r.force_rms_error);
    assert!(r.force_min > 5.0, "min {}", r.force_min);
    assert!((r.coverage - 100.0).abs() < 1e-9, "coverage {}", r.coverage);
    assert!(r.removal > 90.0, "removal {}", r.removal);
}

#[test]
fn robust_to_mass_error_stiffness_and_sensor_noise() {
    for mass_scale in [0.7, 1.3] {
        for k_env in [1500.0, 5000.0, 100_000.0] {
            let r = wipe(mass_scale, k_env, 0.1, 7).unwrap();
            let tag = format!("mass x{mass_scale}, K {k_env}");
            eprintln!(
                "{tag}: F min {:.2} N, rms err {:.3} N, coverage {:.2} %, removal {:.2} %",
                r.force_min, r.force_rms_error, r.coverage, r.removal
            );
            assert!(
                r.force_min > 0.0,
                "{tag}: contact lost (min {})",
                r.force_min
            );
            assert!(r.coverage >= 99.0, "{tag}: coverage {}", r.coverage);
        }
    }
}

#[test]
fn same_seed_same_run() {
    let a = wipe(1.1, 5000.0, 0.1, 3).unwrap();
    let b = wipe(1.1, 5000.0, 0.1, 3).unwrap();
    assert_eq!(a.force_rms_error, b.force_rms_error);
    assert_eq!(a.removal, b.removal);
}

#[test]
fn an_unstable_compensator_stops_the_simulation_with_a_typed_error() {
    // (K + gamma^-2) T / M = 50 >> 0.5: the discrete compensator loop diverges
    let nominal = Gantry::pressed_mass(2.0);
    let q0 = [0.05];
    let plant = ArmPlant::new(
        nominal.clone(),
        PlantConfig::new(1),
        None,
        Surface::horizontal(0.0),
        &q0,
    )
    .unwrap();
    let mut bed = ArmRig::new(plant, FtSensor::ideal(), None);
    let mut ccfg = NricConfig::for_model(&nominal, &q0, nominal.pad_link()).unwrap();
    ccfg.icc.k = vec![1e5];
    let mut ctrl = NricController::new(nominal, ccfg).unwrap();
    let r = Reference {
        q: &[0.06],
        qd: &[0.0],
        qdd: &[0.0],
        force: None,
    };
    let mut outcome = Ok(());
    for _ in 0..5000 {
        if let Err(e) = bed.tick(&mut ctrl, &r, DT) {
            outcome = Err(e);
            break;
        }
    }
    let err = outcome.unwrap_err();
    assert!(
        matches!(
            err,
            Error::EnergyBlowUp { .. } | Error::ExcessiveVelocity { .. } | Error::NonFinite { .. }
        ),
        "{err}"
    );
}

/// Largest `|F - F_ref|` (N) from touch-down until 1 s later, for a 1.5 kg vertical
/// axis pressing on the design sponge (ideal sensor), with or without the damping's
/// reference-rate feed-forward.
fn ramp_error(feed_forward: bool) -> f64 {
    let nominal = Gantry::pressed_mass(1.5);
    let real = MassScaled::new(nominal.clone(), 1.1);
    let pad = PadContact::grid(nominal.pad_link(), 0.02, 0.02, 3, 3);
    let q0 = [0.003];
    let plant = ArmPlant::new(
        real,
        PlantConfig::new(1),
        Some(pad),
        Surface::horizontal(0.0),
        &q0,
    )
    .unwrap();
    let mut bed = ArmRig::new(plant, FtSensor::ideal(), None);
    let mut ccfg = NricConfig::for_model(&nominal, &q0, nominal.pad_link()).unwrap();
    ccfg.icc = IccGains::from_inertia(&[1.5], DT, 0.15);
    if !feed_forward {
        ccfg.force.k_env = 0.0;
    }
    let mut ctrl = NricController::new(nominal, ccfg).unwrap();
    let (mut worst, mut t_touch): (f64, Option<usize>) = (0.0, None);
    for i in 0..2000 {
        let s = (i as f64 * DT / 0.5).min(1.0);
        let q = [q0[0] + (-0.002 - q0[0]) * s];
        let r = Reference {
            q: &q,
            qd: &[0.0],
            qdd: &[0.0],
            force: Some(task(10.0)),
        };
        let rec = bed.tick(&mut ctrl, &r, DT).unwrap();
        let info = ctrl.info();
        if info.mode == Mode::Contact && t_touch.is_none() {
            t_touch = Some(i);
        }
        if t_touch.is_some_and(|t0| i > t0 + 60 && i < t0 + 1000) {
            worst = worst.max((rec.normal_force - info.force_ref).abs());
        }
    }
    worst
}

#[test]
fn the_force_follows_its_ramp_without_lag_or_overshoot() {
    let with = ramp_error(true);
    let without = ramp_error(false);
    eprintln!("ramp error: with {with} N, without {without} N");
    assert!(with < 0.35, "with feed-forward: {with} N");
    assert!(
        with < 0.5 * without,
        "feed-forward {with} N vs none {without} N"
    );
}
