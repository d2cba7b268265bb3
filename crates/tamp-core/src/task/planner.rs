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

use super::grasp::{GraspMode, GraspParams, grasp_modes, grasp_pose};
use super::interfaces::{PathTimer, StripPlanner, TaskGeometry};
use super::spec::{ArmId, TaskSpec};
use super::state::{ObstacleState, TaskState, Transition};
use crate::planning::{
    MotionCheck, MotionPlanner, MotionValidator, Problem, Termination, uniform01,
};
use crate::{FeasibilityPredictor, InverseKinematics, Kinematics, Pose};
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use std::time::{Duration, Instant};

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
    /// Tool speed along a strip (m/s).
    pub wipe_speed: f64,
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
            wipe_speed: 0.1,
            max_nodes: 100_000,
            push: true,
            push_height: 0.03,
            push_finger_offset: 0.0513,
            push_finger_radius: 0.017,
            push_distance: [0.02, 0.06],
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

/// One motion of one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// The arm that moves.
    pub arm: ArmId,
    /// What the motion does.
    pub kind: SegmentKind,
    /// Joint waypoints; consecutive ones are joined by validated straight segments.
    pub path: Vec<Vec<f64>>,
    /// Time of each waypoint from the segment's start (s).
    pub times: Vec<f64>,
}

