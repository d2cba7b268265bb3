//! Executes a [`TaskPlan`] in simulation: both arms as wipe-sim plants under their own
//! NRIC controllers at 1 kHz, the obstacles riding with the gripper's hand while held,
//! the wiper's pad on a compliant surface scoring a powder map, and every tick of the
//! moving arm checked against the collision world as it truly is.
//!
//! The plan is followed as planned; what the planner could not know is absorbed here:
//! - free segments (transit, transfer, reach, release) are the planned polylines, timed
//!   rest to rest under the joint limits scaled by [`ExecConfig::speed_scale`];
//! - a strip is a guarded move: the pad descends from the planned hover pose with the
//!   force task requested, and wherever it touches down (the surface may not be where
//!   the planner believes) that height is taken as the surface; the wipe then follows
//!   the planned joint path's tool poses at that height minus the sponge's compression
//!   `F_ref / K_env` (docs/control.md: the joint task and the force task must agree),
//!   by inverse kinematics warm-started at every tick; the force task is withdrawn at
//!   the strip's end, the pad rises to the bare surface while the force ramps out, then
//!   lifts to the planned hover pose;
//! - a grasp attaches the obstacle where it truly is relative to the hand (perception
//!   error included), a place releases it onto the true surface below the hand.

use crate::bed::{OBSTACLE_SHRINK, PAD_ALLOWANCE, Testbed};
use crate::job::{Interpolation, JobPlan, JobSettings, Motion, scaled_limits, time_path};
use anyhow::{Context, Result, anyhow, bail};
use geom_gjk::{ArmChecker, CheckerOptions, CollisionPair, EnvSource, PartSource};
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::timing::{cruise, min_jerk, sample_knots};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use nric_control::{ForceGains, IccGains, JointGains, Mode, NricConfig, NricController};
use rand::SeedableRng;
use std::sync::Arc;
use tamp_core::{Controller, ForceTask, InverseKinematics, Kinematics, Plant as _, Pose};
use tamp_planner::{ArmId, ObstacleSpec, SegmentKind, Transition};
use wipe_sim::{
    ArmPlant, ArmRig, Footprint, FtSensor, JointFriction, MassScaled, Obstacles, PadContact,
    PlantConfig, PowderMap, Preston, Surface,
};

/// Control period (s).
pub const DT: f64 = 1e-3;
/// How far above the touch-down height the pad is withdrawn while the force ramps out
/// (m), so that the joint task does not press again once the force task is gone.
const RELEASE_CLEARANCE: f64 = 0.001;
/// How long the F/T sensor is averaged in free air before each strip (s).
const TARE_TIME: f64 = 0.1;
/// Powder map cell (m).
pub const CELL: f64 = 0.002;
/// How far below the planned surface the guarded descent goes before giving up (m).
const GUARD_DEPTH: f64 = 0.025;
/// Speed of the guarded descent below the planned surface (m/s).
const GUARD_SPEED: f64 = 0.01;
/// The compensator's gains from the inertia rule at this fraction of its step bound.
const ICC_MARGIN: f64 = 0.15;
/// Bandwidth of the nominal joint PD (rad/s).
const JOINT_W: f64 = 60.0;
/// Bandwidth of the force loop (rad/s): a triple pole on the pad's stiffness.
const FORCE_BANDWIDTH: f64 = 30.0;
/// Contact force at which a box being put down counts as down (N).
pub const PLACE_FORCE: f64 = 2.0;
/// How close to its planned place a box must be for a touch to count as put down (m);
/// a touch further away is a collision, counted as such.
const GUARD_RANGE: f64 = 0.03;
/// Stiffness of a carried box's contact with the surface (N/m).
const BOX_STIFFNESS: f64 = 20_000.0;
/// Largest joint step of a warm-started IK solution between ticks (rad).
const IK_JUMP: f64 = 0.05;
/// The hand held still after it reaches a grasp, before it closes (s).
const GRASP_DWELL: f64 = 0.3;
/// The hand held still before it lets go of a box (after a place, and before and
/// after a push) (s).
const PLACE_DWELL: f64 = 0.2;
/// Settling at the end of a job, before the score (s).
const FINAL_DWELL: f64 = 0.2;
/// After touch-down, the pad settles onto the pressed height in this time (s) while
/// the force ramps.
const SETTLE_TIME: f64 = 0.3;
/// Held at the target force after the ramp, before the wipe (s).
const RAMP_DWELL: f64 = 0.2;
/// The release at a strip's end: the force withdrawn while the pad rises (s), its rise
/// over the first `RELEASE_RISE`.
const RELEASE_TIME: f64 = 0.6;
const RELEASE_RISE: f64 = 0.45;
/// Closing the last IK residual onto the plan's configuration after the lift (s).
const CLOSE_TIME: f64 = 0.1;

