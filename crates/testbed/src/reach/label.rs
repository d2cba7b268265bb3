//! Labelling a tool pose by planning: IK, a collision-free path from home, the
//! spin about the last joint that the features do not see.

use super::data::LabelledPose;
use super::options::{Spin, TrainOptions};
use anyhow::{Context, Result, bail};
use feasibility_svm::FeatureMap;
use geom_gjk::{ArmChecker, CollisionWorld, RobotCollider};
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::RrtConnect;
use nalgebra::{Matrix6xX, Quaternion, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;
use tamp_core::planning::uniform01;
use tamp_core::{InverseKinematics, Kinematics, MotionPlanner, Pose, Problem, Termination};
use tamp_planner::scene::Scene;

// ---------------------------------------------------------------------------
// Labelling

/// Labels `poses[..n]` again with independent random choices, and once more spun by
/// a random angle about the last joint's axis (a change the features do not see),
/// and prints how often the labels differ: the label noise and the ambiguity of the
/// features, which together bound the accuracy any predictor on them can reach.
pub fn relabel_check(
    robot: &str,
    labeller: &dyn Labeller,
    map: &FeatureMap,
    poses: &[LabelledPose],
    n: usize,
    seed: u64,
) {
    let n = n.min(poses.len());
    let spinner = LastAxisSpin::new(map);
    let flips: Vec<(bool, bool, bool)> = poses[..n]
        .par_iter()
        .enumerate()
        .map(|(idx, p)| {
            let mut rng = sample_rng(seed ^ 0x0e1a_be15, idx as u64);
            let again = labeller.label(&p.pose, &mut rng);
            let spun = spinner.random(&p.pose, &mut rng);
            (p.feasible, again, labeller.label(&spun, &mut rng))
        })
        .collect();
    let count = |f: &dyn Fn(&(bool, bool, bool)) -> bool| flips.iter().filter(|x| f(x)).count();
    let f_to_i = count(&|x| x.0 && !x.1);
    let i_to_f = count(&|x| !x.0 && x.1);
    let spin_f_to_i = count(&|x| x.0 && !x.2);
    let spin_i_to_f = count(&|x| !x.0 && x.2);
    let pct = |a: usize| 100.0 * a as f64 / n.max(1) as f64;
    eprintln!(
        "{robot}: relabelling {n} poses: {f_to_i} feasible -> infeasible, {i_to_f} infeasible -> feasible ({:.2} % differ); \
         spun about the last axis: {spin_f_to_i} feasible -> infeasible, {spin_i_to_f} infeasible -> feasible ({:.2} % differ)",
        pct(f_to_i + i_to_f),
        pct(spin_f_to_i + spin_i_to_f)
    );
}

/// Turns tool poses about the last joint's axis through the last joint's origin: a
/// change the feature map does not see (it leaves the last joint's angle out).
#[derive(Debug, Clone, Copy)]
pub struct LastAxisSpin {
    /// The last joint's frame in the tool frame.
    pub tool_to_last: Pose,
    /// The last joint's axis in its own frame.
    pub axis: nalgebra::Unit<Vector3<f64>>,
}

impl LastAxisSpin {
    /// The spin of `map`'s last joint.
    pub(crate) fn new(map: &FeatureMap) -> Self {
        let spec = map.spec();
        let [w, i, j, k] = spec.tool_to_last_rotation;
        Self {
            tool_to_last: Pose::from_parts(
                Translation3::from(Vector3::from(spec.tool_to_last_translation)),
                UnitQuaternion::from_quaternion(Quaternion::new(w, i, j, k)),
            ),
            axis: nalgebra::Unit::new_normalize(Vector3::from(spec.last_axis)),
        }
    }

    /// `tool_pose` turned by `angle` (rad) about the last joint's axis.
    pub(crate) fn spun(&self, tool_pose: &Pose, angle: f64) -> Pose {
        tool_pose
            * self.tool_to_last
            * UnitQuaternion::from_axis_angle(&self.axis, angle)
            * self.tool_to_last.inverse()
    }

    /// `tool_pose` turned by a uniform random angle in `[0, 2 pi)`.
    fn random(&self, tool_pose: &Pose, rng: &mut Pcg64) -> Pose {
        self.spun(tool_pose, std::f64::consts::TAU * uniform01(rng))
    }
}

/// Decides whether a tool pose (arm base frame) is feasible.
pub trait Labeller: Sync {
    /// Label of `tool_pose`; all random choices from `rng`.
    fn label(&self, tool_pose: &Pose, rng: &mut Pcg64) -> bool;
}

/// The paper's labeller: an IK solution that is free of self-collision, reached from
/// the home configuration by a collision-free RRT-Connect path within a timeout;
/// repeated with fresh random choices up to `passes` times while it fails.
pub struct PlanningLabeller {
    /// The IK solver of the tool link.
    pub ik: IkSolver<RobotModel>,
    /// The arm's collision checker in its world (self-collision and the static scene).
    pub checker: ArmChecker,
    /// Where every labelling plan starts.
    pub home: Vec<f64>,
    /// The arm's joint limits.
    pub limits: Vec<tamp_core::JointLimits>,
    /// IK attempts (random restarts) per pass.
    pub ik_tries: u32,
    /// Passes with fresh random choices before a pose is called infeasible.
    pub passes: u32,
    /// The RRT-Connect timeout of one plan.
    pub timeout: Duration,
    /// `Some` for `--spin free`: every IK try but the very first turns the target
    /// about the last joint's axis by a fresh random angle.
    pub spin: Option<LastAxisSpin>,
}

impl Labeller for PlanningLabeller {
    fn label(&self, tool_pose: &Pose, rng: &mut Pcg64) -> bool {
        use tamp_core::StateValidator;
        let ik = |target: &Pose, home_seed: bool, rng: &mut Pcg64| {
            let seed = home_seed.then_some(self.home.as_slice());
            self.ik
                .solve(target, seed, rng)
                .ok()
                .map(|sol| sol.q)
                .filter(|q| self.checker.is_valid(q))
        };
        let plan = |goal: Vec<f64>, rng: &mut Pcg64| {
            let mut planner = RrtConnect::with_limits(self.limits.clone());
            let problem = Problem {
                start: self.home.clone(),
                goals: vec![goal],
            };
            planner
                .solve(
                    &problem,
                    &self.checker,
                    &Termination::timeout(self.timeout),
                    rng,
                )
                .is_ok()
        };
        label_by_planning(
            tool_pose,
            self.passes,
            self.ik_tries,
            self.spin.as_ref(),
            rng,
            ik,
            plan,
        )
    }
}

/// The labelling loop of [`PlanningLabeller`], generic over IK and planning: up to
/// `passes` attempts, each of up to `ik_tries` IK tries (the first seeded at home:
/// `ik(target, true, rng)`), the first collision-free solution (`Some`) planned to
/// from home (`plan`). With a `spin`, every try but the very first (first pass,
/// first try) aims at the pose turned about the last joint's axis by a fresh random
/// angle: the label says whether the pose is reachable at some angle of the last
/// joint. The first pass draws exactly what a one-pass labeller draws, so a pose
/// feasible with one pass is feasible with any number.
pub fn label_by_planning(
    tool_pose: &Pose,
    passes: u32,
    ik_tries: u32,
    spin: Option<&LastAxisSpin>,
    rng: &mut Pcg64,
    mut ik: impl FnMut(&Pose, bool, &mut Pcg64) -> Option<Vec<f64>>,
    mut plan: impl FnMut(Vec<f64>, &mut Pcg64) -> bool,
) -> bool {
    let mut first_pass = true;
    any_pass(passes, || {
        let mut goal = None;
        for t in 0..ik_tries {
            let target = match spin {
                Some(spin) if !(first_pass && t == 0) => spin.random(tool_pose, rng),
                _ => *tool_pose,
            };
            goal = ik(&target, t == 0, rng);
            if goal.is_some() {
                break;
            }
        }
        first_pass = false;
        goal.is_some_and(|q| plan(q, rng))
    })
}

/// Runs `attempt` until it succeeds, at most `passes` times (at least once).
pub fn any_pass(passes: u32, mut attempt: impl FnMut() -> bool) -> bool {
    (0..passes.max(1)).any(|_| attempt())
}

/// One robot as the trainer needs it.
pub struct RobotSetup {
    /// The robot's feature map (base, encoding).
    pub map: FeatureMap,
    /// Where tool poses are sampled.
    pub ball: SamplingBall,
    /// How poses are labelled.
    pub labeller: PlanningLabeller,
}

/// The feature map of an arm: first joint axis (origin, direction) and the last
/// joint's frame and axis, from the kinematic model at `q`.
pub fn feature_map_of(model: &RobotModel, tool: usize, q: &[f64]) -> Result<FeatureMap> {
    let n = model.dof();
    let first = model.joint_link(0).context("model has no joints")?;
    let last = model.joint_link(n - 1).context("model has no joints")?;
    let mut jac = Matrix6xX::zeros(n);
    model.jacobian(q, first, &mut jac)?;
    let axis0 = Vector3::new(jac[(3, 0)], jac[(4, 0)], jac[(5, 0)]);
    let origin0 = model.link_pose(q, first)?.translation.vector;
    model.jacobian(q, last, &mut jac)?;
    let axis_last_world = Vector3::new(jac[(3, n - 1)], jac[(4, n - 1)], jac[(5, n - 1)]);
    let t_last = model.link_pose(q, last)?;
    let t_tool = model.link_pose(q, tool)?;
    let last_axis = t_last.rotation.inverse() * axis_last_world;
    let tool_to_last = t_tool.inverse() * t_last;
    Ok(FeatureMap::new(
        origin0,
        axis0,
        Vector3::x(),
        tool_to_last,
        last_axis,
    )?)
}

/// Loads robot `name` of `scene` (URDF under `root/assets`), checks its home, and
/// builds its feature map, sampling ball and labeller.
pub fn setup_robot(
    name: &str,
    scene: &Scene,
    root: &Path,
    args: &TrainOptions,
) -> Result<RobotSetup> {
    let spec = scene
        .robot(name)
        .with_context(|| format!("robot `{name}` is not in the scene"))?;
    let assets = root.join("assets");
    let urdf = spec.urdf_path(&assets);
    let loaded =
        RobotModel::load(&urdf).with_context(|| format!("loading `{}`", urdf.display()))?;
    let locked: Vec<(&str, f64)> = spec
        .locked_joints
        .iter()
        .map(|(k, v)| (k.as_str(), *v))
        .collect();
    let model = loaded.model.with_locked_joints(&locked)?;
    let home = spec.home.clone();
    if home.len() != model.dof() {
        bail!(
            "{name}: home has {} joints, the model {}",
            home.len(),
            model.dof()
        );
    }
    let tool = model.link_id(&spec.tool_link)?;
    let map = feature_map_of(&model, tool, &home)?;
    // Reach: farthest tool position from the shoulder (the second joint's origin at
    // home) over random configurations; poses are sampled in a ball 10 % larger.
    let shoulder = model.joint_link(1).context("model has one joint only")?;
    let centre = model.link_pose(&home, shoulder)?.translation.vector;
    let mut rng = Pcg64::seed_from_u64(0x5eed);
    let mut reach: f64 = 0.0;
    let limits = model.joint_limits().to_vec();
    let mut q = vec![0.0; model.dof()];
    for _ in 0..4000 {
        for (v, l) in q.iter_mut().zip(&limits) {
            *v = l.lower + uniform01(&mut rng) * l.span();
        }
        let p = model.link_pose(&q, tool)?.translation.vector;
        reach = reach.max((p - centre).norm());
    }
    let kin: Arc<dyn Kinematics> = Arc::new(model.clone());
    let collider = Arc::new(RobotCollider::new(kin, &loaded.geometry)?);
    let mut world = CollisionWorld::new();
    let id = world.add_robot(name, collider, Pose::identity(), &home)?;
    let checker = world.checker(id)?;
    {
        use tamp_core::StateValidator;
        if !checker.is_valid(&home) {
            bail!("{name}: the home configuration is in self-collision");
        }
    }
    let ik = IkSolver::new(
        model,
        &spec.tool_link,
        IkConfig::default().with_attempts(20),
    )?;
    let spin = (args.spin == Spin::Free).then(|| LastAxisSpin::new(&map));
    Ok(RobotSetup {
        map,
        ball: SamplingBall {
            centre,
            radius: 1.1 * reach,
        },
        labeller: PlanningLabeller {
            ik,
            checker,
            home,
            limits,
            ik_tries: args.ik_tries(),
            passes: args.label_passes,
            timeout: Duration::from_millis(args.plan_timeout_ms),
            spin,
        },
    })
}

/// The RNG of sample `index` of stream `seed` (independent of thread scheduling).
pub fn sample_rng(seed: u64, index: u64) -> Pcg64 {
    Pcg64::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ index)
}

/// The ball tool positions are sampled in (base frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplingBall {
    /// Centre (m).
    pub centre: Vector3<f64>,
    /// Radius (m).
    pub radius: f64,
}

/// A random tool pose: position uniform in the ball, orientation uniform (Shoemake).
pub fn sample_pose(ball: &SamplingBall, rng: &mut Pcg64) -> Pose {
    let SamplingBall { centre, radius } = *ball;
    let p = loop {
        let v = Vector3::new(
            2.0 * uniform01(rng) - 1.0,
            2.0 * uniform01(rng) - 1.0,
            2.0 * uniform01(rng) - 1.0,
        );
        if v.norm_squared() <= 1.0 {
            break centre + radius * v;
        }
    };
    let (u1, u2, u3) = (uniform01(rng), uniform01(rng), uniform01(rng));
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    let q = Quaternion::new(
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    );
    Pose::from_parts(Translation3::from(p), UnitQuaternion::from_quaternion(q))
}
