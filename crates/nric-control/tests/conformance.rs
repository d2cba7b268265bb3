//! tamp-core's controller conformance suite run by the NRIC controller on the two-link
//! arm double: finite torques, no state surviving a reset, wrong sizes refused.

use nric_control::{NricConfig, NricController};
use tamp_core::testing::{TwoLinkArm, check_controller};

#[test]
fn the_nric_controller_conforms() {
    let arm = TwoLinkArm::new([0.6, 0.5], [3.0, 2.0], 9.81);
    let q0 = [0.3, -0.5];
    let cfg = NricConfig::for_model(&arm, &q0, 3).expect("config");
    let mut c = NricController::new(arm, cfg).expect("controller");
    check_controller(&mut c, &q0, 1e-3).expect("conforms");
    check_controller(&mut c, &[-1.2, 0.9], 1e-3).expect("conforms away from the start");
}
