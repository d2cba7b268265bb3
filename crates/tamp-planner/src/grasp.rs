//! Grasp regions on box-shaped obstacles (paper section 3.1, unit motion 1).
//!
//! A grasp region is defined on every face whose width across the fingers is no more
//! than [`GraspRules::max_width`] (7 cm): the gripper approaches against the face normal,
//! tilted by up to +/-45 deg about the finger-closing axis, and holds the object with its
//! tool point [`GraspRules::depth`] (2.5 cm) below the face. On a face longer than
//! twice the margin, the grasp point slides along the long axis over the length minus
//! the margins (2.5 cm each side). A 5 cm cube has 6 faces x 4 gripper orientations = 24
//! modes; a 10 x 5 x 5 box has 2 x 4 on its square ends plus 4 x 2 on its long faces,
//! each long-face mode with a 5 cm slide.
//!
//! Tool frame convention (the Panda's TCP): +z is the approach direction (out of the
//! hand, into the object), +y is the finger-closing axis.

use nalgebra::{Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use tamp_core::Pose;

/// The numbers that define grasp regions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspRules {
    /// Largest object width the open gripper can close on (m).
    pub max_width: f64,
    /// Depth of the tool point below the grasped face (m).
    pub depth: f64,
    /// Margin kept free at both ends of a long face (m).
    pub margin: f64,
    /// Largest tilt of the approach from the face normal (rad).
    pub max_tilt: f64,
}

impl Default for GraspRules {
    fn default() -> Self {
        Self {
            max_width: 0.07,
            depth: 0.025,
            margin: 0.025,
            max_tilt: std::f64::consts::FRAC_PI_4,
        }
    }
}

/// One discrete grasp mode: a face, a closing axis and a gripper orientation. Its
/// continuous variables (tilt, slide) are chosen when the grasp is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspMode {
    /// Axis of the face normal in the object frame (0 = x, 1 = y, 2 = z).
    pub normal_axis: usize,
    /// Whether the face is on the positive side of that axis.
    pub positive: bool,
    /// Axis the fingers close along (one of the two in-plane axes).
    pub closing_axis: usize,
    /// The gripper turned by 180 deg about its approach axis.
    pub flipped: bool,
}

/// A fully specified grasp: a mode with its continuous variables.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspParams {
    /// The mode.
    pub mode: GraspMode,
    /// Tilt of the approach about the closing axis (rad), within +/- `max_tilt`.
    pub tilt: f64,
    /// Offset of the grasp point along the face's other in-plane axis (m).
    pub slide: f64,
}

/// Every grasp mode of a box of full side lengths `size`, with the slide range
/// (half-width, m) of each mode.
///
/// ```
/// use tamp_planner::grasp::{grasp_modes, GraspRules};
/// use nalgebra::Vector3;
/// let r = GraspRules::default();
/// assert_eq!(grasp_modes(&Vector3::new(0.05, 0.05, 0.05), &r).len(), 24);
/// assert_eq!(grasp_modes(&Vector3::new(0.10, 0.05, 0.05), &r).len(), 16);
/// assert_eq!(grasp_modes(&Vector3::new(0.10, 0.10, 0.10), &r).len(), 0);
/// ```
pub fn grasp_modes(size: &Vector3<f64>, rules: &GraspRules) -> Vec<(GraspMode, f64)> {
    let mut out = Vec::new();
    for normal_axis in 0..3 {
        for positive in [true, false] {
            for closing_axis in (0..3).filter(|&a| a != normal_axis) {
                if size[closing_axis] > rules.max_width {
                    continue;
                }
                let slide_axis = 3 - normal_axis - closing_axis;
                let slide_half = ((size[slide_axis] - 2.0 * rules.margin) / 2.0).max(0.0);
                for flipped in [false, true] {
                    out.push((
                        GraspMode {
                            normal_axis,
                            positive,
                            closing_axis,
                            flipped,
                        },
                        slide_half,
                    ));
                }
            }
        }
    }
    out
}

