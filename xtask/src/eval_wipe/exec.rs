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

use crate::testbed::{OBSTACLE_SHRINK, PAD_ALLOWANCE, Testbed};
use anyhow::{Context, Result, anyhow, bail};
use geom_gjk::{ArmChecker, CheckerOptions, CollisionPair, EnvSource, PartSource};
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::timing::{Curve, TimingConfig, cruise, min_jerk, parameterize};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use nric_control::{IccGains, JointGains, Mode, NricConfig, NricController};
use rand::SeedableRng;
use std::sync::Arc;
use tamp_core::task::{ArmId, ObstacleSpec, Segment, SegmentKind, TaskPlan, TaskSpec, Transition};
use tamp_core::{
    Controller, ForceTask, InverseKinematics, JointLimits, Kinematics, Plant as _, Pose,
};
use wipe_sim::{
    ArmPlant, Footprint, FtSensor, JointFriction, MassScaled, Obstacles, PadContact, PlantConfig,
    PowderMap, Preston, Surface, Testbed as SimBed,
};

/// Control period (s).
pub const DT: f64 = 1e-3;
/// Sponge stiffness of the plant and of the controller's design (N/m).
pub const K_SPONGE: f64 = 5000.0;
/// The 140 x 50 mm sponge (assets/robots/indy7).
pub const PAD_HALF: [f64; 2] = [0.07, 0.025];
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
/// Contact force at which a box being put down counts as down (N).
pub const PLACE_FORCE: f64 = 2.0;
/// How close to its planned place a box must be for a touch to count as put down (m);
/// a touch further away is a collision, counted as such.
const GUARD_RANGE: f64 = 0.03;
/// Stiffness of a carried box's contact with the surface (N/m).
const BOX_STIFFNESS: f64 = 20_000.0;
/// Largest joint step of a warm-started IK solution between ticks (rad).
const IK_JUMP: f64 = 0.05;

/// What the planner does not know about the world (all zero by default).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct Faults {
    /// Perception error of the obstacles' positions: uniform in +/- this per axis (m).
    pub pose_xy: f64,
    /// Perception error of the obstacles' yaws: uniform in +/- this (rad).
    pub pose_yaw: f64,
    /// The surface is this much higher than the scene says (m).
    pub table_dz: f64,
    /// F/T sensor noise, standard deviation per axis (N).
    pub ft_noise: f64,
    /// F/T sensor bias along each axis (N).
    pub ft_bias: f64,
    /// The plants' masses and inertias are (1 + this) x the controllers' models.
    pub mass_error: f64,
}

/// Execution settings.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ExecConfig {
    /// Desired normal force (N).
    pub force: f64,
    /// Tool speed along a strip (m/s).
    pub wipe_speed: f64,
    /// Free motions use this fraction of the joint velocity and acceleration limits.
    pub speed_scale: f64,
    /// Rate of the recorded snapshots (Hz).
    pub record_hz: f64,
    /// Unmodelled effects.
    pub faults: Faults,
    /// Seed of the sensor noise.
    pub seed: u64,
}

/// One strip as executed.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StripLog {
    /// Strip index.
    pub strip: usize,
    /// Simulation time of each sample (s, from the trial's start).
    #[serde(skip)]
    pub t: Vec<f64>,
    /// True normal force of each sample (N).
    #[serde(skip)]
    pub force: Vec<f64>,
    /// Force reference in effect (N).
    #[serde(skip)]
    pub force_ref: Vec<f64>,
    /// Touch-down time (s).
    pub t_touchdown: f64,
    /// End of the force ramp (s).
    pub t_ramp_end: f64,
    /// Start of the lift-off (s).
    pub t_liftoff: f64,
    /// Touch-down height minus the planned surface height (m).
    pub touchdown_offset_m: f64,
    /// Smallest normal force between touch-down and lift-off (N).
    pub force_min_contact_n: f64,
    /// Smallest and largest normal force between the ramp's end and lift-off (N).
    pub force_min_n: f64,
    /// Largest normal force between the ramp's end and lift-off (N).
    pub force_max_n: f64,
    /// RMS of `F_n - F_ref` between the ramp's end and lift-off (N).
    pub force_rms_error_n: f64,
    /// Samples between the ramp's end and lift-off.
    pub samples: usize,
    /// RMS in-plane distance of the pad from its reference during the wipe (mm).
    pub tracking_rms_mm: f64,
}