mod nominal;
mod wipe;

mod types;

/// The dynamics a simulated arm runs on: the model with the plant's mass error.
type PlantModel = MassScaled<RobotModel>;
use nominal::SETTLE_AFTER_MOTION;
pub use nominal::nominal_duration;
pub use types::{
    Collision, ExecConfig, ExecResult, Faults, Move, POWDER_EVERY, Snapshot, StripLog, WIPE_BLEND,
    WIPE_SPEED, dirt_grid,
};

struct ArmSim {
    bed: ArmRig<PlantModel>,
    ctrl: NricController<RobotModel>,
    model: Arc<RobotModel>,
    base: Pose,
    /// The configuration held while the other arm moves (the last reference).
    hold: Vec<f64>,
    zeros: Vec<f64>,
    poses: Vec<Pose>,
}

impl ArmSim {
    fn world_link_poses(&mut self) -> Result<&[Pose]> {
        self.model.link_poses(self.bed.plant.q(), &mut self.poses)?;
        for p in &mut self.poses {
            *p = self.base * *p;
        }
        Ok(&self.poses)
    }
}

/// The executor of one trial.
pub struct Executor<'a> {
    bed: &'a Testbed,
    cfg: ExecConfig,
    /// The plan's execution settings.
    settings: JobSettings,
    arms: [ArmSim; 2],
    obstacles: Obstacles,
    truth: Vec<ObstacleSpec>,
    map: PowderMap,
    /// Moving arm's checks for the current segment.
    checker: Vec<ArmChecker>,
    /// The arm they check.
    checker_arm: Option<ArmId>,
    /// The gripper arm's true collision model less its hand and fingers.
    gripper_no_hand: Arc<geom_gjk::RobotCollider>,
    /// The arms' collision models without margins.
    colliders: [Arc<geom_gjk::RobotCollider>; 2],
    segment: String,
    surface_z: f64,
    wiper_ik: IkSolver<RobotModel>,
    rng: rand_pcg::Pcg64Mcg,
    t: f64,
    next_snapshot: f64,
    next_powder: f64,
    out: ExecResult,
    /// Grasp poses (world x, y, yaw) of the obstacle being carried.
    picked: Option<(usize, [f64; 3])>,
    force_ref: f64,
    force_now: f64,
    /// Half the wiper pad's contact face (m), from the scene.
    pad_half: [f64; 2],
    /// Names of the objects of the collision worlds, by object id.
    object_names: Vec<String>,
    /// The pad's stiffness against the surface (N/m), from the scene.
    pad_stiffness: f64,
}

fn yaw_of(p: &Pose) -> f64 {
    let x = p.rotation * Vector3::x();
    x.y.atan2(x.x)
}

fn xy_yaw(p: &Pose) -> [f64; 3] {
    [p.translation.x, p.translation.y, yaw_of(p)]
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// The obstacles as they truly are: sampled on the scene's surface, they rest on the
/// true one, `faults.table_dz` higher.
pub fn on_true_surface(sampled: &[ObstacleSpec], faults: &Faults) -> Vec<ObstacleSpec> {
    sampled
        .iter()
        .map(|o| {
            let mut o = o.clone();
            o.initial.translation.z += faults.table_dz;
            o
        })
        .collect()
}

/// Perturbs the obstacles' poses by the perception error: what the planner is told.
/// Perception reports each box's pose on the surface the planner believes in (position
/// and yaw in the plane, the height from the surface model), so a surface height
/// error shifts every grasp by the same amount; the perception error is in the plane.
pub fn perceived(
    truth: &[ObstacleSpec],
    faults: &Faults,
    rng: &mut impl rand::Rng,
) -> Vec<ObstacleSpec> {
    use rand::RngExt;
    truth
        .iter()
        .map(|o| {
            let mut o = o.clone();
            let u = |rng: &mut dyn rand::Rng, h: f64| {
                if h > 0.0 {
                    rng.random_range(-h..=h)
                } else {
                    0.0
                }
            };
            let dx = u(rng, faults.pose_xy);
            let dy = u(rng, faults.pose_xy);
            let dyaw = u(rng, faults.pose_yaw);
            o.initial = Pose::from_parts(
                Translation3::new(
                    o.initial.translation.x + dx,
                    o.initial.translation.y + dy,
                    o.initial.translation.z,
                ),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), dyaw) * o.initial.rotation,
            );
            o
        })
        .collect()
}

