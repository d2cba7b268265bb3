//! The feasibility rules, run in order at a sampled transition's targets.

use super::*;

impl TaskPlanner<'_> {
    pub(super) fn rules_pass(
        &self,
        state: &TaskState,
        t: &Transition,
        stats: &mut TaskStats,
        progress: &mut Progress,
    ) -> bool {
        let rules = self.config.rules;
        let targets = self.targets(state, t);
        if !matches!(t, Transition::Home { .. }) && targets.is_empty() {
            return false;
        }
        // 1. swept box
        if rules.swept_box {
            let t0 = Instant::now();
            let ok = match t {
                Transition::Wipe { strip, .. } => {
                    self.geometry
                        .strip_clear(state, *strip, self.spec.swept_height)
                }
                Transition::Place {
                    obstacle,
                    x,
                    y,
                    yaw,
                } => {
                    let pose = self.place_pose(*obstacle, *x, *y, *yaw);
                    (0..state.wiped.len())
                        .filter(|k| !state.wiped[*k])
                        .all(|k| {
                            self.geometry.obstacle_clear_of_strip(
                                *obstacle,
                                &pose,
                                k,
                                self.spec.swept_height,
                            )
                        })
                }
                _ => true,
            };
            record(
                &mut stats.swept_box,
                t0,
                ok,
                matches!(t, Transition::Wipe { .. } | Transition::Place { .. }),
            );
            if !ok {
                return false;
            }
        }
        // 2. object / tool at the target
        if rules.object_tool {
            let t0 = Instant::now();
            let ok = match t {
                Transition::Grasp { obstacle, .. } => {
                    self.geometry.grasp_clear(state, *obstacle, &targets[0])
                }
                Transition::Place {
                    obstacle,
                    x,
                    y,
                    yaw,
                } => {
                    let pose = self.place_pose(*obstacle, *x, *y, *yaw);
                    self.geometry.place_clear(state, *obstacle, &pose)
                }
                Transition::Wipe { .. } => self.geometry.wiper_clear(state, &targets[0]),
                Transition::Home { .. } => true,
                // the obstacle's end pose free and on the surface (the place rule), the
                // hand clear of the rest behind it and at the end of the push
                Transition::Push { obstacle, .. } => self.push_poses(state, t).is_some_and(|p| {
                    self.geometry.place_clear(state, *obstacle, &p.end)
                        && self.geometry.grasp_clear(state, *obstacle, &p.pre)
                        && self.geometry.grasp_clear(state, *obstacle, &p.end_tool)
                }),
            };
            record(
                &mut stats.object_tool,
                t0,
                ok,
                !matches!(t, Transition::Home { .. }),
            );
            if let Transition::Grasp { obstacle, .. } = t {
                progress.grasp_checked[*obstacle] += 1;
                progress.grasp_clear[*obstacle] += u64::from(ok);
            }
            if !ok {
                return false;
            }
        }
        if let Transition::Place { obstacle, .. } = t {
            progress.place_passed[*obstacle] += 1;
        }
        // 3. robot scope: every target reachable
        let arm = t.arm();
        if let (true, Some(pred)) = (rules.robot_scope, self.arms[arm.index()].predictor)
            && !targets.is_empty()
        {
            let t0 = Instant::now();
            let base_inv = self.spec.arms[arm.index()].base.inverse();
            // a grasp is reached through its pre-grasp pose: both must be reachable
            let pre = match t {
                Transition::Grasp { .. } => Some(self.backed_off(&targets[0])),
                _ => None,
            };
            let ok = targets
                .iter()
                .chain(pre.iter())
                .all(|p| pred.predict(&(base_inv * p)).feasible);
            record(&mut stats.robot_scope, t0, ok, true);
            if !ok {
                // a wipe's targets never change: retry it now and then without the
                // prediction, so that a wrong "unreachable" cannot lose the plan
                let retry = self.config.prediction_retry;
                if let Transition::Wipe { strip, .. } = t
                    && retry > 0
                {
                    let n = &mut progress.strip_predicted_out[*strip];
                    *n += 1;
                    if *n > retry {
                        *n = 0;
                        stats.prediction_retries += 1;
                        return true;
                    }
                }
                return false;
            }
        }
        true
    }
}
