//! Motion planning of a transition that passed the rules: IK, free motions, the
//! constrained wipe, the straight approach and retreat.

use super::*;

impl TaskPlanner<'_> {
    /// IK goals for `arm` at world tool pose `target`: up to `ik_goals` valid ones.
    pub(super) fn ik_goals(
        &self,
        arm: ArmId,
        target: &Pose,
        seed: &[f64],
        validator: &dyn MotionValidator,
        rng: &mut dyn Rng,
    ) -> Vec<Vec<f64>> {
        let m = &self.arms[arm.index()];
        let local = self.spec.arms[arm.index()].base.inverse() * target;
        let mut goals: Vec<Vec<f64>> = Vec::new();
        for attempt in 0..self.config.ik_attempts {
            let s = if attempt == 0 { Some(seed) } else { None };
            if let Ok(sol) = m.ik.solve(&local, s, rng)
                && validator.is_valid(&sol.q)
                && !goals.iter().any(|g| dist(g, &sol.q) < 1e-3)
            {
                goals.push(sol.q);
                if goals.len() >= self.config.ik_goals {
                    break;
                }
            }
        }
        goals
    }

    pub(super) fn free_motion(
        &self,
        start: &[f64],
        goals: Vec<Vec<f64>>,
        validator: &dyn MotionValidator,
        motion: &mut dyn MotionPlanner,
        rng: &mut dyn Rng,
        deadline: Instant,
    ) -> Option<Vec<Vec<f64>>> {
        if goals.is_empty() {
            return None;
        }
        let term = Termination::timeout(self.config.motion_timeout)
            .with_max_iterations(self.config.motion_iterations);
        let term = match deadline.checked_duration_since(Instant::now()) {
            Some(left) => term.with_timeout(left),
            None => return None,
        };
        motion.clear();
        motion
            .solve(
                &Problem {
                    start: start.to_vec(),
                    goals,
                },
                validator,
                &term,
                rng,
            )
            .ok()
            .map(|s| s.path)
    }

    /// Plans the motions of a transition; `None` when no motion was found.
    pub(super) fn plan_transition(
        &self,
        state: &TaskState,
        t: &Transition,
        motion: &mut dyn MotionPlanner,
        rng: &mut dyn Rng,
        deadline: Instant,
    ) -> Option<PlanStep> {
        let arm = t.arm();
        let validator = self.geometry.motion_validator(state, arm);
        let start = state.arm(arm).to_vec();
        let mut next = state.clone();
        let mut segments = Vec::new();
        match t {
            Transition::Home { arm } => {
                let home = self.spec.arms[arm.index()].home.clone();
                let kind = match (arm, state.held()) {
                    (ArmId::Gripper, Some(o)) => SegmentKind::Transfer { obstacle: o },
                    _ => SegmentKind::Transit,
                };
                let path = self.free_motion(
                    &start,
                    vec![home.clone()],
                    &*validator,
                    motion,
                    rng,
                    deadline,
                )?;
                segments.push(Segment::new(*arm, kind, path));
                next.arms[arm.index()] = home;
            }
            Transition::Grasp { obstacle, params } => {
                // free motion to the pre-grasp pose, then the straight approach
                let target = self.targets(state, t).into_iter().next()?;
                let pre = self.backed_off(&target);
                let goals = self.ik_goals(arm, &pre, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_pre = path.last()?.clone();
                segments.push(Segment::new(arm, SegmentKind::Transit, path));
                let contact = self.geometry.contact_validator(state, arm, *obstacle);
                let q_end = self.ik_near(arm, &target, &q_pre, &*contact, rng)?;
                if !contact.check_motion(&q_pre, &q_end).is_valid() {
                    return None;
                }
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Reach {
                        obstacle: *obstacle,
                    },
                    vec![q_pre, q_end.clone()],
                ));
                let ObstacleState::Resting { pose } = &state.obstacles[*obstacle] else {
                    return None;
                };
                let tool = self.tool_pose(arm, &q_end)?;
                next.obstacles[*obstacle] = ObstacleState::Held {
                    grasp: pose.inverse() * tool,
                    params: *params,
                };
                next.arms[arm.index()] = q_end;
            }
            Transition::Place {
                obstacle,
                x,
                y,
                yaw,
            } => {
                let target = self.targets(state, t).into_iter().next()?;
                let goals = self.ik_goals(arm, &target, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_place = path.last()?.clone();
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Transfer {
                        obstacle: *obstacle,
                    },
                    path,
                ));
                next.obstacles[*obstacle] = ObstacleState::Resting {
                    pose: self.place_pose(*obstacle, *x, *y, *yaw),
                };
                // release, then back off straight along the tool axis
                next.arms[arm.index()] = q_place.clone();
                let contact = self.geometry.contact_validator(&next, arm, *obstacle);
                let q_back =
                    self.ik_near(arm, &self.backed_off(&target), &q_place, &*contact, rng)?;
                if !contact.check_motion(&q_place, &q_back).is_valid() {
                    return None;
                }
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Release {
                        obstacle: *obstacle,
                    },
                    vec![q_place, q_back.clone()],
                ));
                next.arms[arm.index()] = q_back;
            }
            Transition::Wipe { strip, .. } => {
                let targets = self.targets(state, t);
                let (on_start, on_end) = (targets.first()?, targets.get(1)?);
                let hover_start = self.hover(on_start);
                let goals = self.ik_goals(arm, &hover_start, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_hover = path.last()?.clone();
                segments.push(Segment::new(arm, SegmentKind::Transit, path));
                // descend: IK seeded at the hover configuration, a straight joint segment
                let q_contact = self.ik_near(arm, on_start, &q_hover, &*validator, rng)?;
                if !validator.check_motion(&q_hover, &q_contact).is_valid() {
                    return None;
                }
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Approach { strip: *strip },
                    vec![q_hover, q_contact.clone()],
                ));
                let term = match deadline.checked_duration_since(Instant::now()) {
                    Some(left) => Termination::timeout(self.config.strip_timeout.min(left))
                        .with_max_iterations(self.config.strip_iterations),
                    None => return None,
                };
                let wipe = self
                    .strip_planner
                    .plan_strip(&q_contact, on_start, on_end, &*validator, &term, rng)
                    .ok()?;
                let q_end = wipe.last()?.clone();
                segments.push(Segment::new(arm, SegmentKind::Wipe { strip: *strip }, wipe));
                let hover_end = self.hover(on_end);
                let q_lift = self.ik_near(arm, &hover_end, &q_end, &*validator, rng)?;
                if !validator.check_motion(&q_end, &q_lift).is_valid() {
                    return None;
                }
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Retreat { strip: *strip },
                    vec![q_end, q_lift.clone()],
                ));
                next.wiped[*strip] = true;
                next.arms[arm.index()] = q_lift;
            }
            Transition::Push { obstacle, .. } => {
                let p = self.push_poses(state, t)?;
                // free motion to the hand behind the face, fingers low
                let goals = self.ik_goals(arm, &p.pre, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_pre = path.last()?.clone();
                segments.push(Segment::new(arm, SegmentKind::Transit, path));
                // straight in until the finger touches the face: the nominal contact, or
                // where the contact validator first meets the obstacle, if just before
                let contact = self.geometry.contact_validator(state, arm, *obstacle);
                let q_nominal = self.ik_continue(arm, &p.contact, &q_pre, rng)?;
                let q_touch = match contact.check_motion(&q_pre, &q_nominal) {
                    MotionCheck::Valid => q_nominal,
                    MotionCheck::Invalid { last_valid } => {
                        if (1.0 - last_valid) * PUSH_BACK > PUSH_EARLY_CONTACT {
                            return None;
                        }
                        let q = lerp(&q_pre, &q_nominal, last_valid);
                        if !contact.check_motion(&q_pre, &q).is_valid() {
                            return None;
                        }
                        q
                    }
                };
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Reach {
                        obstacle: *obstacle,
                    },
                    vec![q_pre, q_touch.clone()],
                ));
                // the push: the tool straight along the surface, the obstacle attached
                // at the contact (IK every centimetre so the carried obstacle keeps to
                // the surface between waypoints)
                let carry = self.push_carry_state(state, *obstacle, &q_touch)?;
                let carried = self.geometry.motion_validator(&carry, arm);
                let touch = self.tool_pose(arm, &q_touch)?;
                let distance = match t {
                    Transition::Push { distance, .. } => *distance,
                    _ => return None,
                };
                let n = ((distance / PUSH_STEP).ceil() as usize).max(1);
                let mut path = vec![q_touch];
                for k in 1..=n {
                    let shift = p.dir * (distance * k as f64 / n as f64);
                    let target = Translation3::from(shift) * touch;
                    let q = self.ik_continue(arm, &target, path.last()?, rng)?;
                    if !carried.check_motion(path.last()?, &q).is_valid() {
                        return None;
                    }
                    path.push(q);
                }
                let q_end = path.last()?.clone();
                let ObstacleState::Held { grasp, .. } = &carry.obstacles[*obstacle] else {
                    return None;
                };
                let end = self.pushed_pose(
                    state,
                    *obstacle,
                    &(self.tool_pose(arm, &q_end)? * grasp.inverse()),
                )?;
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Transfer {
                        obstacle: *obstacle,
                    },
                    path,
                ));
                // let go where it is, then back off up and away from the face
                next.obstacles[*obstacle] = ObstacleState::Resting { pose: end };
                next.arms[arm.index()] = q_end.clone();
                let contact = self.geometry.contact_validator(&next, arm, *obstacle);
                let back = Translation3::from(
                    -p.dir * PUSH_RETREAT_BACK + Vector3::z() * self.spec.approach,
                ) * self.tool_pose(arm, &q_end)?;
                let q_back = self.ik_near(arm, &back, &q_end, &*contact, rng)?;
                if !contact.check_motion(&q_end, &q_back).is_valid() {
                    return None;
                }
                segments.push(Segment::new(
                    arm,
                    SegmentKind::Release {
                        obstacle: *obstacle,
                    },
                    vec![q_end, q_back.clone()],
                ));
                next.arms[arm.index()] = q_back;
            }
        }
        Some(PlanStep {
            transition: t.clone(),
            segments,
            state: next,
        })
    }

    /// An IK solution close to `seed` (a continuation, no jump to another branch),
    /// whether valid or not; `None` when IK fails or jumps.
    pub(super) fn ik_continue(
        &self,
        arm: ArmId,
        target: &Pose,
        seed: &[f64],
        rng: &mut dyn Rng,
    ) -> Option<Vec<f64>> {
        let m = &self.arms[arm.index()];
        let local = self.spec.arms[arm.index()].base.inverse() * target;
        let sol = m.ik.solve(&local, Some(seed), rng).ok()?;
        let jump = sol
            .q
            .iter()
            .zip(seed)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (jump < 0.5).then_some(sol.q)
    }

    /// An IK solution close to `seed` (a short straight move away), or `None`.
    pub(super) fn ik_near(
        &self,
        arm: ArmId,
        target: &Pose,
        seed: &[f64],
        validator: &dyn MotionValidator,
        rng: &mut dyn Rng,
    ) -> Option<Vec<f64>> {
        let m = &self.arms[arm.index()];
        let local = self.spec.arms[arm.index()].base.inverse() * target;
        let sol = m.ik.solve(&local, Some(seed), rng).ok()?;
        // a continuation, not a jump to another IK branch
        let jump = sol
            .q
            .iter()
            .zip(seed)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (jump < 0.5 && validator.is_valid(&sol.q)).then_some(sol.q)
    }
}
