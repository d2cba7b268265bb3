//! The task planner: a random tree over task states whose transitions are pruned by
//! feasibility rules before any motion is planned (the paper's Algorithm 1).
//!
//! Each iteration picks a node (with probability [`TaskPlannerConfig::greedy`] one of
//! the most advanced nodes, otherwise any node uniformly), picks a transition that
//! applies there and samples its continuous variables (grasp mode, tilt and slide;
//! place x, y and yaw; wipe direction). The enabled rules then run in order, cheapest
//! first, stopping at the first that fails: the swept box over a strip, the object /
//! tool collision at the target, and the robot-scope reachability prediction. Only a
//! transition that passes them all is motion-planned (IK, then a free motion and, for
//! a wipe, the constrained strip motion); a node is added when the motion is found,
//! and the search stops at the first state with every strip wiped, or at the timeout.
//!
//! Where grasps of an obstacle that blocks a strip keep failing the object / tool rule
//! (its neighbours leave the open fingers no room), expansions may also try a push
//! ([`Transition::Push`]): the hand comes down behind that obstacle (or a neighbour),
//! one finger moves in to touch its face, the hand pushes it a few centimetres along
//! the surface in a sampled direction (the obstacle carried, attached at the contact)
//! and backs off. Its rules: the end pose free and on the surface (the place rule),
//! the hand clear of the rest at the start and end of the push, reachability.

use crate::grasp::{GraspMode, GraspParams, grasp_modes, grasp_pose};
use crate::interfaces::{StripPlanner, TaskGeometry};
use crate::spec::{ArmId, TaskSpec};
use crate::state::{ObstacleState, TaskState, Transition};
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use std::time::{Duration, Instant};
use tamp_core::planning::{
    MotionCheck, MotionPlanner, MotionValidator, Problem, Termination, uniform01,
};
use tamp_core::{FeasibilityPredictor, InverseKinematics, Kinematics, Pose};

mod motion;
mod prune;
mod push;
mod rules;
mod sampling;
#[cfg(test)]
mod tests;

/// One arm as the planner uses it: kinematics, IK of its tool and, optionally, a
/// reachability predictor (robot-scope rule). Poses given to `ik` and `predictor` are
/// in the arm's base frame.
#[derive(Clone, Copy)]
pub struct ArmModels<'a> {
    /// Kinematic model (base frame = the model's root).
    pub kinematics: &'a dyn Kinematics,
    /// IK of the tool link.
    pub ik: &'a dyn InverseKinematics,
    /// Index of the tool link in `kinematics`.
    pub tool_link: usize,
    /// Reachability predictor for tool poses, if any.
    pub predictor: Option<&'a dyn FeasibilityPredictor>,
}

/// Which feasibility rules run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RuleSwitches {
    /// The 5 cm swept box over a strip (wipe, place).
    pub swept_box: bool,
    /// Object / tool collision at the transition's target.
    pub object_tool: bool,
    /// Reachability prediction of the tool pose.
    pub robot_scope: bool,
}

impl RuleSwitches {
    /// Every rule on.
    pub const ALL: RuleSwitches = RuleSwitches {
        swept_box: true,
        object_tool: true,
        robot_scope: true,
    };
    /// Every rule off (the paper's "without prediction").
    pub const NONE: RuleSwitches = RuleSwitches {
        swept_box: false,
        object_tool: false,
        robot_scope: false,
    };
}