impl Segment {
    /// Duration (s).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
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
    InvalidSpec(#[from] crate::Error),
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
    timer: &'a dyn PathTimer,
    config: TaskPlannerConfig,
}

impl<'a> TaskPlanner<'a> {
    /// A planner for `spec` with the arms' models (indexed by [`ArmId::index`]), the
    /// world's geometry, a constrained strip planner and a path timer.
    pub fn new(
        spec: &'a TaskSpec,
        arms: [ArmModels<'a>; 2],
        geometry: &'a dyn TaskGeometry,
        strip_planner: &'a dyn StripPlanner,
        timer: &'a dyn PathTimer,
        config: TaskPlannerConfig,
    ) -> Self {
        Self {
            spec,
            arms,
            geometry,
            strip_planner,
            timer,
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
        let deadline = start + self.config.timeout;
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
                return Ok(TaskPlan {
                    initial,
                    steps,
                    stats,
                });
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

    /// Picks a transition applicable at `state` and samples its continuous variables.
    ///
    /// The kinds that apply are weighted (grasp, place and wipe 1 each, each arm's
    /// return home [`HOME_WEIGHT`]). A grasp takes, with probability
    /// [`BLOCKER_BIAS`], one of the obstacles that rest on a strip still to wipe (by
    /// `blocking`, see [`Node::blocking`]), otherwise any resting one; its mode is drawn
    /// with weights by where the face points ([`face_weight`]).
    fn sample_transition(
        &self,
        state: &TaskState,
        blocking: &[u64],
        rng: &mut dyn Rng,
    ) -> Option<Transition> {
        const GRASP: u8 = 0;
        const PLACE: u8 = 1;
        const WIPE: u8 = 2;
        const HOME_WIPER: u8 = 3;
        const HOME_GRIPPER: u8 = 4;
        let mut options: [(u8, f64); 5] = [(0, 0.0); 5];
        let mut n = 0;
        let mut push = |k: u8, w: f64| {
            options[n] = (k, w);
            n += 1;
        };
        let held = state.held();
        let resting: Vec<usize> = (0..state.obstacles.len())
            .filter(|i| matches!(state.obstacles[*i], ObstacleState::Resting { .. }))
            .filter(|i| !grasp_modes(&self.spec.obstacles[*i].size, &self.spec.grasp).is_empty())
            .collect();
        let unwiped: Vec<usize> = (0..state.wiped.len())
            .filter(|k| !state.wiped[*k])
            .collect();
        match held {
            Some(_) => push(PLACE, 1.0),
            None => {
                if !resting.is_empty() {
                    push(GRASP, 1.0);
                }
                if !self.at_home(state, ArmId::Gripper) {
                    push(HOME_GRIPPER, HOME_WEIGHT);
                }
            }
        }
        if !unwiped.is_empty() {
            push(WIPE, 1.0);
        }
        if !self.at_home(state, ArmId::Wiper) {
            push(HOME_WIPER, HOME_WEIGHT);
        }
        let options = &options[..n];
        if options.is_empty() {
            return None;
        }
        let total: f64 = options.iter().map(|o| o.1).sum();
        let mut r = uniform01(rng) * total;
        let mut choice = options[options.len() - 1].0;
        for (k, w) in options {
            if r < *w {
                choice = *k;
                break;
            }
            r -= w;
        }
        Some(match choice {
            GRASP => {
                let unwiped_bits = unwiped_mask(state);
                let blockers: Vec<usize> = resting
                    .iter()
                    .copied()
                    .filter(|i| blocking.get(*i).is_some_and(|m| m & unwiped_bits != 0))
                    .collect();
                let pool = if !blockers.is_empty() && uniform01(rng) < BLOCKER_BIAS {
                    &blockers
                } else {
                    &resting
                };
                let obstacle = pool[(rng.next_u64() % pool.len() as u64) as usize];
                let o = &self.spec.obstacles[obstacle];
                let modes = grasp_modes(&o.size, &self.spec.grasp);
                let rot = match &state.obstacles[obstacle] {
                    ObstacleState::Resting { pose } => pose.rotation,
                    ObstacleState::Held { .. } => o.initial.rotation,
                };
                let weights: Vec<f64> = modes
                    .iter()
                    .map(|(m, _)| {
                        let sign = if m.positive { 1.0 } else { -1.0 };
                        face_weight((rot * Vector3::ith(m.normal_axis, sign)).z)
                    })
                    .collect();
                let total: f64 = weights.iter().sum();
                let mut pick = (rng.next_u64() % modes.len() as u64) as usize;
                if total > 0.0 {
                    let mut r = uniform01(rng) * total;
                    for (i, w) in weights.iter().enumerate() {
                        if r < *w {
                            pick = i;
                            break;
                        }
                        r -= w;
                    }
                }
                let (mode, slide_half) = modes[pick];
                let max_tilt = self.spec.grasp.max_tilt;
                Transition::Grasp {
                    obstacle,
                    params: GraspParams {
                        mode,
                        tilt: (2.0 * uniform01(rng) - 1.0) * max_tilt,
                        slide: (2.0 * uniform01(rng) - 1.0) * slide_half,
                    },
                }
            }
            PLACE => {
                let obstacle = held?;
                let s = &self.spec.surface;
                // keep room for the fingers around the obstacles still to be moved: a
                // place next to one of them could leave it with no grasp
                let unwiped_bits = unwiped_mask(state);
                let keep_clear: Vec<(f64, f64, f64)> = state
                    .obstacles
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| blocking.get(*i).is_some_and(|m| m & unwiped_bits != 0))
                    .filter_map(|(i, o)| match o {
                        ObstacleState::Resting { pose } => Some((
                            pose.translation.x,
                            pose.translation.y,
                            footprint_radius(&self.spec.obstacles[i].size),
                        )),
                        ObstacleState::Held { .. } => None,
                    })
                    .collect();
                let r = footprint_radius(&self.spec.obstacles[obstacle].size);
                let mut p = s.center;
                for _ in 0..PLACE_TRIES {
                    let u = (2.0 * uniform01(rng) - 1.0) * s.half_size[0];
                    let v = (2.0 * uniform01(rng) - 1.0) * s.half_size[1];
                    p = s.point(u, v);
                    let roomy = keep_clear
                        .iter()
                        .all(|(x, y, rb)| (p.x - x).hypot(p.y - y) >= r + rb + FINGER_ROOM);
                    if roomy {
                        break;
                    }
                }
                Transition::Place {
                    obstacle,
                    x: p.x,
                    y: p.y,
                    yaw: (2.0 * uniform01(rng) - 1.0) * std::f64::consts::PI,
                }
            }
            WIPE => Transition::Wipe {
                strip: unwiped[(rng.next_u64() % unwiped.len() as u64) as usize],
                flip: rng.next_u64() % 2 == 1,
            },
            HOME_WIPER => Transition::Home { arm: ArmId::Wiper },
            _ => Transition::Home {
                arm: ArmId::Gripper,
            },
        })
    }

    /// World pose of an obstacle placed by `Place { x, y, yaw }`: the face that pointed
    /// down when perceived keeps pointing down, its centre on the surface.
    pub fn place_pose(&self, obstacle: usize, x: f64, y: f64, yaw: f64) -> Pose {
        let o = &self.spec.obstacles[obstacle];
        let r0 = o.initial.rotation;
        let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * r0;
        // half extent along the axis that points down
        let down = r0.inverse() * Vector3::z();
        let half =
            0.5 * (o.size.x * down.x.abs() + o.size.y * down.y.abs() + o.size.z * down.z.abs());
        Pose::from_parts(
            Translation3::new(x, y, self.spec.surface.height() + half),
            r,
        )
    }

    /// `pose` moved back along its own z axis by the approach distance.
    fn backed_off(&self, pose: &Pose) -> Pose {
        pose * Translation3::new(0.0, 0.0, -self.spec.approach)
    }

    fn hover(&self, pose: &Pose) -> Pose {
        Pose::from_parts(
            Translation3::new(0.0, 0.0, self.spec.hover) * pose.translation,
            pose.rotation,
        )
    }

    /// Tool targets of a transition (world frame), the first being the motion's goal.
    fn targets(&self, state: &TaskState, t: &Transition) -> Vec<Pose> {
        match t {
            Transition::Grasp { obstacle, params } => {
                let o = &self.spec.obstacles[*obstacle];
                let ObstacleState::Resting { pose } = &state.obstacles[*obstacle] else {
                    return vec![];
                };
                vec![pose * grasp_pose(&o.size, params, &self.spec.grasp)]
            }
            Transition::Place {
                obstacle,
                x,
                y,
                yaw,
            } => {
                let ObstacleState::Held { grasp, .. } = &state.obstacles[*obstacle] else {
                    return vec![];
                };
                vec![self.place_pose(*obstacle, *x, *y, *yaw) * grasp]
            }
            Transition::Wipe { strip, flip } => {
                let s = &self.spec.strips[*strip];
                vec![s.tool_pose(&s.start, *flip), s.tool_pose(&s.end, *flip)]
            }
            Transition::Home { .. } => vec![],
            Transition::Push { .. } => self
                .push_poses(state, t)
                .map_or_else(Vec::new, |p| vec![p.pre, p.end_tool]),
        }
    }

    /// The poses of a push at `state` (see [`PushPoses`]); `None` when `t` is no push
    /// or its obstacle is not resting.
    fn push_poses(&self, state: &TaskState, t: &Transition) -> Option<PushPoses> {
        let Transition::Push {
            obstacle,
            direction,
            distance,
            hand_yaw,
        } = t
        else {
            return None;
        };
        let ObstacleState::Resting { pose } = state.obstacles.get(*obstacle)? else {
            return None;
        };
        let o = &self.spec.obstacles[*obstacle];
        let d = Vector3::new(direction.cos(), direction.sin(), 0.0);
        // where the line through the centre along -d leaves the box
        let local = pose.rotation.inverse() * d;
        let h = o.size / 2.0;
        let exit = (0..3)
            .filter(|k| local[*k].abs() > 1e-9)
            .map(|k| h[k] / local[k].abs())
            .fold(f64::INFINITY, f64::min);
        if !exit.is_finite() || !distance.is_finite() || *distance <= 0.0 {
            return None;
        }
        let c = pose.translation.vector;
        let finger = c - d * (exit + self.config.push_finger_radius);
        let a = direction + hand_yaw;
        let y = Vector3::new(a.cos(), a.sin(), 0.0);
        let z = -Vector3::z();
        let x = y.cross(&z);
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            Matrix3::from_columns(&[x, y, z]),
        ));
        let tcp = finger - y * self.config.push_finger_offset;
        let contact = Pose::from_parts(
            Translation3::new(
                tcp.x,
                tcp.y,
                self.spec.surface.height() + self.config.push_height,
            ),
            rot,
        );
        Some(PushPoses {
            pre: Translation3::from(-d * PUSH_BACK) * contact,
            contact,
            end_tool: Translation3::from(d * *distance) * contact,
            end: Pose::from_parts(Translation3::from(c + d * *distance), pose.rotation),
            dir: d,
        })
    }

