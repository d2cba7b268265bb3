//! The checks a plan file passes before it runs: what it was made for, the settings,
//! every step's transition and motions (sizes, finite numbers, joint limits, knots
//! that agree with their interpolation, each motion starting where its arm is), and
//! every motion against the scene's collision model.

use super::{Interpolation, JobPlan, Motion, Step};
use crate::Testbed;
use tamp_core::Kinematics;
use tamp_planner::{ArmId, ObstacleSpec, ObstacleState, SegmentKind, TaskSpec, Transition};

/// How far a motion may start from where its arm is, and a knot from where the one
/// before it leads (rad).
pub const CONTINUITY_TOL: f64 = 1e-6;
/// How far the plan's obstacles may be from where the scene has them (m): perception
/// error.
pub const OBSTACLE_POSE_TOL: f64 = 0.03;

/// Why a plan file was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanFileError {
    /// The text is not a plan file (truncated, not JSON, a key missing or unknown).
    #[error("the plan does not parse at line {line}, column {column}: {message}")]
    Parse {
        /// Line of the error (1-based).
        line: usize,
        /// Column of the error (1-based).
        column: usize,
        /// serde's message.
        message: String,
    },
    /// The plan as a whole does not fit the test bed (format, arms, strips,
    /// obstacles, settings).
    #[error("the plan does not fit the test bed: {0}")]
    Plan(String),
    /// A step fails a check.
    #[error("step {step} ({transition}){}: {reason}", motion_label(.motion))]
    Step {
        /// The step's index.
        step: usize,
        /// Its transition's kind ("grasp", "wipe", ...).
        transition: &'static str,
        /// The motion's index within the step and its segment kind, when one fails.
        motion: Option<(usize, String)>,
        /// What is wrong.
        reason: String,
    },
}

fn motion_label(m: &Option<(usize, String)>) -> String {
    m.as_ref()
        .map_or(String::new(), |(i, k)| format!(", motion {i} ({k})"))
}

impl PlanFileError {
    pub(crate) fn plan(reason: impl Into<String>) -> Self {
        PlanFileError::Plan(reason.into())
    }
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

impl JobPlan {
    /// Checks the plan against `bed`, its obstacles truly at `truth` (the scene's,
    /// matched by index and name): the first failure, naming the step, the motion and
    /// the reason.
    pub fn check(&self, bed: &Testbed, truth: &[ObstacleSpec]) -> Result<(), PlanFileError> {
        self.check_frame(bed, truth)?;
        let mut at = [self.arms[0].initial.clone(), self.arms[1].initial.clone()];
        for (i, step) in self.steps.iter().enumerate() {
            self.check_step(bed, i, step, &mut at)?;
        }
        // every motion against the scene, the obstacles where they truly are
        let spec = TaskSpec::from_scene(&bed.scene, truth.to_vec())
            .map_err(|e| PlanFileError::plan(e.to_string()))?;
        let mut plan = self.task_plan();
        for (st, o) in plan.initial.obstacles.iter_mut().zip(truth) {
            *st = ObstacleState::Resting { pose: o.initial };
        }
        match bed.validate_plan(&spec, &plan) {
            Ok(Ok(())) => Ok(()),
            Ok(Err((i, j))) => {
                let step = &self.steps[i];
                Err(PlanFileError::Step {
                    step: i,
                    transition: step.transition.kind(),
                    motion: Some((j, step.motions[j].segment.name().to_owned())),
                    reason: "the motion collides with the scene (or what it carries or pushes \
                             does not end where the step's state has it)"
                        .into(),
                })
            }
            Err(e) => Err(PlanFileError::plan(format!("{e:#}"))),
        }
    }

