//! The options that `eval-wipe`, `plan` and `execute` share: the test bed and its
//! obstacles, how a job is planned, how a plan is executed and scored.

use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use tamp_planner::known::Detections;
use testbed::bed::Testbed;
use testbed::exec::{Faults, WIPE_SPEED};
use testbed::job::JobSettings;
use testbed::trial::TrialConfig;

/// The test bed, its obstacles and the seed.
#[derive(clap::Args, Debug, Clone)]
pub struct BedArgs {
    /// Scene file (default assets/scenes/testbed.toml).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Folder of the reachability models (default assets/models).
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Detections file (JSON: the obstacles at known poses, as perception hands them
    /// over); replaces the scene's obstacles.
    #[arg(long)]
    pub obstacles: Option<PathBuf>,
    /// Seed of the scenes, the planner and the sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

impl BedArgs {
    /// The scene file asked for.
    pub fn scene_path(&self) -> PathBuf {
        self.scene
            .clone()
            .unwrap_or_else(|| crate::repo_root().join("assets/scenes/testbed.toml"))
    }

    /// Loads the test bed, the detections over its scene.
    pub fn load(&self) -> Result<Testbed> {
        let models = self
            .models
            .clone()
            .unwrap_or_else(|| crate::repo_root().join("assets/models"));
        let mut bed = Testbed::load(&self.scene_path(), &models)?;
        if let Some(p) = &self.obstacles {
            let d = Detections::from_file(p)?;
            bed.scene = bed
                .scene
                .with_detections(d)
                .with_context(|| format!("detections {}", p.display()))?;
        }
        Ok(bed)
    }

    /// Fails unless both arms have a reachability model (planning needs them).
    pub fn require_models(&self, bed: &Testbed) -> Result<()> {
        if bed.arms.iter().any(|a| a.predictor.is_none()) {
            bail!(
                "no reachability model <robot>-reach.json in {} for some arm (run `cargo xtask train-svm`)",
                self.models
                    .clone()
                    .unwrap_or_else(|| crate::repo_root().join("assets/models"))
                    .display()
            );
        }
        Ok(())
    }
}

/// How a job is planned.
#[derive(clap::Args, Debug, Clone)]
pub struct PlanArgs {
    /// Desired normal force (N, at most 50).
    #[arg(long, default_value_t = 10.0)]
    pub force: f64,
    /// Planning timeout per trial (s).
    #[arg(long, default_value_t = 20.0)]
    pub plan_timeout: f64,
    /// Free motions run at this fraction of the joint velocity and acceleration limits
    /// (0.01 to 1).
    #[arg(long, default_value_t = 0.3)]
    pub speed_scale: f64,
    /// Perception error of the obstacles' positions: uniform in +/- this (mm).
    #[arg(long, default_value_t = 0.0)]
    pub pose_error_mm: f64,
    /// Perception error of the obstacles' yaws: uniform in +/- this (deg).
    #[arg(long, default_value_t = 0.0)]
    pub yaw_error_deg: f64,
    /// What the planner allows for not knowing where the obstacles truly are: their
    /// boxes grown by this in the plane (mm; perception's accuracy; at least twice the
    /// largest standard deviation a detection's covariance gives) ...
    #[arg(long, default_value_t = 5.0)]
    pub plan_margin_xy_mm: f64,
    /// ... and by this in height (mm; the surface model's accuracy).
    #[arg(long, default_value_t = 10.0)]
    pub plan_margin_z_mm: f64,
}

impl PlanArgs {
    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if !(self.plan_timeout > 0.0 && self.plan_timeout <= 86_400.0) {
            bail!(
                "--plan-timeout must be in (0, 86400] s, got {}",
                self.plan_timeout
            );
        }
        // bounded up front, so that no run's simulated time runs away (a guarded
        // descent at a tiny speed scale, a force the sponge cannot give)
        if !(self.force > 0.0 && self.force <= 50.0) {
            bail!("--force must be in (0, 50] N, got {}", self.force);
        }
        if !(self.speed_scale >= 0.01 && self.speed_scale <= 1.0) {
            bail!(
                "--speed-scale must be in [0.01, 1], got {}",
                self.speed_scale
            );
        }
        if !((0.0..=20.0).contains(&self.pose_error_mm)
            && (0.0..=20.0).contains(&self.yaw_error_deg))
        {
            bail!("fault sizes out of range: pose error 0..20 mm, yaw error 0..20 deg");
        }
        let m = [self.plan_margin_xy_mm, self.plan_margin_z_mm];
        if !m.iter().all(|x| (0.0..50.0).contains(x)) {
            bail!("plan margins must be in [0, 50) mm, got {m:?}");
        }
        Ok(())
    }
}

/// How a plan is executed and scored.
#[derive(clap::Args, Debug, Clone)]
pub struct RunArgs {
    /// Output folder (default target/<command>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// A trial is complete when it is planned, executed, collision-free and at least
    /// this share of the region is pressed (%).
    #[arg(long, default_value_t = 99.0)]
    pub min_coverage: f64,
    /// The surface is this much higher than the scene (and the planner) says (mm).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub table_error_mm: f64,
    /// F/T sensor noise, standard deviation per axis (N).
    #[arg(long, default_value_t = 0.05)]
    pub ft_noise: f64,
    /// F/T sensor bias on each axis (N).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub ft_bias: f64,
    /// The plants' masses and inertias are (1 + this) x the controllers' models.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub mass_error: f64,
    /// Every fault at the sizes: +/-5 mm, +/-3 deg (when planning), table +1 cm
    /// (use --table-error-mm to pick the sign), F/T bias 0.5 N, plant mass +10 %.
    #[arg(long)]
    pub faults: bool,
    /// Skip the recording (run.mcap).
    #[arg(long)]
    pub no_record: bool,
}

impl RunArgs {
    /// Applies `--faults` to the execution's faults (those left at zero) and checks the
    /// values.
    pub fn resolve(&mut self) -> Result<()> {
        if self.faults {
            if self.table_error_mm == 0.0 {
                self.table_error_mm = 10.0;
            }
            if self.ft_bias == 0.0 {
                self.ft_bias = 0.5;
            }
            if self.mass_error == 0.0 {
                self.mass_error = 0.1;
            }
        }
        if !(0.0..=100.0).contains(&self.min_coverage) {
            bail!(
                "--min-coverage must be in [0, 100] %, got {}",
                self.min_coverage
            );
        }
        if !(self.table_error_mm.abs() < 20.0
            && self.ft_noise >= 0.0
            && self.ft_noise.is_finite()
            && self.ft_bias.is_finite()
            && self.mass_error > -0.9
            && self.mass_error < 10.0)
        {
            bail!(
                "fault sizes out of range: |table error| < 20 mm, F/T noise >= 0, mass error in (-0.9, 10)"
            );
        }
        Ok(())
    }

