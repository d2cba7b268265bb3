//! The test bed wired from the project's crates: the robot models (kin-urdf), the
//! collision world and rules (geom-gjk), the planners (motion-rrt) and the reachability
//! predictors (feasibility-svm), offered to the task planner (tamp-core) through its
//! interfaces. `bench-plan` and `eval-wipe` share it.
//!
//! Two contact allowances, both documented where they are used:
//! - obstacles are modelled [`OBSTACLE_SHRINK`] smaller on every side than they are, so
//!   an obstacle resting on the surface (or one the gripper lifts off it) does not count
//!   as touching it;
//! - the wiper's validators see the surface [`PAD_ALLOWANCE`] lower than it is, so the
//!   pad may touch it while wiping (its contact face has no collision margin); every
//!   other part of the wiper arm keeps its 5 mm margin less this allowance.

use crate::geometry::{StripAdapter, TestbedGeometry};
use anyhow::{Context, Result, anyhow, bail};
use feasibility_svm::ReachPredictor;
use geom_gjk::{RobotCollider, TaskRules, ToolModel};
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::StripConfig;
use motion_rrt::{RrtConnect, RrtConnectConfig};
use nalgebra::Vector3;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;
use tamp_core::planning::BoxSampler;
use tamp_core::{FeasibilityPredictor, Kinematics, MotionPlanner, Pose, Shape};
use tamp_planner::scene::{RobotRole, Scene, WiperTool};
use tamp_planner::{ArmId, ArmModels, TaskSpec};
use tamp_planner::{RuleSwitches, TaskPlan, TaskPlanner, TaskPlannerConfig};

/// How much smaller than the truth obstacles are modelled on every side (m).
pub const OBSTACLE_SHRINK: f64 = 0.001;
/// How much lower than the truth the wiper's validators see the surface (m).
pub const PAD_ALLOWANCE: f64 = 0.003;
/// How much smaller an obstacle is modelled while the gripper reaches for it or backs
/// away from it (m): the hand's 5 mm collision margin plus 1 mm, so the fingers and
/// palm may close in on it as the real hand does.
pub const CONTACT_SHRINK: f64 = 0.006;
/// Height above the surface of the space the wiper needs over a strip, which the
/// gripper arm must keep out of for the strip to be wiped (m).
pub const WIPER_SPACE_HEIGHT: f64 = 0.25;
/// The margin of the robots' collision primitives over the parts they model (m;
/// docs/robots.md): arm capsules, bases, the F/T sensor, the wiper holder, the fingers.
pub const MODEL_MARGIN: f64 = 0.005;
/// Random restarts of one IK call in the task planner.
pub const IK_ATTEMPTS: u32 = 8;

/// One arm of the test bed.
pub struct Arm {
    /// Scene name of the robot.
    pub name: String,
    /// The planning model (the Panda's fingers locked open).
    pub model: Arc<RobotModel>,
    /// Its collision model.
    pub collider: Arc<RobotCollider>,
    /// IK of the tool link.
    pub ik: IkSolver<RobotModel>,
    /// Index of the tool link.
    pub tool_link: usize,
    /// Name of the tool link.
    pub tool_name: String,
    /// The primitives rigidly attached to the tool (hand and fingers, or the wiper).
    pub tool: ToolModel,
    /// Links a held object may touch (the gripper's hand and fingers, from the scene).
    pub touch_links: Vec<String>,
    /// The wiper's pad link (from the scene): checked at its size, without the margin
    /// taken off the other links, since it touches the surface.
    pub pad_link: Option<String>,
    /// The committed reachability model, when present.
    pub predictor: Option<ReachPredictor>,
    /// Base pose in the world.
    pub base: Pose,
    /// Extent of the tool along its own x and y axes (m): for the wiper, the width it
    /// sweeps across a strip and its length along it.
    pub tool_extent: [f64; 2],
}

