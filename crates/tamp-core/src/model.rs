//! Kinematics and dynamics of a serial or tree-shaped robot.
//!
//! The convention: a model has `num_links()` links (index 0 is the root) and `dof()`
//! movable joints, ordered depth-first from the root link with children in file order.
//! Poses are in the root link's frame. A frame Jacobian is 6 x dof, rows
//! `[vx, vy, vz, wx, wy, wz]`: the linear velocity of the link frame's origin and the
//! angular velocity, both in root axes (Pinocchio's `LOCAL_WORLD_ALIGNED`).

use crate::{JointLimits, Pose, Result};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3};

/// Forward kinematics and Jacobians.
///
/// Implementations are pure functions of `q`: `&self` methods, safe to call from several
/// threads, writing into caller-provided buffers so that hot loops do not allocate.
pub trait Kinematics: Send + Sync {
    /// Number of movable joints (the length of `q`).
    fn dof(&self) -> usize;
    /// Names of the movable joints, in `q` order.
    fn joint_names(&self) -> &[String];
    /// Limits of the movable joints, in `q` order.
    fn joint_limits(&self) -> &[JointLimits];
    /// Names of all links; index 0 is the root.
    fn link_names(&self) -> &[String];
    /// Number of links.
    fn num_links(&self) -> usize {
        self.link_names().len()
    }
    /// Index of the link called `name`.
    fn link_index(&self, name: &str) -> Option<usize> {
        self.link_names().iter().position(|n| n == name)
    }
    /// Writes the pose of every link (root frame) for configuration `q` into `poses`
    /// (length `num_links()`).
    fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> Result<()>;
    /// Writes the 6 x dof frame Jacobian of link `link` at `q` into `jac` (resized to
    /// 6 x dof if it has another number of columns).
    fn jacobian(&self, q: &[f64], link: usize, jac: &mut Matrix6xX<f64>) -> Result<()>;

    /// Convenience: the pose of one link (allocates a pose buffer).
    fn link_pose(&self, q: &[f64], link: usize) -> Result<Pose> {
        let mut poses = vec![Pose::identity(); self.num_links()];
        self.link_poses(q, &mut poses)?;
        poses
            .get(link)
            .copied()
            .ok_or(crate::Error::IndexOutOfRange {
                what: "link",
                index: link,
                len: poses.len(),
            })
    }

    /// The model as a [`KinematicTree`] of fixed transforms and joint axes, for
    /// consumers that compile their own forward kinematics (batched or vectorised
    /// collision checks). `None` (the default) where the model has no such form.
    /// When `Some`, [`KinematicTree::link_poses`] must agree with
    /// [`Kinematics::link_poses`].
    fn kinematic_tree(&self) -> Option<KinematicTree> {
        None
    }
}

/// How a link moves relative to its joint frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TreeJoint {
    /// Rigidly attached.
    Fixed,
    /// Rotates by `q[index]` about the unit `axis` (joint frame).
    Revolute {
        /// Index into `q`.
        index: usize,
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Slides by `q[index]` along the unit `axis` (joint frame).
    Prismatic {
        /// Index into `q`.
        index: usize,
        /// Unit axis in the joint frame.
        axis: Vector3<f64>,
    },
}

/// One link of a [`KinematicTree`]: its pose is `parent * origin * joint(q)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TreeLink {
    /// Parent link (smaller than this link's index; ignored for the root).
    pub parent: usize,
    /// The joint frame in the parent link's frame.
    pub origin: Pose,
    /// The joint's motion.
    pub joint: TreeJoint,
}

/// A robot's links as a tree of fixed transforms and joints, parents before children
/// (`links[0]` is the root, at the identity).
///
/// ```
/// use tamp_core::model::{KinematicTree, TreeJoint, TreeLink};
/// use tamp_core::{Pose, nalgebra::Vector3};
///
/// // A link 1 m out along x, rotating about z.
/// let tree = KinematicTree {
///     links: vec![
///         TreeLink { parent: 0, origin: Pose::identity(), joint: TreeJoint::Fixed },
///         TreeLink {
///             parent: 0,
///             origin: Pose::translation(1.0, 0.0, 0.0),
///             joint: TreeJoint::Revolute { index: 0, axis: Vector3::z() },
///         },
///     ],
/// };
/// let mut poses = [Pose::identity(); 2];
/// tree.link_poses(&[std::f64::consts::FRAC_PI_2], &mut poses).unwrap();
/// assert!((poses[1].translation.vector - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
/// assert!((poses[1] * Vector3::x() - Vector3::y()).norm() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct KinematicTree {
    /// `links[i]` for link `i`.
    pub links: Vec<TreeLink>,
}

impl KinematicTree {
    /// Checks the tree: parents before children, unit axes, joint indices below `dof`.
    pub fn validate(&self, dof: usize) -> Result<()> {
        for (i, l) in self.links.iter().enumerate().skip(1) {
            if l.parent >= i {
                return Err(crate::Error::IndexOutOfRange {
                    what: "kinematic tree parent",
                    index: l.parent,
                    len: i,
                });
            }
            if let TreeJoint::Revolute { index, axis } | TreeJoint::Prismatic { index, axis } =
                l.joint
            {
                if index >= dof {
                    return Err(crate::Error::IndexOutOfRange {
                        what: "kinematic tree joint",
                        index,
                        len: dof,
                    });
                }
                let n = axis.norm();
                if n.is_nan() || (n - 1.0).abs() >= 1e-9 {
                    return Err(crate::Error::OutOfRange {
                        what: format!("norm of link {i}'s joint axis"),
                        value: n,
                        min: 1.0,
                        max: 1.0,
                    });
                }
            }
        }
        Ok(())
    }

