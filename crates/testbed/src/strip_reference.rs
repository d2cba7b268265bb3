//! The joint reference of `cargo xtask wipe-strip`: the Indy7's pad moved over one
//! strip by inverse kinematics (warm-started at every control tick) and sampled at the
//! control rate: Cartesian pieces (descent, wipe, release, lift) and joint moves, each
//! tick tagged with its phase and, where Cartesian, the pad's desired position.

use crate::exec::DT;
use anyhow::{Result, bail};
use kin_urdf::{IkSolver, RobotModel};
use motion_rrt::timing::min_jerk;
use nalgebra::{Point3, Translation3, UnitQuaternion};
use rand::SeedableRng;
use tamp_core::{InverseKinematics, Pose};

/// What the reference is doing at a tick.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum WipePhase {
    /// A joint move to above the strip.
    Move,
    /// The Cartesian descent onto the surface.
    Descend,
    /// Pressing in place while the force ramps.
    Dwell,
    /// Along the strip.
    Wipe,
    /// The force withdrawn while the pad rises to the bare surface.
    Release,
    /// Up off the surface.
    Lift,
    /// Back home.
    Home,
}

impl WipePhase {
    /// Its name in the figures.
    pub fn name(self) -> &'static str {
        match self {
            WipePhase::Move => "move",
            WipePhase::Descend => "descend",
            WipePhase::Dwell => "dwell",
            WipePhase::Wipe => "wipe",
            WipePhase::Release => "release",
            WipePhase::Lift => "lift",
            WipePhase::Home => "home",
        }
    }
    /// Whether the force task is on.
    pub fn presses(self) -> bool {
        matches!(
            self,
            WipePhase::Descend | WipePhase::Dwell | WipePhase::Wipe
        )
    }
}

/// The reference, sampled at the control rate ([`DT`]).
#[derive(Debug, Clone, Default)]
pub struct SampledReference {
    /// Positions.
    pub q: Vec<Vec<f64>>,
    /// Velocities (central differences).
    pub qd: Vec<Vec<f64>>,
    /// Accelerations (central differences).
    pub qdd: Vec<Vec<f64>>,
    /// The phase of each tick.
    pub phase: Vec<WipePhase>,
    /// Desired pad position (robot frame) where the phase is Cartesian.
    pub pad: Vec<Option<Point3<f64>>>,
}

/// Builds a [`SampledReference`] piece by piece, the pad held at one orientation.
pub struct ReferenceBuilder<'a> {
    ik: &'a IkSolver<RobotModel>,
    rotation: UnitQuaternion<f64>,
    rng: rand_pcg::Pcg64,
    plan: SampledReference,
    last: Vec<f64>,
}

impl<'a> ReferenceBuilder<'a> {
    /// A reference starting at `start`, IK by `ik` at the pad orientation `rotation`,
    /// seeded restarts from `seed`.
    pub fn new(
        ik: &'a IkSolver<RobotModel>,
        rotation: UnitQuaternion<f64>,
        seed: u64,
        start: Vec<f64>,
    ) -> Self {
        Self {
            ik,
            rotation,
            rng: rand_pcg::Pcg64::seed_from_u64(seed),
            plan: SampledReference::default(),
            last: start,
        }
    }

    /// Ticks so far.
    pub fn len(&self) -> usize {
        self.plan.q.len()
    }

    /// Whether no tick is there yet.
    pub fn is_empty(&self) -> bool {
        self.plan.q.is_empty()
    }

    /// IK of the pad at `p`, warm-started where the reference is; fails where the
    /// solution would jump off the branch.
    pub fn solve(&mut self, p: &Point3<f64>) -> Result<Vec<f64>> {
        let target = Pose::from_parts(Translation3::from(p.coords), self.rotation);
        let sol = self
            .ik
            .solve(&target, Some(&self.last), &mut self.rng)
            .map_err(|e| anyhow::anyhow!("IK failed at pad position {p}: {e}"))?;
        // a warm-started solution must stay on the same branch
        let jump = sol
            .q
            .iter()
            .zip(&self.last)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if jump > 0.2 && !self.plan.q.is_empty() {
            bail!(
                "IK jumped by {jump:.3} rad at pad position {p}: the path leaves the reachable branch"
            );
        }
        Ok(sol.q)
    }
    /// One tick at `q`.
    pub fn push(&mut self, q: Vec<f64>, phase: WipePhase, pad: Option<Point3<f64>>) {
        self.last.clone_from(&q);
        self.plan.q.push(q);
        self.plan.phase.push(phase);
        self.plan.pad.push(pad);
    }
    /// A minimum-jerk joint move to `goal`, at most 0.6 rad/s, at least 1 s.
    pub fn joint_move(&mut self, goal: &[f64], phase: WipePhase) {
        let start = self.last.clone();
        let dmax = start
            .iter()
            .zip(goal)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // min-jerk peaks at 1.875 x the mean speed: keep it under 0.6 rad/s
        let t = (1.875 * dmax / 0.6).max(1.0);
        let n = (t / DT).ceil() as usize;
        for k in 1..=n {
            let s = min_jerk(k as f64 / n as f64);
            let q = start
                .iter()
                .zip(goal)
                .map(|(a, b)| a + (b - a) * s)
                .collect();
            self.push(q, phase, None);
        }
    }
    /// `n` ticks of the pad from `from` to `to`, at `profile(k)` of the way at tick `k`.
    pub fn cartesian(
        &mut self,
        from: Point3<f64>,
        to: Point3<f64>,
        n: usize,
        profile: impl Fn(usize) -> f64,
        phase: WipePhase,
    ) -> Result<()> {
        for k in 1..=n {
            let s = profile(k);
            let p = from + (to - from) * s;
            let q = self.solve(&p)?;
            self.push(q, phase, Some(p));
        }
        Ok(())
    }
    /// Held still for `t` seconds.
    pub fn dwell(&mut self, t: f64, phase: WipePhase, pad: Option<Point3<f64>>) {
        let q = self.last.clone();
        for _ in 0..(t / DT).round() as usize {
            self.push(q.clone(), phase, pad);
        }
    }
    /// The reference, velocities and accelerations by central differences (one-sided
    /// at the ends).
    pub fn finish(mut self) -> SampledReference {
        let p = &mut self.plan;
        let n = p.q.len();
        let dof = p.q[0].len();
        let diff = |x: &[Vec<f64>], k: usize| -> Vec<f64> {
            let (a, b, h) = if k == 0 {
                (0, 1.min(n - 1), DT)
            } else if k + 1 >= n {
                (k - 1, k, DT)
            } else {
                (k - 1, k + 1, 2.0 * DT)
            };
            (0..dof).map(|i| (x[b][i] - x[a][i]) / h).collect()
        };
        p.qd = (0..n).map(|k| diff(&p.q, k)).collect();
        p.qdd = (0..n).map(|k| diff(&p.qd, k)).collect();
        self.plan
    }
}
