//! kin-urdf on its own: load the committed Panda with its sidecar files, lock the
//! fingers, and print forward kinematics, the tool Jacobian, dynamics (armature
//! included) and an IK round trip at the home configuration.
//!
//! `cargo run -p kin-urdf --example fk_panda`
//!
//! Give another URDF, tool link and locked joints to inspect your own robot:
//! `cargo run -p kin-urdf --example fk_panda -- path/to/robot.urdf tool_link [joint=value ...]`

use kin_urdf::{IkConfig, IkSolver, RobotModel};
use nalgebra::{DMatrix, DVector, Matrix6xX, Translation3};
use rand::SeedableRng;
use tamp_core::{Dynamics, InverseKinematics, Kinematics, Pose};

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let default_urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/robots/panda/panda.urdf"
    );
    let urdf = args.first().map_or(default_urdf, String::as_str);
    let tool = args.get(1).map_or("panda_hand_tcp", String::as_str);
    // `joint=value` pairs; the Panda's fingers by default (both at 0.04 m, open).
    let locked: Vec<(String, f64)> = if args.len() > 2 {
        args[2..]
            .iter()
            .map(|a| {
                let (j, v) = a.split_once('=').ok_or("locked joints as joint=value")?;
                Ok((j.to_owned(), v.parse::<f64>()?))
            })
            .collect::<Result<_, Box<dyn std::error::Error>>>()?
    } else if args.is_empty() {
        vec![
            ("panda_finger_joint1".into(), 0.04),
            ("panda_finger_joint2".into(), 0.04),
        ]
    } else {
        Vec::new()
    };

    // The URDF plus allowed_collisions.toml and extras.toml from the same folder.
    let loaded = RobotModel::load(urdf)?;
    let full = &loaded.model;
    println!(
        "{}: {} links, {} movable joints, {} collision primitives, {} allowed pairs",
        full.name(),
        full.num_links(),
        full.dof(),
        loaded.geometry.shapes.len(),
        loaded.allowed_pairs.len()
    );
    for m in full.mimic_joints() {
        println!(
            "  mimic (not enforced): {} = {} * {} + {}",
            m.joint, m.multiplier, m.mimicked, m.offset
        );
    }
    for w in full.warnings() {
        println!("  warning: {w}");
    }

    // Lock joints: a reduced model with the remaining joints in the same order.
    let pairs: Vec<(&str, f64)> = locked.iter().map(|(j, v)| (j.as_str(), *v)).collect();
    let model = if pairs.is_empty() {
        full.clone()
    } else {
        full.with_locked_joints(&pairs)?
    };
    // The home of extras.toml, in the reduced model's joint order.
    let q = loaded.extras.home_for(&model);
    println!(
        "planning model: {} dof ({}), home {:?}",
        model.dof(),
        model.joint_names().join(", "),
        q
    );

    // Forward kinematics of every link into a reused buffer.
    let tool_link = model.link_id(tool)?;
    let mut poses = vec![Pose::identity(); model.num_links()];
    model.link_poses(&q, &mut poses)?;
    let tcp = poses[tool_link];
    let t = tcp.translation.vector;
    let z = tcp.rotation * nalgebra::Vector3::z();
    println!(
        "{tool} at home: position [{:.4}, {:.4}, {:.4}] m, z axis [{:.3}, {:.3}, {:.3}]",
        t.x, t.y, t.z, z.x, z.y, z.z
    );

    // Frame Jacobian (rows vx vy vz wx wy wz, base axes) and its singular values.
    let mut jac = Matrix6xX::zeros(model.dof());
    model.jacobian(&q, tool_link, &mut jac)?;
    let sv = jac.clone().svd(false, false).singular_values;
    println!(
        "Jacobian at home: singular values {:.4} .. {:.4}",
        sv.min(),
        sv.max()
    );

    // Dynamics: mass matrix diagonal (armature of extras.toml included), gravity torque.
    let n = model.dof();
    let mut m = DMatrix::zeros(n, n);
    model.mass_matrix(&q, &mut m)?;
    let mut g = DVector::zeros(n);
    model.gravity(&q, &mut g)?;
    let diag: Vec<String> = (0..n).map(|i| format!("{:.3}", m[(i, i)])).collect();
    let grav: Vec<String> = g.iter().map(|x| format!("{x:.2}")).collect();
    println!("M(q) diagonal [kg m^2]: [{}]", diag.join(", "));
    println!("armature      [kg m^2]: {:?}", model.armature());
    println!("gravity torque [N m]:   [{}]", grav.join(", "));

    // IK: the tool 10 cm lower, same orientation, seeded from home.
    let target = Pose::from_parts(
        Translation3::from(tcp.translation.vector - nalgebra::Vector3::new(0.0, 0.0, 0.10)),
        tcp.rotation,
    );
    let ik = IkSolver::new(model.clone(), tool, IkConfig::default())?;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    match ik.solve(&target, Some(&q), &mut rng) {
        Ok(sol) => {
            let reached = model.link_pose(&sol.q, tool_link)?;
            println!(
                "IK 10 cm lower: {} iterations, position error {:.1e} m, orientation error {:.1e} rad, FK check {:.1e} m",
                sol.iterations,
                sol.position_error,
                sol.orientation_error,
                (reached.translation.vector - target.translation.vector).norm()
            );
        }
        // a robot with fewer than 6 joints rarely reaches a full 6-D pose
        Err(e) => println!("IK 10 cm lower: {e}"),
    }
    Ok(())
}
