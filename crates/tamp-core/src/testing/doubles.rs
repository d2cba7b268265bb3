//! Test doubles: small systems with closed-form answers.

use crate::planning::{MotionCheck, MotionValidator, StateValidator};
use crate::{Dynamics, JointLimits, Kinematics, Pose, Result, error::check_vector};
use nalgebra::{DMatrix, DVector, Matrix6xX, Translation3, UnitQuaternion, Vector3};

/// A planar two-link arm with point masses at the link ends, joints about z, links
/// along x, gravity along -y: the textbook arm with closed-form `M`, `C qd` and `g`.
///
/// Links: `base`, `link1` (at joint 1), `link2` (at joint 2), `tip`.
///
/// ```
/// use tamp_core::{Kinematics, testing::TwoLinkArm};
/// let arm = TwoLinkArm::default();
/// let tip = arm.link_pose(&[0.0, 0.0], 3).unwrap();
/// assert!((tip.translation.x - 2.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct TwoLinkArm {
    /// Link lengths (m).
    pub lengths: [f64; 2],
    /// Point masses at the link ends (kg).
    pub masses: [f64; 2],
    /// Gravity magnitude along -y (m/s^2).
    pub g0: f64,
    names: Vec<String>,
    links: Vec<String>,
    limits: Vec<JointLimits>,
}

impl Default for TwoLinkArm {
    fn default() -> Self {
        Self::new([1.0, 1.0], [1.0, 1.0], 9.81)
    }
}

impl TwoLinkArm {
    /// An arm with the given link lengths, end masses and gravity.
    pub fn new(lengths: [f64; 2], masses: [f64; 2], g0: f64) -> Self {
        Self {
            lengths,
            masses,
            g0,
            names: vec!["joint1".into(), "joint2".into()],
            links: ["base", "link1", "link2", "tip"].map(String::from).to_vec(),
            limits: vec![JointLimits::new(-std::f64::consts::PI, std::f64::consts::PI); 2],
        }
    }
    fn points(&self, q: &[f64]) -> [Vector3<f64>; 3] {
        let [l1, l2] = self.lengths;
        let p1 = Vector3::new(l1 * q[0].cos(), l1 * q[0].sin(), 0.0);
        let p2 = p1 + Vector3::new(l2 * (q[0] + q[1]).cos(), l2 * (q[0] + q[1]).sin(), 0.0);
        [Vector3::zeros(), p1, p2]
    }
}

impl Kinematics for TwoLinkArm {
    fn dof(&self) -> usize {
        2
    }
    fn joint_names(&self) -> &[String] {
        &self.names
    }
    fn joint_limits(&self) -> &[JointLimits] {
        &self.limits
    }
    fn link_names(&self) -> &[String] {
        &self.links
    }
    fn link_poses(&self, q: &[f64], poses: &mut [Pose]) -> Result<()> {
        check_vector("q", q, 2)?;
        if poses.len() != 4 {
            return Err(crate::Error::DimensionMismatch {
                what: "poses",
                expected: 4,
                got: poses.len(),
            });
        }
        let [o, p1, p2] = self.points(q);
        let z = Vector3::z_axis();
        poses[0] = Pose::identity();
        poses[1] = Pose::from_parts(
            Translation3::from(o),
            UnitQuaternion::from_axis_angle(&z, q[0]),
        );
        let r12 = UnitQuaternion::from_axis_angle(&z, q[0] + q[1]);
        poses[2] = Pose::from_parts(Translation3::from(p1), r12);
        poses[3] = Pose::from_parts(Translation3::from(p2), r12);
        Ok(())
    }
    fn jacobian(&self, q: &[f64], link: usize, jac: &mut Matrix6xX<f64>) -> Result<()> {
        check_vector("q", q, 2)?;
        if link >= 4 {
            return Err(crate::Error::IndexOutOfRange {
                what: "link",
                index: link,
                len: 4,
            });
        }
        if jac.ncols() != 2 {
            *jac = Matrix6xX::zeros(2);
        }
        jac.fill(0.0);
        let pts = self.points(q);
        let p = match link {
            0 | 1 => pts[0],
            2 => pts[1],
            _ => pts[2],
        };
        let z = Vector3::z();
        // joint j moves link k when j < k (joint 1 moves links 1.., joint 2 moves 2..)
        for j in 0..2 {
            if link > j {
                let v = z.cross(&(p - pts[j]));
                jac.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
                jac[(5, j)] = 1.0;
            }
        }
        Ok(())
    }
}