    /// With probability [`PUSH_SHARE`], a push at `state`, when the gripper holds
    /// nothing and an obstacle resting on a strip still to wipe looks boxed in
    /// (`boxed`, see [`Progress::boxed_in`]); otherwise `None`, drawing nothing from
    /// `rng` when no obstacle looks boxed in.
    ///
    /// The obstacle is one of those, or a resting neighbour within
    /// [`PUSH_NEIGHBOURHOOD`] of one; the direction is, a third of the time each, away
    /// from its nearest neighbour, away from the centre of its neighbours (both spread
    /// by +/- [`PUSH_SPREAD`]), or any; the distance is uniform in
    /// [`TaskPlannerConfig::push_distance`], the hand's yaw uniform in +/- pi/2.
    fn sample_push(
        &self,
        state: &TaskState,
        blocking: &[u64],
        boxed: &[bool],
        rng: &mut dyn Rng,
    ) -> Option<Transition> {
        if state.held().is_some() {
            return None;
        }
        let unwiped = unwiped_mask(state);
        let centre = |i: usize| match &state.obstacles[i] {
            ObstacleState::Resting { pose } => Some(pose.translation.vector),
            ObstacleState::Held { .. } => None,
        };
        let stuck: Vec<usize> = (0..state.obstacles.len())
            .filter(|i| boxed.get(*i).copied().unwrap_or(false))
            .filter(|i| centre(*i).is_some())
            .filter(|i| blocking.get(*i).is_some_and(|m| m & unwiped != 0))
            .collect();
        if stuck.is_empty() || uniform01(rng) >= PUSH_SHARE {
            return None;
        }
        let near = |a: Vector3<f64>, b: Vector3<f64>| (a - b).xy().norm() < PUSH_NEIGHBOURHOOD;
        let pool: Vec<usize> = (0..state.obstacles.len())
            .filter(|j| {
                centre(*j).is_some_and(|cj| {
                    stuck.contains(j)
                        || stuck
                            .iter()
                            .any(|i| centre(*i).is_some_and(|ci| near(ci, cj)))
                })
            })
            .collect();
        let obstacle = pool[(rng.next_u64() % pool.len() as u64) as usize];
        let c = centre(obstacle)?;
        let others: Vec<Vector3<f64>> = (0..state.obstacles.len())
            .filter(|j| *j != obstacle)
            .filter_map(centre)
            .collect();
        let away = |from: Vector3<f64>| {
            let v = c - from;
            v.y.atan2(v.x)
        };
        let spread = (2.0 * uniform01(rng) - 1.0) * PUSH_SPREAD;
        let nearest = others
            .iter()
            .min_by(|a, b| (c - **a).norm().total_cmp(&(c - **b).norm()));
        let neighbours: Vec<&Vector3<f64>> = others.iter().filter(|p| near(**p, c)).collect();
        let direction = match (rng.next_u64() % 3, nearest) {
            (0, Some(p)) => away(*p) + spread,
            (1, _) if !neighbours.is_empty() => {
                let m = neighbours.iter().fold(Vector3::zeros(), |s, p| s + **p)
                    / neighbours.len() as f64;
                away(m) + spread
            }
            _ => (2.0 * uniform01(rng) - 1.0) * std::f64::consts::PI,
        };
        let [lo, hi] = self.config.push_distance;
        Some(Transition::Push {
            obstacle,
            direction,
            distance: lo + uniform01(rng) * (hi - lo),
            hand_yaw: (2.0 * uniform01(rng) - 1.0) * std::f64::consts::FRAC_PI_2,
        })
    }

    /// `state` with obstacle `obstacle` carried by the gripper at configuration `q` as
    /// it is pushed: attached where it rests relative to the tool (the validators'
    /// view of the push's straight horizontal motion).
    fn push_carry_state(&self, state: &TaskState, obstacle: usize, q: &[f64]) -> Option<TaskState> {
        let ObstacleState::Resting { pose } = state.obstacles.get(obstacle)? else {
            return None;
        };
        let tool = self.tool_pose(ArmId::Gripper, q)?;
        let mut carry = state.clone();
        carry.arms[ArmId::Gripper.index()] = q.to_vec();
        carry.obstacles[obstacle] = ObstacleState::Held {
            grasp: pose.inverse() * tool,
            params: PUSH_CONTACT,
        };
        Some(carry)
    }

    fn rules_pass(
        &self,
        state: &TaskState,
        t: &Transition,
        stats: &mut TaskStats,
        progress: &mut Progress,
    ) -> bool {
        let rules = self.config.rules;
        let targets = self.targets(state, t);
        if !matches!(t, Transition::Home { .. }) && targets.is_empty() {
            return false;
        }
        // 1. swept box
        if rules.swept_box {
            let t0 = Instant::now();
            let ok = match t {
                Transition::Wipe { strip, .. } => {
                    self.geometry
                        .strip_clear(state, *strip, self.spec.swept_height)
                }
                Transition::Place {
                    obstacle,
                    x,
                    y,
                    yaw,
                } => {
                    let pose = self.place_pose(*obstacle, *x, *y, *yaw);
                    (0..state.wiped.len())
                        .filter(|k| !state.wiped[*k])
                        .all(|k| {
                            self.geometry.obstacle_clear_of_strip(
                                *obstacle,
                                &pose,
                                k,
                                self.spec.swept_height,
                            )
                        })
                }
                _ => true,
            };
            record(
                &mut stats.swept_box,
                t0,
                ok,
                matches!(t, Transition::Wipe { .. } | Transition::Place { .. }),
            );
            if !ok {
                return false;
            }
        }
        // 2. object / tool at the target
        if rules.object_tool {
            let t0 = Instant::now();
            let ok = match t {
                Transition::Grasp { obstacle, .. } => {
                    self.geometry.grasp_clear(state, *obstacle, &targets[0])
                }
                Transition::Place {
                    obstacle,
                    x,
                    y,
                    yaw,
                } => {
                    let pose = self.place_pose(*obstacle, *x, *y, *yaw);
                    self.geometry.place_clear(state, *obstacle, &pose)
                }
                Transition::Wipe { .. } => self.geometry.wiper_clear(state, &targets[0]),
                Transition::Home { .. } => true,
                // the obstacle's end pose free and on the surface (the place rule), the
                // hand clear of the rest behind it and at the end of the push
                Transition::Push { obstacle, .. } => self.push_poses(state, t).is_some_and(|p| {
                    self.geometry.place_clear(state, *obstacle, &p.end)
                        && self.geometry.grasp_clear(state, *obstacle, &p.pre)
                        && self.geometry.grasp_clear(state, *obstacle, &p.end_tool)
                }),
            };
            record(
                &mut stats.object_tool,
                t0,
                ok,
                !matches!(t, Transition::Home { .. }),
            );
            if let Transition::Grasp { obstacle, .. } = t {
                progress.grasp_checked[*obstacle] += 1;
                progress.grasp_clear[*obstacle] += u64::from(ok);
            }
            if !ok {
                return false;
            }
        }
        if let Transition::Place { obstacle, .. } = t {
            progress.place_passed[*obstacle] += 1;
        }
        // 3. robot scope: every target reachable
        let arm = t.arm();
        if let (true, Some(pred)) = (rules.robot_scope, self.arms[arm.index()].predictor)
            && !targets.is_empty()
        {
            let t0 = Instant::now();
            let base_inv = self.spec.arms[arm.index()].base.inverse();
            // a grasp is reached through its pre-grasp pose: both must be reachable
            let pre = match t {
                Transition::Grasp { .. } => Some(self.backed_off(&targets[0])),
                _ => None,
            };
            let ok = targets
                .iter()
                .chain(pre.iter())
                .all(|p| pred.predict(&(base_inv * p)).feasible);
            record(&mut stats.robot_scope, t0, ok, true);
            if !ok {
                return false;
            }
        }
        true
    }