impl<'a> Executor<'a> {
    /// An executor of `job` (its arms start where the plan starts them) whose obstacles
    /// truly are `truth` (see [`on_true_surface`]; the planner was told
    /// `job.obstacles`), the surface `cfg.faults.table_dz` higher than the scene.
    pub fn new(
        bed: &'a Testbed,
        job: &JobPlan,
        truth: &[ObstacleSpec],
        cfg: ExecConfig,
    ) -> Result<Self> {
        let f = cfg.faults;
        let settings = job.settings;
        if !(settings.force_n > 0.0
            && settings.wipe_speed_m_s > 0.0
            && settings.speed_scale > 0.0
            && settings.speed_scale <= 1.0)
        {
            bail!("force and wipe speed must be positive and the speed scale in (0, 1]");
        }
        if !(f.mass_error > -0.9 && f.ft_noise >= 0.0 && f.table_dz.abs() < 0.02) {
            bail!("faults out of range: mass error > -0.9, F/T noise >= 0, |table dz| < 2 cm");
        }
        let scene = &bed.scene;
        let surface_z = scene.surface_height() + f.table_dz;
        let truth = truth.to_vec();
        let mut obstacles = Obstacles::new();
        for o in &truth {
            let p = &o.initial;
            obstacles.place(
                &o.name,
                [o.size.x, o.size.y, o.size.z],
                o.mass,
                [p.translation.x, p.translation.y, yaw_of(p)],
                surface_z,
            );
        }
        let (ax, _) = scene.region_axes();
        let tool = bed.wiper_tool();
        let pad_half = tool.pad_size.map(|s| s / 2.0);
        let pad_stiffness = tool.stiffness;
        let preston = Preston::calibrated(
            settings.force_n,
            4.0 * pad_half[0] * pad_half[1],
            2.0 * pad_half[1],
            0.97,
        );
        let mut map = PowderMap::new(
            nalgebra::Point2::new(scene.region.center[0], scene.region.center[1]),
            scene.region.size,
            ax.y.atan2(ax.x),
            CELL,
            preston,
        )?;
        map.block_resting(&obstacles);
        let make_arm = |id: ArmId, seed: u64| -> Result<ArmSim> {
            let a = bed.arm(id);
            let model: RobotModel = (*a.model).clone();
            let dof = model.dof();
            let q0 = job.arms[id.index()].initial.clone();
            let mut pcfg = PlantConfig::new(dof);
            pcfg.friction = JointFriction::typical(dof);
            pcfg.tau_max = model.joint_limits().iter().map(|l| l.effort).collect();
            pcfg.dynamics_every = 5;
            let inv = a.base.inverse();
            let (pad, sensor) = match id {
                ArmId::Wiper => {
                    let mut pad = PadContact::grid(a.tool_link, pad_half[0], pad_half[1], 5, 3);
                    pad.stiffness = pad_stiffness;
                    let mut s = FtSensor::new(f.ft_noise, seed);
                    s.bias = Vector3::repeat(f.ft_bias);
                    (Some(pad), s)
                }
                ArmId::Gripper => (None, FtSensor::ideal()),
            };
            let origin =
                inv * Point3::new(scene.region.center[0], scene.region.center[1], surface_z);
            let surface = Surface {
                origin,
                normal: inv.rotation * Vector3::z(),
            };
            let plant = ArmPlant::new(
                MassScaled::new(model.clone(), 1.0 + f.mass_error),
                pcfg,
                pad,
                surface,
                &q0,
            )?;
            let mut ccfg = NricConfig::for_model(&model, &q0, a.tool_link)?;
            let mut m = nalgebra::DMatrix::zeros(dof, dof);
            tamp_core::Dynamics::mass_matrix(&model, &q0, &mut m)?;
            let diag: Vec<f64> = (0..dof).map(|i| m[(i, i)]).collect();
            // compensator at 0.15 of its step bound, joint PD at 60 rad/s with the
            // M qdd feed-forward: free motions track to ~1.5 mrad at 0.3 of the limits
            ccfg.icc = IccGains::from_inertia(&diag, DT, ICC_MARGIN);
            ccfg.joint = JointGains::for_model(&model, &q0, JOINT_W, 1.0)?;
            ccfg.feedforward = true;
            // the force loop designed for the pad the scene describes
            ccfg.force = ForceGains::triple_pole(FORCE_BANDWIDTH, pad_stiffness);
            let mut ctrl = NricController::new(model.clone(), ccfg)?;
            ctrl.reset(&q0, &vec![0.0; dof])?;
            Ok(ArmSim {
                bed: ArmRig::new(plant, sensor, None),
                ctrl,
                model: Arc::new(model),
                base: a.base,
                hold: q0,
                zeros: vec![0.0; dof],
                poses: vec![Pose::identity(); a.model.num_links()],
            })
        };
        let arms = [
            make_arm(ArmId::Wiper, cfg.seed)?,
            make_arm(ArmId::Gripper, cfg.seed ^ 1)?,
        ];
        let wiper = bed.arm(ArmId::Wiper);
        let wiper_ik = IkSolver::new(
            (*wiper.model).clone(),
            &wiper.tool_name,
            IkConfig::default()
                .with_tolerances(1e-9, 1e-8)
                .with_iterations(200)
                .with_attempts(1),
        )?;
        let before: Vec<Pose> = obstacles.all().iter().map(|o| o.pose).collect();
        let out = ExecResult {
            sim_s: 0.0,
            strips: Vec::new(),
            moves: Vec::new(),
            collision_ticks: 0,
            collisions: Vec::new(),
            tracking_max_rad: 0.0,
            idle_drift_max_rad: 0.0,
            snapshots: Vec::new(),
            powder_before: map.clone(),
            powder_after: map.clone(),
            obstacles_before: before.clone(),
            obstacles_after: before,
            obstacle_boxes: truth.iter().map(|o| (o.name.clone(), o.size)).collect(),
        };
        Ok(Self {
            bed,
            cfg,
            settings,
            arms,
            obstacles,
            truth,
            map,
            checker: Vec::new(),
            checker_arm: None,
            gripper_no_hand: bed
                .true_collider_without(ArmId::Gripper, &bed.arm(ArmId::Gripper).touch_links)?,
            colliders: bed.true_colliders()?,
            segment: String::new(),
            surface_z,
            wiper_ik,
            rng: rand_pcg::Pcg64Mcg::seed_from_u64(cfg.seed),
            t: 0.0,
            next_snapshot: 0.0,
            next_powder: 0.0,
            out,
            picked: None,
            force_ref: 0.0,
            force_now: 0.0,
            pad_half,
            pad_stiffness,
            object_names: Vec::new(),
        })
    }

