//! wipe-sim as a test bed for any `tamp_core::Controller` (here nric-control's NRIC
//! controller, a dev-dependency): an x-y-z gantry carrying a 14 x 5 cm sponge pad
//! presses at 10 N and wipes a 10 x 20 cm powder-covered strip at 0.1 m/s. The plant
//! is 10 % heavier than the controller's model, the F/T sensor is noisy, the contact a
//! Kelvin-Voigt sponge with Coulomb friction; the powder map scores the cleaning.
//! Run once on the design sponge (5 kN/m) and once on a softer one (1.5 kN/m).
//!
//! `cargo run -p wipe-sim --example gantry_wipe`

use nalgebra::{Point2, Vector3};
use nric_control::{IccGains, NricConfig, NricController};
use tamp_core::{ForceTask, Reference};
use wipe_sim::testing::Gantry;
use wipe_sim::{
    ArmPlant, ArmRig, FtSensor, JointFriction, MassScaled, PadContact, PlantConfig, PowderMap,
    Preston, Surface,
};

const DT: f64 = 1e-3;
const F_REF: f64 = 10.0;

/// Minimum-jerk profile on [0, 1] and its derivative.
fn smooth(x: f64) -> (f64, f64) {
    let x = x.clamp(0.0, 1.0);
    (
        x * x * x * (10.0 - 15.0 * x + 6.0 * x * x),
        30.0 * x * x * (1.0 - x) * (1.0 - x),
    )
}

fn wipe(stiffness: f64) -> Result<(), Box<dyn std::error::Error>> {
    let nominal = Gantry::xyz([3.0, 2.0, 1.5]);
    let real = MassScaled::new(nominal.clone(), 1.1);
    let mut pad = PadContact::grid(nominal.pad_link(), 0.07, 0.025, 5, 3);
    pad.stiffness = stiffness;
    let mut cfg = PlantConfig::new(3);
    cfg.friction = JointFriction::typical(3);
    cfg.tau_max = vec![200.0; 3];
    let (y0, y1, z_up) = (-0.15, 0.15, 0.01);
    let q0 = [0.0, y0, z_up];
    let plant = ArmPlant::new(real, cfg, Some(pad), Surface::horizontal(0.0), &q0)?;
    // One pass at 10 N removes 97 % of the powder (Preston's law, calibrated).
    let preston = Preston::calibrated(F_REF, 0.14 * 0.05, 0.05, 0.97);
    let map = PowderMap::new(Point2::new(0.0, 0.0), [0.10, 0.20], 0.0, 0.002, preston)?;
    let mut bed = ArmRig::new(plant, FtSensor::new(0.05, 1), Some(map));
    let mut ccfg = NricConfig::for_model(&nominal, &q0, nominal.pad_link())?;
    // compensator gains by the inertia rule (see the nric-control README)
    ccfg.icc = IccGains::from_inertia(&[6.5, 3.5, 1.5], DT, 0.15);
    let mut ctrl = NricController::new(nominal, ccfg)?;

    // Reference: down to the compressed height (for the design stiffness), settle,
    // slide along y, then withdraw the force task and lift off.
    let z_c = -F_REF / 5000.0;
    let (t_down, t_settle, v) = (0.5, 0.5, 0.1);
    let t_wipe = 1.875 * (y1 - y0) / v; // minimum jerk peaking at v
    let t_end = t_down + t_settle + t_wipe + 0.9;
    let task = ForceTask {
        normal: Vector3::z(),
        force: F_REF,
    };
    let (mut fmin, mut fmax, mut se, mut cnt) = (f64::INFINITY, 0.0f64, 0.0, 0);
    for i in 0..(t_end / DT) as usize {
        let t = i as f64 * DT;
        let (mut q, mut qd, mut force) = ([0.0, y0, z_c], [0.0; 3], Some(task));
        if t < t_down {
            let (s, ds) = smooth(t / t_down);
            q[2] = z_up + (z_c - z_up) * s;
            qd[2] = (z_c - z_up) * ds / t_down;
        } else if t < t_down + t_settle {
        } else if t < t_down + t_settle + t_wipe {
            let (s, ds) = smooth((t - t_down - t_settle) / t_wipe);
            q[1] = y0 + (y1 - y0) * s;
            qd[1] = (y1 - y0) * ds / t_wipe;
        } else {
            q[1] = y1;
            force = None;
            let (s, ds) = smooth((t - t_down - t_settle - t_wipe) / 0.6);
            q[2] = z_c + (0.03 - z_c) * s;
            qd[2] = (0.03 - z_c) * ds / 0.6;
        }
        let r = Reference {
            q: &q,
            qd: &qd,
            qdd: &[0.0; 3],
            force,
        };
        let rec = bed.tick(&mut ctrl, &r, DT)?;
        // after the touch-down ramp, until the force task is withdrawn
        if t > t_down + 0.4 && t < t_down + t_settle + t_wipe {
            fmin = fmin.min(rec.normal_force);
            fmax = fmax.max(rec.normal_force);
            se += (rec.normal_force - F_REF).powi(2);
            cnt += 1;
        }
    }
    let map = bed.powder.as_ref().ok_or("no powder map")?;
    let (nx, ny) = map.shape();
    println!(
        "sponge {:.1} kN/m: normal force {:.2} .. {:.2} N (RMS error {:.3} N); powder map {nx} x {ny} cells of {:.1} mm: coverage {:.2} %, removal {:.2} %",
        stiffness / 1e3,
        fmin,
        fmax,
        (se / f64::from(cnt)).sqrt(),
        map.cell_size() * 1e3,
        map.coverage_pct(),
        map.removal_pct()
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for k in [5000.0, 1500.0] {
        wipe(k)?;
    }
    Ok(())
}