/// An obstacle moved by the gripper.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Move {
    /// Obstacle index.
    pub obstacle: usize,
    /// Where it was picked up (world x, y, yaw).
    pub from: [f64; 3],
    /// Where it came to rest (world x, y, yaw).
    pub to: [f64; 3],
    /// Where the plan put it (world x, y, yaw).
    pub planned: [f64; 3],
}

/// Ticks in collision with the same pair in the same kind of segment.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Collision {
    /// Simulation time of the first (s).
    pub t: f64,
    /// How many ticks.
    pub ticks: usize,
    /// The arm.
    pub arm: &'static str,
    /// The segment kind.
    pub segment: String,
    /// What touched what.
    pub what: String,
}

/// The state of the world at one recorded instant.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Simulation time (s).
    pub t: f64,
    /// Joint positions of both arms (by [`ArmId::index`]).
    pub q: [Vec<f64>; 2],
    /// Obstacle poses (world).
    pub obstacles: Vec<Pose>,
    /// True normal force on the pad (N).
    pub force: f64,
    /// Force reference (N).
    pub force_ref: f64,
    /// The powder map's dirt per cell (row-major, `[j * nx + i]`), every
    /// [`POWDER_EVERY`] s.
    pub powder: Option<Vec<f32>>,
}

/// Period of the powder map's snapshots (s).
pub const POWDER_EVERY: f64 = 2.0;

/// The dirt of every cell of `map`, row-major (`[j * nx + i]`).
pub fn dirt_grid(map: &PowderMap) -> Vec<f32> {
    let (nx, ny) = map.shape();
    let mut v = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            v.push(map.dirt(i, j).unwrap_or(0.0) as f32);
        }
    }
    v
}

/// What one executed plan did.
#[derive(Debug, Clone)]
pub struct ExecResult {
    /// Simulated time (s).
    pub sim_s: f64,
    /// The strips, in the order wiped.
    pub strips: Vec<StripLog>,
    /// The obstacle moves.
    pub moves: Vec<Move>,
    /// Ticks with the moving arm (or what it holds) in collision, and idle-arm checks in
    /// collision.
    pub collision_ticks: usize,
    /// The colliding pairs (up to 50 distinct ones).
    pub collisions: Vec<Collision>,
    /// Largest joint-space tracking error of the moving arm over free motions (rad).
    pub tracking_max_rad: f64,
    /// Largest drift of an idle arm from where it was held (rad).
    pub idle_drift_max_rad: f64,
    /// Recorded snapshots.
    pub snapshots: Vec<Snapshot>,
    /// The powder map before the job, obstacles at their true initial places.
    pub powder_before: PowderMap,
    /// The powder map at the end, the obstacles lifted off.
    pub powder_after: PowderMap,
    /// Obstacles at the start (true poses).
    pub obstacles_before: Vec<Pose>,
    /// Obstacles at the end.
    pub obstacles_after: Vec<Pose>,
    /// Names and full sizes of the obstacles (m).
    pub obstacle_boxes: Vec<(String, Vector3<f64>)>,
}

type Plant = MassScaled<RobotModel>;

