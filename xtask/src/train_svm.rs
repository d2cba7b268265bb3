//! `cargo xtask train-svm`: samples tool poses in and beyond each arm's workspace,
//! labels them by planning from home (IK, then a collision-free RRT-Connect with a
//! short timeout), trains the reachability SVMs (encoding comparison and a
//! coarse-to-fine cross-validated grid search), writes `assets/models/<robot>-reach.json`
//! and prints / writes Table 1.
//!
//! Labelling is resumable: every finished sample is appended to
//! `<data-dir>/<robot>-labels-s<seed>[-p<passes>].csv` (poses depend only on the seed
//! and the sample index), and a rerun labels only what is missing.

use anyhow::{Context, Result, bail};
use clap::Args as ClapArgs;
use feasibility_svm::{
    Accuracies, AnswerPath, Encoding, EncodingScore, FEATURE_VERSION, FeatureMap, Kernel,
    MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelFile, ReachPredictor, Scaler, TrainingInfo,
};
use geom_gjk::{ArmChecker, CollisionWorld, RobotCollider};
use indicatif::{ProgressBar, ProgressStyle};
use kin_urdf::{IkConfig, IkSolver, RobotModel};
use motion_rrt::RrtConnect;
use nalgebra::{Matrix6xX, Quaternion, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_pcg::Pcg64;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};
use svm_train::{
    Confusion, Dataset, GridPoint, GridSearch, HoldoutPoint, HoldoutResult, HoldoutSearch,
    SvcParams, pick_best, train, train_edited,
};
use tamp_core::planning::uniform01;
use tamp_core::scene::Scene;
use tamp_core::{InverseKinematics, Kinematics, MotionPlanner, Pose, Problem, Termination};

/// Arguments of `train-svm`.
#[derive(ClapArgs, Debug, Clone)]
pub struct Args {
    /// Which robot(s): indy7, panda or all.
    #[arg(long, default_value = "all")]
    pub robot: String,
    /// Training poses per robot (with --test-only: fresh poses to test on).
    #[arg(long, default_value_t = 20_000)]
    pub samples: usize,
    /// Held-out test poses per robot.
    #[arg(long, default_value_t = 5_000)]
    pub test: usize,
    /// More training poses, drawn after the test poses of the stream: the training
    /// set grows and the test set (the `--test` poses after the first `--samples`)
    /// stays the same.
    #[arg(long, default_value_t = 0)]
    pub extra_samples: usize,
    /// Seed of the pose sampler, the labeller and the folds.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where the models and table1.json go.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Where the labelled poses (resumable) and the CSV datasets go.
    #[arg(long)]
    pub data_dir: Option<PathBuf>,
    /// Label fresh poses and report the committed model's accuracy; no training.
    #[arg(long)]
    pub test_only: bool,
    /// Samples used for the encoding comparison and the coarse grid (the fine grid
    /// runs on the whole training set).
    #[arg(long, default_value_t = 5_000)]
    pub cv_subsample: usize,
    /// Cross-validation folds.
    #[arg(long, default_value_t = 3)]
    pub folds: usize,
    /// Encodings compared by cross-validation on the subsample (all by default).
    #[arg(long, value_delimiter = ',', value_parser = parse_encoding,
          default_value = "raw,sin_cos,relative_sin_cos,axis_vector,cartesian")]
    pub encodings: Vec<Encoding>,
    /// Weights of the azimuth columns tried (on the CV subsample) for the encoding
    /// that scored best unweighted; the best weight is folded into the scaler.
    #[arg(long, value_delimiter = ',', default_value = "1,0.5,0.25")]
    pub azimuth_weights: Vec<f64>,
    /// Largest log2 C of the coarse grid (refinement may go one step beyond). Very
    /// large C with a wide kernel gives huge, cancelling coefficients: thousands of
    /// bounded support vectors, and sums the f32 fast path cannot follow exactly.
    #[arg(long, default_value_t = 10.0)]
    pub max_log2_c: f64,
    /// Samples (a prefix of the training set) for the fine grid; the final model is
    /// trained on the whole set.
    #[arg(long, default_value_t = usize::MAX)]
    pub fine_subsample: usize,
    /// RRT-Connect timeout per pose (ms).
    #[arg(long, default_value_t = 200)]
    pub plan_timeout_ms: u64,
    /// Collision-free IK solutions tried per pose and pass (default: 8 with
    /// `--spin free`, whose tries also search the last joint's angle: with 4, 0.35 %
    /// of 2000 Panda poses changed label when spun, with 8 0.10 %, as many as a plain
    /// relabelling changes; 4 with `--spin fixed`, the old labels).
    #[arg(long)]
    pub ik_tries: Option<u32>,
    /// Independent labelling attempts per pose (IK tries + RRT-Connect each); a pose
    /// is feasible when any attempt reaches it. A found plan proves feasibility, so
    /// the labeller's only error is a missed plan, and each pass removes some of
    /// those. Labels of different pass counts go to different files.
    #[arg(long, default_value_t = 3)]
    pub label_passes: u32,
    /// What a label means. `free`: the pose is reachable at SOME angle of the last
    /// joint (the first IK try takes the pose as given, every further try and pass
    /// turns it about the last joint's axis by a fresh random angle), which is what
    /// the 5-D features describe: they leave that angle out. `fixed`: reachable as
    /// given (the labels before this option; their files keep their names).
    #[arg(long, value_enum, default_value_t = Spin::Free)]
    pub spin: Spin,
    /// Diagnostic: label the first N test poses again with other random choices and
    /// report how often the labels differ (the label noise that bounds accuracy).
    #[arg(long, default_value_t = 0)]
    pub relabel_check: usize,
    /// Label and write the CSV datasets (`<data-dir>/<robot>-{train,test}.csv`), no
    /// training.
    #[arg(long)]
    pub label_only: bool,
    /// Edit the training set: drop the samples the first model misclassifies and
    /// train the final model on the rest (same C, gamma times
    /// --edit-gamma-factor). Far fewer support vectors, smaller coefficients.
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub edit: bool,
    /// Candidates (encoding and azimuth weight) of the coarse stage that get a fine
    /// grid on --fine-subsample samples; the best fine cross-validated accuracy wins.
    #[arg(long, default_value_t = 2)]
    pub fine_candidates: usize,
    /// Factor on gamma for the edited model's training. 2 was chosen on a held-out
    /// slice of the training data (the last 10k of 150k Panda poses): the edited
    /// model at gamma x 2 had half the support vectors of gamma x 1 (1669 vs 3194)
    /// and the same accuracy (98.51 vs 98.46 %; unedited 98.47 %, 7003 SVs).
    #[arg(long, default_value_t = 2.0)]
    pub edit_gamma_factor: f64,
    /// Held-out selection: the last N training poses are held out, each candidate
    /// around the fine grid's pick is trained (and edited, with --edit) on the rest
    /// and scored on them, the best within --max-sv is trained on the whole set.
    /// 0: the fine grid's pick is trained directly. Cross-validation on a subsample
    /// favours wide kernels that underfit the whole set.
    #[arg(long, default_value_t = 0)]
    pub holdout: usize,
    /// Rows (a prefix) the held-out candidates are trained on; 0: all but the
    /// held-out slice.
    #[arg(long, default_value_t = 0)]
    pub holdout_fit: usize,
    /// Offsets (log2) added to the fine grid's log2 gamma for the held-out selection
    /// (with --holdout-gamma-absolute: the log2 gammas themselves).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0,1,2"
    )]
    pub holdout_log2_gamma: Vec<f64>,
    /// --holdout-log2-gamma lists log2 gammas, not offsets (the inputs are
    /// standardised, so a gamma means about the same width in every encoding).
    #[arg(long)]
    pub holdout_gamma_absolute: bool,
    /// Offsets (log2) added to the fine grid's log2 C for the held-out selection.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        default_value = "0"
    )]
    pub holdout_log2_c: Vec<f64>,
    /// Support-vector budget of the held-out selection (prediction time grows with
    /// the support vectors: about 2,200 keep the median under 2 us on this machine).
    #[arg(long, default_value_t = 2200)]
    pub max_sv: usize,
}

