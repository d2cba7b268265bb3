//! `cargo xtask wipe-strip`: the Indy7 wipes one strip of the test bed in simulation
//! (wipe-sim plant, nric-control controller): approach, touch down and ramp to the
//! force, wipe at constant speed, lift off, go home. Prints and writes the force,
//! tracking and cleaning figures as JSON and plots the normal force (paper Fig. 7).
//!
//! The wipe's joint path is generated here by inverse kinematics (kin_urdf::IkSolver,
//! warm-started at every control tick) along the strip at the compressed pad height
//! (surface minus F_ref / K_env), not by motion-rrt's constrained planner.

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::timing::{cruise, min_jerk};
use nalgebra::{Matrix3, Point2, Point3, Rotation3, UnitQuaternion, Vector3};
use nric_control::{ForceGains, Mode, NricConfig, NricController};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;
use tamp_core::{Controller, ForceTask, Kinematics, Plant, Reference};
use tamp_planner::scene::{RobotRole, Scene};
use testbed::strip_reference::{ReferenceBuilder, WipePhase};
use wipe_sim::{
    ArmPlant, ArmRig, FtSensor, JointFriction, MassScaled, PadContact, PlantConfig, PowderMap,
    Preston, Surface,
};

/// Options of `wipe-strip`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Strip index (0-based, across the region).
    #[arg(long, default_value_t = 1)]
    strip: usize,
    /// Desired normal force (N, at most 50).
    #[arg(long, default_value_t = 10.0)]
    force: f64,
    /// Wiping speed along the strip (m/s, 0.001 to 1).
    #[arg(long, default_value_t = 0.1)]
    speed: f64,
    /// Sponge stiffness of the plant (N/m; default the scene's wiper stiffness, which
    /// the controller is designed for).
    #[arg(long)]
    stiffness: Option<f64>,
    /// Plant masses and inertias (armature included) are (1 + this) x the controller's.
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
    mass_error: f64,
    /// F/T sensor noise, standard deviation per axis (N).
    #[arg(long, default_value_t = 0.05)]
    ft_noise: f64,
    /// Plant substeps (5 kHz) between evaluations of M and C qd + g (1 = every substep,
    /// 5 = once per 1 kHz tick; contact and integration always run at 5 kHz).
    #[arg(long, default_value_t = 5)]
    dynamics_every: usize,
    /// Write a CSV trace (t, phase, mode, F_n, F_ref, pad error in the plane, mm) here.
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Compensator gains from the inertia rule (K_i + 4) T / M_ii(q0) = this margin
    /// (documented bound 0.5); 0 keeps the documented 6-DoF values [60, 60, 40, 20, 20, 20].
    #[arg(long, default_value_t = 0.15)]
    icc_margin: f64,
    /// Bandwidth of the nominal joint PD (rad/s): K_p,i = w^2 M_ii(q0), K_v,i = 2 w M_ii(q0).
    /// control.md's 30 rad/s leaves ~1.0 mm RMS of tangential deflection under the pad's
    /// 3 N of friction (NRIC feeds the measured force into the nominal model); 40 halves it.
    #[arg(long, default_value_t = 40.0)]
    joint_w: f64,
    /// Add M_n qdd_d to the nominal joint PD (eq. 1 feed-forward; off in control.md).
    #[arg(long)]
    feedforward: bool,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Scene file (default assets/scenes/testbed.toml).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Write the figures as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Plot the normal force over time to this SVG file.
    #[arg(long)]
    plot: Option<PathBuf>,
}

use testbed::exec::DT;
/// The largest normal force asked (N): the sponge's travel and the arm's torques end
/// well before it, and the simulated time stays bounded.
const MAX_FORCE_N: f64 = 50.0;
/// The slowest and fastest wipes (m/s): a 0.5 m strip in at most 500 s, at least 0.5 s.
const MIN_SPEED: f64 = 1e-3;
const MAX_SPEED: f64 = 1.0;