/// Planner settings. Per-motion limits are iteration caps (so that a plan is the same
/// for a seed on any machine) with a wall-clock safety net.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskPlannerConfig {
    /// Whole-job timeout.
    pub timeout: Duration,
    /// Iteration cap of one free motion plan (250: the motions the search needs are
    /// found in far fewer, and a transition that needs more is better retried with
    /// other variables than planned for long; on the test bed a failing plan at 1500
    /// iterations cost up to 1 s).
    pub motion_iterations: u64,
    /// Wall-clock safety net of one free motion plan (paper: 1 s).
    pub motion_timeout: Duration,
    /// Wall-clock limit of one constrained strip motion (paper: 2 s; the Cartesian
    /// strategy answers in about a millisecond, the fallback rarely needs more).
    pub strip_timeout: Duration,
    /// Iteration cap of one constrained strip motion's fallback planner.
    pub strip_iterations: u64,
    /// Valid IK solutions collected as the goal set of one motion.
    pub ik_goals: usize,
    /// IK calls tried per target.
    pub ik_attempts: usize,
    /// Probability of expanding one of the most advanced nodes.
    pub greedy: f64,
    /// Rules that run.
    pub rules: RuleSwitches,
    /// Cap on the number of tree nodes.
    pub max_nodes: usize,
    /// Whether push transitions are sampled (only where grasps of an obstacle that
    /// blocks a strip keep failing the object / tool rule, see [`Transition::Push`]).
    pub push: bool,
    /// Height of the tool point above the surface while pushing (m). Panda: 3 cm puts
    /// the fingertips 1.7 cm above the surface, below a 5 cm box's centre of mass.
    pub push_height: f64,
    /// Distance in the plane from the tool point to the pushing finger's axis, along
    /// the tool's +y (m). Panda, fingers locked open: 4 cm opening plus 1.13 cm.
    pub push_finger_offset: f64,
    /// Radius of the pushing finger in the plane (m; Panda: 1.7 cm without margin).
    pub push_finger_radius: f64,
    /// Range of the push distance (m).
    pub push_distance: [f64; 2],
    /// A wipe's targets are fixed (the strip does not move), so a reachability
    /// prediction that calls them unreachable would prune that wipe forever: after
    /// this many such prunes of one strip the next wipe of it is motion-planned
    /// without the prediction (and again after as many more), so that a wrong
    /// prediction costs time, never the plan. 0: never.
    pub prediction_retry: u64,
    /// Whether a found plan is pruned ([`TaskPlanner::prune`]): moves and pushes of
    /// obstacles that block no strip, where the plan stays valid without them.
    pub prune: bool,
}

impl Default for TaskPlannerConfig {
    fn default() -> Self {
        Self {
            timeout: Duration::from_secs(10),
            motion_iterations: 250,
            motion_timeout: Duration::from_secs(5),
            strip_timeout: Duration::from_millis(200),
            strip_iterations: 2000,
            ik_goals: 2,
            ik_attempts: 2,
            greedy: 0.7,
            rules: RuleSwitches::ALL,
            max_nodes: 100_000,
            push: true,
            push_height: 0.03,
            push_finger_offset: 0.0513,
            push_finger_radius: 0.017,
            push_distance: [0.02, 0.06],
            prediction_retry: 8,
            prune: true,
        }
    }
}

/// How often a rule ran and pruned, and the time it took.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RuleStats {
    /// Times the rule was evaluated.
    pub runs: u64,
    /// Times it rejected the transition.
    pub prunes: u64,
    /// Total time spent in it.
    pub time: Duration,
}

/// Statistics of one planning run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TaskStats {
    /// Transitions sampled.
    pub sampled: u64,
    /// Transitions that passed the rules and were motion-planned.
    pub motion_plans: u64,
    /// Motion plans that found a motion.
    pub motion_successes: u64,
    /// Tree nodes (the root included).
    pub nodes: usize,
    /// Swept-box rule.
    pub swept_box: RuleStats,
    /// Object / tool rule.
    pub object_tool: RuleStats,
    /// Robot-scope rule.
    pub robot_scope: RuleStats,
    /// Wipes motion-planned without the prediction after
    /// [`TaskPlannerConfig::prediction_retry`] prunes of their strip by it.
    pub prediction_retries: u64,
    /// Steps the pruning took out of the plan found.
    pub pruned_steps: usize,
    /// Time in motion planning (IK, free and constrained motions).
    pub motion_time: Duration,
    /// Motion planning per transition kind, in the order grasp, place, wipe, home.
    pub per_kind: [KindStats; 4],
    /// Motion planning of pushes.
    pub push: KindStats,
    /// Whole planning time.
    pub time: Duration,
}

/// Motion planning of one transition kind.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KindStats {
    /// Motion plans tried.
    pub tried: u64,
    /// Motion plans found.
    pub found: u64,
    /// Time spent in them.
    pub time: Duration,
}