    /// IK goals for `arm` at world tool pose `target`: up to `ik_goals` valid ones.
    fn ik_goals(
        &self,
        arm: ArmId,
        target: &Pose,
        seed: &[f64],
        validator: &dyn MotionValidator,
        rng: &mut dyn Rng,
    ) -> Vec<Vec<f64>> {
        let m = &self.arms[arm.index()];
        let local = self.spec.arms[arm.index()].base.inverse() * target;
        let mut goals: Vec<Vec<f64>> = Vec::new();
        for attempt in 0..self.config.ik_attempts {
            let s = if attempt == 0 { Some(seed) } else { None };
            if let Ok(sol) = m.ik.solve(&local, s, rng)
                && validator.is_valid(&sol.q)
                && !goals.iter().any(|g| dist(g, &sol.q) < 1e-3)
            {
                goals.push(sol.q);
                if goals.len() >= self.config.ik_goals {
                    break;
                }
            }
        }
        goals
    }

    fn free_motion(
        &self,
        start: &[f64],
        goals: Vec<Vec<f64>>,
        validator: &dyn MotionValidator,
        motion: &mut dyn MotionPlanner,
        rng: &mut dyn Rng,
        deadline: Instant,
    ) -> Option<Vec<Vec<f64>>> {
        if goals.is_empty() {
            return None;
        }
        let term = Termination::timeout(self.config.motion_timeout)
            .with_max_iterations(self.config.motion_iterations);
        let term = match deadline.checked_duration_since(Instant::now()) {
            Some(left) => term.with_timeout(left),
            None => return None,
        };
        motion.clear();
        motion
            .solve(
                &Problem {
                    start: start.to_vec(),
                    goals,
                },
                validator,
                &term,
                rng,
            )
            .ok()
            .map(|s| s.path)
    }

    fn segment(&self, arm: ArmId, kind: SegmentKind, path: Vec<Vec<f64>>) -> Segment {
        let limits = self.arms[arm.index()].kinematics.joint_limits();
        let times = match kind {
            SegmentKind::Wipe { .. } => {
                // constant tool speed along the strip
                let mut t = vec![0.0];
                let mut prev = self.tool_pose(arm, &path[0]);
                for q in &path[1..] {
                    let cur = self.tool_pose(arm, q);
                    let d = match (&prev, &cur) {
                        (Some(a), Some(b)) => (b.translation.vector - a.translation.vector).norm(),
                        _ => 0.0,
                    };
                    let last = t.last().copied().unwrap_or(0.0);
                    t.push(last + d / self.config.wipe_speed);
                    prev = cur;
                }
                t
            }
            _ => self.timer.time_path(&path, limits),
        };
        Segment {
            arm,
            kind,
            path,
            times,
        }
    }

