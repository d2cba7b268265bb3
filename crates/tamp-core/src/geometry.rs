//! Collision geometry of a robot as primitives attached to its links, and the list of
//! link pairs never to check against each other.
//!
//! A model crate (kin-urdf) produces a [`RobotGeometry`]; a collision crate (geom-gjk)
//! consumes it. Neither needs to know the other.

use crate::Pose;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// A primitive collision shape in its own frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Shape {
    /// A sphere about the origin.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A box centred at the origin.
    Box {
        /// Half the side lengths along x, y, z (m).
        half_extents: Vector3<f64>,
    },
    /// A capsule along the local z axis, centred at the origin.
    Capsule {
        /// Half the length of the core segment (m).
        half_length: f64,
        /// Radius (m).
        radius: f64,
    },
    /// A cylinder along the local z axis, centred at the origin.
    Cylinder {
        /// Half the length (m).
        half_length: f64,
        /// Radius (m).
        radius: f64,
    },
    /// The convex hull of points.
    Convex {
        /// The points (at least 4, not coplanar).
        points: Vec<Point3<f64>>,
    },
}

impl Shape {
    /// Radius of a sphere about the shape's origin that contains the whole shape.
    ///
    /// ```
    /// use tamp_core::Shape;
    /// let s = Shape::Capsule { half_length: 0.1, radius: 0.05 };
    /// assert!((s.bounding_radius() - 0.15).abs() < 1e-12);
    /// ```
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Shape::Sphere { radius } => *radius,
            Shape::Box { half_extents } => half_extents.norm(),
            Shape::Capsule {
                half_length,
                radius,
            } => half_length + radius,
            Shape::Cylinder {
                half_length,
                radius,
            } => (half_length * half_length + radius * radius).sqrt(),
            Shape::Convex { points } => points.iter().map(|p| p.coords.norm()).fold(0.0, f64::max),
        }
    }

    /// Whether every size is finite and positive (and a hull has at least 4 points).
    pub fn is_valid(&self) -> bool {
        let pos = |x: f64| x.is_finite() && x > 0.0;
        match self {
            Shape::Sphere { radius } => pos(*radius),
            Shape::Box { half_extents } => half_extents.iter().all(|x| pos(*x)),
            Shape::Capsule {
                half_length,
                radius,
            } => half_length.is_finite() && *half_length >= 0.0 && pos(*radius),
            Shape::Cylinder {
                half_length,
                radius,
            } => pos(*half_length) && pos(*radius),
            Shape::Convex { points } => {
                points.len() >= 4 && points.iter().all(|p| p.iter().all(|x| x.is_finite()))
            }
        }
    }
}

/// One collision primitive fixed to a link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkShape {
    /// Index of the link (as in [`crate::Kinematics::link_names`]).
    pub link: usize,
    /// Pose of the shape in the link frame.
    pub origin: Pose,
    /// The shape.
    pub shape: Shape,
}

/// Unordered pairs of link names that are never checked against each other.
///
/// ```
/// use tamp_core::AllowedCollisions;
/// let mut acm = AllowedCollisions::default();
/// acm.allow("link1", "link0");
/// assert!(acm.is_allowed("link0", "link1"));
/// assert!(!acm.is_allowed("link0", "link2"));
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AllowedCollisions {
    pairs: BTreeSet<(String, String)>,
}

impl AllowedCollisions {
    fn key(a: &str, b: &str) -> (String, String) {
        if a <= b {
            (a.to_owned(), b.to_owned())
        } else {
            (b.to_owned(), a.to_owned())
        }
    }
    /// Marks the pair `(a, b)` as never to be checked.
    pub fn allow(&mut self, a: &str, b: &str) {
        self.pairs.insert(Self::key(a, b));
    }
    /// Whether the pair `(a, b)` (either order) is allowed to touch.
    pub fn is_allowed(&self, a: &str, b: &str) -> bool {
        a == b || self.pairs.contains(&Self::key(a, b))
    }
    /// The pairs, each with the lexicographically smaller name first.
    pub fn pairs(&self) -> impl Iterator<Item = (&str, &str)> {
        self.pairs.iter().map(|(a, b)| (a.as_str(), b.as_str()))
    }
    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }
    /// Whether there are no pairs.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }
}

/// The collision description of a robot: primitives per link plus the allowed pairs.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RobotGeometry {
    /// Link names, index-aligned with the kinematic model's links.
    pub link_names: Vec<String>,
    /// Every collision primitive.
    pub shapes: Vec<LinkShape>,
    /// Link pairs never checked.
    pub allowed: AllowedCollisions,
}
