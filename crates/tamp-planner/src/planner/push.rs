//! The push: the open gripper nudges a resting obstacle along the surface.

use super::*;

impl TaskPlanner<'_> {
    /// The poses of a push at `state` (see [`PushPoses`]); `None` when `t` is no push
    /// or its obstacle is not resting.
    pub(super) fn push_poses(&self, state: &TaskState, t: &Transition) -> Option<PushPoses> {
        let Transition::Push {
            obstacle,
            direction,
            distance,
            hand_yaw,
        } = t
        else {
            return None;
        };
        let ObstacleState::Resting { pose } = state.obstacles.get(*obstacle)? else {
            return None;
        };
        let o = &self.spec.obstacles[*obstacle];
        let d = Vector3::new(direction.cos(), direction.sin(), 0.0);
        // where the line through the centre along -d leaves the box
        let local = pose.rotation.inverse() * d;
        let h = o.size / 2.0;
        let exit = (0..3)
            .filter(|k| local[*k].abs() > 1e-9)
            .map(|k| h[k] / local[k].abs())
            .fold(f64::INFINITY, f64::min);
        if !exit.is_finite() || !distance.is_finite() || *distance <= 0.0 {
            return None;
        }
        let c = pose.translation.vector;
        let finger = c - d * (exit + self.config.push_finger_radius);
        let a = direction + hand_yaw;
        let y = Vector3::new(a.cos(), a.sin(), 0.0);
        let z = -Vector3::z();
        let x = y.cross(&z);
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[x, y, z]),
        ));
        let tcp = finger - y * self.config.push_finger_offset;
        let contact = Pose::from_parts(
            Translation3::new(
                tcp.x,
                tcp.y,
                self.spec.surface.height() + self.config.push_height,
            ),
            rot,
        );
        Some(PushPoses {
            pre: Translation3::from(-d * PUSH_BACK) * contact,
            contact,
            end_tool: Translation3::from(d * *distance) * contact,
            end: Pose::from_parts(Translation3::from(c + d * *distance), pose.rotation),
            dir: d,
        })
    }

    /// With probability [`PUSH_SHARE`], a push at `state`, when the gripper holds
    /// nothing and an obstacle resting on a strip still to wipe looks boxed in
    /// (`boxed`, see [`Progress::boxed_in`]); otherwise `None`, drawing nothing from
    /// `rng` when no obstacle looks boxed in.
    ///
    /// The obstacle is one of those, or a resting neighbour within
    /// [`PUSH_NEIGHBOURHOOD`] of one; the direction is, a third of the time each, away
    /// from its nearest neighbour, away from the centre of its neighbours (both spread
    /// by +/- [`PUSH_SPREAD`]), or any; the distance is uniform in
    /// [`TaskPlannerConfig::push_distance`], the hand's yaw uniform in +/- pi/2.
    pub(super) fn sample_push(
        &self,
        state: &TaskState,
        blocking: &[u64],
        boxed: &[bool],
        rng: &mut dyn Rng,
    ) -> Option<Transition> {
        if state.held().is_some() {
            return None;
        }
        let unwiped = unwiped_mask(state);
        let centre = |i: usize| match &state.obstacles[i] {
            ObstacleState::Resting { pose } => Some(pose.translation.vector),
            ObstacleState::Held { .. } => None,
        };
        let stuck: Vec<usize> = (0..state.obstacles.len())
            .filter(|i| boxed.get(*i).copied().unwrap_or(false))
            .filter(|i| centre(*i).is_some())
            .filter(|i| blocking.get(*i).is_some_and(|m| m & unwiped != 0))
            .collect();
        if stuck.is_empty() || uniform01(rng) >= PUSH_SHARE {
            return None;
        }
        let near = |a: Vector3<f64>, b: Vector3<f64>| (a - b).xy().norm() < PUSH_NEIGHBOURHOOD;
        let pool: Vec<usize> = (0..state.obstacles.len())
            .filter(|j| {
                centre(*j).is_some_and(|cj| {
                    stuck.contains(j)
                        || stuck
                            .iter()
                            .any(|i| centre(*i).is_some_and(|ci| near(ci, cj)))
                })
            })
            .collect();
        let obstacle = pool[(rng.next_u64() % pool.len() as u64) as usize];
        let c = centre(obstacle)?;
        let others: Vec<Vector3<f64>> = (0..state.obstacles.len())
            .filter(|j| *j != obstacle)
            .filter_map(centre)
            .collect();
        let away = |from: Vector3<f64>| {
            let v = c - from;
            v.y.atan2(v.x)
        };
        let spread = (2.0 * uniform01(rng) - 1.0) * PUSH_SPREAD;
        let nearest = others
            .iter()
            .min_by(|a, b| (c - **a).norm().total_cmp(&(c - **b).norm()));
        let neighbours: Vec<&Vector3<f64>> = others.iter().filter(|p| near(**p, c)).collect();
        let direction = match (rng.next_u64() % 3, nearest) {
            (0, Some(p)) => away(*p) + spread,
            (1, _) if !neighbours.is_empty() => {
                let m = neighbours.iter().fold(Vector3::zeros(), |s, p| s + **p)
                    / neighbours.len() as f64;
                away(m) + spread
            }
            _ => (2.0 * uniform01(rng) - 1.0) * std::f64::consts::PI,
        };
        let [lo, hi] = self.config.push_distance;
        Some(Transition::Push {
            obstacle,
            direction,
            distance: lo + uniform01(rng) * (hi - lo),
            hand_yaw: (2.0 * uniform01(rng) - 1.0) * std::f64::consts::FRAC_PI_2,
        })
    }

    /// `state` with obstacle `obstacle` carried by the gripper at configuration `q` as
    /// it is pushed: attached where it rests relative to the tool (the validators'
    /// view of the push's straight horizontal motion).
    pub(super) fn push_carry_state(
        &self,
        state: &TaskState,
        obstacle: usize,
        q: &[f64],
    ) -> Option<TaskState> {
        let ObstacleState::Resting { pose } = state.obstacles.get(obstacle)? else {
            return None;
        };
        let tool = self.tool_pose(ArmId::Gripper, q)?;
        let mut carry = state.clone();
        carry.arms[ArmId::Gripper.index()] = q.to_vec();
        carry.obstacles[obstacle] = ObstacleState::Held {
            grasp: pose.inverse() * tool,
            params: PUSH_CONTACT,
        };
        Some(carry)
    }

    /// Where a pushed obstacle rests given where the hand carried it to (`carried`):
    /// that position in the plane, its resting height and orientation unchanged.
    pub(super) fn pushed_pose(
        &self,
        state: &TaskState,
        obstacle: usize,
        carried: &Pose,
    ) -> Option<Pose> {
        let ObstacleState::Resting { pose } = state.obstacles.get(obstacle)? else {
            return None;
        };
        let t = carried.translation.vector;
        Some(Pose::from_parts(
            Translation3::new(t.x, t.y, pose.translation.z),
            pose.rotation,
        ))
    }
}

/// The poses of one push (world frame).
pub(super) struct PushPoses {
    /// The tool behind the obstacle, [`PUSH_BACK`] before the contact.
    pub(super) pre: Pose,
    /// The tool with the pushing finger touching the face (nominal).
    pub(super) contact: Pose,
    /// The tool at the end of the push.
    pub(super) end_tool: Pose,
    /// The obstacle at the end of the push.
    pub(super) end: Pose,
    /// The push direction (unit, in the plane).
    pub(super) dir: Vector3<f64>,
}