/// What a segment of the plan does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SegmentKind {
    /// A free motion (nothing held).
    Transit,
    /// A motion carrying obstacle `obstacle`.
    Transfer {
        /// The held obstacle.
        obstacle: usize,
    },
    /// The gripper's straight approach to a grasp of `obstacle`.
    Reach {
        /// The obstacle about to be grasped.
        obstacle: usize,
    },
    /// The gripper's straight retreat after placing `obstacle`.
    Release {
        /// The obstacle just placed.
        obstacle: usize,
    },
    /// The wiper descends from hover onto the start of `strip`.
    Approach {
        /// The strip.
        strip: usize,
    },
    /// The constrained motion along `strip`, in contact.
    Wipe {
        /// The strip.
        strip: usize,
    },
    /// The wiper lifts off at the end of `strip`.
    Retreat {
        /// The strip.
        strip: usize,
    },
}

impl SegmentKind {
    /// Its name as the plan file writes it: "transit", "transfer", "reach", "release",
    /// "approach", "wipe" or "retreat".
    pub fn name(&self) -> &'static str {
        match self {
            SegmentKind::Transit => "transit",
            SegmentKind::Transfer { .. } => "transfer",
            SegmentKind::Reach { .. } => "reach",
            SegmentKind::Release { .. } => "release",
            SegmentKind::Approach { .. } => "approach",
            SegmentKind::Wipe { .. } => "wipe",
            SegmentKind::Retreat { .. } => "retreat",
        }
    }
}

/// One motion of one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// The arm that moves.
    pub arm: ArmId,
    /// What the motion does.
    pub kind: SegmentKind,
    /// Joint waypoints; consecutive ones are joined by validated straight segments.
    /// Untimed: whoever executes the plan times it under its own limits and speeds.
    pub path: Vec<Vec<f64>>,
}

impl Segment {
    /// A motion of `arm` along `path`.
    pub fn new(arm: ArmId, kind: SegmentKind, path: Vec<Vec<f64>>) -> Self {
        Self { arm, kind, path }
    }
}

/// One transition of the plan with its motions and the state it leads to.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanStep {
    /// The transition.
    pub transition: Transition,
    /// Its motions, in order.
    pub segments: Vec<Segment>,
    /// The task state after it.
    pub state: TaskState,
}

/// A solved job: the steps from the initial state to a goal state.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskPlan {
    /// The initial state.
    pub initial: TaskState,
    /// The steps, in order.
    pub steps: Vec<PlanStep>,
    /// Statistics of the search.
    pub stats: TaskStats,
}

impl TaskPlan {
    /// Every segment, in order.
    pub fn segments(&self) -> impl Iterator<Item = &Segment> {
        self.steps.iter().flat_map(|s| s.segments.iter())
    }
    /// Number of obstacle moves (place transitions).
    pub fn obstacle_moves(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s.transition, Transition::Place { .. }))
            .count()
    }
    /// Number of pushes.
    pub fn pushes(&self) -> usize {
        self.steps
            .iter()
            .filter(|s| matches!(s.transition, Transition::Push { .. }))
            .count()
    }
}

/// Why a job has no plan.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TaskError {
    /// The task description is malformed.
    #[error("invalid task: {0}")]
    InvalidSpec(#[from] tamp_core::Error),
    /// The initial state is invalid (an arm in collision at its start).
    #[error("the {arm} arm's initial configuration is invalid")]
    InvalidStart {
        /// The arm.
        arm: &'static str,
    },
    /// An obstacle lies on a strip and has no grasp region (every face too wide).
    #[error(
        "obstacle `{obstacle}` blocks strip {strip} and cannot be grasped (no face {max_width} m wide or less)"
    )]
    Ungraspable {
        /// The obstacle's name.
        obstacle: String,
        /// A strip it blocks.
        strip: usize,
        /// The widest face the gripper takes.
        max_width: f64,
    },
    /// No plan before the timeout; `cause` names what never succeeded, when known.
    #[error("no plan within {:.2} s ({} motion plans): {cause}", stats.time.as_secs_f64(), stats.motion_plans)]
    Timeout {
        /// Statistics of the search.
        stats: Box<TaskStats>,
        /// The most likely reason.
        cause: FailureCause,
    },
}

