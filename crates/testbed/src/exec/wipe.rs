//! The wipe skill of the executor: a guarded touch-down from the planned hover pose, the
//! force ramp, the wipe along the planned tool path at the touched height, the release
//! and the lift.

use super::*;

impl Executor<'_> {
    /// IK of the wiper's pad at `target` (robot frame), warm-started at `seed`.
    fn wiper_ik(&mut self, target: &Pose, seed: &[f64]) -> Result<Vec<f64>> {
        let sol = self
            .wiper_ik
            .solve(target, Some(seed), &mut self.rng)
            .map_err(|e| anyhow!("wiper IK failed at {:?}: {e}", target.translation.vector))?;
        let jump = max_abs_diff(&sol.q, seed);
        if jump > IK_JUMP {
            bail!(
                "wiper IK jumped {jump:.3} rad at {:?}",
                target.translation.vector
            );
        }
        Ok(sol.q)
    }

    /// One strip: guarded descent, ramp, wipe, release, lift.
    pub(super) fn wipe(
        &mut self,
        strip: usize,
        approach: &Motion,
        wipe: &Motion,
        retreat: &Motion,
    ) -> Result<()> {
        let arm = ArmId::Wiper;
        for s in [approach, wipe, retreat] {
            if s.arm != arm {
                bail!(
                    "strip {strip}: a {:?} segment of the {}",
                    s.segment,
                    s.arm.name()
                );
            }
            check_dof(s, self.arms[arm.index()].hold.len())?;
        }
        let force = match wipe.force_n {
            Some(f) if f > 0.0 => f,
            f => bail!("strip {strip}: the wipe asks for a force of {f:?} N"),
        };
        let w = &self.arms[arm.index()];
        let model = Arc::clone(&w.model);
        let tool = self.bed.arm(arm).tool_link;
        let inv = w.base.inverse();
        let dof = model.dof();
        let normal = inv.rotation * Vector3::z();
        let task = ForceTask { normal, force };
        let delta = force / self.pad_stiffness;
        let planned_z = (inv * Point3::new(0.0, 0.0, self.bed.scene.surface_height())).z;
        let (q_hover, q_contact) = (
            approach.knots.first().context("empty approach")?.q.clone(),
            approach.knots.last().context("empty approach")?.q.clone(),
        );
        let hover = model.link_pose(&q_hover, tool)?;
        let contact = model.link_pose(&q_contact, tool)?;
        self.begin_segment(arm, &format!("{:?}", approach.segment), None)?;
        // tare the F/T sensor in free air at the hover pose
        let zeros = vec![0.0; dof];
        let mut sum = Vector3::zeros();
        let n_tare = (TARE_TIME / DT).round() as usize;
        for _ in 0..n_tare {
            sum += self
                .tick(arm, &q_hover, &zeros, &zeros, None)?
                .measured_force;
        }
        self.arms[arm.index()]
            .bed
            .sensor
            .tare(&(sum / n_tare as f64));
        let mut log = StripLog {
            strip,
            t: Vec::new(),
            force: Vec::new(),
            force_ref: Vec::new(),
            t_touchdown: f64::NAN,
            t_ramp_end: f64::NAN,
            t_liftoff: f64::NAN,
            touchdown_offset_m: f64::NAN,
            force_min_contact_n: f64::INFINITY,
            force_min_n: f64::INFINITY,
            force_max_n: f64::NEG_INFINITY,
            force_rms_error_n: 0.0,
            samples: 0,
            tracking_rms_mm: 0.0,
        };
        // a tick of the wiper at joint reference q (velocity by backward difference)
        let mut prev = q_hover.clone();
        let mut prev_qd = vec![0.0; dof];
        let mut step = |me: &mut Self,
                        q: &[f64],
                        force: Option<ForceTask>,
                        log: &mut StripLog|
         -> Result<wipe_sim::TickRecord> {
            let qd: Vec<f64> = q.iter().zip(&prev).map(|(a, b)| (a - b) / DT).collect();
            let qdd: Vec<f64> = qd.iter().zip(&prev_qd).map(|(a, b)| (a - b) / DT).collect();
            let rec = me.tick(arm, q, &qd, &qdd, force)?;
            prev.copy_from_slice(q);
            prev_qd.copy_from_slice(&qd);
            log.t.push(me.t);
            log.force.push(rec.normal_force);
            log.force_ref.push(me.force_ref);
            Ok(rec)
        };
        let at_height = |p: &Pose, z: f64| -> Pose {
            let mut p = *p;
            p.translation.vector += normal * (z - p.translation.vector.dot(&normal));
            p
        };
        // ---- guarded descent from hover to the compressed height, then slowly deeper
        let d_desc = hover.translation.vector.dot(&normal) - (planned_z - delta);
        let t_desc = crate::job::contact_move_time(d_desc);
        let n_desc = (t_desc / DT).ceil() as usize;
        let n_guard = ((GUARD_DEPTH - delta) / GUARD_SPEED / DT).ceil() as usize;
        let mut q_ref = q_hover.clone();
        let mut touched: Option<f64> = None;
        for k in 1..=(n_desc + n_guard) {
            let z = if k <= n_desc {
                let s = min_jerk(k as f64 / n_desc as f64);
                hover.translation.vector.dot(&normal) * (1.0 - s) + (planned_z - delta) * s
            } else {
                planned_z - delta - GUARD_SPEED * DT * (k - n_desc) as f64
            };
            let s = (k as f64 / n_desc as f64).min(1.0);
            let mut target = at_height(&contact, z);
            target.rotation = hover.rotation.slerp(&contact.rotation, min_jerk(s));
            q_ref = self.wiper_ik(&target, &q_ref)?;
            let rec = step(self, &q_ref, Some(task), &mut log)?;
            if self.arms[0].ctrl.info().mode == Mode::Contact {
                touched = Some(rec.pad_pose.translation.vector.dot(&normal));
                break;
            }
        }
        let Some(z_touch) = touched else {
            bail!(
                "strip {strip}: no contact within {:.0} mm below the planned surface",
                1e3 * GUARD_DEPTH
            );
        };
        log.t_touchdown = self.t;
        log.touchdown_offset_m = z_touch - planned_z;
        let z_press = z_touch - delta;
        // ---- settle onto the pressed height while the force ramps up
        let from = model.link_pose(&q_ref, tool)?;
        let n_settle = (SETTLE_TIME / DT) as usize;
        for k in 1..=n_settle {
            let s = min_jerk(k as f64 / n_settle as f64);
            let z = from.translation.vector.dot(&normal) * (1.0 - s) + z_press * s;
            let target = at_height(&contact, z);
            q_ref = self.wiper_ik(&target, &q_ref)?;
            step(self, &q_ref, Some(task), &mut log)?;
        }
        for _ in 0..5000 {
            if self.arms[0].ctrl.info().force_ref >= force - 1e-9 {
                break;
            }
            step(self, &q_ref, Some(task), &mut log)?;
        }
        let q_ref_dwell = q_ref.clone();
        for _ in 0..(RAMP_DWELL / DT) as usize {
            step(self, &q_ref_dwell, Some(task), &mut log)?;
        }
        log.t_ramp_end = self.t;
        // ---- the wipe: the planned path's tool poses at the pressed height
        self.begin_segment(arm, &format!("{:?}", wipe.segment), None)?;
        let path = wipe.path();
        let s_at = crate::job::tool_arc_lengths(self.bed, arm, &path)?;
        let len = s_at.last().copied().unwrap_or(0.0);
        let (ta, speed) = (WIPE_BLEND, self.settings.wipe_speed_m_s);
        let n_wipe = ((len / speed + ta) / DT).ceil() as usize;
        let mut qi = vec![0.0; dof];
        let (mut se_f, mut se_xy) = (0.0, 0.0);
        for k in 1..=n_wipe {
            let s = cruise(k as f64 * DT, len, speed, ta);
            let i = s_at
                .partition_point(|x| *x <= s)
                .clamp(1, s_at.len().max(2) - 1);
            let (a, b) = (&path[i - 1], &path[i.min(path.len() - 1)]);
            let h = s_at[i] - s_at[i - 1];
            let u = if h > 1e-12 {
                ((s - s_at[i - 1]) / h).clamp(0.0, 1.0)
            } else {
                1.0
            };
            for j in 0..dof {
                qi[j] = a[j] + u * (b[j] - a[j]);
            }
            let target = at_height(&model.link_pose(&qi, tool)?, z_press);
            q_ref = self.wiper_ik(&target, &q_ref)?;
            let rec = step(self, &q_ref, Some(task), &mut log)?;
            let f = rec.normal_force;
            log.force_min_n = log.force_min_n.min(f);
            log.force_max_n = log.force_max_n.max(f);
            se_f += (f - force).powi(2);
            let e = rec.pad_pose.translation.vector - target.translation.vector;
            se_xy += (e - normal * e.dot(&normal)).norm_squared();
            log.samples += 1;
        }
        log.t_liftoff = self.t;
        if log.samples > 0 {
            log.force_rms_error_n = (se_f / log.samples as f64).sqrt();
            log.tracking_rms_mm = 1e3 * (se_xy / log.samples as f64).sqrt();
        }
        log.force_min_contact_n = log
            .t
            .iter()
            .zip(&log.force)
            .filter(|(t, _)| **t >= log.t_touchdown && **t <= log.t_liftoff)
            .map(|(_, f)| *f)
            .fold(f64::INFINITY, f64::min);
        // ---- release: force withdrawn while the pad rises to the bare surface
        self.begin_segment(arm, &format!("{:?}", retreat.segment), None)?;
        let end = model.link_pose(&q_ref, tool)?;
        let n_rel = (RELEASE_TIME / DT) as usize;
        for k in 1..=n_rel {
            let s = min_jerk(k as f64 / (RELEASE_RISE / DT));
            let target = at_height(&end, z_press + (delta + RELEASE_CLEARANCE) * s);
            q_ref = self.wiper_ik(&target, &q_ref)?;
            step(self, &q_ref, None, &mut log)?;
        }
        // ---- lift to the planned hover pose at the strip's end
        let q_lift = retreat.knots.last().context("empty retreat")?.q.clone();
        let lift = model.link_pose(&q_lift, tool)?;
        let from = model.link_pose(&q_ref, tool)?;
        let d = (lift.translation.vector - from.translation.vector).norm();
        let n_lift = (crate::job::contact_move_time(d) / DT).ceil() as usize;
        for k in 1..=n_lift {
            let s = min_jerk(k as f64 / n_lift as f64);
            let target = Pose::from_parts(
                Translation3::from(from.translation.vector.lerp(&lift.translation.vector, s)),
                from.rotation.slerp(&lift.rotation, s),
            );
            q_ref = self.wiper_ik(&target, &q_ref)?;
            step(self, &q_ref, None, &mut log)?;
        }
        // close the last IK residual onto the plan's configuration
        let n_close = (CLOSE_TIME / DT) as usize;
        let q_end = q_ref.clone();
        for k in 1..=n_close {
            let s = min_jerk(k as f64 / n_close as f64);
            let q: Vec<f64> = q_end
                .iter()
                .zip(&q_lift)
                .map(|(a, b)| a + (b - a) * s)
                .collect();
            step(self, &q, None, &mut log)?;
        }
        self.arms[0].hold = q_lift;
        self.out.strips.push(log);
        Ok(())
    }
}