    fn check_frame(&self, bed: &Testbed, truth: &[ObstacleSpec]) -> Result<(), PlanFileError> {
        let bad = PlanFileError::plan;
        for id in ArmId::BOTH {
            let (a, b) = (&self.arms[id.index()], bed.arm(id));
            if a.role != id || a.name != b.name || a.joints != b.model.joint_names() {
                return Err(bad(format!(
                    "arm {} is `{}` ({:?}) with joints {:?}; the test bed's {} is `{}` with {:?}",
                    id.index(),
                    a.name,
                    a.role,
                    a.joints,
                    id.name(),
                    b.name,
                    b.model.joint_names()
                )));
            }
            check_config(bed, id, &a.initial)
                .map_err(|r| bad(format!("the {}'s initial configuration: {r}", id.name())))?;
        }
        let strips = bed.scene.strips();
        let same = self.strips.len() == strips.len()
            && self.strips.iter().zip(&strips).all(|(a, b)| {
                max_diff(&a.start, b.start.coords.as_slice()) < 1e-9
                    && max_diff(&a.end, b.end.coords.as_slice()) < 1e-9
                    && (a.width - b.width).abs() < 1e-9
            });
        if !same {
            return Err(bad(format!(
                "its {} strips are not the scene's {} (made for another region)",
                self.strips.len(),
                strips.len()
            )));
        }
        if self.obstacles.len() != truth.len() {
            return Err(bad(format!(
                "{} obstacles in the plan, {} in the scene",
                self.obstacles.len(),
                truth.len()
            )));
        }
        for (k, (p, t)) in self.obstacles.iter().zip(truth).enumerate() {
            let off = (p.pose.translation.vector - t.initial.translation.vector).norm();
            if p.name != t.name
                || max_diff(&p.size, t.size.as_slice()) > 1e-9
                || off > OBSTACLE_POSE_TOL
            {
                return Err(bad(format!(
                    "obstacle {k} is `{}` ({:?} m) {:.3} m from the scene's `{}` ({:?} m)",
                    p.name,
                    p.size,
                    off,
                    t.name,
                    t.size.as_slice()
                )));
            }
        }
        let s = &self.settings;
        let in_range = s.force_n > 0.0
            && s.force_n <= 50.0
            && s.wipe_speed_m_s > 0.0
            && s.wipe_speed_m_s <= 0.5
            && s.speed_scale >= 0.01
            && s.speed_scale <= 1.0;
        if !in_range {
            return Err(bad(format!(
                "settings out of range (force (0, 50] N, wipe speed (0, 0.5] m/s, speed scale [0.01, 1]): {s:?}"
            )));
        }
        Ok(())
    }

