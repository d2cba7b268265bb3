//! What an execution is told (faults, settings) and what it reports (strips, moves,
//! collisions, snapshots).

use super::*;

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

/// The pad's speed along a strip (m/s) that the test bed's commands wipe at.
pub const WIPE_SPEED: f64 = 0.1;

/// How long the wipe's speed blends in at the start of a strip and out at its end (s).
pub const WIPE_BLEND: f64 = 0.25;

/// Execution settings (the force, wipe speed and speed scale are the plan's,
/// [`crate::job::JobSettings`]).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ExecConfig {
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