/// The most likely reason a search timed out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FailureCause {
    /// No grasp of this blocking obstacle was ever planned.
    #[error("obstacle `{0}` could never be grasped")]
    NoGrasp(String),
    /// Every grasp of this blocking obstacle that was sampled failed the object / tool
    /// rule: the hand or the open fingers would meet another obstacle or the surface
    /// (with its neighbours where they are, the obstacle cannot be picked up).
    #[error("every grasp of obstacle `{0}` met another obstacle or the surface")]
    GraspBlocked(String),
    /// No free place on the surface for this obstacle passed the rules.
    #[error("no free place was found for obstacle `{0}`")]
    NoFreePlace(String),
    /// This strip could never be wiped.
    #[error("strip {0} could never be wiped")]
    StripUnreachable(usize),
    /// Nothing more specific is known.
    #[error("search exhausted")]
    Unknown,
}

struct Node {
    state: TaskState,
    parent: Option<usize>,
    step: Option<PlanStep>,
    /// Progress toward the goal (see [`TaskPlanner::score`]).
    score: i64,
    /// Per obstacle, the strips its resting pose blocks (bit `k` for strip `k`; 0 when
    /// held). Strips past the 64th are never marked: the mask only guides the search,
    /// the rules stay exact.
    blocking: Vec<u64>,
    /// Expansions of this node whose motion plan failed.
    fails: u32,
}

/// Per-obstacle and per-strip success counters, for the failure cause and the choice
/// of pushes.
#[derive(Default)]
struct Progress {
    grasped: Vec<u64>,
    /// Grasps of each obstacle the object / tool rule looked at, and let through.
    grasp_checked: Vec<u64>,
    grasp_clear: Vec<u64>,
    place_passed: Vec<u64>,
    strip_wiped: Vec<u64>,
    /// Per strip, the robot-scope prunes of its wipe since its last retry.
    strip_predicted_out: Vec<u64>,
}

impl Progress {
    /// Per obstacle, whether it looks boxed in: never grasped, and of the (at least
    /// [`PUSH_AFTER`]) grasps of it the object / tool rule looked at, fewer than one in
    /// [`PUSH_CLEAR_RATIO`] were clear.
    fn boxed_in(&self) -> Vec<bool> {
        self.grasped
            .iter()
            .zip(&self.grasp_checked)
            .zip(&self.grasp_clear)
            .map(|((g, n), c)| *g == 0 && *n >= PUSH_AFTER && c * PUSH_CLEAR_RATIO < *n)
            .collect()
    }
}

/// The clear-and-wipe task planner.
pub struct TaskPlanner<'a> {
    spec: &'a TaskSpec,
    arms: [ArmModels<'a>; 2],
    geometry: &'a dyn TaskGeometry,
    strip_planner: &'a dyn StripPlanner,
    config: TaskPlannerConfig,
}