/// Extent along the tool's x and y axes of the box primitives rigidly attached to the
/// tool link (the pad, its holder), in the tool frame at `q`.
fn tool_extent(
    collider: &RobotCollider,
    model: &RobotModel,
    tool_link: usize,
    q: &[f64],
) -> Result<[f64; 2]> {
    let mut poses = vec![Pose::identity(); model.num_links()];
    model.link_poses(q, &mut poses)?;
    let inv = poses[tool_link].inverse();
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in collider.parts() {
        if !collider.rigidly_attached(p.link, tool_link) {
            continue;
        }
        if let Shape::Box { half_extents: h } = p.collider.shape() {
            let local = inv * poses[p.link] * p.origin;
            for c in 0..8 {
                let corner = nalgebra::Point3::new(
                    if c & 1 == 0 { -h.x } else { h.x },
                    if c & 2 == 0 { -h.y } else { h.y },
                    if c & 4 == 0 { -h.z } else { h.z },
                );
                let w = local * corner;
                for (k, v) in [w.x, w.y].into_iter().enumerate() {
                    lo[k] = lo[k].min(v);
                    hi[k] = hi[k].max(v);
                }
            }
        }
    }
    Ok([0, 1].map(|k| if hi[k] > lo[k] { hi[k] - lo[k] } else { 0.0 }))
}

/// Tool poses of random configurations a reachability model is asked about when it is
/// loaded.
const SANITY_POSES: usize = 200;

/// Whether `p` calls any of [`SANITY_POSES`] tool poses of random configurations (within
/// the joint limits, seeded) feasible: a model that calls every pose the arm reaches
/// infeasible would prune every transition, and the job would time out blaming a strip.
fn predicts_some_reachable(model: &RobotModel, tool_link: usize, p: &ReachPredictor) -> bool {
    use rand::SeedableRng;
    use tamp_core::planning::StateSampler;
    let sampler = BoxSampler::new(model.joint_limits().to_vec());
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
    let mut q = vec![0.0; model.dof()];
    (0..SANITY_POSES).any(|_| {
        sampler.sample(&mut rng, &mut q);
        model
            .link_pose(&q, tool_link)
            .is_ok_and(|pose| p.predict(&pose).feasible)
    })
}

/// The scene with both arms loaded.
pub struct Testbed {
    /// The scene file's contents.
    pub scene: Scene,
    /// The arms, by [`ArmId::index`].
    pub arms: [Arm; 2],
    /// The geometric feasibility rules of the surface and strips.
    pub rules: TaskRules,
}