    /// Plans the motions of a transition; `None` when no motion was found.
    fn plan_transition(
        &self,
        state: &TaskState,
        t: &Transition,
        motion: &mut dyn MotionPlanner,
        rng: &mut dyn Rng,
        deadline: Instant,
    ) -> Option<PlanStep> {
        let arm = t.arm();
        let validator = self.geometry.motion_validator(state, arm);
        let start = state.arm(arm).to_vec();
        let mut next = state.clone();
        let mut segments = Vec::new();
        match t {
            Transition::Home { arm } => {
                let home = self.spec.arms[arm.index()].home.clone();
                let kind = match (arm, state.held()) {
                    (ArmId::Gripper, Some(o)) => SegmentKind::Transfer { obstacle: o },
                    _ => SegmentKind::Transit,
                };
                let path = self.free_motion(
                    &start,
                    vec![home.clone()],
                    &*validator,
                    motion,
                    rng,
                    deadline,
                )?;
                segments.push(self.segment(*arm, kind, path));
                next.arms[arm.index()] = home;
            }
            Transition::Grasp { obstacle, params } => {
                // free motion to the pre-grasp pose, then the straight approach
                let target = self.targets(state, t).into_iter().next()?;
                let pre = self.backed_off(&target);
                let goals = self.ik_goals(arm, &pre, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_pre = path.last()?.clone();
                segments.push(self.segment(arm, SegmentKind::Transit, path));
                let contact = self.geometry.contact_validator(state, arm, *obstacle);
                let q_end = self.ik_near(arm, &target, &q_pre, &*contact, rng)?;
                if !contact.check_motion(&q_pre, &q_end).is_valid() {
                    return None;
                }
                segments.push(self.segment(
                    arm,
                    SegmentKind::Reach {
                        obstacle: *obstacle,
                    },
                    vec![q_pre, q_end.clone()],
                ));
                let ObstacleState::Resting { pose } = &state.obstacles[*obstacle] else {
                    return None;
                };
                let tool = self.tool_pose(arm, &q_end)?;
                next.obstacles[*obstacle] = ObstacleState::Held {
                    grasp: pose.inverse() * tool,
                    params: *params,
                };
                next.arms[arm.index()] = q_end;
            }
            Transition::Place {
                obstacle,
                x,
                y,
                yaw,
            } => {
                let target = self.targets(state, t).into_iter().next()?;
                let goals = self.ik_goals(arm, &target, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_place = path.last()?.clone();
                segments.push(self.segment(
                    arm,
                    SegmentKind::Transfer {
                        obstacle: *obstacle,
                    },
                    path,
                ));
                next.obstacles[*obstacle] = ObstacleState::Resting {
                    pose: self.place_pose(*obstacle, *x, *y, *yaw),
                };
                // release, then back off straight along the tool axis
                next.arms[arm.index()] = q_place.clone();
                let contact = self.geometry.contact_validator(&next, arm, *obstacle);
                let q_back =
                    self.ik_near(arm, &self.backed_off(&target), &q_place, &*contact, rng)?;
                if !contact.check_motion(&q_place, &q_back).is_valid() {
                    return None;
                }
                segments.push(self.segment(
                    arm,
                    SegmentKind::Release {
                        obstacle: *obstacle,
                    },
                    vec![q_place, q_back.clone()],
                ));
                next.arms[arm.index()] = q_back;
            }
            Transition::Wipe { strip, .. } => {
                let targets = self.targets(state, t);
                let (on_start, on_end) = (targets.first()?, targets.get(1)?);
                let hover_start = self.hover(on_start);
                let goals = self.ik_goals(arm, &hover_start, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_hover = path.last()?.clone();
                segments.push(self.segment(arm, SegmentKind::Transit, path));
                // descend: IK seeded at the hover configuration, a straight joint segment
                let q_contact = self.ik_near(arm, on_start, &q_hover, &*validator, rng)?;
                if !validator.check_motion(&q_hover, &q_contact).is_valid() {
                    return None;
                }
                segments.push(self.segment(
                    arm,
                    SegmentKind::Approach { strip: *strip },
                    vec![q_hover, q_contact.clone()],
                ));
                let term = match deadline.checked_duration_since(Instant::now()) {
                    Some(left) => Termination::timeout(self.config.strip_timeout.min(left))
                        .with_max_iterations(self.config.strip_iterations),
                    None => return None,
                };
                let wipe = self
                    .strip_planner
                    .plan_strip(&q_contact, on_start, on_end, &*validator, &term, rng)
                    .ok()?;
                let q_end = wipe.last()?.clone();
                segments.push(self.segment(arm, SegmentKind::Wipe { strip: *strip }, wipe));
                let hover_end = self.hover(on_end);
                let q_lift = self.ik_near(arm, &hover_end, &q_end, &*validator, rng)?;
                if !validator.check_motion(&q_end, &q_lift).is_valid() {
                    return None;
                }
                segments.push(self.segment(
                    arm,
                    SegmentKind::Retreat { strip: *strip },
                    vec![q_end, q_lift.clone()],
                ));
                next.wiped[*strip] = true;
                next.arms[arm.index()] = q_lift;
            }
            Transition::Push { obstacle, .. } => {
                let p = self.push_poses(state, t)?;
                // free motion to the hand behind the face, fingers low
                let goals = self.ik_goals(arm, &p.pre, &start, &*validator, rng);
                let path = self.free_motion(&start, goals, &*validator, motion, rng, deadline)?;
                let q_pre = path.last()?.clone();
                segments.push(self.segment(arm, SegmentKind::Transit, path));
                // straight in until the finger touches the face: the nominal contact, or
                // where the contact validator first meets the obstacle, if just before
                let contact = self.geometry.contact_validator(state, arm, *obstacle);
                let q_nominal = self.ik_continue(arm, &p.contact, &q_pre, rng)?;
                let q_touch = match contact.check_motion(&q_pre, &q_nominal) {
                    MotionCheck::Valid => q_nominal,
                    MotionCheck::Invalid { last_valid } => {
                        if (1.0 - last_valid) * PUSH_BACK > PUSH_EARLY_CONTACT {
                            return None;
                        }
                        let q = lerp(&q_pre, &q_nominal, last_valid);
                        if !contact.check_motion(&q_pre, &q).is_valid() {
                            return None;
                        }
                        q
                    }
                };
                segments.push(self.segment(
                    arm,
                    SegmentKind::Reach {
                        obstacle: *obstacle,
                    },
                    vec![q_pre, q_touch.clone()],
                ));
                // the push: the tool straight along the surface, the obstacle attached
                // at the contact (IK every centimetre so the carried obstacle keeps to
                // the surface between waypoints)
                let carry = self.push_carry_state(state, *obstacle, &q_touch)?;
                let carried = self.geometry.motion_validator(&carry, arm);
                let touch = self.tool_pose(arm, &q_touch)?;
                let distance = match t {
                    Transition::Push { distance, .. } => *distance,
                    _ => return None,
                };
                let n = ((distance / PUSH_STEP).ceil() as usize).max(1);
                let mut path = vec![q_touch];
                for k in 1..=n {
                    let shift = p.dir * (distance * k as f64 / n as f64);
                    let target = Translation3::from(shift) * touch;
                    let q = self.ik_continue(arm, &target, path.last()?, rng)?;
                    if !carried.check_motion(path.last()?, &q).is_valid() {
                        return None;
                    }
                    path.push(q);
                }
                let q_end = path.last()?.clone();
                let ObstacleState::Held { grasp, .. } = &carry.obstacles[*obstacle] else {
                    return None;
                };
                let end = self.pushed_pose(
                    state,
                    *obstacle,
                    &(self.tool_pose(arm, &q_end)? * grasp.inverse()),
                )?;
                segments.push(self.segment(
                    arm,
                    SegmentKind::Transfer {
                        obstacle: *obstacle,
                    },
                    path,
                ));
                // let go where it is, then back off up and away from the face
                next.obstacles[*obstacle] = ObstacleState::Resting { pose: end };
                next.arms[arm.index()] = q_end.clone();
                let contact = self.geometry.contact_validator(&next, arm, *obstacle);
                let back = Translation3::from(
                    -p.dir * PUSH_RETREAT_BACK + Vector3::z() * self.spec.approach,
                ) * self.tool_pose(arm, &q_end)?;
                let q_back = self.ik_near(arm, &back, &q_end, &*contact, rng)?;
                if !contact.check_motion(&q_end, &q_back).is_valid() {
                    return None;
                }
                segments.push(self.segment(
                    arm,
                    SegmentKind::Release {
                        obstacle: *obstacle,
                    },
                    vec![q_end, q_back.clone()],
                ));
                next.arms[arm.index()] = q_back;
            }
        }
        Some(PlanStep {
            transition: t.clone(),
            segments,
            state: next,
        })
    }

    /// Where a pushed obstacle rests given where the hand carried it to (`carried`):
    /// that position in the plane, its resting height and orientation unchanged.
    fn pushed_pose(&self, state: &TaskState, obstacle: usize, carried: &Pose) -> Option<Pose> {
        let ObstacleState::Resting { pose } = state.obstacles.get(obstacle)? else {
            return None;
        };
        let t = carried.translation.vector;
        Some(Pose::from_parts(
            Translation3::new(t.x, t.y, pose.translation.z),
            pose.rotation,
        ))
    }

    /// An IK solution close to `seed` (a continuation, no jump to another branch),
    /// whether valid or not; `None` when IK fails or jumps.
    fn ik_continue(
        &self,
        arm: ArmId,
        target: &Pose,
        seed: &[f64],
        rng: &mut dyn Rng,
    ) -> Option<Vec<f64>> {
        let m = &self.arms[arm.index()];
        let local = self.spec.arms[arm.index()].base.inverse() * target;
        let sol = m.ik.solve(&local, Some(seed), rng).ok()?;
        let jump = sol
            .q
            .iter()
            .zip(seed)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (jump < 0.5).then_some(sol.q)
    }

    /// An IK solution close to `seed` (a short straight move away), or `None`.
    fn ik_near(
        &self,
        arm: ArmId,
        target: &Pose,
        seed: &[f64],
        validator: &dyn MotionValidator,
        rng: &mut dyn Rng,
    ) -> Option<Vec<f64>> {
        let m = &self.arms[arm.index()];
        let local = self.spec.arms[arm.index()].base.inverse() * target;
        let sol = m.ik.solve(&local, Some(seed), rng).ok()?;
        // a continuation, not a jump to another IK branch
        let jump = sol
            .q
            .iter()
            .zip(seed)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (jump < 0.5 && validator.is_valid(&sol.q)).then_some(sol.q)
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

/// The poses of one push (world frame).
struct PushPoses {
    /// The tool behind the obstacle, [`PUSH_BACK`] before the contact.
    pre: Pose,
    /// The tool with the pushing finger touching the face (nominal).
    contact: Pose,
    /// The tool at the end of the push.
    end_tool: Pose,
    /// The obstacle at the end of the push.
    end: Pose,
    /// The push direction (unit, in the plane).
    dir: Vector3<f64>,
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

#[cfg(test)]
mod tests {
    //! The search's guidance on the closed-form double world: goal states hold
    //! nothing, obstacles off the strips are left alone, grasp modes by face.
    use super::*;
    use crate::task::TrapezoidTimer;
    use crate::testing::task_double::{
        DoubleStripPlanner, DoubleWorld, FreeFlyer, StraightLinePlanner, double_spec,
    };
    use rand::SeedableRng;

    fn plan(spec: &TaskSpec, config: TaskPlannerConfig, seed: u64) -> Result<TaskPlan, TaskError> {
        plan_in(spec, &DoubleWorld::new(spec.clone()), config, seed)
    }

    /// A job planned on `geometry` (the double world or a narrowing of it), the plan
    /// re-validated.
    fn plan_in(
        spec: &TaskSpec,
        geometry: &dyn TaskGeometry,
        config: TaskPlannerConfig,
        seed: u64,
    ) -> Result<TaskPlan, TaskError> {
        let flyer = FreeFlyer::default();
        let arm = flyer.arm_models();
        let strip = DoubleStripPlanner {
            base: spec.arms[ArmId::Wiper.index()].base,
        };
        let planner = TaskPlanner::new(spec, [arm, arm], geometry, &strip, &TrapezoidTimer, config);
        let mut wiper = StraightLinePlanner {
            limits: flyer.joint_limits().to_vec(),
        };
        let mut gripper = wiper.clone();
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let r = planner.plan(&mut [&mut wiper, &mut gripper], &mut rng);
        if let Ok(p) = &r {
            assert_eq!(planner.validate_plan(p), Ok(()));
        }
        r
    }

    fn final_state(p: &TaskPlan) -> &TaskState {
        p.steps.last().map_or(&p.initial, |s| &s.state)
    }

    #[test]
    fn a_state_holding_an_obstacle_is_no_goal() {
        let spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.0, 0.0)]);
        let mut s = TaskState::initial(&spec);
        s.wiped.iter_mut().for_each(|w| *w = true);
        assert!(s.is_goal());
        s.obstacles[0] = ObstacleState::Held {
            grasp: Pose::identity(),
            params: GraspParams {
                mode: grasp_modes(&spec.obstacles[0].size, &spec.grasp)[0].0,
                tilt: 0.0,
                slide: 0.0,
            },
        };
        assert!(!s.is_goal());
    }

    #[test]
    fn plans_end_with_every_obstacle_put_down() {
        // the job of the `task_double` example, whose seed 1 used to end holding A2
        let spec = double_spec(&[
            ("A1", [0.05, 0.05, 0.05], 0.0, 0.05),
            ("A2", [0.05, 0.05, 0.05], -0.1, -0.12),
        ]);
        for seed in 0..20 {
            for rules in [RuleSwitches::ALL, RuleSwitches::NONE] {
                let cfg = TaskPlannerConfig {
                    rules,
                    ..Default::default()
                };
                let p = plan(&spec, cfg, seed).expect("a plan");
                let last = final_state(&p);
                assert!(last.wiped.iter().all(|w| *w));
                assert_eq!(last.held(), None, "seed {seed}: the plan ends holding");
                let mut held = None;
                for step in &p.steps {
                    match step.transition {
                        Transition::Grasp { obstacle, .. } => held = Some(obstacle),
                        Transition::Place { obstacle, .. } => {
                            assert_eq!(held.take(), Some(obstacle));
                        }
                        _ => {}
                    }
                }
                assert_eq!(held, None, "seed {seed}: a grasp without its place");
            }
        }
    }

    #[test]
    fn obstacles_off_the_strips_stay_where_they_are() {
        // two cubes block strips, four rest beside the region: only the two move
        let spec = double_spec(&[
            ("A1", [0.05, 0.05, 0.05], 0.0, 0.1),
            ("A2", [0.05, 0.05, 0.05], -0.1, -0.15),
            ("F1", [0.05, 0.05, 0.05], 0.3, 0.3),
            ("F2", [0.05, 0.05, 0.05], 0.3, -0.3),
            ("F3", [0.05, 0.05, 0.05], -0.3, 0.3),
            ("F4", [0.05, 0.05, 0.05], -0.3, -0.3),
        ]);
        let mut needless = 0;
        let mut plans = 0;
        for seed in 0..10 {
            let p = plan(&spec, TaskPlannerConfig::default(), seed).expect("a plan");
            plans += p.stats.motion_plans;
            let moved: Vec<usize> = p
                .steps
                .iter()
                .filter_map(|s| match s.transition {
                    Transition::Grasp { obstacle, .. } => Some(obstacle),
                    _ => None,
                })
                .collect();
            assert!(moved.contains(&0) && moved.contains(&1), "{moved:?}");
            needless += moved.iter().filter(|o| **o >= 2).count();
        }
        eprintln!("{needless} needless moves, {plans} motion plans in 10 jobs");
        assert!(needless <= 4, "{needless} needless moves in 10 jobs");
        assert!(plans <= 10 * 40, "{plans} motion plans in 10 jobs");
    }

    #[test]
    fn places_keep_room_for_the_fingers_around_obstacles_still_to_move() {
        let spec = double_spec(&[
            ("A1", [0.05, 0.05, 0.05], 0.0, 0.0),
            ("A2", [0.05, 0.05, 0.05], 0.3, 0.3),
        ]);
        let world = DoubleWorld::new(spec.clone());
        let flyer = FreeFlyer::default();
        let arm = flyer.arm_models();
        let strip = DoubleStripPlanner::default();
        let planner = TaskPlanner::new(
            &spec,
            [arm, arm],
            &world,
            &strip,
            &TrapezoidTimer,
            TaskPlannerConfig::default(),
        );
        let mut state = TaskState::initial(&spec);
        state.obstacles[1] = ObstacleState::Held {
            grasp: Pose::identity(),
            params: GraspParams {
                mode: grasp_modes(&spec.obstacles[1].size, &spec.grasp)[0].0,
                tilt: 0.0,
                slide: 0.0,
            },
        };
        let blocking = planner.blocking_of(&state);
        assert_eq!(blocking, vec![0b010, 0]);
        let r = footprint_radius(&spec.obstacles[0].size);
        assert!((r - 0.5 * 0.05f64.hypot(0.05)).abs() < 1e-12);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let (mut places, mut close) = (0, 0);
        for _ in 0..2000 {
            if let Some(Transition::Place { x, y, .. }) =
                planner.sample_transition(&state, &blocking, &mut rng)
            {
                places += 1;
                if x.hypot(y) < 2.0 * r + FINGER_ROOM {
                    close += 1;
                }
            }
        }
        // the disc kept clear is 5 % of the surface: all 8 draws land in it 4e-11 of the time
        assert!(places > 500, "{places} places");
        assert_eq!(
            close, 0,
            "{close} of {places} places crowd the cube on the strip"
        );
    }

    #[test]
    fn grasp_modes_follow_the_face_directions() {
        assert_eq!(face_weight(1.0), 1.0);
        assert_eq!(face_weight(0.0), 0.25);
        assert_eq!(face_weight(-1.0), 0.0);
        // sampled grasps never take the face the obstacle rests on
        let spec = double_spec(&[("A1", [0.05, 0.05, 0.05], 0.0, 0.0)]);
        let world = DoubleWorld::new(spec.clone());
        let flyer = FreeFlyer::default();
        let arm = flyer.arm_models();
        let strip = DoubleStripPlanner::default();
        let planner = TaskPlanner::new(
            &spec,
            [arm, arm],
            &world,
            &strip,
            &TrapezoidTimer,
            TaskPlannerConfig::default(),
        );
        let state = TaskState::initial(&spec);
        let blocking = planner.blocking_of(&state);
        assert_eq!(
            blocking,
            vec![0b010],
            "the cube at the centre blocks strip 1"
        );
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let (mut top, mut side) = (0, 0);
        for _ in 0..2000 {
            if let Some(Transition::Grasp { params, .. }) =
                planner.sample_transition(&state, &blocking, &mut rng)
            {
                let m = params.mode;
                assert!(m.normal_axis != 2 || m.positive, "bottom face sampled");
                if m.normal_axis == 2 {
                    top += 1;
                } else {
                    side += 1;
                }
            }
        }
        // 4 top modes at weight 1 against 16 side modes at 0.25: even odds
        let f = f64::from(top) / f64::from(top + side);
        assert!((f - 0.5).abs() < 0.06, "top share {f}");
    }

    /// The double world with its tool rule narrowed by `clear` (a grasp or push pose
    /// passes only when the double world's rule and `clear` both pass).
    struct Narrowed<F> {
        world: DoubleWorld,
        clear: F,
    }

    impl<F: Fn(&TaskState, usize, &Pose) -> bool + Send + Sync> TaskGeometry for Narrowed<F> {
        fn motion_validator<'a>(
            &'a self,
            state: &TaskState,
            arm: ArmId,
        ) -> Box<dyn MotionValidator + 'a> {
            self.world.motion_validator(state, arm)
        }
        fn contact_validator<'a>(
            &'a self,
            state: &TaskState,
            arm: ArmId,
            obstacle: usize,
        ) -> Box<dyn MotionValidator + 'a> {
            self.world.contact_validator(state, arm, obstacle)
        }
        fn place_clear(&self, state: &TaskState, obstacle: usize, pose: &Pose) -> bool {
            self.world.place_clear(state, obstacle, pose)
        }
        fn grasp_clear(&self, state: &TaskState, obstacle: usize, tool: &Pose) -> bool {
            self.world.grasp_clear(state, obstacle, tool) && (self.clear)(state, obstacle, tool)
        }
        fn wiper_clear(&self, state: &TaskState, tool: &Pose) -> bool {
            self.world.wiper_clear(state, tool)
        }
        fn strip_clear(&self, state: &TaskState, strip: usize, height: f64) -> bool {
            self.world.strip_clear(state, strip, height)
        }
        fn obstacle_clear_of_strip(
            &self,
            obstacle: usize,
            pose: &Pose,
            strip: usize,
            height: f64,
        ) -> bool {
            self.world
                .obstacle_clear_of_strip(obstacle, pose, strip, height)
        }
    }