    /// The pose of every link at `q` (a reference implementation, f64).
    pub fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> Result<()> {
        crate::error::check_vector("q", q, q.len())?;
        if poses.len() != self.links.len() {
            return Err(crate::Error::DimensionMismatch {
                what: "poses",
                expected: self.links.len(),
                got: poses.len(),
            });
        }
        for (i, l) in self.links.iter().enumerate() {
            let motion = match l.joint {
                TreeJoint::Fixed => Pose::identity(),
                TreeJoint::Revolute { index, axis } => {
                    let x = *q.get(index).ok_or(crate::Error::IndexOutOfRange {
                        what: "q",
                        index,
                        len: q.len(),
                    })?;
                    Pose::rotation(axis * x)
                }
                TreeJoint::Prismatic { index, axis } => {
                    let x = *q.get(index).ok_or(crate::Error::IndexOutOfRange {
                        what: "q",
                        index,
                        len: q.len(),
                    })?;
                    Pose::from_parts((axis * x).into(), Default::default())
                }
            };
            poses[i] = if i == 0 {
                l.origin * motion
            } else {
                poses[l.parent] * l.origin * motion
            };
        }
        Ok(())
    }
}

/// Rigid-body dynamics: `M(q) qdd + C(q, qd) qd + g(q) = tau`.
///
/// Rotor armature, where the model has it, is part of `M`'s diagonal.
pub trait Dynamics: Kinematics {
    /// Gravity vector in root axes (m/s^2), e.g. `[0, 0, -9.81]`.
    fn gravity_vector(&self) -> Vector3<f64>;
    /// Joint-space mass matrix `M(q)` into `m` (dof x dof, resized if needed).
    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) -> Result<()>;
    /// Inverse dynamics `tau = M qdd + C qd + g` (RNEA) into `tau`.
    fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut DVector<f64>,
    ) -> Result<()>;
    /// Generalised gravity `g(q)` into `g`.
    fn gravity(&self, q: &[f64], g: &mut DVector<f64>) -> Result<()> {
        let n = self.dof();
        let zeros = vec![0.0; n];
        self.inverse_dynamics(q, &zeros, &zeros, g)
    }
    /// Bias forces `C(q, qd) qd + g(q)` into `b`.
    fn bias_forces(&self, q: &[f64], qd: &[f64], b: &mut DVector<f64>) -> Result<()> {
        let zeros = vec![0.0; self.dof()];
        self.inverse_dynamics(q, qd, &zeros, b)
    }
    /// Coriolis and centrifugal torques `C(q, qd) qd` into `c`.
    fn coriolis(&self, q: &[f64], qd: &[f64], c: &mut DVector<f64>) -> Result<()> {
        let mut g = DVector::zeros(self.dof());
        self.gravity(q, &mut g)?;
        self.bias_forces(q, qd, c)?;
        *c -= g;
        Ok(())
    }
    /// Forward dynamics `qdd = M^-1 (tau - C qd - g)` into `qdd`.
    fn forward_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        qdd: &mut DVector<f64>,
    ) -> Result<()> {
        let n = self.dof();
        crate::error::check_vector("tau", tau, n)?;
        let mut m = DMatrix::zeros(n, n);
        self.mass_matrix(q, &mut m)?;
        let mut b = DVector::zeros(n);
        self.bias_forces(q, qd, &mut b)?;
        let rhs = DVector::from_column_slice(tau) - b;
        let chol = m.cholesky().ok_or_else(|| {
            crate::Error::Numerical("mass matrix is not positive definite".into())
        })?;
        *qdd = chol.solve(&rhs);
        Ok(())
    }
}

/// A solution found by an inverse-kinematics solver.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint positions (within limits).
    pub q: Vec<f64>,
    /// Distance between the reached and the target position (m).
    pub position_error: f64,
    /// Angle between the reached and the target orientation (rad).
    pub orientation_error: f64,
    /// Solver iterations used, all restarts together.
    pub iterations: u32,
}

/// Why an inverse-kinematics query failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// No restart converged within tolerance; the best attempt is attached.
    #[error(
        "no IK solution within tolerance (best: {:.2e} m, {:.2e} rad)",
        best.position_error,
        best.orientation_error
    )]
    NotConverged {
        /// The closest configuration found.
        best: IkSolution,
    },
    /// The query itself was malformed (non-finite target, wrong seed length).
    #[error("bad IK query: {0}")]
    BadQuery(#[from] crate::Error),
}

/// Inverse kinematics of one tool frame of an arm: a configuration placing the tool at
/// `target` (root frame), position and orientation.
pub trait InverseKinematics: Send + Sync {
    /// Number of joints of the solutions.
    fn dof(&self) -> usize;
    /// Solves for `target`, starting from `seed` when given (then from random
    /// restarts drawn from `rng`).
    fn solve(
        &self,
        target: &Pose,
        seed: Option<&[f64]>,
        rng: &mut dyn rand::Rng,
    ) -> Result<IkSolution, IkError>;
}