fn load_arm(scene: &Scene, assets: &Path, role: RobotRole, models_dir: &Path) -> Result<Arm> {
    let spec = scene
        .robot_with_role(role)
        .ok_or_else(|| anyhow!("the scene has no robot with role {role:?}"))?;
    let urdf = spec.urdf_path(assets);
    let loaded = RobotModel::load(&urdf).with_context(|| format!("loading {}", urdf.display()))?;
    let locked: Vec<(&str, f64)> = spec
        .locked_joints
        .iter()
        .map(|(k, v)| (k.as_str(), *v))
        .collect();
    let mut model = loaded.model.clone();
    if !locked.is_empty() {
        model = model
            .with_locked_joints(&locked)
            .with_context(|| format!("locking joints of {}", spec.name))?;
    }
    if model.dof() != spec.home.len() {
        return Err(anyhow!(
            "{}: home has {} values but the planning model has {} joints",
            spec.name,
            spec.home.len(),
            model.dof()
        ));
    }
    let mut geometry = model.geometry();
    geometry.allowed = loaded.geometry.allowed.clone();
    let collider = Arc::new(
        RobotCollider::from_kinematics(model.clone(), &geometry)
            .with_context(|| format!("collision model of {}", spec.name))?,
    );
    let tool_link = model
        .link_index(&spec.tool_link)
        .ok_or_else(|| anyhow!("{}: no tool link `{}`", spec.name, spec.tool_link))?;
    let tool = ToolModel::from_robot(&collider, &spec.tool_link, &spec.home)?;
    let tool_extent = tool_extent(&collider, &model, tool_link, &spec.home)?;
    // few restarts: the task planner samples many targets and an unreachable one
    // should fail fast; a reachable one converges in the first few
    let ik = IkSolver::new(
        model.clone(),
        &spec.tool_link,
        IkConfig::default().with_attempts(IK_ATTEMPTS),
    )?;
    let known = |link: &str, key: &str| -> Result<()> {
        if model.link_index(link).is_none() {
            bail!(
                "{}: `{key}` names `{link}`, which is not a link of {}",
                spec.name,
                urdf.display()
            );
        }
        Ok(())
    };
    let (touch_links, pad_link) = match role {
        RobotRole::Gripper => {
            let g = spec.gripper.as_ref().with_context(|| {
                format!(
                    "{}: the gripper arm needs a `gripper` table (touch_links: the links a held object may touch)",
                    spec.name
                )
            })?;
            for l in &g.touch_links {
                known(l, "gripper.touch_links")?;
            }
            (g.touch_links.clone(), None)
        }
        RobotRole::Wiper => {
            let w = spec.wiper.as_ref().with_context(|| {
                format!(
                    "{}: the wiper arm needs a `wiper` table (pad_link, pad_size, stiffness)",
                    spec.name
                )
            })?;
            known(&w.pad_link, "wiper.pad_link")?;
            (Vec::new(), Some(w.pad_link.clone()))
        }
    };
    let model_file = models_dir.join(format!("{}-reach.json", spec.name));
    let predictor = match std::fs::read_to_string(&model_file) {
        Ok(text) => {
            let p = ReachPredictor::from_json(&text)
                .with_context(|| format!("reading {}", model_file.display()))?;
            if p.model().robot != spec.name {
                bail!(
                    "{}: the model is for robot `{}`, not for the scene's `{}`",
                    model_file.display(),
                    p.model().robot,
                    spec.name
                );
            }
            if !predicts_some_reachable(&model, tool_link, &p) {
                bail!(
                    "{}: the model calls every one of {SANITY_POSES} tool poses the arm reaches \
                     (random configurations) infeasible: it cannot be {}'s (retrain it: \
                     `cargo xtask train-svm`)",
                    model_file.display(),
                    spec.name
                );
            }
            Some(p)
        }
        // an arm without a model plans without the prediction
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => bail!("reading {}: {e}", model_file.display()),
    };
    Ok(Arm {
        name: spec.name.clone(),
        model: Arc::new(model),
        collider,
        ik,
        tool_link,
        tool_name: spec.tool_link.clone(),
        tool,
        touch_links,
        pad_link,
        predictor,
        base: spec.base_pose(),
        tool_extent,
    })
}

impl Testbed {
    /// Loads the scene at `scene_path`, the robots it names and the reachability
    /// models in `models_dir` (`<robot>-reach.json`; an arm without one plans with the
    /// robot-scope rule off).
    pub fn load(scene_path: &Path, models_dir: &Path) -> Result<Self> {
        let scene = Scene::from_file(scene_path)
            .with_context(|| format!("loading scene {}", scene_path.display()))?;
        let assets = scene
            .assets_dir()
            .ok_or_else(|| anyhow!("cannot tell the assets folder of {}", scene_path.display()))?;
        let wiper = load_arm(&scene, &assets, RobotRole::Wiper, models_dir)?;
        let gripper = load_arm(&scene, &assets, RobotRole::Gripper, models_dir)?;
        let rules = crate::world::task_rules(&scene)?;
        Ok(Self {
            scene,
            arms: [wiper, gripper],
            rules,
        })
    }

    /// The arm `id`.
    pub fn arm(&self, id: ArmId) -> &Arm {
        &self.arms[id.index()]
    }