    #[test]
    fn an_obstacle_whose_every_grasp_is_blocked_is_named() {
        let spec = double_spec(&[
            ("A1", [0.05, 0.05, 0.05], 0.0, 0.1),
            ("A2", [0.05, 0.05, 0.05], -0.1, -0.15),
        ]);
        // obstacle 1's every grasp blocked (as if its neighbours stood where the open
        // fingers go)
        let geometry = Narrowed {
            world: DoubleWorld::new(spec.clone()),
            clear: |_: &TaskState, obstacle: usize, _: &Pose| obstacle != 1,
        };
        let timeout = Duration::from_millis(200);
        let config = TaskPlannerConfig {
            timeout,
            ..Default::default()
        };
        let t0 = Instant::now();
        match plan_in(&spec, &geometry, config, 4) {
            Err(TaskError::Timeout { cause, stats }) => {
                assert_eq!(cause, FailureCause::GraspBlocked("A2".into()));
                assert!(stats.object_tool.prunes > 0);
            }
            other => panic!("expected a timeout, got {other:?}"),
        }
        assert!(t0.elapsed() < timeout + Duration::from_millis(100));
        // the blocking is the object / tool rule's finding: with that rule off the
        // double's motion validators, which do not model it, let A2 be taken
        let config = TaskPlannerConfig {
            timeout,
            rules: RuleSwitches {
                object_tool: false,
                ..RuleSwitches::ALL
            },
            ..Default::default()
        };
        assert!(plan_in(&spec, &geometry, config, 4).is_ok_and(|p| {
            p.steps
                .iter()
                .any(|s| matches!(s.transition, Transition::Grasp { obstacle: 1, .. }))
        }));
    }

