//! Test doubles for the integration tests: a spatial 6-joint arm with a hand on a fixed
//! joint, its capsule geometry, and seeded random helpers.

#![allow(dead_code)]

use geom_gjk::RobotCollider;
use nalgebra::{Isometry3, Matrix6xX, Translation3, UnitQuaternion, Vector3};
use std::sync::Arc;
use tamp_core::{
    AllowedCollisions, JointLimits, KinematicTree, Kinematics, LinkShape, Pose, Result,
    RobotGeometry, Shape, TreeJoint, TreeLink, error::check_vector,
};

/// Six revolute joints (axes z, y, y, z, y, z in their link frames), links of the given
/// lengths along z, and a `hand` link fixed 0.1 m past link 6.
#[derive(Debug, Clone)]
pub struct Chain6 {
    pub lengths: [f64; 6],
    joints: Vec<String>,
    links: Vec<String>,
    limits: Vec<JointLimits>,
}

pub const AXES: [usize; 6] = [2, 1, 1, 2, 1, 2];

impl Default for Chain6 {
    fn default() -> Self {
        Self {
            lengths: [0.3, 0.4, 0.35, 0.1, 0.1, 0.08],
            joints: (1..=6).map(|i| format!("j{i}")).collect(),
            links: ["base", "l1", "l2", "l3", "l4", "l5", "l6", "hand"]
                .map(String::from)
                .to_vec(),
            limits: vec![JointLimits::new(-3.0, 3.0); 6],
        }
    }
}

fn axis(k: usize) -> Vector3<f64> {
    let mut v = Vector3::zeros();
    v[k] = 1.0;
    v
}

impl Kinematics for Chain6 {
    fn dof(&self) -> usize {
        6
    }
    fn joint_names(&self) -> &[String] {
        &self.joints
    }
    fn joint_limits(&self) -> &[JointLimits] {
        &self.limits
    }
    fn link_names(&self) -> &[String] {
        &self.links
    }
    fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> Result<()> {
        check_vector("q", q, 6)?;
        poses[0] = Pose::identity();
        // joint i sits at the end of link i (link 0 = base of height 0.1)
        let mut t = Pose::identity();
        for i in 0..6 {
            let off = if i == 0 { 0.1 } else { self.lengths[i - 1] };
            t *= Pose::from_parts(
                Translation3::new(0.0, 0.0, off),
                UnitQuaternion::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis(AXES[i])),
                    q[i],
                ),
            );
            poses[i + 1] = t;
        }
        poses[7] = t * Pose::translation(0.0, 0.0, self.lengths[5] + 0.02);
        Ok(())
    }
    fn kinematic_tree(&self) -> Option<KinematicTree> {
        let mut links = vec![TreeLink {
            parent: 0,
            origin: Pose::identity(),
            joint: TreeJoint::Fixed,
        }];
        for (i, &k) in AXES.iter().enumerate() {
            let off = if i == 0 { 0.1 } else { self.lengths[i - 1] };
            links.push(TreeLink {
                parent: i,
                origin: Pose::translation(0.0, 0.0, off),
                joint: TreeJoint::Revolute {
                    index: i,
                    axis: axis(k),
                },
            });
        }
        links.push(TreeLink {
            parent: 6,
            origin: Pose::translation(0.0, 0.0, self.lengths[5] + 0.02),
            joint: TreeJoint::Fixed,
        });
        Some(KinematicTree { links })
    }
    fn jacobian(&self, q: &[f64], link: usize, jac: &mut Matrix6xX<f64>) -> Result<()> {
        let mut poses = vec![Pose::identity(); 8];
        self.link_poses(q, &mut poses)?;
        if jac.ncols() != 6 {
            *jac = Matrix6xX::zeros(6);
        }
        jac.fill(0.0);
        let p = poses[link].translation.vector;
        for j in 0..6 {
            if link > j {
                let w = poses[j + 1].rotation * axis(AXES[j]);
                let v = w.cross(&(p - poses[j + 1].translation.vector));
                jac.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
                jac.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
            }
        }
        Ok(())
    }
}

/// A capsule along z from the link origin over `len`.
pub fn capsule_on(link: usize, len: f64, radius: f64) -> LinkShape {
    LinkShape {
        link,
        origin: Isometry3::translation(0.0, 0.0, len / 2.0),
        shape: Shape::Capsule {
            half_length: len / 2.0,
            radius,
        },
    }
}

/// Capsules on the links, a box on the hand, adjacent links allowed.
pub fn chain6_geometry(arm: &Chain6) -> RobotGeometry {
    let mut shapes = vec![LinkShape {
        link: 0,
        origin: Isometry3::translation(0.0, 0.0, 0.05),
        shape: Shape::Cylinder {
            half_length: 0.05,
            radius: 0.08,
        },
    }];
    for (i, l) in arm.lengths.iter().enumerate() {
        shapes.push(capsule_on(i + 1, *l, 0.04));
    }
    shapes.push(LinkShape {
        link: 7,
        origin: Isometry3::translation(0.0, 0.0, 0.03),
        shape: Shape::Box {
            half_extents: Vector3::new(0.08, 0.02, 0.03),
        },
    });
    let mut allowed = AllowedCollisions::default();
    let names = arm.link_names();
    for i in 0..7 {
        allowed.allow(&names[i], &names[i + 1]);
    }
    allowed.allow("l5", "hand");
    allowed.allow("l5", "l3");
    RobotGeometry {
        link_names: names.to_vec(),
        shapes,
        allowed,
    }
}

pub fn chain6_robot() -> Arc<RobotCollider> {
    let arm = Chain6::default();
    let g = chain6_geometry(&arm);
    Arc::new(RobotCollider::from_kinematics(arm, &g).expect("valid chain"))
}

/// A uniform f64 in [lo, hi).
pub fn uniform(rng: &mut dyn tamp_core::rand::Rng, lo: f64, hi: f64) -> f64 {
    lo + tamp_core::planning::uniform01(rng) * (hi - lo)
}

/// A random configuration within limits.
pub fn random_q(rng: &mut dyn tamp_core::rand::Rng, n: usize) -> Vec<f64> {
    (0..n).map(|_| uniform(rng, -3.0, 3.0)).collect()
}