    /// Plans one job with the obstacles grown by `margins` within `timeout` seconds, the
    /// plan re-validated end to end.
    pub fn plan_job(
        &self,
        spec: &TaskSpec,
        strip: &StripAdapter,
        margins: Vector3<f64>,
        timeout: f64,
        rng: &mut impl tamp_core::rand::Rng,
    ) -> std::result::Result<TaskPlan, PlanFailure> {
        let bed = self;
        let geometry = bed
            .geometry_with_margins(spec, margins)
            .map_err(|e| PlanFailure::Setup(format!("{e:#}")))?;
        let config = TaskPlannerConfig {
            timeout: Duration::from_secs_f64(timeout.max(0.1)),
            rules: RuleSwitches::ALL,
            ..Default::default()
        };
        let planner = TaskPlanner::new(spec, bed.arm_models(true), &geometry, strip, config);
        let [mut w, mut g] =
            motion_planners(bed).map_err(|e| PlanFailure::Setup(format!("{e:#}")))?;
        let mut motions: [&mut dyn MotionPlanner; 2] = [&mut w, &mut g];
        planner
            .plan(&mut motions, rng)
            .map_err(PlanFailure::Task)
            .and_then(|p| {
                planner
                    .validate_plan(&p)
                    .map(|()| p)
                    .map_err(|(step, segment)| PlanFailure::Revalidation { step, segment })
            })
    }

    /// Re-validates `plan` (made for `spec`) against the test bed without margins: the
    /// first (step, segment) that collides or does not continue where the last ended.
    pub fn validate_plan(
        &self,
        spec: &TaskSpec,
        plan: &TaskPlan,
    ) -> Result<std::result::Result<(), (usize, usize)>> {
        let geometry = self.geometry(spec)?;
        let strip = self.strip_planner();
        let planner = TaskPlanner::new(
            spec,
            self.arm_models(false),
            &geometry,
            &strip,
            TaskPlannerConfig::default(),
        );
        Ok(planner.validate_plan(plan))
    }

    /// The wiping tool of the wiper arm (pad, stiffness), as the scene gives it.
    pub fn wiper_tool(&self) -> &WiperTool {
        self.scene
            .robot(&self.arm(ArmId::Wiper).name)
            .and_then(|r| r.wiper.as_ref())
            .expect("checked when the test bed was loaded")
    }

    /// The arms as the task planner sees them; `prediction` switches the SVMs on.
    pub fn arm_models(&self, prediction: bool) -> [ArmModels<'_>; 2] {
        ArmId::BOTH.map(|id| {
            let a = self.arm(id);
            ArmModels {
                kinematics: a.model.as_ref(),
                ik: &a.ik,
                tool_link: a.tool_link,
                predictor: if prediction {
                    a.predictor.as_ref().map(|p| p as &dyn FeasibilityPredictor)
                } else {
                    None
                },
            }
        })
    }

    /// The collision side of one job (its obstacles).
    pub fn geometry(&self, spec: &TaskSpec) -> Result<TestbedGeometry<'_>> {
        TestbedGeometry::new(self, spec, Vector3::zeros())
    }

    /// [`Testbed::geometry`] for obstacles known only to within `margins` (m): every
    /// obstacle modelled `margins.x.max(margins.y)` larger in the plane (perception's
    /// accuracy) and `margins.z` taller (the surface model's: a box on a surface 1 cm
    /// higher than believed stands 1 cm taller), in every rule and validator; its bottom
    /// stays where it is, so a placed box still stands on the surface. An obstacle the
    /// hand closes on or lets go of keeps its contact allowance instead.
    pub fn geometry_with_margins(
        &self,
        spec: &TaskSpec,
        margins: Vector3<f64>,
    ) -> Result<TestbedGeometry<'_>> {
        if !margins
            .iter()
            .all(|m| m.is_finite() && *m >= 0.0 && *m < 0.05)
        {
            return Err(anyhow!(
                "planning margins must be in [0, 5 cm), got {margins:?}"
            ));
        }
        TestbedGeometry::new(self, spec, margins)
    }

    /// The constrained strip planner of the wiper.
    pub fn strip_planner(&self) -> StripAdapter {
        let a = self.arm(ArmId::Wiper);
        StripAdapter {
            model: Arc::clone(&a.model),
            tool_link: a.tool_link,
            base: a.base,
            config: StripConfig::default(),
            pad: self.wiper_tool().pad_size,
            width: self.scene.strips().first().map_or(0.0, |s| s.width),
        }
    }
}