impl Dynamics for TwoLinkArm {
    fn gravity_vector(&self) -> Vector3<f64> {
        Vector3::new(0.0, -self.g0, 0.0)
    }
    fn mass_matrix(&self, q: &[f64], m: &mut DMatrix<f64>) -> Result<()> {
        check_vector("q", q, 2)?;
        let [l1, l2] = self.lengths;
        let [m1, m2] = self.masses;
        let c2 = q[1].cos();
        if m.shape() != (2, 2) {
            *m = DMatrix::zeros(2, 2);
        }
        m[(0, 0)] = m1 * l1 * l1 + m2 * (l1 * l1 + 2.0 * l1 * l2 * c2 + l2 * l2);
        m[(0, 1)] = m2 * (l1 * l2 * c2 + l2 * l2);
        m[(1, 0)] = m[(0, 1)];
        m[(1, 1)] = m2 * l2 * l2;
        Ok(())
    }
    fn inverse_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut DVector<f64>,
    ) -> Result<()> {
        check_vector("qd", qd, 2)?;
        check_vector("qdd", qdd, 2)?;
        let mut m = DMatrix::zeros(2, 2);
        self.mass_matrix(q, &mut m)?;
        let [l1, l2] = self.lengths;
        let [m1, m2] = self.masses;
        let s2 = q[1].sin();
        let h = m2 * l1 * l2 * s2;
        let c = [
            -h * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]),
            h * qd[0] * qd[0],
        ];
        let c1 = q[0].cos();
        let c12 = (q[0] + q[1]).cos();
        let g = [
            (m1 + m2) * self.g0 * l1 * c1 + m2 * self.g0 * l2 * c12,
            m2 * self.g0 * l2 * c12,
        ];
        if tau.len() != 2 {
            *tau = DVector::zeros(2);
        }
        for i in 0..2 {
            tau[i] = m[(i, 0)] * qdd[0] + m[(i, 1)] * qdd[1] + c[i] + g[i];
        }
        Ok(())
    }
}

/// An n-dimensional point robot in the box `[-1, 1]^n` among spherical obstacles: the
/// simplest world a planner must solve. Segments are checked every `resolution` (in
/// joint-space distance), end points included.
///
/// ```
/// use tamp_core::{StateValidator, MotionValidator, testing::DiscWorld};
/// let w = DiscWorld::new(2, vec![(vec![0.0, 0.0], 0.5)], 0.01);
/// assert!(!w.is_valid(&[0.0, 0.0]));
/// assert!(w.is_valid(&[0.9, 0.9]));
/// assert!(!w.check_motion(&[-0.9, 0.0], &[0.9, 0.0]).is_valid());
/// ```
#[derive(Debug, Clone)]
pub struct DiscWorld {
    dof: usize,
    obstacles: Vec<(Vec<f64>, f64)>,
    resolution: f64,
    checks: std::sync::Arc<std::sync::atomic::AtomicU64>,
}

impl DiscWorld {
    /// A world of dimension `dof` with `(centre, radius)` obstacles.
    pub fn new(dof: usize, obstacles: Vec<(Vec<f64>, f64)>, resolution: f64) -> Self {
        Self {
            dof,
            obstacles,
            resolution,
            checks: Default::default(),
        }
    }
    /// A 2-D world with a wall at x = 0 from y = -1 to y = 0.8 (a narrow gap on top),
    /// made of discs: a planner must go around it.
    pub fn wall() -> Self {
        let obstacles = (0..=18)
            .map(|i| (vec![0.0, -1.0 + 0.1 * i as f64], 0.06))
            .collect();
        Self::new(2, obstacles, 0.005)
    }
    /// The number of state checks done so far (through any clone).
    pub fn checks(&self) -> u64 {
        self.checks.load(std::sync::atomic::Ordering::Relaxed)
    }
    /// The box limits of the world, for a sampler.
    pub fn limits(&self) -> Vec<JointLimits> {
        vec![JointLimits::new(-1.0, 1.0); self.dof]
    }
}

