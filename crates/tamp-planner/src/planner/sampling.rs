//! Sampling a transition at a node: which one applies, and its continuous variables.

use super::*;

impl TaskPlanner<'_> {
    /// Picks a transition applicable at `state` and samples its continuous variables.
    ///
    /// The kinds that apply are weighted (grasp, place and wipe 1 each, each arm's
    /// return home [`HOME_WEIGHT`]). A grasp takes, with probability
    /// [`BLOCKER_BIAS`], one of the obstacles that rest on a strip still to wipe (by
    /// `blocking`, see [`Node::blocking`]), otherwise any resting one; its mode is drawn
    /// with weights by where the face points ([`face_weight`]).
    pub(super) fn sample_transition(
        &self,
        state: &TaskState,
        blocking: &[u64],
        rng: &mut dyn Rng,
    ) -> Option<Transition> {
        const GRASP: u8 = 0;
        const PLACE: u8 = 1;
        const WIPE: u8 = 2;
        const HOME_WIPER: u8 = 3;
        const HOME_GRIPPER: u8 = 4;
        let mut options: [(u8, f64); 5] = [(0, 0.0); 5];
        let mut n = 0;
        let mut push = |k: u8, w: f64| {
            options[n] = (k, w);
            n += 1;
        };
        let held = state.held();
        let resting: Vec<usize> = (0..state.obstacles.len())
            .filter(|i| matches!(state.obstacles[*i], ObstacleState::Resting { .. }))
            .filter(|i| !grasp_modes(&self.spec.obstacles[*i].size, &self.spec.grasp).is_empty())
            .collect();
        let unwiped: Vec<usize> = (0..state.wiped.len())
            .filter(|k| !state.wiped[*k])
            .collect();
        match held {
            Some(_) => push(PLACE, 1.0),
            None => {
                if !resting.is_empty() {
                    push(GRASP, 1.0);
                }
                if !self.at_home(state, ArmId::Gripper) {
                    push(HOME_GRIPPER, HOME_WEIGHT);
                }
            }
        }
        if !unwiped.is_empty() {
            push(WIPE, 1.0);
        }
        if !self.at_home(state, ArmId::Wiper) {
            push(HOME_WIPER, HOME_WEIGHT);
        }
        let options = &options[..n];
        if options.is_empty() {
            return None;
        }
        let total: f64 = options.iter().map(|o| o.1).sum();
        let mut r = uniform01(rng) * total;
        let mut choice = options[options.len() - 1].0;
        for (k, w) in options {
            if r < *w {
                choice = *k;
                break;
            }
            r -= w;
        }
        Some(match choice {
            GRASP => {
                let unwiped_bits = unwiped_mask(state);
                let blockers: Vec<usize> = resting
                    .iter()
                    .copied()
                    .filter(|i| blocking.get(*i).is_some_and(|m| m & unwiped_bits != 0))
                    .collect();
                let pool = if !blockers.is_empty() && uniform01(rng) < BLOCKER_BIAS {
                    &blockers
                } else {
                    &resting
                };
                let obstacle = pool[(rng.next_u64() % pool.len() as u64) as usize];
                let o = &self.spec.obstacles[obstacle];
                let modes = grasp_modes(&o.size, &self.spec.grasp);
                let rot = match &state.obstacles[obstacle] {
                    ObstacleState::Resting { pose } => pose.rotation,
                    ObstacleState::Held { .. } => o.initial.rotation,
                };
                let weights: Vec<f64> = modes
                    .iter()
                    .map(|(m, _)| {
                        let sign = if m.positive { 1.0 } else { -1.0 };
                        face_weight((rot * Vector3::ith(m.normal_axis, sign)).z)
                    })
                    .collect();
                let total: f64 = weights.iter().sum();
                let mut pick = (rng.next_u64() % modes.len() as u64) as usize;
                if total > 0.0 {
                    let mut r = uniform01(rng) * total;
                    for (i, w) in weights.iter().enumerate() {
                        if r < *w {
                            pick = i;
                            break;
                        }
                        r -= w;
                    }
                }
                let (mode, slide_half) = modes[pick];
                let max_tilt = self.spec.grasp.max_tilt;
                Transition::Grasp {
                    obstacle,
                    params: GraspParams {
                        mode,
                        tilt: (2.0 * uniform01(rng) - 1.0) * max_tilt,
                        slide: (2.0 * uniform01(rng) - 1.0) * slide_half,
                    },
                }
            }
            PLACE => {
                let obstacle = held?;
                let s = &self.spec.surface;
                // keep room for the fingers around the obstacles still to be moved: a
                // place next to one of them could leave it with no grasp
                let unwiped_bits = unwiped_mask(state);
                let keep_clear: Vec<(f64, f64, f64)> = state
                    .obstacles
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| blocking.get(*i).is_some_and(|m| m & unwiped_bits != 0))
                    .filter_map(|(i, o)| match o {
                        ObstacleState::Resting { pose } => Some((
                            pose.translation.x,
                            pose.translation.y,
                            footprint_radius(&self.spec.obstacles[i].size),
                        )),
                        ObstacleState::Held { .. } => None,
                    })
                    .collect();
                let r = footprint_radius(&self.spec.obstacles[obstacle].size);
                let mut p = s.center;
                for _ in 0..PLACE_TRIES {
                    let u = (2.0 * uniform01(rng) - 1.0) * s.half_size[0];
                    let v = (2.0 * uniform01(rng) - 1.0) * s.half_size[1];
                    p = s.point(u, v);
                    let roomy = keep_clear
                        .iter()
                        .all(|(x, y, rb)| (p.x - x).hypot(p.y - y) >= r + rb + FINGER_ROOM);
                    if roomy {
                        break;
                    }
                }
                Transition::Place {
                    obstacle,
                    x: p.x,
                    y: p.y,
                    yaw: (2.0 * uniform01(rng) - 1.0) * std::f64::consts::PI,
                }
            }
            WIPE => Transition::Wipe {
                strip: unwiped[(rng.next_u64() % unwiped.len() as u64) as usize],
                flip: rng.next_u64() % 2 == 1,
            },
            HOME_WIPER => Transition::Home { arm: ArmId::Wiper },
            _ => Transition::Home {
                arm: ArmId::Gripper,
            },
        })
    }

    /// World pose of an obstacle placed by `Place { x, y, yaw }`: the face that pointed
    /// down when perceived keeps pointing down, its centre on the surface.
    pub fn place_pose(&self, obstacle: usize, x: f64, y: f64, yaw: f64) -> Pose {
        let o = &self.spec.obstacles[obstacle];
        let r0 = o.initial.rotation;
        let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * r0;
        // half extent along the axis that points down
        let down = r0.inverse() * Vector3::z();
        let half =
            0.5 * (o.size.x * down.x.abs() + o.size.y * down.y.abs() + o.size.z * down.z.abs());
        Pose::from_parts(
            Translation3::new(x, y, self.spec.surface.height() + half),
            r,
        )
    }

    /// `pose` moved back along its own z axis by the approach distance.
    pub(super) fn backed_off(&self, pose: &Pose) -> Pose {
        pose * Translation3::new(0.0, 0.0, -self.spec.approach)
    }

    pub(super) fn hover(&self, pose: &Pose) -> Pose {
        Pose::from_parts(
            Translation3::new(0.0, 0.0, self.spec.hover) * pose.translation,
            pose.rotation,
        )
    }

    /// Tool targets of a transition (world frame), the first being the motion's goal.
    pub(super) fn targets(&self, state: &TaskState, t: &Transition) -> Vec<Pose> {
        match t {
            Transition::Grasp { obstacle, params } => {
                let o = &self.spec.obstacles[*obstacle];
                let ObstacleState::Resting { pose } = &state.obstacles[*obstacle] else {
                    return vec![];
                };
                vec![pose * grasp_pose(&o.size, params, &self.spec.grasp)]
            }
            Transition::Place {
                obstacle,
                x,
                y,
                yaw,
            } => {
                let ObstacleState::Held { grasp, .. } = &state.obstacles[*obstacle] else {
                    return vec![];
                };
                vec![self.place_pose(*obstacle, *x, *y, *yaw) * grasp]
            }
            Transition::Wipe { strip, flip } => {
                let s = &self.spec.strips[*strip];
                vec![s.tool_pose(&s.start, *flip), s.tool_pose(&s.end, *flip)]
            }
            Transition::Home { .. } => vec![],
            Transition::Push { .. } => self
                .push_poses(state, t)
                .map_or_else(Vec::new, |p| vec![p.pre, p.end_tool]),
        }
    }
}