/// The label definition (`--spin`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spin {
    /// Reachable at some angle of the last joint.
    Free,
    /// Reachable as given.
    Fixed,
}

impl Spin {
    /// IK tries per pose and pass unless `--ik-tries` says otherwise.
    pub fn default_ik_tries(self) -> u32 {
        match self {
            Spin::Free => 8,
            Spin::Fixed => 4,
        }
    }
}

impl Args {
    /// IK tries per pose and pass (`--ik-tries`, else the spin's default).
    pub fn ik_tries(&self) -> u32 {
        self.ik_tries.unwrap_or(self.spin.default_ik_tries())
    }
}

fn parse_encoding(s: &str) -> Result<Encoding, String> {
    Encoding::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = Encoding::ALL.iter().map(|e| e.name()).collect();
        format!("unknown encoding `{s}` (one of {})", names.join(", "))
    })
}

// ---------------------------------------------------------------------------
// Labelling

/// Labels `poses[..n]` again with independent random choices, and once more spun by
/// a random angle about the last joint's axis (a change the features do not see),
/// and prints how often the labels differ: the label noise and the ambiguity of the
/// features, which together bound the accuracy any predictor on them can reach.
fn relabel_check(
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
struct LastAxisSpin {
    /// The last joint's frame in the tool frame.
    tool_to_last: Pose,
    /// The last joint's axis in its own frame.
    axis: nalgebra::Unit<Vector3<f64>>,
}

impl LastAxisSpin {
    /// The spin of `map`'s last joint.
    fn new(map: &FeatureMap) -> Self {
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
    fn spun(&self, tool_pose: &Pose, angle: f64) -> Pose {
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
    ik: IkSolver<RobotModel>,
    checker: ArmChecker,
    home: Vec<f64>,
    limits: Vec<tamp_core::JointLimits>,
    ik_tries: u32,
    passes: u32,
    timeout: Duration,
    /// `Some` for `--spin free`: every IK try but the very first turns the target
    /// about the last joint's axis by a fresh random angle.
    spin: Option<LastAxisSpin>,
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
fn label_by_planning(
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
fn any_pass(passes: u32, mut attempt: impl FnMut() -> bool) -> bool {
    (0..passes.max(1)).any(|_| attempt())
}

/// One robot as the trainer needs it.
struct RobotSetup {
    map: FeatureMap,
    /// Centre and radius of the sampling ball (base frame).
    centre: Vector3<f64>,
    radius: f64,
    labeller: PlanningLabeller,
}

/// The feature map of an arm: first joint axis (origin, direction) and the last
/// joint's frame and axis, from the kinematic model at `q`.
fn feature_map_of(model: &RobotModel, tool: usize, q: &[f64]) -> Result<FeatureMap> {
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

fn setup_robot(name: &str, scene: &Scene, args: &Args) -> Result<RobotSetup> {
    let spec = scene
        .robot(name)
        .with_context(|| format!("robot `{name}` is not in the scene"))?;
    let assets = crate::repo_root().join("assets");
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
        centre,
        radius: 1.1 * reach,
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
fn sample_rng(seed: u64, index: u64) -> Pcg64 {
    Pcg64::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ index)
}

/// A random tool pose: position uniform in the ball, orientation uniform (Shoemake).
fn sample_pose(centre: &Vector3<f64>, radius: f64, rng: &mut Pcg64) -> Pose {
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

/// The resumable label file
/// `<dir>/<robot>-<kind>-s<seed>[-p<passes>][-t<ik tries>][-spin].csv`: one-pass
/// labels keep the name they had before passes existed, fixed-spin labels with the
/// default 4 IK tries the name they had before `--spin` and `--ik-tries` were part
/// of it, so files of different label definitions never mix.
fn labels_file(dir: &Path, robot: &str, kind: &str, args: &Args) -> PathBuf {
    let passes = if args.label_passes > 1 {
        format!("-p{}", args.label_passes)
    } else {
        String::new()
    };
    let tries = if args.ik_tries() == args.spin.default_ik_tries() {
        String::new()
    } else {
        format!("-t{}", args.ik_tries())
    };
    let spin = match args.spin {
        Spin::Free => "-spin",
        Spin::Fixed => "",
    };
    dir.join(format!(
        "{robot}-{kind}-s{}{passes}{tries}{spin}.csv",
        args.seed
    ))
}

/// Training and test poses of a labelled stream: the first `samples` and everything
/// after the test poses (`--extra-samples`) train, the `test` poses after the first
/// `samples` test, so the test set stays the same when the training set grows.
fn split_poses(
    poses: &[LabelledPose],
    samples: usize,
    test: usize,
) -> (Vec<LabelledPose>, &[LabelledPose]) {
    let first = samples.min(poses.len());
    let test_end = samples.saturating_add(test).min(poses.len());
    let mut train = poses[..first].to_vec();
    train.extend_from_slice(&poses[test_end..]);
    (train, &poses[first..test_end])
}

/// A labelled pose as stored in the resumable file.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LabelledPose {
    pose: Pose,
    feasible: bool,
}

const LABEL_HEADER: &str = "index,x,y,z,qw,qx,qy,qz,label";

fn read_labels(path: &Path) -> Result<BTreeMap<u64, LabelledPose>> {
    let mut out = BTreeMap::new();
    if !path.is_file() {
        return Ok(out);
    }
    let f = std::fs::File::open(path)?;
    for (k, line) in std::io::BufReader::new(f).lines().enumerate() {
        let line = line?;
        if k == 0 || line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        // A torn last line (interrupted write) is skipped, not an error.
        if cells.len() != 9 {
            continue;
        }
        let nums: Option<Vec<f64>> = cells[1..8].iter().map(|c| c.parse().ok()).collect();
        let (Ok(index), Some(n), Ok(label)) =
            (cells[0].parse::<u64>(), nums, cells[8].parse::<u8>())
        else {
            continue;
        };
        // Written from a unit quaternion with round-trip precision: keep it as is.
        let q = UnitQuaternion::new_unchecked(Quaternion::new(n[3], n[4], n[5], n[6]));
        out.insert(
            index,
            LabelledPose {
                pose: Pose::from_parts(Translation3::new(n[0], n[1], n[2]), q),
                feasible: label == 1,
            },
        );
    }
    Ok(out)
}

/// Labels samples `range` of stream `seed` (resuming from `path`) and returns them in
/// index order.
fn label_range(
    robot: &str,
    centre: &Vector3<f64>,
    radius: f64,
    labeller: &dyn Labeller,
    seed: u64,
    range: std::ops::Range<u64>,
    path: &Path,
) -> Result<Vec<LabelledPose>> {
    let mut done = read_labels(path)?;
    let todo: Vec<u64> = range.clone().filter(|i| !done.contains_key(i)).collect();
    if !todo.is_empty() {
        let new_file = !path.is_file();
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .with_context(|| format!("opening `{}`", path.display()))?;
        if new_file {
            writeln!(file, "{LABEL_HEADER}")?;
        }
        let bar = ProgressBar::new(todo.len() as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} ({per_sec}, eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_prefix(format!("labelling {robot}"));
        for chunk in todo.chunks(512) {
            let labelled: Vec<(u64, LabelledPose)> = chunk
                .par_iter()
                .map(|&i| {
                    let mut rng = sample_rng(seed, i);
                    let pose = sample_pose(centre, radius, &mut rng);
                    let feasible = labeller.label(&pose, &mut rng);
                    bar.inc(1);
                    (i, LabelledPose { pose, feasible })
                })
                .collect();
            let mut text = String::new();
            for (i, l) in &labelled {
                let t = l.pose.translation.vector;
                let q = l.pose.rotation;
                text.push_str(&format!(
                    "{i},{},{},{},{},{},{},{},{}\n",
                    t.x,
                    t.y,
                    t.z,
                    q.w,
                    q.i,
                    q.j,
                    q.k,
                    u8::from(l.feasible)
                ));
            }
            file.write_all(text.as_bytes())?;
            file.flush()?;
            done.extend(labelled);
        }
        bar.finish_and_clear();
    }
    Ok(range.filter_map(|i| done.get(&i).copied()).collect())
}

fn to_dataset(map: &FeatureMap, poses: &[LabelledPose]) -> Result<Dataset> {
    Ok(Dataset::new(
        poses.iter().map(|p| map.features(&p.pose)).collect(),
        poses.iter().map(|p| p.feasible).collect(),
    )?)
}

// ---------------------------------------------------------------------------
// Training and reporting

/// One row of Table 1.
#[derive(Debug, Clone, Serialize)]
pub struct TableRow {
    /// Robot name.
    pub robot: String,
    /// Feasible-class accuracy on the test set.
    pub feasible_acc: f64,
    /// Infeasible-class accuracy on the test set.
    pub infeasible_acc: f64,
    /// Overall accuracy on the test set.
    pub all_acc: f64,
    /// Training samples.
    pub n_train: usize,
    /// Test samples.
    pub n_test: usize,
    /// Support vectors.
    pub n_sv: usize,
    /// Training time of the final model (s).
    pub train_s: f64,
    /// Median prediction time per pose (ns), pose to label, fast path.
    pub predict_ns_median: f64,
    /// Mean prediction time per pose (ns), reference-path answers included.
    pub predict_ns_mean: f64,
    /// Test poses whose answer came from the f64 reference path (the fast path's
    /// error bound straddled the threshold).
    pub reference_fallbacks: usize,
    /// With `--spin free`: the accuracy on the same poses' fixed-spin labels, where
    /// a label file of that definition holds them all.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixed_spin_acc: Option<Accuracies>,
}

/// With `--spin free`: the predictor's accuracy on the fixed-spin labels of
/// `poses` (indices `first..`), read from that definition's label file `kind` when
/// it holds every one of them (the same sampler stream draws the same poses), and
/// printed; `None` otherwise.
fn fixed_spin_accuracy(
    robot: &str,
    p: &ReachPredictor,
    data_dir: &Path,
    kind: &str,
    args: &Args,
    first: u64,
    poses: &[LabelledPose],
) -> Result<Option<Accuracies>> {
    if args.spin == Spin::Fixed {
        return Ok(None);
    }
    let fixed_args = Args {
        spin: Spin::Fixed,
        ..args.clone()
    };
    let path = labels_file(data_dir, robot, kind, &fixed_args);
    let fixed = read_labels(&path)?;
    let mut old = Vec::with_capacity(poses.len());
    for (i, lp) in (first..).zip(poses) {
        match fixed.get(&i) {
            Some(f) if (f.pose.translation.vector - lp.pose.translation.vector).norm() < 1e-9 => {
                old.push(*f)
            }
            _ => return Ok(None),
        }
    }
    let acc = evaluate(p, &old).acc;
    eprintln!(
        "{robot}: on the fixed-spin labels of the same {} poses (`{}`, {} labels differ): all {:.2} %, feasible {:.2} %, infeasible {:.2} %",
        old.len(),
        path.display(),
        old.iter()
            .zip(poses)
            .filter(|(a, b)| a.feasible != b.feasible)
            .count(),
        100.0 * acc.all_acc,
        100.0 * acc.feasible_acc,
        100.0 * acc.infeasible_acc
    );
    Ok(Some(acc))
}

#[derive(Debug, Serialize)]
struct Table {
    robots: Vec<TableRow>,
}

/// Encoding comparison and grid search on a subsample, then the weight of the best
/// encoding's azimuth columns on the same subsample, fine grid on (a prefix of) the
/// whole set, final training on all of it. Returns the model file (without test
/// figures) and the training time.
fn train_model(
    robot: &str,
    map: &FeatureMap,
    train_set: &Dataset,
    args: &Args,
) -> Result<(ModelFile, f64)> {
    let base = SvcParams::new(1.0, 1.0).cache_mb(200.0).check()?;
    let n_sub = args.cv_subsample.min(train_set.len());
    let sub = train_set.subset(&(0..n_sub).collect::<Vec<_>>());
    let coarse = GridSearch {
        log2_c: [1.0, 3.0, 5.0, 7.0, 9.0, 11.0]
            .into_iter()
            .filter(|&c| c <= args.max_log2_c)
            .collect(),
        log2_gamma: vec![-6.0, -4.0, -2.0, 0.0, 2.0],
        folds: args.folds,
        refine_rounds: 1,
        refine_step: 1.0,
        seed: args.seed,
    };
    // Scaled (and azimuth-weighted) design matrix of a data set.
    let design = |set: &Dataset, enc: Encoding, w: f64| -> Result<(Vec<f64>, Scaler)> {
        let mut x = set.encode(enc);
        let mut weights = vec![1.0; enc.dim()];
        for &k in enc.azimuth_columns() {
            weights[k] = w;
        }
        let scaler = Scaler::fit(&x, enc.dim())?.weighted(&weights)?;
        x.chunks_mut(enc.dim()).for_each(|r| scaler.apply(r));
        Ok((x, scaler))
    };
    let search = |enc: Encoding, w: f64| -> Result<(Encoding, f64, GridPoint)> {
        let t0 = Instant::now();
        let (x, _) = design(&sub, enc, w)?;
        let r = coarse.run(&x, enc.dim(), &sub.labels, &base)?;
        eprintln!(
            "{robot}: encoding {:<16} azimuth weight {w:<4} cv accuracy {:.4} at C = 2^{}, gamma = 2^{} ({} points, {:.1} s)",
            enc.name(),
            r.best.cv_accuracy,
            r.best.log2_c,
            r.best.log2_gamma,
            r.evaluated.len(),
            t0.elapsed().as_secs_f64()
        );
        Ok((enc, w, r.best))
    };
    let mut scores = Vec::new();
    for &enc in &args.encodings {
        scores.push(search(enc, 1.0)?);
    }
    let pick = |scores: &[(Encoding, f64, GridPoint)]| {
        scores
            .iter()
            .copied()
            .reduce(|a, b| {
                if b.2.cv_accuracy > a.2.cv_accuracy {
                    b
                } else {
                    a
                }
            })
            .context("no encoding")
    };
    // Azimuth weights for the best unweighted encoding that has azimuth columns.
    let with_azimuth: Vec<(Encoding, f64, GridPoint)> = scores
        .iter()
        .copied()
        .filter(|s| !s.0.azimuth_columns().is_empty())
        .collect();
    if let Ok((enc, _, _)) = pick(&with_azimuth) {
        for &w in &args.azimuth_weights {
            if w != 1.0 {
                scores.push(search(enc, w)?);
            }
        }
    }
    // The best few of the coarse stage each get a fine grid on the larger sample
    // (a small sample favours wide kernels and can misorder close candidates).
    let mut ranked = scores.clone();
    ranked.sort_by(|a, b| b.2.cv_accuracy.total_cmp(&a.2.cv_accuracy));
    let n_fine = args.fine_subsample.min(train_set.len());
    let mut fine_all: Vec<(Encoding, f64, GridPoint)> = Vec::new();
    for &(enc, weight, best) in ranked.iter().take(args.fine_candidates.max(1)) {
        let (x, _) = design(train_set, enc, weight)?;
        let t0 = Instant::now();
        let fine = GridSearch {
            log2_c: vec![best.log2_c],
            log2_gamma: vec![best.log2_gamma],
            folds: args.folds,
            refine_rounds: 1,
            refine_step: 0.5,
            seed: args.seed,
        }
        .run(
            &x[..n_fine * enc.dim()],
            enc.dim(),
            &train_set.labels[..n_fine],
            &base,
        )?;
        eprintln!(
            "{robot}: fine grid for {} (azimuth weight {weight}) on {n_fine} samples: cv accuracy {:.4} at C = 2^{}, gamma = 2^{} ({:.1} s)",
            enc.name(),
            fine.best.cv_accuracy,
            fine.best.log2_c,
            fine.best.log2_gamma,
            t0.elapsed().as_secs_f64()
        );
        fine_all.push((enc, weight, fine.best));
    }
    let best_fine = pick(&fine_all)?;
    // Held out: every fine candidate (encoding and weight) with its offsets, scored
    // at (nearly) the final size; the best within the SV budget across all of them.
    let (enc, weight, log2_c, log2_gamma, holdout_note) = if args.holdout > 0 {
        let mut all: Vec<(Encoding, f64, HoldoutPoint)> = Vec::new();
        for &(enc, w, fine) in &fine_all {
            let (x, _) = design(train_set, enc, w)?;
            let r = holdout_stage(robot, enc, w, &x, &train_set.labels, &fine, &base, args)?;
            all.extend(r.evaluated.into_iter().map(|p| (enc, w, p)));
        }
        let points: Vec<HoldoutPoint> = all.iter().map(|a| a.2.clone()).collect();
        let (enc, w, best) = all
            .get(pick_best(&points, args.max_sv))
            .cloned()
            .context("no held-out candidate")?;
        eprintln!(
            "{robot}: held-out pick {} (azimuth weight {w}), C = 2^{}, gamma = 2^{}: accuracy {:.4}, {} SVs",
            enc.name(),
            best.log2_c,
            best.log2_gamma,
            best.accuracy.all_acc,
            best.n_sv
        );
        let scores: Vec<String> = all
            .iter()
            .map(|(e, w, p)| {
                format!(
                    "{} w{w} 2^{}/2^{}: {:.4} ({} SVs)",
                    e.name(),
                    p.log2_c,
                    p.log2_gamma,
                    p.accuracy.all_acc,
                    p.n_sv
                )
            })
            .collect();
        let n_fit = holdout_fit_size(train_set.len(), args)?;
        let note = format!(
            "; encoding, C and gamma chosen on the last {} training poses held out (each \
             candidate trained on the first {n_fit}{}, at most {} SVs; encoding weight C/gamma: \
             accuracy): {}; the pick retrained on all",
            args.holdout,
            if args.edit { ", edited" } else { "" },
            args.max_sv,
            scores.join(", ")
        );
        (enc, w, best.log2_c, best.log2_gamma, note)
    } else {
        let (enc, w, f) = best_fine;
        (enc, w, f.log2_c, f.log2_gamma, String::new())
    };
    let fine = best_fine.2;
    let (x, scaler) = design(train_set, enc, weight)?;
    let params = base.with_c_gamma(log2_c.exp2(), log2_gamma.exp2())?;
    let t0 = Instant::now();
    let (model, edit_note) = if args.edit {
        let second = base.with_c_gamma(params.c(), params.gamma() * args.edit_gamma_factor)?;
        let e = train_edited(&x, enc.dim(), &train_set.labels, &params, &second)?;
        let note = format!(
            "; edited: the first model ({} SVs) misclassified {} of {} training samples, \
             the final model was trained on the rest at gamma x {}",
            e.first.n_sv(),
            train_set.len() - e.kept.len(),
            train_set.len(),
            args.edit_gamma_factor
        );
        eprintln!(
            "{robot}: edited: {} SVs -> {} SVs ({} samples dropped)",
            e.first.n_sv(),
            e.model.n_sv(),
            train_set.len() - e.kept.len()
        );
        (e.model, note)
    } else {
        (
            train(&x, enc.dim(), &train_set.labels, &params)?,
            String::new(),
        )
    };
    let train_s = t0.elapsed().as_secs_f64();
    let predicted: Vec<bool> = x.chunks(enc.dim()).map(|r| model.predict(r)).collect();
    let train_acc = Confusion::from_labels(&train_set.labels, &predicted).accuracies();
    let svm = model.to_rbf_svm()?;
    let file = ModelFile {
        format: MODEL_FORMAT.into(),
        format_version: MODEL_FORMAT_VERSION,
        robot: robot.into(),
        feature_version: FEATURE_VERSION,
        encoding: enc,
        feature_map: map.spec().clone(),
        scaler,
        kernel: Kernel::Rbf { gamma: svm.gamma() },
        support_vectors: svm
            .support_vectors()
            .chunks(enc.dim())
            .map(<[f64]>::to_vec)
            .collect(),
        coefficients: svm.coef().to_vec(),
        bias: svm.bias(),
        threshold: 0.0,
        training: TrainingInfo {
            set_hash: train_set.hash(),
            n_train: train_set.len(),
            c: params.c(),
            class_weights: params.class_weights(),
            cv_accuracy: Some(fine.cv_accuracy),
            train: Some(train_acc),
            test: None,
            encoding_scores: scores
                .iter()
                .map(|(e, w, b)| EncodingScore {
                    encoding: *e,
                    cv_accuracy: b.cv_accuracy,
                    c: b.c(),
                    gamma: b.gamma(),
                    azimuth_weight: *w,
                })
                .collect(),
            train_s: Some(train_s),
            notes: format!(
                "labels: IK ({} collision-free tries, 20 restarts) + RRT-Connect from home, \
                 {} ms timeout, up to {} passes, self-collision only, {}; poses uniform in a ball of 1.1x reach \
                 about the shoulder, uniform orientation; sampler seed {}; \
                 encodings and azimuth weights compared by {}-fold CV on {} samples, \
                 azimuth weight {} (folded into the scaler), fine grid on {} samples for each of the {} best coarse candidates, the best by fine CV kept",
                args.ik_tries(),
                args.plan_timeout_ms,
                args.label_passes,
                match args.spin {
                    Spin::Free =>
                        "feasible at some angle of the last joint (every IK try but the first turns the pose about its axis by a random angle)",
                    Spin::Fixed => "feasible as sampled (the last joint's angle fixed by the pose)",
                },
                args.seed,
                args.folds,
                n_sub,
                weight,
                n_fine,
                args.fine_candidates
            ) + &holdout_note
                + &edit_note,
        },
    };
    Ok((file, train_s))
}

/// Rows the held-out selection trains on: the first `--holdout-fit` (all but the
/// held-out slice when 0 or larger).
fn holdout_fit_size(n: usize, args: &Args) -> Result<usize> {
    let avail = n
        .checked_sub(args.holdout)
        .filter(|&k| k > 0)
        .with_context(|| format!("--holdout {} leaves no training poses of {n}", args.holdout))?;
    Ok(if args.holdout_fit == 0 {
        avail
    } else {
        args.holdout_fit.min(avail)
    })
}

/// The held-out selection (`--holdout`) for one encoding: candidates around its
/// fine grid's pick trained on the first rows of `x` (see [`holdout_fit_size`]),
/// scored on the last `args.holdout` rows.
#[allow(clippy::too_many_arguments)]
fn holdout_stage(
    robot: &str,
    enc: Encoding,
    weight: f64,
    x: &[f64],
    labels: &[bool],
    fine: &GridPoint,
    base: &svm_train::SvcValidParams,
    args: &Args,
) -> Result<HoldoutResult> {
    let dim = enc.dim();
    let n_fit = holdout_fit_size(labels.len(), args)?;
    let n_val = labels.len() - args.holdout;
    let mut candidates = Vec::new();
    for &dc in &args.holdout_log2_c {
        for &dg in &args.holdout_log2_gamma {
            let g0 = if args.holdout_gamma_absolute {
                0.0
            } else {
                fine.log2_gamma
            };
            candidates.push((fine.log2_c + dc, g0 + dg));
        }
    }
    let search = HoldoutSearch {
        candidates,
        edit_gamma_factor: args.edit.then_some(args.edit_gamma_factor),
        max_sv: args.max_sv,
    };
    let t0 = Instant::now();
    let r = search.run(
        &x[..n_fit * dim],
        &labels[..n_fit],
        &x[n_val * dim..],
        &labels[n_val..],
        dim,
        base,
    )?;
    for p in &r.evaluated {
        eprintln!(
            "{robot}: held out {} ({} w{weight}, trained on {n_fit}): C = 2^{}, gamma = 2^{}: accuracy {:.4} (feasible {:.4}), {} SVs",
            args.holdout,
            enc.name(),
            p.log2_c,
            p.log2_gamma,
            p.accuracy.all_acc,
            p.accuracy.feasible_acc,
            p.n_sv
        );
    }
    eprintln!(
        "{robot}: held-out search for {} took {:.1} s",
        enc.name(),
        t0.elapsed().as_secs_f64()
    );
    Ok(r)
}

/// What [`evaluate`] measures.
struct Evaluation {
    acc: Accuracies,
    /// Median and mean time per prediction (pose to label), ns.
    ns_median: f64,
    ns_mean: f64,
    /// Labels on which the predictor's answer differs from the f64 reference path.
    disagree: usize,
    /// Answers the fast path left to the reference path (its error bound straddled
    /// the threshold).
    fallbacks: usize,
}

/// Accuracies of a predictor on a labelled set, its time per prediction (pose to
/// label), how often it differs from the f64 reference and how often the
/// reference path answered.
fn evaluate(p: &ReachPredictor, poses: &[LabelledPose]) -> Evaluation {
    let mut times = Vec::with_capacity(poses.len());
    let mut predicted = Vec::with_capacity(poses.len());
    let (mut disagree, mut fallbacks) = (0, 0);
    for lp in poses {
        let t0 = Instant::now();
        let (pred, path) = p.predict_certified(std::hint::black_box(&lp.pose));
        times.push(t0.elapsed().as_nanos() as f64);
        predicted.push(pred.feasible);
        fallbacks += usize::from(path == AnswerPath::Reference);
        if (p.decision_reference(&lp.pose) > p.threshold()) != pred.feasible {
            disagree += 1;
        }
    }
    let ns_mean = times.iter().sum::<f64>() / times.len().max(1) as f64;
    times.sort_by(f64::total_cmp);
    let ns_median = times.get(times.len() / 2).copied().unwrap_or(f64::NAN);
    let truth: Vec<bool> = poses.iter().map(|l| l.feasible).collect();
    Evaluation {
        acc: Confusion::from_labels(&truth, &predicted).accuracies(),
        ns_median,
        ns_mean,
        disagree,
        fallbacks,
    }
}

fn print_table(rows: &[TableRow]) {
    println!(
        "{:<8} {:>9} {:>11} {:>8} {:>8} {:>7} {:>6} {:>9} {:>12} {:>10} {:>9}",
        "robot",
        "feasible",
        "infeasible",
        "all",
        "n_train",
        "n_test",
        "n_sv",
        "train_s",
        "predict_ns",
        "mean_ns",
        "fallback"
    );
    for r in rows {
        println!(
            "{:<8} {:>8.2}% {:>10.2}% {:>7.2}% {:>8} {:>7} {:>6} {:>9.2} {:>12.0} {:>10.0} {:>9}",
            r.robot,
            100.0 * r.feasible_acc,
            100.0 * r.infeasible_acc,
            100.0 * r.all_acc,
            r.n_train,
            r.n_test,
            r.n_sv,
            r.train_s,
            r.predict_ns_median,
            r.predict_ns_mean,
            r.reference_fallbacks
        );
    }
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    let robots: Vec<&str> = match args.robot.as_str() {
        "all" => vec!["indy7", "panda"],
        "indy7" => vec!["indy7"],
        "panda" => vec!["panda"],
        other => bail!("unknown robot `{other}` (indy7, panda or all)"),
    };
    let root = crate::repo_root();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("assets/models"));
    let data_dir = args
        .data_dir
        .clone()
        .unwrap_or_else(|| root.join("target/train-svm"));
    std::fs::create_dir_all(&out)?;
    std::fs::create_dir_all(&data_dir)?;
    let scene = Scene::from_file(root.join("assets/scenes/testbed.toml"))?;
    let mut rows = Vec::new();
    for name in robots {
        let setup = setup_robot(name, &scene, &args)?;
        eprintln!(
            "{name}: sampling ball radius {:.3} m about {:?}",
            setup.radius,
            setup.centre.as_slice()
        );
        let model_path = out.join(format!("{name}-reach.json"));
        if args.test_only {
            let text = std::fs::read_to_string(&model_path)
                .with_context(|| format!("reading `{}`", model_path.display()))?;
            let predictor = ReachPredictor::from_json(&text)?;
            // A stream of its own: fresh poses, not the training ones.
            let stream = args.seed ^ 0x7e57_0000_0000_0000;
            let t0 = Instant::now();
            let poses = label_range(
                name,
                &setup.centre,
                setup.radius,
                &setup.labeller,
                stream,
                0..args.samples as u64,
                &labels_file(&data_dir, name, "labels-test", &args),
            )?;
            eprintln!(
                "{name}: {} poses labelled in {:.1} s",
                poses.len(),
                t0.elapsed().as_secs_f64()
            );
            let ev = evaluate(&predictor, &poses);
            eprintln!(
                "{name}: answers differ from the f64 reference on {} of {} labels; the reference path answered {}",
                ev.disagree,
                poses.len(),
                ev.fallbacks
            );
            let fixed_spin_acc =
                fixed_spin_accuracy(name, &predictor, &data_dir, "labels-test", &args, 0, &poses)?;
            let acc = &ev.acc;
            rows.push(TableRow {
                robot: name.into(),
                feasible_acc: acc.feasible_acc,
                infeasible_acc: acc.infeasible_acc,
                all_acc: acc.all_acc,
                n_train: predictor.model().training.n_train,
                n_test: poses.len(),
                n_sv: predictor.n_sv(),
                train_s: predictor.model().training.train_s.unwrap_or(f64::NAN),
                predict_ns_median: ev.ns_median,
                predict_ns_mean: ev.ns_mean,
                reference_fallbacks: ev.fallbacks,
                fixed_spin_acc,
            });
            continue;
        }
        let total = (args.samples + args.test + args.extra_samples) as u64;
        let t0 = Instant::now();
        let poses = label_range(
            name,
            &setup.centre,
            setup.radius,
            &setup.labeller,
            args.seed,
            0..total,
            &labels_file(&data_dir, name, "labels", &args),
        )?;
        eprintln!(
            "{name}: {} poses labelled ({:.1} % feasible) in {:.1} s (resumed samples included)",
            poses.len(),
            100.0 * poses.iter().filter(|p| p.feasible).count() as f64 / poses.len().max(1) as f64,
            t0.elapsed().as_secs_f64()
        );
        let (train_poses, test_poses) = split_poses(&poses, args.samples, args.test);
        let (train_poses, test_poses) = (train_poses.as_slice(), test_poses);
        if args.relabel_check > 0 {
            relabel_check(
                name,
                &setup.labeller,
                &setup.map,
                test_poses,
                args.relabel_check,
                args.seed,
            );
        }
        let train_set = to_dataset(&setup.map, train_poses)?;
        let test_set = to_dataset(&setup.map, test_poses)?;
        let csv_encoding = Some(Encoding::AxisVector);
        train_set.write_csv_file(&data_dir.join(format!("{name}-train.csv")), csv_encoding)?;
        test_set.write_csv_file(&data_dir.join(format!("{name}-test.csv")), csv_encoding)?;
        if args.label_only {
            continue;
        }
        let (mut file, train_s) = train_model(name, &setup.map, &train_set, &args)?;
        let predictor = ReachPredictor::from_model(file.clone())?;
        let ev = evaluate(&predictor, test_poses);
        eprintln!(
            "{name}: answers differ from the f64 reference on {} of {} test labels; the reference path answered {}",
            ev.disagree,
            test_poses.len(),
            ev.fallbacks
        );
        let fixed_spin_acc = fixed_spin_accuracy(
            name,
            &predictor,
            &data_dir,
            "labels",
            &args,
            args.samples as u64,
            test_poses,
        )?;
        let acc = &ev.acc;
        file.training.test = Some(acc.clone());
        std::fs::write(&model_path, file.to_json()?)?;
        eprintln!("{name}: wrote {}", model_path.display());
        rows.push(TableRow {
            robot: name.into(),
            feasible_acc: acc.feasible_acc,
            infeasible_acc: acc.infeasible_acc,
            all_acc: acc.all_acc,
            n_train: train_set.len(),
            n_test: test_set.len(),
            n_sv: predictor.n_sv(),
            train_s,
            predict_ns_median: ev.ns_median,
            predict_ns_mean: ev.ns_mean,
            reference_fallbacks: ev.fallbacks,
            fixed_spin_acc,
        });
    }
    if args.label_only {
        return Ok(());
    }
    print_table(&rows);
    let table_path = out.join(if args.test_only {
        "table1-test-only.json"
    } else {
        "table1.json"
    });
    std::fs::write(
        &table_path,
        serde_json::to_string_pretty(&Table { robots: rows })?,
    )?;
    eprintln!("wrote {}", table_path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feasible when the tool is within 0.8 m of the origin.
    struct BallLabeller;
    impl Labeller for BallLabeller {
        fn label(&self, p: &Pose, _rng: &mut Pcg64) -> bool {
            p.translation.vector.norm() < 0.8
        }
    }

    #[test]
    fn labelling_resumes_without_relabelling_and_is_deterministic() -> Result<()> {
        let dir = std::env::temp_dir().join(format!("train-svm-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let path = dir.join("labels.csv");
        let _ = std::fs::remove_file(&path);
        let c = Vector3::zeros();
        let first = label_range("t", &c, 1.2, &BallLabeller, 3, 0..300, &path)?;
        let again = label_range("t", &c, 1.2, &BallLabeller, 3, 0..500, &path)?;
        assert_eq!(again.len(), 500);
        for (a, b) in again[..300].iter().zip(&first) {
            assert_eq!(a.feasible, b.feasible);
            assert!((a.pose.translation.vector - b.pose.translation.vector).norm() < 1e-15);
            assert!(a.pose.rotation.angle_to(&b.pose.rotation) < 1e-12);
        }
        let lines = std::fs::read_to_string(&path)?.lines().count();
        assert_eq!(lines, 501, "header + 500 samples, none labelled twice");
        let fresh = dir.join("fresh.csv");
        let _ = std::fs::remove_file(&fresh);
        let direct = label_range("t", &c, 1.2, &BallLabeller, 3, 0..500, &fresh)?;
        for (a, b) in direct.iter().zip(&again) {
            assert_eq!(a.feasible, b.feasible);
            assert!((a.pose.translation.vector - b.pose.translation.vector).norm() < 1e-12);
        }
        let _ = std::fs::remove_dir_all(&dir);
        Ok(())
    }

    /// Tool poses of random collision-free configurations are reachable: the
    /// labeller must call (nearly) all of them feasible.
    #[test]
    fn labeller_accepts_poses_of_valid_configurations() -> Result<()> {
        use tamp_core::StateValidator;
        let root = crate::repo_root();
        let scene = Scene::from_file(root.join("assets/scenes/testbed.toml"))?;
        let args = Args {
            robot: "indy7".into(),
            samples: 0,
            test: 0,
            extra_samples: 0,
            seed: 1,
            out: None,
            data_dir: None,
            test_only: false,
            cv_subsample: 0,
            folds: 3,
            azimuth_weights: vec![1.0],
            fine_subsample: usize::MAX,
            max_log2_c: 10.0,
            encodings: Encoding::ALL.to_vec(),
            plan_timeout_ms: 200,
            ik_tries: Some(4),
            label_passes: 1,
            spin: Spin::Fixed,
            relabel_check: 0,
            label_only: false,
            edit: true,
            fine_candidates: 2,
            edit_gamma_factor: 1.0,
            holdout: 0,
            holdout_fit: 0,
            holdout_gamma_absolute: false,
            holdout_log2_gamma: vec![0.0],
            holdout_log2_c: vec![0.0],
            max_sv: 2200,
        };
        for name in ["indy7", "panda"] {
            let setup = setup_robot(name, &scene, &args)?;
            let lab = &setup.labeller;
            let model = lab.ik.model();
            let tool = lab.ik.tool();
            let mut rng = Pcg64::seed_from_u64(11);
            let (mut n, mut ok) = (0, 0);
            let mut q = vec![0.0; model.dof()];
            while n < 400 {
                for (v, l) in q.iter_mut().zip(&lab.limits) {
                    *v = l.lower + uniform01(&mut rng) * l.span();
                }
                if !lab.checker.is_valid(&q) {
                    continue;
                }
                n += 1;
                let pose = model.link_pose(&q, tool)?;
                if lab.label(&pose, &mut rng) {
                    ok += 1;
                }
            }
            eprintln!("{name}: {ok} of {n} reachable poses labelled feasible");
            assert!(
                ok * 100 >= n * 97,
                "{name}: {ok} of {n} reachable poses labelled feasible"
            );
        }
        Ok(())
    }

    /// A toy IK that reaches a pose only when the tool's x axis points up (z > 0.05):
    /// the given pose (x axis horizontal) is reachable only at another angle of the
    /// last joint, whose axis is the tool's y axis through a point 0.1 m along z.
    /// `free` labels it feasible, `fixed` infeasible; spun targets keep the last
    /// joint's position and the features; labels and draws repeat for a seed.
    #[test]
    fn free_spin_labels_poses_reachable_at_another_angle_of_the_last_joint() -> Result<()> {
        let tool_to_last = Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.1),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        );
        let map = FeatureMap::new(
            Vector3::zeros(),
            Vector3::z(),
            Vector3::x(),
            tool_to_last,
            Vector3::z(),
        )?;
        let spin = LastAxisSpin::new(&map);
        let up = |p: &Pose| (p.rotation * Vector3::x()).z > 0.05;
        let given = Pose::translation(0.5, 0.1, 0.3);
        let upright = Pose::from_parts(
            Translation3::new(0.5, 0.1, 0.3),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -1.0),
        );
        assert!(!up(&given) && up(&upright));
        let last = map.last_joint_pose(&given).translation.vector;
        let f0 = map.features(&given).to_array();
        // Label with the toy IK, recording every target it was asked for.
        let label = |pose: &Pose, spin: Option<&LastAxisSpin>, seed: u64| {
            let mut targets: Vec<Pose> = Vec::new();
            let mut rng = sample_rng(seed, 0);
            let ok = label_by_planning(
                pose,
                3,
                8,
                spin,
                &mut rng,
                |t, _home, _rng| {
                    targets.push(*t);
                    up(t).then(Vec::new)
                },
                |_q, _rng| true,
            );
            (ok, targets)
        };
        for seed in 0..50 {
            let (free, targets) = label(&given, Some(&spin), seed);
            assert!(free, "seed {seed}: reachable at another spin");
            assert!(targets.len() >= 2, "the first try takes the pose as given");
            assert!(targets[0].translation.vector == given.translation.vector);
            assert!(targets[0].rotation.angle_to(&given.rotation) < 1e-12);
            for t in &targets {
                let p = map.last_joint_pose(t).translation.vector;
                assert!(
                    (p - last).norm() < 1e-12,
                    "spun about the last joint's origin"
                );
                for (a, b) in map.features(t).to_array().iter().zip(f0) {
                    assert!((a - b).abs() < 1e-9, "the features do not see the spin");
                }
            }
            assert!(
                targets[1..]
                    .iter()
                    .any(|t| t.rotation.angle_to(&given.rotation) > 1e-3),
                "further tries are spun"
            );
            let (fixed, targets) = label(&given, None, seed);
            assert!(!fixed, "seed {seed}: not reachable as given");
            assert_eq!(
                targets.len(),
                24,
                "3 passes x 8 tries, all at the given pose"
            );
            assert!(
                targets
                    .iter()
                    .all(|t| t.rotation.angle_to(&given.rotation) < 1e-12)
            );
            // A pose reachable as given: one IK call under both definitions.
            assert_eq!(label(&upright, Some(&spin), seed).1.len(), 1);
            assert_eq!(label(&upright, None, seed).1.len(), 1);
            // Deterministic for a seed: the same label from the same draws.
            let (again, targets_again) = label(&given, Some(&spin), seed);
            let (_, targets) = label(&given, Some(&spin), seed);
            assert!(again);
            assert_eq!(targets, targets_again);
        }
        // A spin by 2 pi is the identity, by pi/2 turns the tool's x axis up.
        let full = spin.spun(&given, std::f64::consts::TAU);
        assert!(full.rotation.angle_to(&given.rotation) < 1e-9);
        assert!(
            up(&spin.spun(&given, std::f64::consts::FRAC_PI_2))
                != up(&spin.spun(&given, -std::f64::consts::FRAC_PI_2))
        );
        Ok(())
    }

    #[test]
    fn passes_stop_at_the_first_success_and_name_their_files() {
        for (passes, succeed_at, want, calls) in [
            (3, 2, true, 2),
            (3, 9, false, 3),
            (0, 1, true, 1),
            (0, 2, false, 1),
        ] {
            let mut n = 0;
            let got = any_pass(passes, || {
                n += 1;
                n == succeed_at
            });
            assert_eq!(
                (got, n),
                (want, calls),
                "passes {passes}, success at {succeed_at}"
            );
        }
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            args: Args,
        }
        let mut args = <Cli as clap::Parser>::parse_from(["train-svm", "--seed", "4"]).args;
        assert_eq!(args.label_passes, 3);
        let dir = Path::new("d");
        assert_eq!(
            labels_file(dir, "panda", "labels", &args),
            dir.join("panda-labels-s4-p3-spin.csv")
        );
        let fixed = <Cli as clap::Parser>::parse_from(["train-svm", "--spin", "fixed"]).args;
        assert_eq!(
            labels_file(dir, "panda", "labels", &fixed),
            dir.join("panda-labels-s1-p3.csv")
        );
        args.label_passes = 1;
        assert_eq!(args.spin, Spin::Free);
        assert_eq!(args.ik_tries(), 8);
        assert_eq!(
            labels_file(dir, "panda", "labels", &args),
            dir.join("panda-labels-s4-spin.csv")
        );
        args.ik_tries = Some(4);
        assert_eq!(
            labels_file(dir, "panda", "labels", &args),
            dir.join("panda-labels-s4-t4-spin.csv")
        );
        // Fixed spin with 4 tries: the names the old labels have.
        args.spin = Spin::Fixed;
        assert_eq!(
            labels_file(dir, "panda", "labels", &args),
            dir.join("panda-labels-s4.csv")
        );
        args.ik_tries = None;
        assert_eq!(args.ik_tries(), 4);
        args.label_passes = 3;
        assert_eq!(
            labels_file(dir, "panda", "labels-test", &args),
            dir.join("panda-labels-test-s4-p3.csv")
        );
    }

    /// `--holdout` takes negative offsets, refuses to hold out everything, trains
    /// on `--holdout-fit` rows and scores every candidate (the fine pick plus the
    /// offsets), the wide kernel worse on the synthetic shell.
    #[test]
    fn holdout_stage_scores_the_offsets() -> Result<()> {
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            args: Args,
        }
        let mut args = <Cli as clap::Parser>::parse_from([
            "train-svm",
            "--holdout",
            "400",
            "--holdout-log2-gamma",
            "-8,0",
            "--holdout-log2-c",
            "-1,0",
        ])
        .args;
        assert_eq!(args.holdout_log2_gamma, vec![-8.0, 0.0]);
        let data = svm_train::synthetic::reach_shell(1200, 5);
        let enc = Encoding::AxisVector;
        let x = data.encode(enc);
        let fine = GridPoint {
            log2_c: 6.0,
            log2_gamma: 0.0,
            cv_accuracy: 0.9,
        };
        let base = SvcParams::new(1.0, 1.0).check()?;
        let r = holdout_stage("t", enc, 1.0, &x, &data.labels, &fine, &base, &args)?;
        let got: Vec<(f64, f64)> = r
            .evaluated
            .iter()
            .map(|p| (p.log2_c, p.log2_gamma))
            .collect();
        assert_eq!(got, vec![(5.0, -8.0), (5.0, 0.0), (6.0, -8.0), (6.0, 0.0)]);
        assert_eq!(
            r.best().log2_gamma,
            0.0,
            "gamma 2^-8 is far too wide for the shell"
        );
        assert!(r.evaluated.iter().all(|p| p.accuracy.n == 400));
        assert_eq!(holdout_fit_size(1200, &args)?, 800);
        args.holdout_gamma_absolute = true;
        let fine_wide = GridPoint {
            log2_gamma: -5.0,
            ..fine
        };
        let r = holdout_stage("t", enc, 1.0, &x, &data.labels, &fine_wide, &base, &args)?;
        let got: Vec<f64> = r.evaluated.iter().map(|p| p.log2_gamma).collect();
        assert_eq!(got, vec![-8.0, 0.0, -8.0, 0.0], "absolute, not offsets");
        args.holdout_fit = 300;
        assert_eq!(holdout_fit_size(1200, &args)?, 300);
        args.holdout = 1200;
        assert!(holdout_stage("t", enc, 1.0, &x, &data.labels, &fine, &base, &args).is_err());
        Ok(())
    }

    #[test]
    fn extra_samples_train_and_leave_the_test_set_alone() {
        let poses: Vec<LabelledPose> = (0..10)
            .map(|i| LabelledPose {
                pose: Pose::translation(f64::from(i), 0.0, 0.0),
                feasible: i % 2 == 0,
            })
            .collect();
        let x = |p: &[LabelledPose]| -> Vec<f64> {
            p.iter().map(|l| l.pose.translation.vector.x).collect()
        };
        let (train, test) = split_poses(&poses, 4, 2);
        assert_eq!(x(&train), vec![0.0, 1.0, 2.0, 3.0, 6.0, 7.0, 8.0, 9.0]);
        assert_eq!(x(test), vec![4.0, 5.0]);
        let (train, test) = split_poses(&poses[..6], 4, 2);
        assert_eq!(x(&train), vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(x(test), vec![4.0, 5.0]);
        let (train, test) = split_poses(&poses[..3], 4, 2);
        assert_eq!((train.len(), test.len()), (3, 0));
    }

    #[test]
    fn sampled_poses_fill_the_ball() {
        let mut rng = sample_rng(1, 0);
        let c = Vector3::new(0.0, 0.0, 0.3);
        let mut inside_half = 0;
        for _ in 0..4000 {
            let p = sample_pose(&c, 1.0, &mut rng);
            let d = (p.translation.vector - c).norm();
            assert!(d <= 1.0 + 1e-12);
            assert!((p.rotation.norm() - 1.0).abs() < 1e-12);
            if d < 0.5 {
                inside_half += 1;
            }
        }
        // Uniform in volume: 1/8 of the samples within half the radius.
        assert!(
            (inside_half as f64 / 4000.0 - 0.125).abs() < 0.03,
            "{inside_half}"
        );
    }

    #[test]
    fn feature_map_of_the_indy7_puts_the_first_axis_on_base_z() -> Result<()> {
        let root = crate::repo_root();
        let loaded = RobotModel::load(root.join("assets/robots/indy7/indy7.urdf"))?;
        let model = loaded.model;
        let tool = model.link_id("wiper_pad")?;
        let q = vec![0.1; model.dof()];
        let map = feature_map_of(&model, tool, &q)?;
        let s = map.spec();
        assert!((Vector3::from(s.axis_direction) - Vector3::z()).norm() < 1e-9);
        // The last joint's frame from the tool pose equals the link pose.
        let last = model.joint_link(model.dof() - 1).context("joint")?;
        let t_tool = model.link_pose(&q, tool)?;
        let t_last = model.link_pose(&q, last)?;
        let got = map.last_joint_pose(&t_tool);
        assert!((got.translation.vector - t_last.translation.vector).norm() < 1e-9);
        // Features are unchanged by the last joint's own angle.
        let mut q2 = q.clone();
        q2[model.dof() - 1] += 1.0;
        let f1 = map.features(&t_tool);
        let f2 = map.features(&model.link_pose(&q2, tool)?);
        for (a, b) in f1.to_array().iter().zip(f2.to_array()) {
            assert!((a - b).abs() < 1e-9, "{f1:?} {f2:?}");
        }
        Ok(())
    }
}