    /// Runs every step of `job` (the plan this executor was made for); at the end lifts
    /// the obstacles off the map.
    pub fn run(mut self, job: &JobPlan, on_step: &dyn Fn(usize, usize)) -> Result<ExecResult> {
        let n = job.steps.len();
        for (i, step) in job.steps.iter().enumerate() {
            on_step(i, n);
            let segs = &step.motions;
            match &step.transition {
                Transition::Grasp { obstacle, .. } => {
                    for s in segs {
                        self.free(s)?;
                    }
                    self.dwell(seg_arm(segs)?, GRASP_DWELL)?;
                    self.grasp(*obstacle)?;
                }
                Transition::Place { obstacle, .. } => {
                    let (first, rest) = segs.split_first().context("a place without motions")?;
                    let stopped = self.free_guarded(first, true)?;
                    self.dwell(first.arm, PLACE_DWELL)?;
                    let planned = match step.after.obstacles.get(*obstacle) {
                        Some(tamp_planner::ObstacleState::Resting { pose }) => xy_yaw(pose),
                        _ => bail!("the plan's place of obstacle {obstacle} leaves it held"),
                    };
                    self.release(*obstacle, planned)?;
                    for (k, s) in rest.iter().enumerate() {
                        if k == 0 && stopped {
                            // the box touched down early: back off straight from where
                            // the hand is to where the retreat ends, timed again
                            let end = s.knots.last().context("an empty retreat")?.q.clone();
                            let path = vec![self.arms[s.arm.index()].hold.clone(), end];
                            let limits = scaled_limits(self.bed, s.arm, self.settings.speed_scale);
                            let s = Motion {
                                knots: time_path(&path, &limits)?,
                                ..s.clone()
                            };
                            self.free(&s)?;
                        } else {
                            self.free(s)?;
                        }
                    }
                }
                Transition::Wipe { strip, .. } => {
                    let mut k = 0;
                    while k < segs.len() {
                        if let SegmentKind::Approach { strip: s } = segs[k].segment {
                            let (a, w, r) = (
                                &segs[k],
                                segs.get(k + 1).context("an approach without its wipe")?,
                                segs.get(k + 2).context("a wipe without its retreat")?,
                            );
                            if s != *strip
                                || w.segment != (SegmentKind::Wipe { strip: s })
                                || r.segment != (SegmentKind::Retreat { strip: s })
                            {
                                bail!(
                                    "the wipe of strip {strip} is not approach, wipe and retreat \
                                     of that strip: {:?}, {:?}, {:?}",
                                    a.segment,
                                    w.segment,
                                    r.segment
                                );
                            }
                            self.wipe(*strip, a, w, r)?;
                            k += 3;
                        } else {
                            self.free(&segs[k])?;
                            k += 1;
                        }
                    }
                }
                Transition::Home { .. } => {
                    for s in segs {
                        self.free(s)?;
                    }
                }
                Transition::Push { obstacle, .. } => {
                    // transit and reach; the box attached where it truly is relative to
                    // the hand (fingers open, no closing) and pushed along the surface
                    // (no place guard); let go where it ends, as after a place; back off
                    for s in segs {
                        match s.segment {
                            SegmentKind::Transfer { .. } => {
                                self.dwell(s.arm, PLACE_DWELL)?;
                                self.grasp(*obstacle)?;
                                self.free(s)?;
                                self.dwell(s.arm, PLACE_DWELL)?;
                                let planned = match step.after.obstacles.get(*obstacle) {
                                    Some(tamp_planner::ObstacleState::Resting { pose }) => {
                                        xy_yaw(pose)
                                    }
                                    _ => bail!(
                                        "the plan's push of obstacle {obstacle} leaves it held"
                                    ),
                                };
                                self.release(*obstacle, planned)?;
                            }
                            _ => self.free(s)?,
                        }
                    }
                }
            }
        }
        // settle, then lift the obstacles off and score
        self.dwell(ArmId::Wiper, FINAL_DWELL)?;
        self.snapshot(true);
        self.map.clear_blocked();
        self.out.powder_after = self.map.clone();
        self.out.obstacles_after = self.obstacles.all().iter().map(|o| o.pose).collect();
        self.out.sim_s = self.t;
        Ok(self.out)
    }