/// Why [`Testbed::plan_job`] found no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanFailure {
    /// The task planner's answer: an invalid start, an ungraspable blocker, or a timeout
    /// with its most likely cause (which obstacle, which strip, which rule).
    #[error(transparent)]
    Task(tamp_planner::TaskError),
    /// The plan found fails the end-to-end re-validation.
    #[error("segment {segment} of step {step} fails re-validation")]
    Revalidation {
        /// The step.
        step: usize,
        /// The segment within it.
        segment: usize,
    },
    /// The planner could not be set up (margins, motion planners).
    #[error("{0}")]
    Setup(String),
}

impl PlanFailure {
    /// The failure as JSON: `error` (the message), `kind`, and the typed cause's
    /// fields (`cause`, `obstacle`, `strip`, `arm`, ...).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        use tamp_planner::{FailureCause, TaskError};
        let detail = match self {
            PlanFailure::Task(TaskError::InvalidStart { arm }) => {
                json!({ "kind": "invalid_start", "arm": arm })
            }
            PlanFailure::Task(TaskError::Ungraspable {
                obstacle,
                strip,
                max_width,
            }) => json!({
                "kind": "ungraspable", "obstacle": obstacle, "strip": strip, "max_width_m": max_width,
            }),
            PlanFailure::Task(TaskError::InvalidSpec(e)) => {
                json!({ "kind": "invalid_task", "reason": e.to_string() })
            }
            PlanFailure::Task(TaskError::Timeout { stats, cause }) => {
                let cause = match cause {
                    FailureCause::NoGrasp(o) => json!({ "rule": "no_grasp", "obstacle": o }),
                    FailureCause::GraspBlocked(o) => {
                        json!({ "rule": "object_tool", "obstacle": o })
                    }
                    FailureCause::NoFreePlace(o) => {
                        json!({ "rule": "no_free_place", "obstacle": o })
                    }
                    FailureCause::StripUnreachable(k) => {
                        json!({ "rule": "strip_unreachable", "strip": k })
                    }
                    _ => json!({ "rule": "unknown" }),
                };
                json!({
                    "kind": "timeout", "planning_s": stats.time.as_secs_f64(),
                    "motion_plans": stats.motion_plans, "cause": cause,
                })
            }
            PlanFailure::Task(_) => json!({ "kind": "task" }),
            PlanFailure::Revalidation { step, segment } => {
                json!({ "kind": "revalidation", "step": step, "segment": segment })
            }
            PlanFailure::Setup(_) => json!({ "kind": "setup" }),
        };
        let mut v = detail;
        v["error"] = json!(self.to_string());
        v
    }
}

/// The obstacle mix of a count, (A cubes, B boxes): the paper's 2 A + 1 B at three,
/// then two to one.
pub fn mix(n: u32) -> (u32, u32) {
    match n {
        0 => (0, 0),
        1 => (1, 0),
        2 => (1, 1),
        3 => (2, 1),
        n => (n - n / 3, n / 3),
    }
}

/// The free-motion planners of both arms.
pub fn motion_planners(bed: &Testbed) -> Result<[RrtConnect<BoxSampler>; 2]> {
    let make = |id: ArmId| -> Result<RrtConnect<BoxSampler>> {
        let limits = bed.arm(id).model.joint_limits().to_vec();
        Ok(RrtConnect::new(
            BoxSampler::new(limits),
            RrtConnectConfig::default(),
        )?)
    };
    Ok([make(ArmId::Wiper)?, make(ArmId::Gripper)?])
}

#[cfg(test)]
mod tests {
    use super::mix;

    #[test]
    fn obstacle_mixes_follow_the_paper_then_two_to_one() {
        assert_eq!(mix(0), (0, 0));
        assert_eq!(mix(1), (1, 0));
        assert_eq!(mix(2), (1, 1));
        assert_eq!(mix(3), (2, 1));
        assert_eq!(mix(6), (4, 2));
        assert_eq!(mix(10), (7, 3));
    }
}