    /// Room kept for the hand: a grasp (or push) pose whose tool point comes within this
    /// of another resting obstacle's centre fails the tool rule, as the open fingers
    /// would meet that neighbour.
    const HAND_ROOM: f64 = 0.065;

    fn hand_room(state: &TaskState, obstacle: usize, tool: &Pose) -> bool {
        let p = tool.translation.vector;
        state.obstacles.iter().enumerate().all(|(j, o)| match o {
            ObstacleState::Resting { pose } if j != obstacle => {
                (pose.translation.vector - p).xy().norm() >= HAND_ROOM
            }
            _ => true,
        })
    }

    #[test]
    fn two_boxed_in_obstacles_are_freed_by_a_push() {
        // two cubes 6 cm apart (1 cm between their faces) on the strips: every grasp of
        // either puts the hand within 6.5 cm of the other's centre
        let spec = double_spec(&[
            ("A1", [0.05, 0.05, 0.05], 0.0, 0.03),
            ("A2", [0.05, 0.05, 0.05], 0.06, 0.03),
        ]);
        let geometry = Narrowed {
            world: DoubleWorld::new(spec.clone()),
            clear: hand_room,
        };
        let run = |push: bool, seed: u64| {
            let config = TaskPlannerConfig {
                timeout: Duration::from_millis(if push { 5000 } else { 300 }),
                push,
                ..Default::default()
            };
            plan_in(&spec, &geometry, config, seed)
        };
        // without pushes: no plan, the boxed-in obstacle named
        match run(false, 1) {
            Err(TaskError::Timeout { cause, .. }) => {
                assert!(matches!(cause, FailureCause::GraspBlocked(_)), "{cause:?}");
            }
            other => panic!("expected a timeout, got {other:?}"),
        }
        for seed in 0..5 {
            let p = run(true, seed).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert!(p.pushes() >= 1, "seed {seed}: solved without a push");
            assert!(p.stats.push.found as usize >= p.pushes());
            let mut state = p.initial.clone();
            for step in &p.steps {
                if let Transition::Push {
                    obstacle,
                    direction,
                    distance,
                    ..
                } = step.transition
                {
                    assert_eq!(state.held(), None);
                    // the obstacle moved by the distance along the direction, on the
                    // surface, its orientation kept
                    let (ObstacleState::Resting { pose: a }, ObstacleState::Resting { pose: b }) =
                        (&state.obstacles[obstacle], &step.state.obstacles[obstacle])
                    else {
                        panic!("a push leaves its obstacle resting");
                    };
                    let moved = b.translation.vector - a.translation.vector;
                    let want = Vector3::new(direction.cos(), direction.sin(), 0.0) * distance;
                    assert!((moved - want).norm() < 1e-6, "{moved:?} vs {want:?}");
                    assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
                    let kinds: Vec<SegmentKind> = step.segments.iter().map(|s| s.kind).collect();
                    assert_eq!(
                        kinds,
                        vec![
                            SegmentKind::Transit,
                            SegmentKind::Reach { obstacle },
                            SegmentKind::Transfer { obstacle },
                            SegmentKind::Release { obstacle },
                        ]
                    );
                }
                state = step.state.clone();
            }
            assert!(state.is_goal());
            // the first grasp comes after a push
            let first_grasp = p
                .steps
                .iter()
                .position(|s| matches!(s.transition, Transition::Grasp { .. }));
            let first_push = p
                .steps
                .iter()
                .position(|s| matches!(s.transition, Transition::Push { .. }));
            assert!(first_push < first_grasp, "seed {seed}");
        }
    }
}