    /// The output folder, `target/<command>` by default.
    pub fn out_dir(&self, command: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| crate::repo_root().join("target").join(command))
    }
}

/// The trials' configuration from the options (`plan` absent: a plan read from a
/// file, whose settings are its own).
pub fn trial_config(bed: &Testbed, plan: Option<&PlanArgs>, run: Option<&RunArgs>) -> TrialConfig {
    let faults = Faults {
        pose_xy: plan.map_or(0.0, |p| p.pose_error_mm * 1e-3),
        pose_yaw: plan.map_or(0.0, |p| p.yaw_error_deg.to_radians()),
        table_dz: run.map_or(0.0, |r| r.table_error_mm * 1e-3),
        ft_noise: run.map_or(0.0, |r| r.ft_noise),
        ft_bias: run.map_or(0.0, |r| r.ft_bias),
        mass_error: run.map_or(0.0, |r| r.mass_error),
    };
    TrialConfig {
        counts: bed
            .scene
            .obstacles
            .count
            .iter()
            .map(|(k, n)| (k.clone(), *n))
            .collect(),
        plan_timeout: plan.map_or(0.0, |p| p.plan_timeout),
        // at least two standard deviations of the detections' positions in the plane
        margins: plan.map_or(nalgebra::Vector3::zeros(), |p| {
            let xy = (p.plan_margin_xy_mm * 1e-3).max(2.0 * bed.scene.placed_xy_sigma());
            nalgebra::Vector3::new(xy, xy, p.plan_margin_z_mm * 1e-3)
        }),
        settings: JobSettings {
            force_n: plan.map_or(0.0, |p| p.force),
            wipe_speed_m_s: WIPE_SPEED,
            speed_scale: plan.map_or(0.0, |p| p.speed_scale),
        },
        record_hz: 50.0,
        faults,
    }
}
