//! The Indy7 (kin-urdf model of assets/robots/indy7, armature from extras.toml) under
//! the NRIC controller: press on the 5 kN/m sponge and slide 10 cm at 0.1 m/s along a
//! joint path from IK at the compressed height; the hierarchy's identities on its real
//! mass matrix; and an allocation-free closed loop.
#![allow(clippy::unwrap_used)]
#![allow(unsafe_code)] // the counting allocator below

use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::timing::cruise;
use nalgebra::{
    DMatrix, DVector, Matrix3, Matrix6xX, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use nric_control::{IccGains, Mode, NricConfig, NricController, hierarchy};
use rand::SeedableRng;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use tamp_core::{Dynamics, ForceTask, InverseKinematics, Kinematics, Pose, Reference};
use wipe_sim::{
    ArmPlant, ArmRig, FtSensor, JointFriction, MassScaled, PadContact, PlantConfig, Surface,
};

/// Counts the allocations of the current thread (tests run in parallel).
struct Counting;
thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

const DT: f64 = 1e-3;
const SURFACE: f64 = 0.01; // the whiteboard's top in the Indy7's base frame (testbed.toml)

fn indy7() -> (RobotModel, usize) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/robots/indy7/indy7.urdf"
    );
    let model = RobotModel::load(path).unwrap().model;
    let pad = model.link_id("wiper_pad").unwrap();
    (model, pad)
}

/// Joint path: the pad pressed at the compressed height, then sliding 0.1 m along +y.
fn path(model: &RobotModel) -> Vec<Vec<f64>> {
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
        Matrix3::from_columns(&[Vector3::x(), -Vector3::y(), -Vector3::z()]),
    ));
    let ik = IkSolver::new(
        model.clone(),
        "wiper_pad",
        IkConfig::default().with_tolerances(1e-9, 1e-8),
    )
    .unwrap();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    let z_c = SURFACE - 10.0 / 5000.0;
    let mut q = vec![0.0, -0.3, -1.8, 0.0, -1.0, 0.0];
    let mut out = vec![];
    let (t_press, t_slide) = (1.2, 1.3);
    for k in 0..((t_press + t_slide) / DT) as usize {
        let t = k as f64 * DT;
        // above the surface for 0.3 s, down to the compressed height by 0.6 s, then dwell
        let z = if t < 0.3 {
            SURFACE + 0.002
        } else if t < 0.6 {
            SURFACE + 0.002 + (z_c - SURFACE - 0.002) * (t - 0.3) / 0.3
        } else {
            z_c
        };
        let y = -0.05 + cruise(t - t_press, 0.1, 0.1, 0.2);
        let target = Pose::from_parts(Translation3::new(0.55, y, z), rot);
        q = ik.solve(&target, Some(&q), &mut rng).unwrap().q;
        out.push(q.clone());
    }
    out
}

struct Run {
    rms: f64,
    min: f64,
    xy_rms_mm: f64,
}

fn run(mass_scale: f64, stiffness: f64, noise: f64, count_allocs: bool) -> Run {
    let (model, pad_link) = indy7();
    let qs = path(&model);
    let n = qs.len();
    let qd: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            (0..6)
                .map(|i| (qs[b][i] - qs[a][i]) / ((b - a) as f64 * DT))
                .collect()
        })
        .collect();
    let mut cfg = PlantConfig::new(6);
    cfg.friction = JointFriction::typical(6);
    cfg.tau_max = model.joint_limits().iter().map(|l| l.effort).collect();
    cfg.dynamics_every = 5;
    let mut pad = PadContact::grid(pad_link, 0.07, 0.025, 5, 3);
    pad.stiffness = stiffness;
    let plant = ArmPlant::new(
        MassScaled::new(model.clone(), mass_scale),
        cfg,
        Some(pad),
        Surface::horizontal(SURFACE),
        &qs[0],
    )
    .unwrap();
    let mut bed = ArmRig::new(plant, FtSensor::new(noise, 5), None);
    let q_ref = &qs[qs.len() / 2];
    let mut ccfg = NricConfig::for_model(&model, q_ref, pad_link).unwrap();
    let mut m = DMatrix::zeros(6, 6);
    model.mass_matrix(q_ref, &mut m).unwrap();
    ccfg.icc = IccGains::from_inertia(&(0..6).map(|i| m[(i, i)]).collect::<Vec<_>>(), DT, 0.15);
    let mut ctrl = NricController::new(model.clone(), ccfg).unwrap();
    let task = ForceTask {
        normal: Vector3::z(),
        force: 10.0,
    };
    let zeros = [0.0; 6];
    let (mut se, mut min, mut cnt, mut se_xy) = (0.0, f64::INFINITY, 0, 0.0);
    let mut allocs = 0;
    for k in 0..n {
        let r = Reference {
            q: &qs[k],
            qd: &qd[k],
            qdd: &zeros,
            force: Some(task),
        };
        let before = ALLOCS.with(Cell::get);
        let rec = bed.tick(&mut ctrl, &r, DT).unwrap();
        if k > 100 {
            allocs += ALLOCS.with(Cell::get) - before;
        }
        if k as f64 * DT > 1.2 {
            assert_eq!(ctrl.mode(), Mode::Contact);
            se += (rec.normal_force - 10.0).powi(2);
            min = min.min(rec.normal_force);
            let p = model
                .link_pose(&qs[k], pad_link)
                .unwrap()
                .translation
                .vector;
            se_xy += (rec.pad_pose.translation.vector - p).xy().norm_squared();
            cnt += 1;
        }
    }
    if count_allocs {
        assert_eq!(allocs, 0, "the closed loop allocated");
    }
    Run {
        rms: (se / cnt as f64).sqrt(),
        min,
        xy_rms_mm: 1e3 * (se_xy / cnt as f64).sqrt(),
    }
}