    /// Builds the collision check of `arm`'s motions from the world as it truly is now;
    /// `contact` is the obstacle the hand closes on or lets go of (modelled
    /// [`CONTACT_SHRINK`] smaller, as the planner does). Also checks the idle arm once.
    fn begin_segment(&mut self, arm: ArmId, kind: &str, contact: Option<usize>) -> Result<()> {
        self.segment = kind.to_string();
        self.checker = self.checker_for(arm, contact)?;
        self.checker_arm = Some(arm);
        let idle = arm.other();
        let c = self.checker_in(idle, None, false)?;
        let q = self.arms[idle.index()].bed.plant.q().to_vec();
        if let Some(pair) = c.first_collision(&q)? {
            self.note_collision(idle, &pair);
        }
        Ok(())
    }

    /// The checks of `arm`'s motions: one of the whole arm against the world; when the
    /// hand closes on or lets go of obstacle `contact`, that obstacle is left out of it
    /// and a second check holds it against the arm less its hand and fingers (which may
    /// touch what they grasp, as they may touch what they hold).
    fn checker_for(&mut self, arm: ArmId, contact: Option<usize>) -> Result<Vec<ArmChecker>> {
        let mut out = vec![self.checker_in(arm, contact, false)?];
        if contact.is_some() && arm == ArmId::Gripper {
            out.push(self.checker_in(arm, contact, true)?);
        }
        Ok(out)
    }