struct ArmSim {
    bed: SimBed<Plant>,
    ctrl: NricController<RobotModel>,
    model: Arc<RobotModel>,
    base: Pose,
    /// The configuration held while the other arm moves (the last reference).
    hold: Vec<f64>,
    zeros: Vec<f64>,
    poses: Vec<Pose>,
    limits: Vec<JointLimits>,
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
    /// An executor of a job of `spec` whose obstacles truly are `truth` (see
    /// [`on_true_surface`]; the planner was told `spec.obstacles`), the surface
    /// `cfg.faults.table_dz` higher than the scene.
    pub fn new(
        bed: &'a Testbed,
        spec: &TaskSpec,
        truth: &[ObstacleSpec],
        cfg: ExecConfig,
    ) -> Result<Self> {
        let f = cfg.faults;
        if !(cfg.force > 0.0
            && cfg.wipe_speed > 0.0
            && cfg.speed_scale > 0.0
            && cfg.speed_scale <= 1.0)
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
        let preston = Preston::calibrated(
            cfg.force,
            4.0 * PAD_HALF[0] * PAD_HALF[1],
            2.0 * PAD_HALF[1],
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
            let q0 = spec.arms[id.index()].home.clone();
            let mut pcfg = PlantConfig::new(dof);
            pcfg.friction = JointFriction::typical(dof);
            pcfg.tau_max = model.joint_limits().iter().map(|l| l.effort).collect();
            pcfg.dynamics_every = 5;
            let inv = a.base.inverse();
            let (pad, sensor) = match id {
                ArmId::Wiper => {
                    let mut pad = PadContact::grid(a.tool_link, PAD_HALF[0], PAD_HALF[1], 5, 3);
                    pad.stiffness = K_SPONGE;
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
            let mut ctrl = NricController::new(model.clone(), ccfg)?;
            ctrl.reset(&q0, &vec![0.0; dof])?;
            Ok(ArmSim {
                bed: SimBed::new(plant, sensor, None),
                ctrl,
                limits: model.joint_limits().to_vec(),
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
        })
    }

    /// Runs every step of `plan`; at the end lifts the obstacles off the map.
    pub fn run(mut self, plan: &TaskPlan, on_step: &dyn Fn(usize, usize)) -> Result<ExecResult> {
        let n = plan.steps.len();
        for (i, step) in plan.steps.iter().enumerate() {
            on_step(i, n);
            let segs = &step.segments;
            match &step.transition {
                Transition::Grasp { obstacle, .. } => {
                    for s in segs {
                        self.free(s)?;
                    }
                    self.dwell(seg_arm(segs)?, 0.3)?;
                    self.grasp(*obstacle)?;
                }
                Transition::Place { obstacle, .. } => {
                    let (first, rest) = segs.split_first().context("a place without motions")?;
                    let stopped = self.free_guarded(first, true)?;
                    self.dwell(first.arm, 0.2)?;
                    let planned = match step.state.obstacles.get(*obstacle) {
                        Some(tamp_core::task::ObstacleState::Resting { pose }) => xy_yaw(pose),
                        _ => bail!("the plan's place of obstacle {obstacle} leaves it held"),
                    };
                    self.release(*obstacle, planned)?;
                    for (k, s) in rest.iter().enumerate() {
                        if k == 0 && stopped {
                            // the box touched down early: back off from where the hand is
                            let mut s = s.clone();
                            if let Some(q0) = s.path.first_mut() {
                                q0.clone_from(&self.arms[s.arm.index()].hold);
                            }
                            self.free(&s)?;
                        } else {
                            self.free(s)?;
                        }
                    }
                }
                Transition::Wipe { strip, .. } => {
                    let mut k = 0;
                    while k < segs.len() {
                        if let SegmentKind::Approach { .. } = segs[k].kind {
                            let (a, w, r) = (
                                &segs[k],
                                segs.get(k + 1).context("an approach without its wipe")?,
                                segs.get(k + 2).context("a wipe without its retreat")?,
                            );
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
                        match s.kind {
                            SegmentKind::Transfer { .. } => {
                                self.dwell(s.arm, 0.2)?;
                                self.grasp(*obstacle)?;
                                self.free(s)?;
                                self.dwell(s.arm, 0.2)?;
                                let planned = match step.state.obstacles.get(*obstacle) {
                                    Some(tamp_core::task::ObstacleState::Resting { pose }) => {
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
        self.dwell(ArmId::Wiper, 0.2)?;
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
                    crate::testbed::Inflate::shrunk(OBSTACLE_SHRINK)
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
            // world objects: the table, the surface, then the obstacles
            PartSource::Object(id) => id
                .index()
                .checked_sub(2)
                .and_then(|k| self.truth.get(k))
                .map_or_else(|| "held object".into(), |o| format!("held {}", o.name)),
        };
        let env = |e: &EnvSource| match e {
            EnvSource::Object(id) => match id.index() {
                0 => "table".to_string(),
                1 => "surface".to_string(),
                k => self
                    .truth
                    .get(k - 2)
                    .map_or_else(|| format!("object {k}"), |o| o.name.clone()),
            },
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
            let fp = Footprint::of_pose(&(base * rec.pad_pose), PAD_HALF);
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

    /// A planned free segment: the polyline, timed rest to rest.
    fn free(&mut self, seg: &Segment) -> Result<()> {
        self.free_guarded(seg, false).map(|_| ())
    }

    /// [`Self::free`]; with `guard`, the motion stops where the contact force on what the
    /// arm carries first exceeds [`PLACE_FORCE`] (a box put down on a surface higher than
    /// planned), and the arm is held there. Returns whether it stopped early.
    fn free_guarded(&mut self, seg: &Segment, guard: bool) -> Result<bool> {
        let arm = seg.arm;
        let contact = match seg.kind {
            SegmentKind::Reach { obstacle } | SegmentKind::Release { obstacle } => Some(obstacle),
            _ => None,
        };
        check_dof(seg, self.arms[arm.index()].hold.len())?;
        self.begin_segment(arm, &format!("{:?}", seg.kind), contact)?;
        let start = self.arms[arm.index()].hold.clone();
        if let Some(q0) = seg.path.first()
            && max_abs_diff(q0, &start) > 1e-6
        {
            bail!(
                "segment {:?} of the {} starts {:.2e} rad away from where the arm is held",
                seg.kind,
                arm.name(),
                max_abs_diff(q0, &start)
            );
        }
        let length: f64 = seg
            .path
            .windows(2)
            .map(|w| max_abs_diff(&w[0], &w[1]))
            .sum();
        if seg.path.len() < 2 || length < 1e-9 {
            return Ok(false);
        }
        let s = self.cfg.speed_scale;
        let limits: Vec<JointLimits> = self.arms[arm.index()]
            .limits
            .iter()
            .map(|l| JointLimits {
                velocity: l.velocity * s,
                acceleration: l.acceleration * s,
                ..*l
            })
            .collect();
        let traj = parameterize(
            Curve::polyline(&seg.path)?,
            &limits,
            &TimingConfig::default(),
        )
        .with_context(|| format!("timing {:?} of the {}", seg.kind, arm.name()))?;
        let n = (traj.duration() / DT).ceil() as usize;
        let dof = limits.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        // the guard watches the last few centimetres of the tool's way down only
        let model = Arc::clone(&self.arms[arm.index()].model);
        let tool = self.bed.arm(arm).tool_link;
        let goal = match seg.path.last() {
            Some(q) => model.link_pose(q, tool)?.translation.vector,
            None => Vector3::zeros(),
        };
        for k in 1..=n + 100 {
            let t = (k as f64 * DT).min(traj.duration());
            traj.sample_into(t, &mut q, &mut qd, &mut qdd);
            if k > n {
                // at rest at the end (the sample at the duration keeps the last deceleration)
                qd.fill(0.0);
                qdd.fill(0.0);
            }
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
        if let Some(last) = seg.path.last() {
            self.arms[arm.index()].hold.clone_from(last);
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
    fn wipe(
        &mut self,
        strip: usize,
        approach: &Segment,
        wipe: &Segment,
        retreat: &Segment,
    ) -> Result<()> {
        let arm = ArmId::Wiper;
        for s in [approach, wipe, retreat] {
            if s.arm != arm {
                bail!(
                    "strip {strip}: a {:?} segment of the {}",
                    s.kind,
                    s.arm.name()
                );
            }
            check_dof(s, self.arms[arm.index()].hold.len())?;
        }
        let w = &self.arms[arm.index()];
        let model = Arc::clone(&w.model);
        let tool = self.bed.arm(arm).tool_link;
        let inv = w.base.inverse();
        let dof = model.dof();
        let normal = inv.rotation * Vector3::z();
        let task = ForceTask {
            normal,
            force: self.cfg.force,
        };
        let delta = self.cfg.force / K_SPONGE;
        let planned_z = (inv * Point3::new(0.0, 0.0, self.bed.scene.surface_height())).z;
        let (q_hover, q_contact) = (
            approach.path.first().context("empty approach")?.clone(),
            approach.path.last().context("empty approach")?.clone(),
        );
        let hover = model.link_pose(&q_hover, tool)?;
        let contact = model.link_pose(&q_contact, tool)?;
        self.begin_segment(arm, &format!("{:?}", approach.kind), None)?;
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
        let t_desc = (1.875 * d_desc.abs() / 0.04).max(1.0);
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
        let n_settle = (0.3 / DT) as usize;
        for k in 1..=n_settle {
            let s = min_jerk(k as f64 / n_settle as f64);
            let z = from.translation.vector.dot(&normal) * (1.0 - s) + z_press * s;
            let target = at_height(&contact, z);
            q_ref = self.wiper_ik(&target, &q_ref)?;
            step(self, &q_ref, Some(task), &mut log)?;
        }
        for _ in 0..5000 {
            if self.arms[0].ctrl.info().force_ref >= self.cfg.force - 1e-9 {
                break;
            }
            step(self, &q_ref, Some(task), &mut log)?;
        }
        let q_ref_dwell = q_ref.clone();
        for _ in 0..(0.2 / DT) as usize {
            step(self, &q_ref_dwell, Some(task), &mut log)?;
        }
        log.t_ramp_end = self.t;
        // ---- the wipe: the planned path's tool poses at the pressed height
        self.begin_segment(arm, &format!("{:?}", wipe.kind), None)?;
        let poses: Vec<Pose> = wipe
            .path
            .iter()
            .map(|q| model.link_pose(q, tool))
            .collect::<tamp_core::Result<_>>()?;
        let mut s_at = vec![0.0];
        for p in poses.windows(2) {
            let d = (p[1].translation.vector - p[0].translation.vector).norm();
            s_at.push(s_at[s_at.len() - 1] + d);
        }
        let len = s_at.last().copied().unwrap_or(0.0);
        let ta = 0.25;
        let n_wipe = ((len / self.cfg.wipe_speed + ta) / DT).ceil() as usize;
        let mut qi = vec![0.0; dof];
        let (mut se_f, mut se_xy) = (0.0, 0.0);
        for k in 1..=n_wipe {
            let s = cruise(k as f64 * DT, len, self.cfg.wipe_speed, ta);
            let i = s_at
                .partition_point(|x| *x <= s)
                .clamp(1, s_at.len().max(2) - 1);
            let (a, b) = (&wipe.path[i - 1], &wipe.path[i.min(wipe.path.len() - 1)]);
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
            se_f += (f - self.cfg.force).powi(2);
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
        self.begin_segment(arm, &format!("{:?}", retreat.kind), None)?;
        let end = model.link_pose(&q_ref, tool)?;
        let n_rel = (0.6 / DT) as usize;
        for k in 1..=n_rel {
            let s = min_jerk(k as f64 / (0.45 / DT));
            let target = at_height(&end, z_press + (delta + RELEASE_CLEARANCE) * s);
            q_ref = self.wiper_ik(&target, &q_ref)?;
            step(self, &q_ref, None, &mut log)?;
        }
        // ---- lift to the planned hover pose at the strip's end
        let q_lift = retreat.path.last().context("empty retreat")?.clone();
        let lift = model.link_pose(&q_lift, tool)?;
        let from = model.link_pose(&q_ref, tool)?;
        let d = (lift.translation.vector - from.translation.vector).norm();
        let n_lift = ((1.875 * d / 0.04).max(1.0) / DT).ceil() as usize;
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
        let n_close = (0.1 / DT) as usize;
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

/// Fails unless every waypoint of `seg` has `dof` values.
fn check_dof(seg: &Segment, dof: usize) -> Result<()> {
    if let Some(q) = seg.path.iter().find(|q| q.len() != dof) {
        bail!(
            "a {:?} segment of the {} has a waypoint of {} values, the arm has {dof} joints",
            seg.kind,
            seg.arm.name(),
            q.len()
        );
    }
    Ok(())
}

fn seg_arm(segs: &[Segment]) -> Result<ArmId> {
    segs.first()
        .map(|s| s.arm)
        .context("a step without motions")
}