#[test]
fn indy7_presses_and_slides_within_the_targets_without_allocating() {
    let r = run(1.1, 5000.0, 0.05, true);
    eprintln!(
        "Indy7: force rms err {:.3} N, min {:.2} N, pad xy rms {:.3} mm",
        r.rms, r.min, r.xy_rms_mm
    );
    assert!(r.rms < 0.1, "force rms error {}", r.rms);
    assert!(r.min > 5.0, "force min {}", r.min);
    assert!(r.xy_rms_mm < 1.0, "pad tracking {} mm", r.xy_rms_mm);
}

#[test]
fn indy7_keeps_contact_under_mass_error_stiffness_and_noise() {
    for (mass, k) in [
        (0.7, 1500.0),
        (1.3, 1500.0),
        (0.7, 100_000.0),
        (1.3, 100_000.0),
    ] {
        let r = run(mass, k, 0.1, false);
        eprintln!(
            "mass x{mass}, K {k}: rms {:.3} N, min {:.2} N, xy {:.2} mm",
            r.rms, r.min, r.xy_rms_mm
        );
        assert!(r.min > 0.0, "mass x{mass}, K {k}: contact lost");
    }
}

#[test]
fn hierarchy_identities_hold_on_the_indy7() {
    let (model, pad) = indy7();
    let q = [0.1, -0.4, -1.7, 0.2, -1.1, 0.3];
    let mut m = DMatrix::zeros(6, 6);
    model.mass_matrix(&q, &mut m).unwrap();
    let mut jac = Matrix6xX::zeros(6);
    model.jacobian(&q, pad, &mut jac).unwrap();
    let n = Vector3::z();
    let j1 = DVector::from_iterator(6, (0..6).map(|c| n.dot(&jac.fixed_view::<3, 1>(0, c))));
    let pinv = hierarchy::inertia_weighted_pinv(&m, &j1).unwrap();
    assert!((j1.dot(&pinv) - 1.0).abs() < 1e-12);
    let proj = hierarchy::null_space_projector(&m, &j1).unwrap();
    let minv_j = m.clone().try_inverse().unwrap() * &j1;
    assert!((&proj * minv_j).amax() < 1e-10);
    // the same projector from an explicit null-space basis
    let basis = {
        // complete j1 / |j1| to an orthonormal basis by Gram-Schmidt on the unit vectors
        let u = &j1 / j1.norm();
        let mut rows: Vec<DVector<f64>> = vec![];
        for e in 0..6 {
            let mut v = DVector::from_fn(6, |i, _| if i == e { 1.0 } else { 0.0 });
            v -= &u * u.dot(&v);
            for r in &rows {
                v -= r * r.dot(&v);
            }
            if v.norm() > 1e-6 && rows.len() < 5 {
                rows.push(v.normalize());
            }
        }
        DMatrix::from_fn(5, 6, |i, j| rows[i][j])
    };
    let from_basis = hierarchy::null_space_projector_from_basis(&m, &basis).unwrap();
    assert!((&from_basis - &proj).amax() < 1e-10);
}