    fn checker_in(
        &mut self,
        arm: ArmId,
        contact: Option<usize>,
        without_hand: bool,
    ) -> Result<ArmChecker> {
        let q = [
            self.arms[0].bed.plant.q().to_vec(),
            self.arms[1].bed.plant.q().to_vec(),
        ];
        let mut truth = self.truth.clone();
        for (i, (o, t)) in self.obstacles.all().iter().zip(&mut truth).enumerate() {
            t.initial = o.pose;
            if Some(i) == contact && !without_hand {
                // out of the way, far below the table
                t.initial.translation.z -= 10.0;
            }
        }
        // the wiper's sponge may press into the surface (and into the table where a
        // lowered board leaves the table top level with it)
        let dz = self.cfg.faults.table_dz;
        let offsets = if arm == ArmId::Wiper {
            [dz.min(0.0) - PAD_ALLOWANCE, dz - PAD_ALLOWANCE]
        } else {
            [0.0, dz]
        };
        let colliders = if without_hand {
            [&self.colliders[0], &self.gripper_no_hand]
        } else {
            [&self.colliders[0], &self.colliders[1]]
        };
        let (mut w, robots, ids) =
            self.bed
                .world_with(colliders, &truth, [&q[0], &q[1]], offsets, |_| {
                    crate::geometry::Inflate::shrunk(OBSTACLE_SHRINK)
                })?;
        let gripper = self.bed.arm(ArmId::Gripper);
        if let Some((held, _)) = self.picked {
            let tool = w.link_pose(robots[ArmId::Gripper.index()], &gripper.tool_name)?;
            let grasp = tool.inverse() * self.obstacles.get(held)?.pose;
            let touch: Vec<&str> = gripper.touch_links.iter().map(String::as_str).collect();
            w.attach(
                ids[held],
                robots[ArmId::Gripper.index()],
                &gripper.tool_name,
                grasp,
                &touch,
            )?;
        }
        // every world of the execution holds the same objects under the same ids
        self.object_names = w
            .object_ids()
            .map(|id| w.object_name(id).map(str::to_owned))
            .collect::<geom_gjk::Result<_>>()?;
        Ok(ArmChecker::new(
            &w,
            robots[arm.index()],
            CheckerOptions::default(),
        )?)
    }

    fn note_collision(&mut self, arm: ArmId, pair: &CollisionPair) {
        self.out.collision_ticks += 1;
        let what = self.describe(arm, pair);
        if let Some(c) = self
            .out
            .collisions
            .iter_mut()
            .find(|c| c.what == what && c.segment == self.segment)
        {
            c.ticks += 1;
        } else if self.out.collisions.len() < 50 {
            self.out.collisions.push(Collision {
                t: self.t,
                ticks: 1,
                arm: arm.name(),
                segment: self.segment.clone(),
                what,
            });
        }
    }

    fn describe(&self, arm: ArmId, pair: &CollisionPair) -> String {
        let a = self.bed.arm(arm);
        let part = |p: &PartSource| match p {
            PartSource::Link(i) => a.collider.parts().get(*i).map_or_else(
                || format!("part {i}"),
                |p| {
                    a.model
                        .link_names()
                        .get(p.link)
                        .cloned()
                        .unwrap_or_default()
                },
            ),
            PartSource::Object(id) => self
                .object_names
                .get(id.index())
                .map_or_else(|| "held object".into(), |n| format!("held {n}")),
        };
        let env = |e: &EnvSource| match e {
            EnvSource::Object(id) => self
                .object_names
                .get(id.index())
                .cloned()
                .unwrap_or_else(|| format!("object {}", id.index())),
            EnvSource::Robot(_, _) => format!("{} arm", self.bed.arm(arm.other()).name),
        };
        match pair {
            CollisionPair::SelfCollision(x, y) => {
                format!("{} self: {} / {}", a.name, part(x), part(y))
            }
            CollisionPair::Environment(x, e) | CollisionPair::Blocked(x, e) => {
                format!("{} {} / {}", a.name, part(x), env(e))
            }
        }
    }

