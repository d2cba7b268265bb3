//! The values a caller hands to the [`crate::Recorder`].

use tamp_core::{Pose, RobotGeometry, Shape};

/// One frame's pose in its parent frame (a `foxglove.FrameTransform`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform<'a> {
    /// The parent frame, e.g. `"world"`.
    pub parent: &'a str,
    /// The frame placed, e.g. `"indy7/link3"`.
    pub child: &'a str,
    /// The child frame's pose in the parent frame.
    pub pose: Pose,
}

/// A scene entity: primitives drawn in one frame (a `foxglove.SceneEntity`).
///
/// Entities are written *frame-locked*: they follow their frame as the transforms on
/// `/tf` move it, so a robot link's primitives are sent once and ride with the link.
/// An entity replaces the earlier one with the same `id` on the same topic.
#[derive(Debug, Clone, PartialEq)]
pub struct Entity {
    /// Identifier, unique per topic.
    pub id: String,
    /// The frame the primitives' poses are given in.
    pub frame_id: String,
    /// The shapes.
    pub primitives: Vec<Primitive>,
}

/// One shape of an entity.
///
/// Drawn as Foxglove primitives: a box as a cube (size = 2 half-extents), a sphere as a
/// sphere, a cylinder (axis z) as a cylinder of size `[2r, 2r, length]`, a capsule
/// (axis z) as a cylinder plus a sphere at each end of its core segment, and a convex
/// hull (at most [`crate::MAX_HULL_POINTS`] points) as a triangle list of its hull.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitive {
    /// Pose of the shape in the entity frame.
    pub pose: Pose,
    /// The shape.
    pub shape: Shape,
    /// Colour `[r, g, b, a]`, each in 0..=1.
    pub color: [f64; 4],
}

/// A row-major grid of one float per cell (a `foxglove.Grid` with the single FLOAT32
/// field `"value"`).
///
/// Cell `(col, row)` holds `values[row * columns + col]`; it spans
/// `[col, col + 1] * cell_size[0]` along the pose's x axis and
/// `[row, row + 1] * cell_size[1]` along its y axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridMsg<'a> {
    /// The frame the pose is given in.
    pub frame_id: &'a str,
    /// Pose of the corner of cell (0, 0); the grid lies in this pose's x-y plane.
    pub pose: Pose,
    /// Cells per row (along x).
    pub columns: usize,
    /// Rows (along y).
    pub rows: usize,
    /// Cell size along x and y (m).
    pub cell_size: [f64; 2],
    /// `columns * rows` values, row-major.
    pub values: &'a [f32],
}

/// One entity per link that has collision shapes: entity id and frame id are
/// `format!("{frame_prefix}{link_name}")`, every shape in `color`.
///
/// Publish the links' poses as transforms to those same frame names and the shapes
/// ride along. A shape whose link index is out of range of `link_names` is skipped.
///
/// ```
/// use mcap_scene::robot_entities;
/// use tamp_core::{LinkShape, Pose, RobotGeometry, Shape};
/// let geom = RobotGeometry {
///     link_names: vec!["base".into(), "arm".into()],
///     shapes: vec![LinkShape {
///         link: 1,
///         origin: Pose::identity(),
///         shape: Shape::Sphere { radius: 0.1 },
///     }],
///     ..Default::default()
/// };
/// let ents = robot_entities(&geom, "indy7/", [1.0, 0.5, 0.0, 1.0]);
/// assert_eq!(ents.len(), 1);
/// assert_eq!(ents[0].frame_id, "indy7/arm");
/// ```
pub fn robot_entities(
    geometry: &RobotGeometry,
    frame_prefix: &str,
    color: [f64; 4],
) -> Vec<Entity> {
    let mut per_link: Vec<Vec<Primitive>> = vec![Vec::new(); geometry.link_names.len()];
    for s in &geometry.shapes {
        if let Some(list) = per_link.get_mut(s.link) {
            list.push(Primitive {
                pose: s.origin,
                shape: s.shape.clone(),
                color,
            });
        }
    }
    geometry
        .link_names
        .iter()
        .zip(per_link)
        .filter(|(_, prims)| !prims.is_empty())
        .map(|(name, primitives)| {
            let frame = format!("{frame_prefix}{name}");
            Entity {
                id: frame.clone(),
                frame_id: frame,
                primitives,
            }
        })
        .collect()
}