impl<'a> TaskPlanner<'a> {
    /// A planner for `spec` with the arms' models (indexed by [`ArmId::index`]), the
    /// world's geometry and a constrained strip planner.
    pub fn new(
        spec: &'a TaskSpec,
        arms: [ArmModels<'a>; 2],
        geometry: &'a dyn TaskGeometry,
        strip_planner: &'a dyn StripPlanner,
        config: TaskPlannerConfig,
    ) -> Self {
        Self {
            spec,
            arms,
            geometry,
            strip_planner,
            config,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &TaskPlannerConfig {
        &self.config
    }

    fn tool_pose(&self, arm: ArmId, q: &[f64]) -> Option<Pose> {
        let m = &self.arms[arm.index()];
        let local = m.kinematics.link_pose(q, m.tool_link).ok()?;
        Some(self.spec.arms[arm.index()].base * local)
    }

    fn strip_clear_now(&self, state: &TaskState, k: usize) -> bool {
        self.geometry.strip_clear(state, k, self.spec.swept_height)
    }

    /// The strips (bit `k` for strip `k`) that obstacle `i` resting at `pose` blocks;
    /// none when the swept-box rule is off.
    fn blocks(&self, i: usize, pose: &Pose) -> u64 {
        let mut m = 0u64;
        if !self.config.rules.swept_box {
            return m;
        }
        for k in 0..self.spec.strips.len().min(64) {
            if !self
                .geometry
                .obstacle_clear_of_strip(i, pose, k, self.spec.swept_height)
            {
                m |= 1 << k;
            }
        }
        m
    }

    /// The blocking masks of every obstacle in `state` (see [`Node::blocking`]); all
    /// zero when the swept-box rule is off, whose query they are.
    fn blocking_of(&self, state: &TaskState) -> Vec<u64> {
        if !self.config.rules.swept_box {
            return vec![0; state.obstacles.len()];
        }
        state
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| match o {
                ObstacleState::Resting { pose } => self.blocks(i, pose),
                ObstacleState::Held { .. } => 0,
            })
            .collect()
    }

    /// Progress of a state toward the goal, for the greedy node choice: strips wiped
    /// count most, then each obstacle still resting on a strip to wipe counts against,
    /// a strip ready to wipe counts for, and holding an obstacle counts a little
    /// against (so that taking a blocking obstacle and putting it down off the strips
    /// each advance, while taking one that blocks nothing does not).
    ///
    /// Which obstacles block which strips, and which strips are ready, are the
    /// swept-box rule's queries: with that rule off the score counts only the strips
    /// wiped and the held obstacle, and the search learns what blocks a strip only from
    /// failed motion plans (the paper's planner without prediction).
    fn score(&self, state: &TaskState, blocking: &[u64]) -> i64 {
        let unwiped = unwiped_mask(state);
        let blockers = blocking.iter().filter(|m| *m & unwiped != 0).count() as i64;
        let mut ready = 0i64;
        for (k, w) in state.wiped.iter().enumerate() {
            let bit = if k < 64 { 1u64 << k } else { 0 };
            if !*w
                && self.config.rules.swept_box
                && blocking.iter().all(|m| m & bit == 0)
                && self.strip_clear_now(state, k)
            {
                ready += 1;
            }
        }
        let wiped = state.wiped.iter().filter(|w| **w).count() as i64;
        let held = i64::from(state.held().is_some());
        100 * wiped - 10 * blockers + 3 * ready - 5 * held
    }

    /// Plans the whole job with a free-motion planner per arm (indexed by
    /// [`ArmId::index`]), drawing every random choice from `rng`.
    pub fn plan(
        &self,
        motion: &mut [&mut dyn MotionPlanner; 2],
        rng: &mut dyn Rng,
    ) -> Result<TaskPlan, TaskError> {
        let start = Instant::now();
        // a timeout past what an Instant can hold is no deadline at all
        let deadline = start
            .checked_add(self.config.timeout)
            .unwrap_or_else(|| start + Duration::from_secs(86_400 * 365 * 100));
        self.spec.validate()?;
        let initial = TaskState::initial(self.spec);
        for arm in ArmId::BOTH {
            let v = self.geometry.motion_validator(&initial, arm);
            if !v.is_valid(initial.arm(arm)) {
                return Err(TaskError::InvalidStart { arm: arm.name() });
            }
        }
        for (k, _) in self.spec.strips.iter().enumerate() {
            for (i, o) in self.spec.obstacles.iter().enumerate() {
                let mut only = initial.clone();
                for (j, st) in only.obstacles.iter_mut().enumerate() {
                    if j != i {
                        // move the others far away to test obstacle i alone
                        *st = ObstacleState::Resting {
                            pose: Pose::translation(1e6, 1e6, -1e6),
                        };
                    }
                }
                if !self.strip_clear_now(&only, k)
                    && grasp_modes(&o.size, &self.spec.grasp).is_empty()
                {
                    return Err(TaskError::Ungraspable {
                        obstacle: o.name.clone(),
                        strip: k,
                        max_width: self.spec.grasp.max_width,
                    });
                }
            }
        }
        let mut stats = TaskStats::default();
        let mut progress = Progress {
            grasped: vec![0; self.spec.obstacles.len()],
            grasp_checked: vec![0; self.spec.obstacles.len()],
            grasp_clear: vec![0; self.spec.obstacles.len()],
            place_passed: vec![0; self.spec.obstacles.len()],
            strip_wiped: vec![0; self.spec.strips.len()],
            strip_predicted_out: vec![0; self.spec.strips.len()],
        };
        let blocking = self.blocking_of(&initial);
        let mut nodes = vec![Node {
            score: self.score(&initial, &blocking),
            state: initial.clone(),
            parent: None,
            step: None,
            blocking,
            fails: 0,
        }];
        if initial.is_goal() {
            stats.nodes = 1;
            stats.time = start.elapsed();
            return Ok(TaskPlan {
                initial,
                steps: vec![],
                stats,
            });
        }
        let mut best_score = nodes[0].score;
        let mut best: Vec<usize> = vec![0];
        loop {
            if Instant::now() >= deadline || nodes.len() >= self.config.max_nodes {
                stats.nodes = nodes.len();
                stats.time = start.elapsed();
                let cause = self.failure_cause(&initial, &progress);
                return Err(TaskError::Timeout {
                    stats: Box::new(stats),
                    cause,
                });
            }
            let pick = if uniform01(rng) < self.config.greedy {
                // among the most advanced nodes, those whose expansions keep failing
                // are picked less often
                let mut p = best[(rng.next_u64() % best.len() as u64) as usize];
                for _ in 0..3 {
                    if uniform01(rng) * (1.0 + f64::from(nodes[p].fails) / 8.0) < 1.0 {
                        break;
                    }
                    p = best[(rng.next_u64() % best.len() as u64) as usize];
                }
                p
            } else {
                (rng.next_u64() % nodes.len() as u64) as usize
            };
            let parent = nodes[pick].state.clone();
            let pushed = if self.config.push {
                let boxed = progress.boxed_in();
                self.sample_push(&parent, &nodes[pick].blocking, &boxed, rng)
            } else {
                None
            };
            let Some(transition) =
                pushed.or_else(|| self.sample_transition(&parent, &nodes[pick].blocking, rng))
            else {
                continue;
            };
            stats.sampled += 1;
            if !self.rules_pass(&parent, &transition, &mut stats, &mut progress) {
                continue;
            }
            stats.motion_plans += 1;
            let t0 = Instant::now();
            let arm_planner = &mut *motion[transition.arm().index()];
            let result = self.plan_transition(&parent, &transition, arm_planner, rng, deadline);
            let dt = t0.elapsed();
            stats.motion_time += dt;
            let kind = match transition {
                Transition::Grasp { .. } => &mut stats.per_kind[0],
                Transition::Place { .. } => &mut stats.per_kind[1],
                Transition::Wipe { .. } => &mut stats.per_kind[2],
                Transition::Home { .. } => &mut stats.per_kind[3],
                Transition::Push { .. } => &mut stats.push,
            };
            kind.tried += 1;
            kind.time += dt;
            kind.found += u64::from(result.is_some());
            let Some(step) = result else {
                nodes[pick].fails += 1;
                continue;
            };
            stats.motion_successes += 1;
            match &transition {
                Transition::Grasp { obstacle, .. } => progress.grasped[*obstacle] += 1,
                Transition::Wipe { strip, .. } => progress.strip_wiped[*strip] += 1,
                _ => {}
            }
            let mut blocking = nodes[pick].blocking.clone();
            match (
                &transition,
                step.state.obstacles.get(transition_obstacle(&transition)),
            ) {
                (Transition::Grasp { obstacle, .. }, _) => blocking[*obstacle] = 0,
                (
                    Transition::Place { obstacle, .. } | Transition::Push { obstacle, .. },
                    Some(ObstacleState::Resting { pose }),
                ) => {
                    blocking[*obstacle] = self.blocks(*obstacle, pose);
                }
                _ => {}
            }
            let score = self.score(&step.state, &blocking);
            let goal = step.state.is_goal();
            nodes.push(Node {
                state: step.state.clone(),
                parent: Some(pick),
                step: Some(step),
                score,
                blocking,
                fails: 0,
            });
            let id = nodes.len() - 1;
            if score > best_score {
                best_score = score;
                best.clear();
            }
            if score == best_score {
                best.push(id);
            }
            if goal {
                stats.nodes = nodes.len();
                stats.time = start.elapsed();
                let mut steps = Vec::new();
                let mut cur = Some(id);
                while let Some(c) = cur {
                    let node = &mut nodes[c];
                    if let Some(s) = node.step.take() {
                        steps.push(s);
                    }
                    cur = node.parent;
                }
                steps.reverse();
                let plan = TaskPlan {
                    initial,
                    steps,
                    stats,
                };
                let (mut plan, pruned) = if self.config.prune {
                    self.prune(plan, motion, rng)
                } else {
                    (plan, 0)
                };
                plan.stats.pruned_steps = pruned;
                plan.stats.time = start.elapsed();
                return Ok(plan);
            }
        }
    }

    fn failure_cause(&self, initial: &TaskState, progress: &Progress) -> FailureCause {
        for (k, _) in self.spec.strips.iter().enumerate() {
            if self.strip_clear_now(initial, k) {
                continue;
            }
            for (i, o) in self.spec.obstacles.iter().enumerate() {
                let mut only = initial.clone();
                for (j, st) in only.obstacles.iter_mut().enumerate() {
                    if j != i {
                        *st = ObstacleState::Resting {
                            pose: Pose::translation(1e6, 1e6, -1e6),
                        };
                    }
                }
                if self.strip_clear_now(&only, k) {
                    continue;
                }
                if progress.grasped[i] == 0 {
                    // every grasp the tool rule looked at met something: the obstacle
                    // is boxed in (by its neighbours, at the fingers' opening)
                    if progress.grasp_checked[i] > 0 && progress.grasp_clear[i] == 0 {
                        return FailureCause::GraspBlocked(o.name.clone());
                    }
                    return FailureCause::NoGrasp(o.name.clone());
                }
                if progress.place_passed[i] == 0 {
                    return FailureCause::NoFreePlace(o.name.clone());
                }
            }
        }
        match progress.strip_wiped.iter().position(|n| *n == 0) {
            Some(k) => FailureCause::StripUnreachable(k),
            None => FailureCause::Unknown,
        }
    }

    fn at_home(&self, state: &TaskState, arm: ArmId) -> bool {
        state
            .arm(arm)
            .iter()
            .zip(&self.spec.arms[arm.index()].home)
            .all(|(a, b)| (a - b).abs() < 1e-9)
    }

    /// Re-validates every segment of `plan` against the world as it is at that point of
    /// the plan; returns the index (step, segment) of the first invalid one.
    ///
    /// A push's Transfer is checked with the obstacle carried (attached where it rests
    /// relative to the tool at the segment's start), and must end with it where the
    /// step's state has it resting.
    pub fn validate_plan(&self, plan: &TaskPlan) -> Result<(), (usize, usize)> {
        let mut state = plan.initial.clone();
        for (i, step) in plan.steps.iter().enumerate() {
            let mut at: Option<&[f64]> = None;
            for (j, seg) in step.segments.iter().enumerate() {
                let from = at.unwrap_or(state.arm(seg.arm));
                let v = match (seg.kind, &step.transition) {
                    (SegmentKind::Reach { obstacle }, _) => {
                        self.geometry.contact_validator(&state, seg.arm, obstacle)
                    }
                    (SegmentKind::Release { obstacle }, _) => {
                        self.geometry
                            .contact_validator(&step.state, seg.arm, obstacle)
                    }
                    (SegmentKind::Transfer { obstacle }, Transition::Push { .. }) => {
                        let Some(carry) = self.push_carry_state(&state, obstacle, from) else {
                            return Err((i, j));
                        };
                        let ends_there = match (
                            &carry.obstacles[obstacle],
                            &step.state.obstacles.get(obstacle),
                            seg.path.last().and_then(|q| self.tool_pose(seg.arm, q)),
                        ) {
                            (
                                ObstacleState::Held { grasp, .. },
                                Some(ObstacleState::Resting { pose }),
                                Some(tool),
                            ) => self
                                .pushed_pose(&state, obstacle, &(tool * grasp.inverse()))
                                .is_some_and(|p| {
                                    (p.translation.vector - pose.translation.vector).norm() < 1e-6
                                        && p.rotation.angle_to(&pose.rotation) < 1e-6
                                }),
                            _ => false,
                        };
                        if !ends_there {
                            return Err((i, j));
                        }
                        self.geometry.motion_validator(&carry, seg.arm)
                    }
                    _ => self.geometry.motion_validator(&state, seg.arm),
                };
                let ok = seg.path.first().is_some_and(|q| dist(q, from) < 1e-9)
                    && seg
                        .path
                        .windows(2)
                        .all(|w| v.check_motion(&w[0], &w[1]).is_valid());
                if !ok {
                    return Err((i, j));
                }
                at = seg.path.last().map(Vec::as_slice);
            }
            state = step.state.clone();
        }
        Ok(())
    }
}

/// How far behind the contact the hand comes down before moving in (m).
const PUSH_BACK: f64 = 0.03;
/// How much before the nominal contact the finger may meet the face (m): the contact
/// validator's word for where it touches, within the finger's modelling error.
const PUSH_EARLY_CONTACT: f64 = 0.008;
/// Spacing of the IK waypoints along a push (m).
const PUSH_STEP: f64 = 0.01;
/// How far the hand backs off from the face after a push (m), while it rises by the
/// approach distance.
const PUSH_RETREAT_BACK: f64 = 0.01;
/// Grasps of an obstacle the object / tool rule must have looked at before it may
/// count as boxed in.
const PUSH_AFTER: u64 = 8;
/// An obstacle counts as boxed in while fewer than one in this many of its grasps the
/// object / tool rule looked at were clear.
const PUSH_CLEAR_RATIO: u64 = 10;
/// Probability that an expansion tries a push while some blocking obstacle looks
/// boxed in.
const PUSH_SHARE: f64 = 0.35;
/// Neighbours of a boxed-in obstacle within this distance (centre to centre, m) may
/// be pushed instead.
const PUSH_NEIGHBOURHOOD: f64 = 0.15;
/// Spread of a push direction about "away from the neighbours" (rad).
const PUSH_SPREAD: f64 = std::f64::consts::FRAC_PI_3;
/// What [`ObstacleState::Held`] carries for an obstacle being pushed (the validators
/// look at its `grasp` only; a push is no grasp mode).
const PUSH_CONTACT: GraspParams = GraspParams {
    mode: GraspMode {
        normal_axis: 2,
        positive: true,
        closing_axis: 0,
        flipped: false,
    },
    tilt: 0.0,
    slide: 0.0,
};

fn lerp(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
}

/// Weight of an arm's return home among the transition kinds (grasp, place and wipe
/// weigh 1): going home is needed only now and then, and always succeeds.
const HOME_WEIGHT: f64 = 0.4;

/// Room kept free beside an obstacle still to be moved, beyond its footprint circle
/// (m), for the open fingers of a grasp: on the Panda, the 1.5 cm the 8 cm opening
/// leaves beside a 5 cm face, a finger's 1.5 cm and its 5 mm collision margin.
const FINGER_ROOM: f64 = 0.035;

/// Place samples drawn until one keeps room for the fingers around every obstacle
/// still to be moved (the last one is taken otherwise).
const PLACE_TRIES: usize = 8;

/// Radius of the circle around an obstacle's footprint, whichever face it rests on
/// (half the diagonal of its two largest sides).
fn footprint_radius(size: &Vector3<f64>) -> f64 {
    let mut d = [size.x.abs(), size.y.abs(), size.z.abs()];
    d.sort_by(f64::total_cmp);
    0.5 * d[1].hypot(d[2])
}

/// Probability that a grasp takes one of the obstacles resting on a strip still to
/// wipe (when there is one) rather than any resting obstacle.
const BLOCKER_BIAS: f64 = 0.9;

/// Sampling weight of a grasp mode by the world z of its face's outward normal: the
/// top face 1, the side faces 0.25, the face the obstacle rests on 0 (the hand would
/// have to pass through the surface).
fn face_weight(normal_z: f64) -> f64 {
    if normal_z > 0.5 {
        1.0
    } else if normal_z > -0.5 {
        0.25
    } else {
        0.0
    }
}

/// The strips of `state` still to wipe, as a mask (strips past the 64th left out).
fn unwiped_mask(state: &TaskState) -> u64 {
    state
        .wiped
        .iter()
        .enumerate()
        .take(64)
        .filter(|(_, w)| !**w)
        .fold(0, |m, (k, _)| m | (1 << k))
}

/// The obstacle a grasp or place moves (`usize::MAX` for other transitions).
fn transition_obstacle(t: &Transition) -> usize {
    match t {
        Transition::Grasp { obstacle, .. }
        | Transition::Place { obstacle, .. }
        | Transition::Push { obstacle, .. } => *obstacle,
        _ => usize::MAX,
    }
}

fn record(r: &mut RuleStats, t0: Instant, ok: bool, ran: bool) {
    if ran {
        r.runs += 1;
        r.time += t0.elapsed();
        if !ok {
            r.prunes += 1;
        }
    }
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}