/// Runs `wipe-strip`.
pub fn run(args: Args) -> Result<()> {
    if !(args.force > 0.0
        && args.force <= MAX_FORCE_N
        && args.speed >= MIN_SPEED
        && args.speed <= MAX_SPEED
        && args.stiffness.is_none_or(|k| k > 0.0 && k.is_finite())
        && args.mass_error > -0.9
        && args.mass_error < 10.0)
    {
        bail!(
            "--force must be in (0, {MAX_FORCE_N}] N, --speed in [{MIN_SPEED}, {MAX_SPEED}] m/s, --stiffness positive, --mass-error in (-0.9, 10)"
        );
    }
    let root = crate::repo_root();
    let scene_path = args
        .scene
        .clone()
        .unwrap_or_else(|| root.join("assets/scenes/testbed.toml"));
    let scene = Scene::from_file(&scene_path)
        .with_context(|| format!("reading {}", scene_path.display()))?;
    let spec = scene
        .robot_with_role(RobotRole::Wiper)
        .context("the scene has no wiper robot")?;
    let tool = spec.wiper.as_ref().with_context(|| {
        format!(
            "{}: the wiper needs a `wiper` table in the scene",
            spec.name
        )
    })?;
    let k_design = tool.stiffness;
    let pad_half = tool.pad_size.map(|s| s / 2.0);
    let assets = scene.assets_dir().unwrap_or_else(|| root.join("assets"));
    let urdf = spec.urdf_path(&assets);
    let loaded = RobotModel::load(&urdf).with_context(|| format!("loading {}", urdf.display()))?;
    let model = loaded.model;
    let pad_link = model.link_id(&spec.tool_link)?;
    let strips = scene.strips();
    let strip = *strips.get(args.strip).with_context(|| {
        format!(
            "strip {} out of range (the scene has {})",
            args.strip,
            strips.len()
        )
    })?;

    // Everything in the robot's root frame; the base may only turn about z.
    let base = spec.base_pose();
    let inv = base.inverse();
    let normal = inv.rotation * Vector3::z();
    if (normal - Vector3::z()).norm() > 1e-9 {
        bail!("the wiper's base is tilted: the powder map needs a horizontal surface in its frame");
    }
    let start = inv * strip.start;
    let end = inv * strip.end;
    let dir = (end - start).normalize();
    let surface_z = start.z;
    let z_c = surface_z - args.force / k_design; // compressed pad height
    let z_up = surface_z + 0.05;
    // pad +z into the surface, pad y (its 50 mm side) along the strip
    let zp = -normal;
    let yp = dir;
    let xp = yp.cross(&zp);
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[xp, yp, zp]),
    ));

    // ---- the reference: IK along the Cartesian phases, min-jerk joint moves
    let t_plan = Instant::now();
    let ik = IkSolver::new(
        model.clone(),
        &spec.tool_link,
        IkConfig::default()
            .with_tolerances(1e-9, 1e-8)
            .with_iterations(200),
    )?;
    let home = if spec.home.len() == model.dof() {
        spec.home.clone()
    } else {
        loaded.home.clone()
    };
    let mut planner = ReferenceBuilder::new(&ik, rotation, args.seed, home.clone());
    let above = Point3::new(start.x, start.y, z_up);
    let q_above = planner.solve(&above)?;
    planner.push(home.clone(), WipePhase::Move, None);
    planner.joint_move(&q_above, WipePhase::Move);
    planner.dwell(0.3, WipePhase::Move, Some(above));
    let down = Point3::new(start.x, start.y, z_c);
    let n_down = (1.5 / DT) as usize;
    planner.cartesian(
        above,
        down,
        n_down,
        |k| min_jerk(k as f64 / n_down as f64),
        WipePhase::Descend,
    )?;
    planner.dwell(0.6, WipePhase::Dwell, Some(down));
    let len = (end - start).norm();
    let ta = 0.25;
    let n_wipe = ((len / args.speed + ta) / DT).ceil() as usize;
    let finish = Point3::new(end.x, end.y, z_c);
    planner.cartesian(
        down,
        finish,
        n_wipe,
        |k| cruise(k as f64 * DT, len, args.speed, ta) / len,
        WipePhase::Wipe,
    )?;
    let t_liftoff = planner.len() as f64 * DT;
    // release: the force task is withdrawn (the reference ramps to zero in 0.47 s, then
    // the hierarchy blends out in 0.05 s) while the joint path rises to the bare
    // surface, where the force is zero: the joint task then takes the normal back smoothly
    let released = Point3::new(end.x, end.y, surface_z);
    let n_rel = (0.6 / DT) as usize;
    planner.cartesian(
        finish,
        released,
        n_rel,
        |k| min_jerk(k as f64 / (0.45 / DT)),
        WipePhase::Release,
    )?;
    let lifted = Point3::new(end.x, end.y, z_up);
    let n_lift = (1.0 / DT) as usize;
    planner.cartesian(
        released,
        lifted,
        n_lift,
        |k| min_jerk(k as f64 / n_lift as f64),
        WipePhase::Lift,
    )?;
    planner.joint_move(&home, WipePhase::Home);
    planner.dwell(0.5, WipePhase::Home, None);
    let plan = planner.finish();
    let plan_s = t_plan.elapsed().as_secs_f64();

    // ---- plant, sensor, powder map, controller
    let dof = model.dof();
    let q0 = plan.q[0].clone();
    let efforts: Vec<f64> = model.joint_limits().iter().map(|l| l.effort).collect();
    let mut pcfg = PlantConfig::new(dof);
    pcfg.friction = JointFriction::typical(dof);
    pcfg.tau_max.clone_from(&efforts);
    pcfg.dynamics_every = args.dynamics_every;
    let mut pad = PadContact::grid(pad_link, pad_half[0], pad_half[1], 5, 3);
    pad.stiffness = args.stiffness.unwrap_or(k_design);
    let surface = Surface {
        origin: Point3::new(start.x, start.y, surface_z),
        normal,
    };
    let plant = ArmPlant::new(
        MassScaled::new(model.clone(), 1.0 + args.mass_error),
        pcfg,
        Some(pad),
        surface,
        &q0,
    )?;
    let preston = Preston::calibrated(
        args.force,
        4.0 * pad_half[0] * pad_half[1],
        2.0 * pad_half[1],
        0.97,
    );
    let mid = nalgebra::center(&start, &end);
    let map = PowderMap::new(
        Point2::new(mid.x, mid.y),
        [len, strip.width],
        dir.y.atan2(dir.x),
        0.002,
        preston,
    )?;
    let mut bed = ArmRig::new(plant, FtSensor::new(args.ft_noise, args.seed), Some(map));
    // gains at the start of the wipe
    let q_wipe0 = plan
        .phase
        .iter()
        .position(|p| *p == WipePhase::Wipe)
        .map_or(q0.clone(), |k| plan.q[k].clone());
    let mut ccfg = NricConfig::for_model(&model, &q_wipe0, pad_link)?;
    ccfg.force = ForceGains::triple_pole(30.0, k_design);
    if args.icc_margin > 0.0 {
        let mut m = nalgebra::DMatrix::zeros(dof, dof);
        tamp_core::Dynamics::mass_matrix(&model, &q_wipe0, &mut m)?;
        let diag: Vec<f64> = (0..dof).map(|i| m[(i, i)]).collect();
        ccfg.icc = nric_control::IccGains::from_inertia(&diag, DT, args.icc_margin);
    }
    ccfg.joint = nric_control::JointGains::for_model(&model, &q_wipe0, args.joint_w, 1.0)?;
    ccfg.feedforward = args.feedforward;
    let icc_k = ccfg.icc.k.clone();
    let mut ctrl = NricController::new(model.clone(), ccfg)?;
    ctrl.reset(&q0, &vec![0.0; dof])?;

    // ---- closed loop
    let n = plan.q.len();
    let bar = ProgressBar::new(n as u64);
    bar.set_style(ProgressStyle::with_template(
        "wipe-strip {bar:40} {pos}/{len} ticks {msg}",
    )?);
    let task = ForceTask {
        normal,
        force: args.force,
    };
    let mut log_t = Vec::with_capacity(n);
    let mut log_f = Vec::with_capacity(n);
    let mut log_ref = Vec::with_capacity(n);
    let (mut t_ramp_end, mut f_min, mut f_max, mut se_f, mut se_xy, mut cnt) =
        (None, f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0, 0usize);
    let mut xy_max: f64 = 0.0;
    let (mut prev_tau, mut tau_step) = (vec![0.0; dof], 0.0f64);
    let mut trace = String::new();
    let mut f_peak: f64 = 0.0;
    let wall = Instant::now();
    let cpu0 = thread_cpu_s();
    for k in 0..n {
        let force = plan.phase[k].presses().then_some(task);
        let r = Reference {
            q: &plan.q[k],
            qd: &plan.qd[k],
            qdd: &plan.qdd[k],
            force,
        };
        let rec = bed.tick(&mut ctrl, &r, DT)?;
        let info = ctrl.info();
        let t = rec.t;
        if k > 0 {
            for (a, b) in bed.torque().iter().zip(&prev_tau) {
                tau_step = tau_step.max((a - b).abs());
            }
        }
        prev_tau.copy_from_slice(bed.torque());
        if t_ramp_end.is_none() && info.mode == Mode::Contact && info.force_ref >= args.force - 1e-9
        {
            t_ramp_end = Some(t);
        }
        f_peak = f_peak.max(rec.normal_force);
        if t_ramp_end.is_some() && t < t_liftoff + 1e-9 && plan.phase[k].presses() {
            f_min = f_min.min(rec.normal_force);
            f_max = f_max.max(rec.normal_force);
            se_f += (rec.normal_force - args.force).powi(2);
            if let Some(p) = plan.pad[k] {
                let e = rec.pad_pose.translation.vector - p.coords;
                let e_plane = e - normal * e.dot(&normal);
                se_xy += e_plane.norm_squared();
                xy_max = xy_max.max(e_plane.norm());
            }
            cnt += 1;
        }
        if args.trace.is_some() {
            let e = plan.pad[k].map_or(0.0, |p| {
                let e = rec.pad_pose.translation.vector - p.coords;
                (e - normal * e.dot(&normal)).norm()
            });
            trace.push_str(&format!(
                "{t:.4},{},{:?},{:.5},{:.5},{:.5}\n",
                plan.phase[k].name(),
                info.mode,
                rec.normal_force,
                info.force_ref,
                1e3 * e
            ));
        }
        log_t.push(t);
        log_f.push(rec.normal_force);
        log_ref.push(if info.mode == Mode::Free || info.mode == Mode::Approach {
            0.0
        } else {
            info.force_ref
        });
        if k % 250 == 0 {
            bar.set_position(k as u64);
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let cpu_s = thread_cpu_s().zip(cpu0).map(|(a, b)| a - b);
    bar.finish_and_clear();
    let sim_s = n as f64 * DT;
    if cnt == 0 {
        bail!("the pad never reached the force ramp's end: no contact");
    }
    let map = bed.powder.as_ref().context("powder map")?;
    let q_end = bed.plant.q().to_vec();
    let home_err = q_end
        .iter()
        .zip(&home)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let phases: Vec<_> = {
        let mut v: Vec<serde_json::Value> = vec![];
        let mut k0 = 0;
        for k in 1..=n {
            if k == n || plan.phase[k] != plan.phase[k0] {
                v.push(json!({"phase": plan.phase[k0].name(), "t0": k0 as f64 * DT, "t1": k as f64 * DT}));
                k0 = k;
            }
        }
        v
    };
    let out = json!({
        "force_rms_error_n": (se_f / cnt as f64).sqrt(),
        "force_min_n": f_min,
        "force_max_n": f_max,
        "force_peak_n": f_peak,
        "tracking_rms_mm": 1e3 * (se_xy / cnt as f64).sqrt(),
        "tracking_max_mm": 1e3 * xy_max,
        "coverage_pct": map.coverage_pct(),
        "removal_pct": map.removal_pct(),
        "real_time_factor": sim_s / cpu_s.unwrap_or(wall_s),
        "real_time_factor_wall": sim_s / wall_s,
        "cpu_time_s": cpu_s,
        "sim_time_s": sim_s,
        "wall_time_s": wall_s,
        "plan_time_s": plan_s,
        "ramp_end_s": t_ramp_end,
        "liftoff_s": t_liftoff,
        "home_error_rad": home_err,
        "max_torque_step_nm": tau_step,
        "strip": {"index": args.strip, "start_world": [strip.start.x, strip.start.y, strip.start.z],
                  "end_world": [strip.end.x, strip.end.y, strip.end.z], "width": strip.width, "length": len},
        "config": {
            "force_n": args.force, "speed_m_s": args.speed, "sponge_n_m": args.stiffness.unwrap_or(k_design),
            "controller_designed_for_n_m": k_design, "plant_mass_scale": 1.0 + args.mass_error,
            "ft_noise_n": args.ft_noise, "icc_margin": args.icc_margin, "joint_w": args.joint_w, "feedforward": args.feedforward, "icc_k": icc_k, "dynamics_every_substeps": args.dynamics_every, "seed": args.seed, "control_hz": 1.0 / DT, "plant_hz": 5000.0,
            "joint_path": "IK (kin_urdf::IkSolver) at every tick along the strip at the compressed height, not motion-rrt",
            "compressed_height_m": z_c, "robot": spec.name, "tool_link": spec.tool_link,
        },
        "phases": phases,
    });
    outln!("{}", serde_json::to_string_pretty(&out)?);
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&out)?)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.trace {
        std::fs::write(
            path,
            format!("t,phase,mode,force_n,force_ref_n,pad_plane_error_mm\n{trace}"),
        )
        .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        plot(
            path,
            &log_t,
            &log_f,
            &log_ref,
            args.force,
            t_ramp_end.unwrap_or(0.0),
            t_liftoff,
        )?;
    }
    Ok(())
}

