//! Pruning a found plan: moves (a grasp and its place) and pushes of obstacles that
//! block no strip where they rest are taken out when the rest of the plan stays valid
//! without them, or with the gripper sent home in their place (the search may take an
//! obstacle it did not have to, by chance or to get the gripper out of the wiper's
//! way; where it made room for a later grasp, the later motions fail without it and the
//! move stays).

use super::{PlanStep, Segment, SegmentKind, TaskPlan, TaskPlanner, dist};
use crate::spec::ArmId;
use crate::state::{ObstacleState, TaskState, Transition};
use rand::Rng;
use std::time::{Duration, Instant};
use tamp_core::planning::MotionPlanner;

/// Steps that move obstacle `obstacle` and could go: a grasp and its place, or a push.
struct Candidate {
    obstacle: usize,
    steps: Vec<usize>,
}

impl TaskPlanner<'_> {
    /// `plan` without the moves and pushes of obstacles that block no strip where they
    /// rest, where every later motion stays valid with the obstacle left where it was
    /// (the gripper's next free motion planned again from where it then is; the plan
    /// re-validated end to end), else with the gripper going home instead. Returns the
    /// plan and how many steps fewer it has.
    pub fn prune(
        &self,
        plan: TaskPlan,
        motion: &mut [&mut dyn MotionPlanner; 2],
        rng: &mut dyn Rng,
    ) -> (TaskPlan, usize) {
        let mut plan = plan;
        let mut removed = 0;
        'again: loop {
            for c in self.candidates(&plan) {
                for home in [false, true] {
                    if let Some(p) = self.without(&plan, &c, home, motion, rng)
                        && self.validate_plan(&p).is_ok()
                    {
                        removed += plan.steps.len() - p.steps.len();
                        plan = p;
                        continue 'again;
                    }
                }
            }
            return (plan, removed);
        }
    }

    /// The state before step `i`.
    fn before(plan: &TaskPlan, i: usize) -> &TaskState {
        if i == 0 {
            &plan.initial
        } else {
            &plan.steps[i - 1].state
        }
    }

    fn candidates(&self, plan: &TaskPlan) -> Vec<Candidate> {
        let touches = |t: &Transition, i: usize| match t {
            Transition::Grasp { obstacle, .. }
            | Transition::Place { obstacle, .. }
            | Transition::Push { obstacle, .. } => *obstacle == i,
            _ => false,
        };
        let mut out = Vec::new();
        for (g, step) in plan.steps.iter().enumerate() {
            let (i, steps) = match step.transition {
                Transition::Grasp { obstacle, .. } => {
                    let Some(p) = (g + 1..plan.steps.len())
                        .find(|&k| plan.steps[k].transition.arm() == ArmId::Gripper)
                    else {
                        continue;
                    };
                    if !matches!(plan.steps[p].transition, Transition::Place { obstacle: o, .. } if o == obstacle)
                    {
                        continue;
                    }
                    (obstacle, vec![g, p])
                }
                Transition::Push { obstacle, .. } => (obstacle, vec![g]),
                _ => continue,
            };
            let last = *steps.last().unwrap_or(&g);
            let blocks_none = match &Self::before(plan, g).obstacles[i] {
                ObstacleState::Resting { pose } => (0..self.spec.strips.len()).all(|k| {
                    self.geometry
                        .obstacle_clear_of_strip(i, pose, k, self.spec.swept_height)
                }),
                ObstacleState::Held { .. } => false,
            };
            let later = plan.steps[last + 1..]
                .iter()
                .any(|s| touches(&s.transition, i));
            if blocks_none && !later {
                out.push(Candidate { obstacle: i, steps });
            }
        }
        out
    }

    /// `plan` without `c`'s steps (with `home`, a return home of the gripper in their
    /// place), the obstacle left where it rested, the gripper's next free motion planned
    /// from where the gripper then is.
    fn without(
        &self,
        plan: &TaskPlan,
        c: &Candidate,
        home: bool,
        motion: &mut [&mut dyn MotionPlanner; 2],
        rng: &mut dyn Rng,
    ) -> Option<TaskPlan> {
        let first = c.steps[0];
        let before = Self::before(plan, first);
        let rest = before.obstacles[c.obstacle].clone();
        let mut q = before.arm(ArmId::Gripper).to_vec();
        let g = ArmId::Gripper.index();
        let mut out = TaskPlan {
            initial: plan.initial.clone(),
            steps: plan.steps[..first].to_vec(),
            stats: plan.stats.clone(),
        };
        let plan_free = |me: &Self,
                         from: &TaskState,
                         q: &[f64],
                         to: Vec<f64>,
                         motion: &mut [&mut dyn MotionPlanner; 2],
                         rng: &mut dyn Rng| {
            let validator = me.geometry.motion_validator(from, ArmId::Gripper);
            let deadline = Instant::now() + Duration::from_secs(1);
            me.free_motion(q, vec![to], &*validator, &mut *motion[g], rng, deadline)
        };
        if home {
            let to = self.spec.arms[g].home.clone();
            if dist(&q, &to) < 1e-9 {
                return None;
            }
            let path = plan_free(self, before, &q, to.clone(), motion, rng)?;
            let mut state = before.clone();
            state.arms[g].clone_from(&to);
            out.steps.push(PlanStep {
                transition: Transition::Home {
                    arm: ArmId::Gripper,
                },
                segments: vec![Segment::new(ArmId::Gripper, SegmentKind::Transit, path)],
                state,
            });
            q = to;
        }
        let mut reconnect = true;
        for (k, s) in plan.steps.iter().enumerate().skip(first) {
            if c.steps.contains(&k) {
                continue;
            }
            let mut s = s.clone();
            if reconnect {
                s.state.arms[g].clone_from(&q);
            }
            s.state.obstacles[c.obstacle] = rest.clone();
            if reconnect && s.transition.arm() == ArmId::Gripper {
                // its first motion from where the gripper is now
                let seg = s.segments.first_mut()?;
                if seg.path.first().is_some_and(|a| dist(a, &q) > 1e-9) {
                    let end = seg.path.last()?.clone();
                    let prev = out.steps.last().map_or(&plan.initial, |p| &p.state);
                    seg.path = plan_free(self, prev, &q, end, motion, rng)?;
                }
                // the rest of the step is as planned, and so are the later ones
                s.state = plan.steps[k].state.clone();
                s.state.obstacles[c.obstacle] = rest.clone();
                reconnect = false;
            }
            out.steps.push(s);
        }
        Some(out)
    }
}
