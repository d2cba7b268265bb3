//! Obstacles on the surface: held ones ride with a hand link through their grasp
//! transform, released ones rest on the surface where they were put.

use crate::powder::Footprint;
use crate::{Error, Result};
use nalgebra::{Translation3, UnitQuaternion, Vector2, Vector3};
use tamp_core::Pose;

/// Whether an obstacle rests or is carried.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObstacleState {
    /// Resting on the surface.
    Resting,
    /// Held by link `link` of the gripper arm, `grasp` = `link_pose^-1 * obstacle_pose`.
    Held {
        /// Hand link index (in the gripper arm's link poses).
        link: usize,
        /// Obstacle pose in the hand link's frame.
        grasp: Pose,
    },
}

/// A box obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Name (e.g. its type and number).
    pub name: String,
    /// Half extents of the box (m).
    pub half_extents: Vector3<f64>,
    /// Mass (kg).
    pub mass: f64,
    /// Pose of the box centre (world).
    pub pose: Pose,
    /// Resting or held.
    pub state: ObstacleState,
}

/// The obstacles of the scene.
#[derive(Debug, Clone, Default)]
pub struct Obstacles {
    items: Vec<Obstacle>,
}

impl Obstacles {
    /// No obstacles.
    pub fn new() -> Self {
        Self::default()
    }
    /// Places a resting box of `size` (m) with its bottom on the surface at height
    /// `surface_z`, centred at `(x, y)` and rotated by `yaw`. Returns its index.
    pub fn place(
        &mut self,
        name: &str,
        size: [f64; 3],
        mass: f64,
        at: [f64; 3],
        surface_z: f64,
    ) -> usize {
        let [x, y, yaw] = at;
        let half = Vector3::new(size[0], size[1], size[2]) * 0.5;
        self.items.push(Obstacle {
            name: name.to_string(),
            half_extents: half,
            mass,
            pose: Pose::from_parts(
                Translation3::new(x, y, surface_z + half.z),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
            ),
            state: ObstacleState::Resting,
        });
        self.items.len() - 1
    }
    /// All obstacles.
    pub fn all(&self) -> &[Obstacle] {
        &self.items
    }
    /// Obstacle `id`.
    pub fn get(&self, id: usize) -> Result<&Obstacle> {
        self.items.get(id).ok_or(Error::UnknownObstacle(id))
    }

    /// Attaches obstacle `id` to hand link `link`, now at `link_pose`: from here on it
    /// rides with the link.
    pub fn grasp(&mut self, id: usize, link: usize, link_pose: &Pose) -> Result<()> {
        let o = self.items.get_mut(id).ok_or(Error::UnknownObstacle(id))?;
        o.state = ObstacleState::Held {
            link,
            grasp: link_pose.inverse() * o.pose,
        };
        Ok(())
    }

    /// Moves every held obstacle with its hand link (`hand_poses` indexed by link).
    pub fn update(&mut self, hand_poses: &[Pose]) -> Result<()> {
        for o in &mut self.items {
            if let ObstacleState::Held { link, grasp } = o.state {
                let p = hand_poses
                    .get(link)
                    .ok_or(tamp_core::Error::IndexOutOfRange {
                        what: "hand link",
                        index: link,
                        len: hand_poses.len(),
                    })?;
                o.pose = p * grasp;
            }
        }
        Ok(())
    }

    /// Releases obstacle `id`: it comes to rest on the surface (height `surface_z`)
    /// below where it was let go, keeping its yaw.
    pub fn release(&mut self, id: usize, surface_z: f64) -> Result<()> {
        let o = self.items.get_mut(id).ok_or(Error::UnknownObstacle(id))?;
        let x = o.pose.rotation * Vector3::x();
        let yaw = x.y.atan2(x.x);
        o.pose = Pose::from_parts(
            Translation3::new(
                o.pose.translation.x,
                o.pose.translation.y,
                surface_z + o.half_extents.z,
            ),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        );
        o.state = ObstacleState::Resting;
        Ok(())
    }

    /// Footprints of the resting obstacles, for the powder map.
    pub fn resting_footprints(&self) -> impl Iterator<Item = Footprint> + '_ {
        self.items
            .iter()
            .filter(|o| o.state == ObstacleState::Resting)
            .map(|o| {
                let mut fp = Footprint::of_pose(&o.pose, [o.half_extents.x, o.half_extents.y]);
                fp.half = Vector2::new(o.half_extents.x, o.half_extents.y);
                fp
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_obstacle_rides_with_the_hand_and_rests_where_released() {
        let mut obs = Obstacles::new();
        let id = obs.place("A0", [0.05, 0.05, 0.05], 0.1, [0.1, 0.2, 0.0], 0.01);
        let hand = Pose::from_parts(Translation3::new(0.1, 0.2, 0.2), UnitQuaternion::identity());
        obs.grasp(id, 3, &hand).unwrap();
        let mut poses = vec![Pose::identity(); 4];
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.5);
        poses[3] = Pose::from_parts(Translation3::new(-0.1, 0.0, 0.3), yaw);
        obs.update(&poses).unwrap();
        let o = obs.get(id).unwrap();
        // the box keeps its offset (0, 0, -0.165) in the hand frame
        assert!((o.pose.translation.vector - Vector3::new(-0.1, 0.0, 0.135)).norm() < 1e-12);
        assert_eq!(obs.resting_footprints().count(), 0);
        obs.release(id, 0.01).unwrap();
        let o = obs.get(id).unwrap();
        assert!((o.pose.translation.z - 0.035).abs() < 1e-12);
        assert!((o.pose.translation.x + 0.1).abs() < 1e-12);
        let fp: Vec<_> = obs.resting_footprints().collect();
        assert_eq!(fp.len(), 1);
        assert!((fp[0].yaw - 0.5).abs() < 1e-12);
        assert!(obs.grasp(9, 0, &hand).is_err());
        // the powder map follows: blocked under the resting box only
        let pre = crate::Preston { k: 1.0 };
        let mut map =
            crate::PowderMap::new(nalgebra::Point2::new(0.0, 0.0), [0.4, 0.4], 0.0, 0.002, pre)
                .unwrap();
        map.block_resting(&obs);
        assert!(
            (map.blocked_cells() as f64 - 625.0).abs() < 60.0,
            "{}",
            map.blocked_cells()
        );
        obs.grasp(id, 3, &poses[3]).unwrap();
        map.block_resting(&obs);
        assert_eq!(map.blocked_cells(), 0);
    }
}
