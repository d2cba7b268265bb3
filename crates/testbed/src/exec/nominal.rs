//! How long the executor takes for a plan where everything goes as planned: the
//! motions' durations, the dwells, the settling after each motion, and the wipe skill's
//! phases (tare, guarded descent, settle, force ramp, wipe, release, lift), from the
//! same constants the executor runs with.

use super::*;

/// Ticks a free motion runs past its duration, at rest, before the next (s).
pub(super) const SETTLE_AFTER_MOTION: f64 = 100.0 * DT;

/// The simulated time `job` takes on `bed` when the surface is where the plan has it
/// and every motion goes as planned (s); contact comes where the surface is, so faults
/// change it a little.
pub fn nominal_duration(bed: &Testbed, job: &JobPlan) -> Result<f64> {
    let free = |m: &Motion| {
        if m.knots.len() < 2 || m.length() < 1e-9 {
            0.0
        } else {
            m.duration() + SETTLE_AFTER_MOTION
        }
    };
    let mut t = 0.0;
    for step in &job.steps {
        let segs = &step.motions;
        match &step.transition {
            Transition::Grasp { .. } => {
                t += segs.iter().map(free).sum::<f64>() + GRASP_DWELL;
            }
            Transition::Place { .. } => {
                t += segs.iter().map(free).sum::<f64>() + PLACE_DWELL;
            }
            Transition::Push { .. } => {
                t += segs.iter().map(free).sum::<f64>() + 2.0 * PLACE_DWELL;
            }
            Transition::Home { .. } => t += segs.iter().map(free).sum::<f64>(),
            Transition::Wipe { .. } => {
                let force = segs
                    .iter()
                    .find_map(|m| m.force_n)
                    .unwrap_or(job.settings.force_n);
                for m in segs {
                    t += match m.segment {
                        SegmentKind::Approach { .. } => wipe_approach(bed, force, m)?,
                        SegmentKind::Wipe { .. } => wipe_pass(bed, job, m)?,
                        SegmentKind::Retreat { .. } => wipe_retreat(bed, m)?,
                        _ => free(m),
                    };
                }
            }
        }
    }
    Ok(t + FINAL_DWELL)
}

/// The tool's height along the surface normal at `q` (the wiper's base frame).
fn tool_height(bed: &Testbed, q: &[f64]) -> Result<f64> {
    let w = bed.arm(ArmId::Wiper);
    let normal = w.base.inverse().rotation * Vector3::z();
    Ok(w.model
        .link_pose(q, w.tool_link)?
        .translation
        .vector
        .dot(&normal))
}

/// Tare, the guarded descent to the touch, settling and the force ramp, the dwell.
fn wipe_approach(bed: &Testbed, force: f64, m: &Motion) -> Result<f64> {
    let w = bed.arm(ArmId::Wiper);
    let stiffness = bed.wiper_tool().stiffness;
    let delta = force / stiffness;
    let inv = w.base.inverse();
    let normal = inv.rotation * Vector3::z();
    let planned = (inv * Point3::new(0.0, 0.0, bed.scene.surface_height()))
        .coords
        .dot(&normal);
    let hover = tool_height(bed, &m.knots.first().context("empty approach")?.q)?;
    let d = hover - (planned - delta);
    let t_desc = crate::job::contact_move_time(d);
    // contact is sensed once the sponge is pressed by the contact threshold
    let gains = ForceGains::triple_pole(FORCE_BANDWIDTH, stiffness);
    let touch = planned - gains.contact_threshold / stiffness;
    let s = if d.abs() > 1e-12 {
        ((hover - touch) / d).clamp(0.0, 1.0)
    } else {
        1.0
    };
    // the minimum-jerk progress reaches `s` at this fraction of the descent
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if min_jerk(mid) < s {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let ramp = std::f64::consts::FRAC_PI_2 * force / gains.ramp_rate;
    // the ramp starts at the touch and runs on while the pad settles
    Ok(TARE_TIME + hi * t_desc + SETTLE_TIME.max(ramp) + RAMP_DWELL)
}

/// The wipe along the strip at the wipe speed.
fn wipe_pass(bed: &Testbed, job: &JobPlan, m: &Motion) -> Result<f64> {
    let s = crate::job::tool_arc_lengths(bed, ArmId::Wiper, &m.path())?;
    let len = s.last().copied().unwrap_or(0.0);
    Ok(len / job.settings.wipe_speed_m_s + WIPE_BLEND)
}

/// Release, lift to the planned end of the retreat, closing onto it.
fn wipe_retreat(bed: &Testbed, m: &Motion) -> Result<f64> {
    let w = bed.arm(ArmId::Wiper);
    let (a, b) = (
        &m.knots.first().context("empty retreat")?.q,
        &m.knots.last().context("empty retreat")?.q,
    );
    let pa = w.model.link_pose(a, w.tool_link)?.translation.vector;
    let pb = w.model.link_pose(b, w.tool_link)?.translation.vector;
    Ok(RELEASE_TIME + crate::job::contact_move_time((pb - pa).norm()) + CLOSE_TIME)
}