/// CPU time of this thread (s), from /proc/thread-self/schedstat (Linux): the
/// real-time factor on one core, unaffected by other processes sharing the machine.
fn thread_cpu_s() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn plot(
    path: &PathBuf,
    t: &[f64],
    f: &[f64],
    fref: &[f64],
    target: f64,
    t0: f64,
    t1: f64,
) -> Result<()> {
    use plotters::prelude::*;
    let root = SVGBackend::new(path, (1000, 480)).into_drawing_area();
    root.fill(&WHITE)
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    let t_max = t.last().copied().unwrap_or(1.0);
    let f_top = f
        .iter()
        .copied()
        .fold(target * 1.3, f64::max)
        .min(target * 3.0);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Indy7 wiping one strip: normal force (cf. paper Fig. 7)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..t_max, -0.5..f_top)
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc("normal force (N)")
        .draw()
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(t0, -0.5), (t1, f_top)],
            RGBColor(230, 240, 255).filled(),
        )))
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    chart
        .draw_series(LineSeries::new(
            t.iter().zip(fref).map(|(a, b)| (*a, *b)),
            BLACK.stroke_width(1),
        ))
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?
        .label("F_ref (ramped)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    chart
        .draw_series(LineSeries::new(
            t.iter().zip(f).map(|(a, b)| (*a, *b)),
            BLUE.stroke_width(1),
        ))
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?
        .label("F_n (true contact)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    root.present().map_err(|e| anyhow::anyhow!("plot: {e}"))?;
    Ok(())
}
