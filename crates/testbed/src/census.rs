//! The grasp census of a job (`bench-plan --census`): how many grid grasps of each
//! obstacle pass each stage of the gripper's feasibility rules, and which obstacles no
//! grid grasp can ever take (a true deadlock, not a planner's miss).

use crate::{Testbed, TestbedGeometry};
use nalgebra::{Translation3, Vector3};
use tamp_core::{FeasibilityPredictor, InverseKinematics};
use tamp_planner::grasp::{GraspParams, grasp_modes, grasp_pose};
use tamp_planner::{ArmId, ObstacleState, TaskGeometry, TaskSpec, TaskState};

/// Where an obstacle taken off the board is put by the census (far from everything).
pub fn far_away() -> tamp_core::Pose {
    tamp_core::Pose::translation(1e6, 1e6, -1e6)
}

/// The stages of [`grasp_funnel`], in order.
pub const FUNNEL: [&str; 6] = [
    "grasps",
    "tool rule alone",
    "with the others",
    "robot scope",
    "pre-grasp IK",
    "approach",
];

/// How many grasps of obstacle `i` in `state`, on a grid of its modes (the face it
/// rests on left out), 9 tilts and 5 slides, pass each stage of [`FUNNEL`] in turn: the
/// tool rule with the other obstacles away, the tool rule, the robot-scope
/// prediction (grasp and pre-grasp), a valid IK solution of the pre-grasp (3 tries),
/// a valid straight approach from it to the grasp.
pub fn grasp_funnel(
    bed: &Testbed,
    spec: &TaskSpec,
    geometry: &TestbedGeometry<'_>,
    state: &TaskState,
    i: usize,
    rng: &mut dyn rand::Rng,
) -> [u32; 6] {
    let arm = bed.arm(ArmId::Gripper);
    let base_inv = arm.base.inverse();
    let validator = geometry.motion_validator(state, ArmId::Gripper);
    let contact = geometry.contact_validator(state, ArmId::Gripper, i);
    let o = &spec.obstacles[i];
    let ObstacleState::Resting { pose } = state.obstacles[i] else {
        return [0; 6];
    };
    let mut alone = state.clone();
    for (j, st) in alone.obstacles.iter_mut().enumerate() {
        if j != i {
            *st = ObstacleState::Resting { pose: far_away() };
        }
    }
    let mut n = [0u32; 6];
    for (mode, slide_half) in grasp_modes(&o.size, &spec.grasp) {
        let sign = if mode.positive { 1.0 } else { -1.0 };
        if (pose.rotation * Vector3::ith(mode.normal_axis, sign)).z < -0.5 {
            continue;
        }
        for ti in -4..=4 {
            for si in -2..=2 {
                let params = GraspParams {
                    mode,
                    tilt: f64::from(ti) / 4.0 * spec.grasp.max_tilt,
                    slide: f64::from(si) / 2.0 * slide_half,
                };
                let tool = pose * grasp_pose(&o.size, &params, &spec.grasp);
                let pre = tool * Translation3::new(0.0, 0.0, -spec.approach);
                n[0] += 1;
                if !geometry.grasp_clear(&alone, i, &tool) {
                    continue;
                }
                n[1] += 1;
                if !geometry.grasp_clear(state, i, &tool) {
                    continue;
                }
                n[2] += 1;
                if let Some(p) = &arm.predictor
                    && !(p.predict(&(base_inv * tool)).feasible
                        && p.predict(&(base_inv * pre)).feasible)
                {
                    continue;
                }
                n[3] += 1;
                let Some(qp) = (0..3).find_map(|_| {
                    arm.ik
                        .solve(&(base_inv * pre), None, rng)
                        .ok()
                        .filter(|s| validator.is_valid(&s.q))
                }) else {
                    continue;
                };
                n[4] += 1;
                let Ok(qg) = arm.ik.solve(&(base_inv * tool), Some(&qp.q), rng) else {
                    continue;
                };
                if contact.check_motion(&qp.q, &qg.q).is_valid() {
                    n[5] += 1;
                }
            }
        }
    }
    n
}

/// What `bench-plan --census` finds in one job.
pub struct Census {
    /// The report, one line per obstacle and a verdict.
    pub lines: Vec<String>,
    /// The obstacles that can never be taken: after every other one that can has been
    /// taken off the board (one by one, each as soon as one grid grasp of it passes
    /// every stage of [`grasp_funnel`]), none of their grid grasps does.
    pub stuck: Vec<usize>,
}

/// The census of one job: per obstacle its [`grasp_funnel`], then the obstacles taken
/// off the board one by one while one can be, and those left (see [`Census::stuck`]).
pub fn census(
    bed: &Testbed,
    spec: &TaskSpec,
    geometry: &TestbedGeometry<'_>,
    rng: &mut dyn rand::Rng,
) -> Census {
    let mut state = TaskState::initial(spec);
    let funnel_line = |name: &str, n: [u32; 6]| {
        let stages: Vec<String> = FUNNEL
            .iter()
            .zip(n)
            .map(|(s, k)| format!("{s} {k}"))
            .collect();
        format!("  {name}: {}", stages.join(" | "))
    };
    let mut lines = Vec::new();
    for (i, o) in spec.obstacles.iter().enumerate() {
        let n = grasp_funnel(bed, spec, geometry, &state, i, rng);
        let t = o.initial.translation;
        let name = format!(
            "{} at ({:.3}, {:.3}) yaw {:.2}",
            o.name,
            t.x,
            t.y,
            o.initial.rotation.euler_angles().2
        );
        lines.push(funnel_line(&name, n));
    }
    let on_board = |st: &TaskState, i: usize| matches!(st.obstacles[i], ObstacleState::Resting { pose } if pose.translation.z > -1.0);
    let mut order = Vec::new();
    while let Some(i) = (0..spec.obstacles.len())
        .find(|&i| on_board(&state, i) && grasp_funnel(bed, spec, geometry, &state, i, rng)[5] > 0)
    {
        state.obstacles[i] = ObstacleState::Resting { pose: far_away() };
        order.push(spec.obstacles[i].name.as_str());
    }
    let stuck: Vec<usize> = (0..spec.obstacles.len())
        .filter(|&i| on_board(&state, i))
        .collect();
    for &i in &stuck {
        let n = grasp_funnel(bed, spec, geometry, &state, i, rng);
        let name = format!("{} once the others are off", spec.obstacles[i].name);
        lines.push(funnel_line(&name, n));
    }
    let names: Vec<&str> = stuck
        .iter()
        .map(|&i| spec.obstacles[i].name.as_str())
        .collect();
    lines.push(format!(
        "  taken off one by one: {}; never graspable: {}",
        if order.is_empty() {
            "none".to_string()
        } else {
            order.join(" ")
        },
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(" ")
        }
    ));
    Census { lines, stuck }
}