    /// One control tick: the moving arm follows `(q, qd, qdd)` (with `force` requested),
    /// the other holds still; obstacles, the map, the collision check and the log follow.
    fn tick(
        &mut self,
        arm: ArmId,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        force: Option<ForceTask>,
    ) -> Result<wipe_sim::TickRecord> {
        let mut moving = None;
        for id in ArmId::BOTH {
            let a = &mut self.arms[id.index()];
            let r = if id == arm {
                tamp_core::Reference { q, qd, qdd, force }
            } else {
                tamp_core::Reference {
                    q: &a.hold,
                    qd: &a.zeros,
                    qdd: &a.zeros,
                    force: None,
                }
            };
            let rec = a
                .bed
                .tick(&mut a.ctrl, &r, DT)
                .with_context(|| format!("simulating the {} at t = {:.3} s", id.name(), self.t))?;
            if id == arm {
                moving = Some(rec);
            } else {
                let d = max_abs_diff(a.bed.plant.q(), &a.hold);
                self.out.idle_drift_max_rad = self.out.idle_drift_max_rad.max(d);
            }
        }
        let rec = moving.ok_or_else(|| anyhow!("no moving arm"))?;
        self.t += DT;
        if self.picked.is_some() {
            let g = &mut self.arms[ArmId::Gripper.index()];
            let poses = g.world_link_poses()?;
            self.obstacles.update(poses)?;
        }
        if self.checker_arm != Some(arm) {
            bail!(
                "internal: the {} moves under the other arm's collision check",
                arm.name()
            );
        }
        let qa = self.arms[arm.index()].bed.plant.q().to_vec();
        let mut hit = None;
        for c in &self.checker {
            if let Some(pair) = c.first_collision(&qa)? {
                hit = Some(pair);
                break;
            }
        }
        if let Some(pair) = hit {
            self.note_collision(arm, &pair);
        }
        if arm == ArmId::Wiper {
            let base = self.arms[0].base;
            let fp = Footprint::of_pose(&(base * rec.pad_pose), self.pad_half);
            self.map.update(&fp, rec.normal_force, rec.slide_speed, DT);
        }
        let info = self.arms[arm.index()].ctrl.info();
        self.force_now = if arm == ArmId::Wiper {
            rec.normal_force
        } else {
            0.0
        };
        self.force_ref = if matches!(info.mode, Mode::Contact | Mode::LiftOff) {
            info.force_ref
        } else {
            0.0
        };
        self.snapshot(false);
        Ok(rec)
    }

    fn snapshot(&mut self, force: bool) {
        if !force && self.t + 1e-9 < self.next_snapshot {
            return;
        }
        self.next_snapshot = self.t + 1.0 / self.cfg.record_hz;
        let powder = (force || self.t + 1e-9 >= self.next_powder).then(|| {
            self.next_powder = self.t + POWDER_EVERY;
            dirt_grid(&self.map)
        });
        self.out.snapshots.push(Snapshot {
            powder,
            t: self.t,
            q: [
                self.arms[0].bed.plant.q().to_vec(),
                self.arms[1].bed.plant.q().to_vec(),
            ],
            obstacles: self.obstacles.all().iter().map(|o| o.pose).collect(),
            force: self.force_now,
            force_ref: self.force_ref,
        });
    }

    /// Holds `arm` still at its last reference for `secs`.
    fn dwell(&mut self, arm: ArmId, secs: f64) -> Result<()> {
        if self.checker_arm != Some(arm) {
            self.begin_segment(arm, "Dwell", None)?;
        }
        let q = self.arms[arm.index()].hold.clone();
        let z = vec![0.0; q.len()];
        for _ in 0..(secs / DT).round() as usize {
            self.tick(arm, &q, &z, &z, None)?;
        }
        Ok(())
    }

    /// A planned free motion, followed knot to knot.
    fn free(&mut self, seg: &Motion) -> Result<()> {
        self.free_guarded(seg, false).map(|_| ())
    }

