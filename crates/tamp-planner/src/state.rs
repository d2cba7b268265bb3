//! Task states and the transitions between them.

use crate::grasp::GraspParams;
use crate::spec::{ArmId, TaskSpec};
use tamp_core::Pose;

/// Where an obstacle is.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "state", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleState {
    /// Resting on the surface at a world pose.
    Resting {
        /// World pose of the obstacle's centre.
        pose: Pose,
    },
    /// Held by the gripper.
    Held {
        /// The tool pose in the object frame (`T_object_tool`).
        grasp: Pose,
        /// The grasp's parameters.
        params: GraspParams,
    },
}

/// A node of the task tree: every obstacle, both arms, the strips done.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskState {
    /// Configuration of each arm, by [`ArmId::index`].
    pub arms: [Vec<f64>; 2],
    /// Each obstacle's state, index-aligned with [`TaskSpec::obstacles`].
    pub obstacles: Vec<ObstacleState>,
    /// Which strips are wiped, index-aligned with [`TaskSpec::strips`].
    pub wiped: Vec<bool>,
}

impl TaskState {
    /// The initial state of a job: arms at home, obstacles where they are, nothing wiped.
    pub fn initial(spec: &TaskSpec) -> Self {
        Self {
            arms: [spec.arms[0].home.clone(), spec.arms[1].home.clone()],
            obstacles: spec
                .obstacles
                .iter()
                .map(|o| ObstacleState::Resting { pose: o.initial })
                .collect(),
            wiped: vec![false; spec.strips.len()],
        }
    }
    /// Whether this is a goal state: every strip wiped and nothing held (an obstacle
    /// the gripper took must have been put down again).
    pub fn is_goal(&self) -> bool {
        self.wiped.iter().all(|w| *w) && self.held().is_none()
    }
    /// The obstacle the gripper holds, if any.
    pub fn held(&self) -> Option<usize> {
        self.obstacles
            .iter()
            .position(|o| matches!(o, ObstacleState::Held { .. }))
    }
    /// The world pose of obstacle `i`, given the gripper's tool pose `gripper_tool`
    /// (needed only when it is held).
    pub fn obstacle_pose(&self, i: usize, gripper_tool: &Pose) -> Pose {
        match &self.obstacles[i] {
            ObstacleState::Resting { pose } => *pose,
            ObstacleState::Held { grasp, .. } => gripper_tool * grasp.inverse(),
        }
    }
    /// Configuration of `arm`.
    pub fn arm(&self, arm: ArmId) -> &[f64] {
        &self.arms[arm.index()]
    }
}

/// A unit motion with its continuous variables (paper section 3.1).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Transition {
    /// The gripper takes a resting obstacle.
    Grasp {
        /// Which obstacle.
        obstacle: usize,
        /// The grasp mode and its variables.
        params: GraspParams,
    },
    /// The gripper puts the held obstacle's bottom face centre on the surface.
    Place {
        /// Which obstacle (the held one).
        obstacle: usize,
        /// World x of the bottom face centre.
        x: f64,
        /// World y of the bottom face centre.
        y: f64,
        /// Rotation about the surface normal (rad), applied to the perceived orientation.
        yaw: f64,
    },
    /// The wiper wipes a strip: approach to its start, constrained motion to its end.
    Wipe {
        /// Which strip.
        strip: usize,
        /// The wiper turned by 180 deg about the surface normal.
        flip: bool,
    },
    /// An arm returns home.
    Home {
        /// Which arm.
        arm: ArmId,
    },
    /// The gripper, fingers as they are (open), pushes a resting obstacle straight
    /// along the surface: the hand comes down behind the obstacle, one finger moves in
    /// to touch the face, the hand pushes it `distance` along `direction` (the obstacle
    /// slides with the hand, kept on the surface, its orientation unchanged) and backs
    /// off up and away.
    Push {
        /// Which obstacle.
        obstacle: usize,
        /// World direction of the push in the surface plane (rad about world z, from
        /// world x).
        direction: f64,
        /// How far the obstacle moves (m).
        distance: f64,
        /// Angle of the finger axis (tool y) from the push direction about world z
        /// (rad, within +/- pi/2): the finger on the tool's +y side pushes, the other
        /// one stays behind or beside it.
        hand_yaw: f64,
    },
}

impl Transition {
    /// The arm that moves.
    pub fn arm(&self) -> ArmId {
        match self {
            Transition::Grasp { .. } | Transition::Place { .. } | Transition::Push { .. } => {
                ArmId::Gripper
            }
            Transition::Wipe { .. } => ArmId::Wiper,
            Transition::Home { arm } => *arm,
        }
    }
    /// A short name: "grasp", "place", "wipe", "home", "push".
    pub fn kind(&self) -> &'static str {
        match self {
            Transition::Grasp { .. } => "grasp",
            Transition::Place { .. } => "place",
            Transition::Wipe { .. } => "wipe",
            Transition::Home { .. } => "home",
            Transition::Push { .. } => "push",
        }
    }
}