impl StateValidator for DiscWorld {
    fn dof(&self) -> usize {
        self.dof
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.checks
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        q.len() == self.dof
            && q.iter().all(|x| x.is_finite() && (-1.0..=1.0).contains(x))
            && self
                .obstacles
                .iter()
                .all(|(c, r)| c.iter().zip(q).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() > r * r)
    }
}

impl MotionValidator for DiscWorld {
    fn check_motion(&self, a: &[f64], b: &[f64]) -> MotionCheck {
        if a.len() != self.dof || b.len() != self.dof {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        let steps = ((d / self.resolution).ceil() as usize).max(1);
        let mut q = vec![0.0; self.dof];
        let mut last = 0.0;
        for i in 0..=steps {
            let t = i as f64 / steps as f64;
            for k in 0..self.dof {
                q[k] = a[k] + t * (b[k] - a[k]);
            }
            if !self.is_valid(&q) {
                return MotionCheck::Invalid { last_valid: last };
            }
            last = t;
        }
        MotionCheck::Valid
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{check_dynamics_identities, check_jacobian_fd};

    #[test]
    fn two_link_arm_jacobian_matches_finite_differences() {
        let arm = TwoLinkArm::new([0.7, 0.4], [2.0, 1.0], 9.81);
        for link in 0..4 {
            let r = check_jacobian_fd(&arm, &[0.3, -1.1], link, 1e-6).unwrap();
            assert!(r.max_error() < 1e-8, "link {link}: {r:?}");
        }
    }

    #[test]
    fn two_link_arm_dynamics_identities_hold() {
        let arm = TwoLinkArm::new([0.7, 0.4], [2.0, 1.0], 9.81);
        let r =
            check_dynamics_identities(&arm, &[0.3, -1.1], &[0.5, -2.0], &[1.0, 0.2], 1e-6).unwrap();
        assert!(r.mass_asymmetry < 1e-14);
        assert!(r.mass_min_eigenvalue > 0.0);
        assert!(r.rnea_residual < 1e-12);
        assert!(r.forward_residual < 1e-9);
        assert!(r.passivity_residual < 1e-7, "{r:?}");
    }

    #[test]
    fn jacobian_check_detects_a_wrong_jacobian() {
        struct Broken(TwoLinkArm);
        impl Kinematics for Broken {
            fn dof(&self) -> usize {
                2
            }
            fn joint_names(&self) -> &[String] {
                self.0.joint_names()
            }
            fn joint_limits(&self) -> &[JointLimits] {
                self.0.joint_limits()
            }
            fn link_names(&self) -> &[String] {
                self.0.link_names()
            }
            fn link_poses(&self, q: &[f64], p: &mut [Pose]) -> Result<()> {
                self.0.link_poses(q, p)
            }
            fn jacobian(&self, q: &[f64], l: usize, j: &mut Matrix6xX<f64>) -> Result<()> {
                self.0.jacobian(q, l, j)?;
                j[(0, 1)] += 0.01;
                Ok(())
            }
        }
        let r = check_jacobian_fd(&Broken(TwoLinkArm::default()), &[0.3, 0.2], 3, 1e-6).unwrap();
        assert!(r.max_error() > 0.009);
    }

    #[test]
    fn disc_world_wall_blocks_the_straight_line() {
        let w = DiscWorld::wall();
        assert!(w.is_valid(&[-0.5, 0.0]) && w.is_valid(&[0.5, 0.0]));
        match w.check_motion(&[-0.5, 0.0], &[0.5, 0.0]) {
            MotionCheck::Invalid { last_valid } => assert!(last_valid > 0.4 && last_valid < 0.5),
            MotionCheck::Valid => panic!("the wall must block"),
        }
        assert!(w.check_motion(&[-0.5, 0.95], &[0.5, 0.95]).is_valid());
    }
}