    /// [`Self::free`]; with `guard`, the motion stops where the contact force on what the
    /// arm carries first exceeds [`PLACE_FORCE`] (a box put down on a surface higher than
    /// planned), and the arm is held there. Returns whether it stopped early.
    fn free_guarded(&mut self, seg: &Motion, guard: bool) -> Result<bool> {
        let arm = seg.arm;
        let contact = match seg.segment {
            SegmentKind::Reach { obstacle } | SegmentKind::Release { obstacle } => Some(obstacle),
            _ => None,
        };
        if seg.interpolation != Interpolation::ConstantAcceleration {
            bail!(
                "a free {:?} motion of the {} is {:?}",
                seg.segment,
                arm.name(),
                seg.interpolation
            );
        }
        check_dof(seg, self.arms[arm.index()].hold.len())?;
        self.begin_segment(arm, &format!("{:?}", seg.segment), contact)?;
        let start = self.arms[arm.index()].hold.clone();
        if let Some(k0) = seg.knots.first()
            && max_abs_diff(&k0.q, &start) > 1e-6
        {
            bail!(
                "motion {:?} of the {} starts {:.2e} rad away from where the arm is held",
                seg.segment,
                arm.name(),
                max_abs_diff(&k0.q, &start)
            );
        }
        if seg.knots.len() < 2 || seg.length() < 1e-9 {
            return Ok(false);
        }
        let duration = seg.duration();
        let n = (duration / DT).ceil() as usize;
        let dof = start.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        // the guard watches the last few centimetres of the tool's way down only
        let model = Arc::clone(&self.arms[arm.index()].model);
        let tool = self.bed.arm(arm).tool_link;
        let goal = match seg.knots.last() {
            Some(k) => model.link_pose(&k.q, tool)?.translation.vector,
            None => Vector3::zeros(),
        };
        let settle = (SETTLE_AFTER_MOTION / DT).round() as usize;
        for k in 1..=n + settle {
            let t = (k as f64 * DT).min(duration);
            // at rest at the end
            sample_knots(&seg.knots, t, &mut q, &mut qd, &mut qdd);
            let rec = self.tick(arm, &q, &qd, &qdd, None)?;
            let a = &mut self.arms[arm.index()];
            let e = max_abs_diff(a.bed.plant.q(), &q);
            self.out.tracking_max_rad = self.out.tracking_max_rad.max(e);
            if guard
                && rec.normal_force > PLACE_FORCE
                && (model.link_pose(&q, tool)?.translation.vector - goal).norm() < GUARD_RANGE
            {
                let here = a.bed.plant.q().to_vec();
                a.hold = here;
                return Ok(true);
            }
        }
        if let Some(last) = seg.knots.last() {
            self.arms[arm.index()].hold.clone_from(&last.q);
        }
        Ok(false)
    }

    fn grasp(&mut self, obstacle: usize) -> Result<()> {
        let g = &mut self.arms[ArmId::Gripper.index()];
        let tool = self.bed.arm(ArmId::Gripper).tool_link;
        let poses = g.world_link_poses()?;
        let at = poses[tool];
        self.obstacles.grasp(obstacle, tool, &at)?;
        let o = self.obstacles.get(obstacle)?;
        // the box's bottom face touches what it is put down on: a stiff contact at its
        // corners and centre, in the hand link's frame
        let in_hand = at.inverse() * o.pose;
        let h = o.half_extents;
        let mut pad = PadContact::grid(tool, h.x, h.y, 2, 2);
        pad.points = [
            (-1.0, -1.0),
            (-1.0, 1.0),
            (1.0, -1.0),
            (1.0, 1.0),
            (0.0, 0.0),
        ]
        .iter()
        .map(|(u, v)| (in_hand * Point3::new(u * h.x, v * h.y, -h.z)).coords)
        .collect();
        pad.half_extents = [h.x, h.y];
        pad.stiffness = BOX_STIFFNESS;
        pad.damping = 2.0 * (BOX_STIFFNESS * 2.0).sqrt();
        self.picked = Some((obstacle, xy_yaw(&o.pose)));
        self.arms[ArmId::Gripper.index()]
            .bed
            .plant
            .set_pad(Some(pad))?;
        self.map.block_resting(&self.obstacles);
        Ok(())
    }

    fn release(&mut self, obstacle: usize, planned: [f64; 3]) -> Result<()> {
        let Some((held, from)) = self.picked else {
            bail!("placing obstacle {obstacle}, but the hand holds nothing");
        };
        if held != obstacle {
            bail!("placing obstacle {obstacle}, but the hand holds {held}");
        }
        self.obstacles.release(obstacle, self.surface_z)?;
        self.arms[ArmId::Gripper.index()].bed.plant.set_pad(None)?;
        self.picked = None;
        self.map.block_resting(&self.obstacles);
        self.out.moves.push(Move {
            obstacle,
            from,
            to: xy_yaw(&self.obstacles.get(obstacle)?.pose),
            planned,
        });
        Ok(())
    }
}

/// Fails unless every knot of `seg` has `dof` values.
fn check_dof(seg: &Motion, dof: usize) -> Result<()> {
    if let Some(k) = seg
        .knots
        .iter()
        .find(|k| k.q.len() != dof || k.qd.len() != dof || k.qdd.len() != dof)
    {
        bail!(
            "a {:?} motion of the {} has a knot of {} values, the arm has {dof} joints",
            seg.segment,
            seg.arm.name(),
            k.q.len()
        );
    }
    Ok(())
}

fn seg_arm(segs: &[Motion]) -> Result<ArmId> {
    segs.first()
        .map(|s| s.arm)
        .context("a step without motions")
}