    fn check_step(
        &self,
        bed: &Testbed,
        i: usize,
        step: &Step,
        at: &mut [Vec<f64>; 2],
    ) -> Result<(), PlanFileError> {
        let fail = |motion: Option<usize>, reason: String| PlanFileError::Step {
            step: i,
            transition: step.transition.kind(),
            motion: motion.map(|j| (j, step.motions[j].segment.name().to_owned())),
            reason,
        };
        let (n_obs, n_strips) = (self.obstacles.len(), self.strips.len());
        let index_ok = match &step.transition {
            Transition::Grasp { obstacle, .. }
            | Transition::Place { obstacle, .. }
            | Transition::Push { obstacle, .. } => *obstacle < n_obs,
            Transition::Wipe { strip, .. } => *strip < n_strips,
            Transition::Home { .. } => true,
        };
        if !index_ok {
            return Err(fail(
                None,
                "names an obstacle or strip the plan does not have".into(),
            ));
        }
        if step.after.obstacles.len() != n_obs || step.after.wiped.len() != n_strips {
            return Err(fail(
                None,
                format!(
                    "its state after has {} obstacles and {} strips, the plan {n_obs} and {n_strips}",
                    step.after.obstacles.len(),
                    step.after.wiped.len()
                ),
            ));
        }
        if step.motions.is_empty() {
            return Err(fail(None, "has no motions".into()));
        }
        let arm = step.transition.arm();
        for (j, m) in step.motions.iter().enumerate() {
            if m.arm != arm {
                return Err(fail(
                    Some(j),
                    format!(
                        "moves the {}, the {} transition moves the {}",
                        m.arm.name(),
                        step.transition.kind(),
                        arm.name()
                    ),
                ));
            }
            let contact = matches!(
                m.segment,
                SegmentKind::Approach { .. }
                    | SegmentKind::Wipe { .. }
                    | SegmentKind::Retreat { .. }
            );
            if contact != (m.interpolation == Interpolation::ForceControlled) {
                return Err(fail(
                    Some(j),
                    format!(
                        "a {} motion cannot be {:?}",
                        m.segment.name(),
                        m.interpolation
                    ),
                ));
            }
            match (m.segment, m.force_n) {
                (SegmentKind::Wipe { .. }, Some(f)) if f > 0.0 && f <= 50.0 => {}
                (SegmentKind::Wipe { .. }, f) => {
                    return Err(fail(
                        Some(j),
                        format!("a wipe needs a force in (0, 50] N, got {f:?}"),
                    ));
                }
                (_, Some(_)) => {
                    return Err(fail(Some(j), "only a wipe asks for a force".into()));
                }
                _ => {}
            }
            check_motion(bed, m, &at[m.arm.index()]).map_err(|r| fail(Some(j), r))?;
            if let Some(k) = m.knots.last() {
                at[m.arm.index()].clone_from(&k.q);
            }
        }
        Ok(())
    }
}

/// A configuration of `arm`: its size, finite, within the joint limits.
fn check_config(bed: &Testbed, arm: ArmId, q: &[f64]) -> Result<(), String> {
    let model = &bed.arm(arm).model;
    if q.len() != model.dof() {
        return Err(format!("{} values for {} joints", q.len(), model.dof()));
    }
    for (j, (x, l)) in q.iter().zip(model.joint_limits()).enumerate() {
        if !x.is_finite() {
            return Err(format!(
                "joint {} is not a finite number",
                model.joint_names()[j]
            ));
        }
        if *x < l.lower - 1e-9 || *x > l.upper + 1e-9 {
            return Err(format!(
                "joint {} at {x:.4} rad is past its limits [{:.4}, {:.4}]",
                model.joint_names()[j],
                l.lower,
                l.upper
            ));
        }
    }
    Ok(())
}

fn check_motion(bed: &Testbed, m: &Motion, from: &[f64]) -> Result<(), String> {
    let model = &bed.arm(m.arm).model;
    let limits = model.joint_limits();
    let names = model.joint_names();
    let Some(first) = m.knots.first() else {
        return Err("has no knots".into());
    };
    for (k, p) in m.knots.iter().enumerate() {
        check_config(bed, m.arm, &p.q).map_err(|r| format!("knot {k}: {r}"))?;
        if p.qd.len() != p.q.len() || p.qdd.len() != p.q.len() || !p.t.is_finite() {
            return Err(format!(
                "knot {k}: velocities, accelerations or time malformed"
            ));
        }
        if p.qd.iter().chain(&p.qdd).any(|x| !x.is_finite()) {
            return Err(format!(
                "knot {k}: a velocity or acceleration is not finite"
            ));
        }
    }
    if first.t.abs() > 1e-12 {
        return Err(format!("its first knot is at {} s, not 0", first.t));
    }
    if let Some(k) = m.knots.windows(2).position(|w| w[1].t <= w[0].t) {
        return Err(format!("knot {}'s time does not increase", k + 1));
    }
    let d = max_diff(&first.q, from);
    if d > CONTINUITY_TOL {
        return Err(format!(
            "starts {d:.3e} rad away from where the arm is (the last motion's end)"
        ));
    }
    if m.interpolation == Interpolation::ForceControlled {
        return Ok(());
    }
    // rest to rest, within the velocity and acceleration limits, each knot where the
    // one before leads
    let last = m.knots.last().unwrap_or(first);
    if max_diff(&first.qd, &vec![0.0; first.q.len()]) > 1e-9
        || max_diff(&last.qd, &vec![0.0; last.q.len()]) > 1e-9
    {
        return Err("does not start and end at rest".into());
    }
    for (k, p) in m.knots.iter().enumerate() {
        for (j, l) in limits.iter().enumerate() {
            if p.qd[j].abs() > l.velocity * (1.0 + 1e-6) {
                return Err(format!(
                    "knot {k}: joint {} at {:.3} rad/s is past its velocity limit {:.3}",
                    names[j], p.qd[j], l.velocity
                ));
            }
            if p.qdd[j].abs() > l.acceleration * (1.0 + 1e-6) {
                return Err(format!(
                    "knot {k}: joint {} at {:.3} rad/s^2 is past its acceleration limit {:.3}",
                    names[j], p.qdd[j], l.acceleration
                ));
            }
        }
    }
    for (k, w) in m.knots.windows(2).enumerate() {
        let tau = w[1].t - w[0].t;
        for (j, name) in names.iter().enumerate() {
            let q = w[0].q[j] + w[0].qd[j] * tau + 0.5 * w[0].qdd[j] * tau * tau;
            let qd = w[0].qd[j] + w[0].qdd[j] * tau;
            if (q - w[1].q[j]).abs() > CONTINUITY_TOL
                || (qd - w[1].qd[j]).abs() > CONTINUITY_TOL * w[1].qd[j].abs().max(1.0) * 10.0
            {
                return Err(format!(
                    "knot {} does not follow from knot {k} at constant acceleration (joint {}: \
                     {:.6} rad expected, {:.6} given): a jump",
                    k + 1,
                    name,
                    q,
                    w[1].q[j]
                ));
            }
        }
    }
    Ok(())
}