/// The tool pose in the object frame (`T_object_tool`) for a grasp of a box of full
/// side lengths `size`.
///
/// The grasp point lies `depth` below the face centre (moved by `slide` along the
/// face's long axis); the tool's +z is the inward face normal turned by `tilt` about
/// the closing axis; the tool's +y is the closing axis (negated when flipped).
pub fn grasp_pose(size: &Vector3<f64>, grasp: &GraspParams, rules: &GraspRules) -> Pose {
    let m = grasp.mode;
    let e = |i: usize| Vector3::ith(i, 1.0);
    let sign = if m.positive { 1.0 } else { -1.0 };
    let n = e(m.normal_axis) * sign;
    let slide_axis = 3 - m.normal_axis - m.closing_axis;
    let point = n * (size[m.normal_axis] / 2.0 - rules.depth) + e(slide_axis) * grasp.slide;
    let y = e(m.closing_axis) * if m.flipped { -1.0 } else { 1.0 };
    let tilt = Rotation3::from_axis_angle(&Unit::new_unchecked(y), grasp.tilt);
    let z = tilt * (-n);
    let x = y.cross(&z);
    let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    Pose::from_parts(
        Translation3::from(point),
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_modes_cover_six_faces_four_orientations_without_slide() {
        let r = GraspRules::default();
        let modes = grasp_modes(&Vector3::new(0.05, 0.05, 0.05), &r);
        assert_eq!(modes.len(), 24);
        for face in 0..6 {
            let n = modes
                .iter()
                .filter(|(m, _)| m.normal_axis * 2 + usize::from(!m.positive) == face)
                .count();
            assert_eq!(n, 4, "face {face}");
        }
        assert!(modes.iter().all(|(_, s)| *s == 0.0));
    }

    #[test]
    fn long_box_long_faces_slide_over_five_centimetres() {
        let r = GraspRules::default();
        let modes = grasp_modes(&Vector3::new(0.10, 0.05, 0.05), &r);
        let long: Vec<_> = modes.iter().filter(|(m, _)| m.normal_axis != 0).collect();
        let ends: Vec<_> = modes.iter().filter(|(m, _)| m.normal_axis == 0).collect();
        assert_eq!(ends.len(), 8);
        assert_eq!(long.len(), 8);
        for (m, s) in long {
            assert_ne!(m.closing_axis, 0, "cannot close across 10 cm");
            assert!((2.0 * s - 0.05).abs() < 1e-12, "slide range {s}");
        }
        assert!(ends.iter().all(|(_, s)| *s == 0.0));
    }

    #[test]
    fn grasp_pose_points_into_the_face_at_depth() {
        let r = GraspRules::default();
        let size = Vector3::new(0.10, 0.05, 0.05);
        let mode = GraspMode {
            normal_axis: 2,
            positive: true,
            closing_axis: 1,
            flipped: false,
        };
        let p = grasp_pose(
            &size,
            &GraspParams {
                mode,
                tilt: 0.0,
                slide: 0.02,
            },
            &r,
        );
        // top face grasp: tool z points down, tool point 2.5 cm below the top face
        let z = p.rotation * Vector3::z();
        assert!((z - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((p.translation.z - 0.0).abs() < 1e-12);
        assert!((p.translation.x - 0.02).abs() < 1e-12);
        let y = p.rotation * Vector3::y();
        assert!((y - Vector3::y()).norm() < 1e-12);
        // tilt keeps the closing axis and turns the approach
        let t = grasp_pose(
            &size,
            &GraspParams {
                mode,
                tilt: 0.5,
                slide: 0.0,
            },
            &r,
        );
        let zt = t.rotation * Vector3::z();
        assert!((zt.dot(&Vector3::new(0.0, 0.0, -1.0)) - 0.5f64.cos()).abs() < 1e-12);
        assert!(((t.rotation * Vector3::y()) - Vector3::y()).norm() < 1e-12);
        assert!((t.rotation.to_rotation_matrix().matrix().determinant() - 1.0).abs() < 1e-12);
    }
}
