//! Fuzz target: arbitrary bytes (UTF-8, lossily) into the URDF loader. Any outcome but a
//! panic is fine: a model or a typed error. When a model loads, its kinematics and
//! dynamics are exercised at q = 0 as well.
#![no_main]

use libfuzzer_sys::fuzz_target;
use tamp_core::{Dynamics, Kinematics, Pose};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(model) = kin_urdf::RobotModel::from_urdf_str(&text) {
        let n = model.dof();
        let q = vec![0.0; n];
        let mut poses = vec![Pose::identity(); model.num_links()];
        let _ = model.link_poses(&q, &mut poses);
        let mut jac = tamp_core::nalgebra::Matrix6xX::zeros(n);
        let _ = model.jacobian(&q, model.num_links() - 1, &mut jac);
        let mut m = tamp_core::nalgebra::DMatrix::zeros(n, n);
        let _ = model.mass_matrix(&q, &mut m);
        let mut tau = tamp_core::nalgebra::DVector::zeros(n);
        let _ = model.inverse_dynamics(&q, &q, &q, &mut tau);
        let _ = model.geometry();
    }
});
