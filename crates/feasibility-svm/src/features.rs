//! The 5-D reachability feature map and its encodings.
//!
//! A target tool pose (in the arm's base frame) is moved to the frame of the arm's
//! *last joint* through the tool's fixed offset; the last joint's position is then
//! expressed in cylindrical coordinates about the arm's *first* joint axis
//! (`r`, `theta`, `h`), and the last joint's rotation axis as azimuth and elevation
//! (`lambda`, `psi`) in the same frame. The last joint's own angle is left out: it does
//! not decide whether a static pose is reachable.
//!
//! The angles `theta` and `lambda` jump by 2 pi at +/- pi, a seam that an RBF kernel
//! sees as a large distance. [`Encoding`] offers seam-free alternatives; which one is
//! used is recorded in the model file.

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tamp_core::Pose;

/// Version of the feature definition; bumped whenever [`FeatureMap::features`] or an
/// [`Encoding`] changes meaning, so that old model files are refused.
pub const FEATURE_VERSION: u32 = 1;

/// Largest number of columns an [`Encoding`] produces.
pub const MAX_ENCODED_DIM: usize = 7;

/// The five raw features of one pose.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RawFeatures {
    /// Distance of the last joint from the first axis (m).
    pub r: f64,
    /// Azimuth of the last joint about the first axis (rad, in (-pi, pi]).
    pub theta: f64,
    /// Height of the last joint along the first axis (m).
    pub h: f64,
    /// Azimuth of the last joint's rotation axis (rad, in (-pi, pi]).
    pub lambda: f64,
    /// Elevation of the last joint's rotation axis above the plane normal to the
    /// first axis (rad, in [-pi/2, pi/2]).
    pub psi: f64,
}

impl RawFeatures {
    /// Column names in CSV order.
    pub const NAMES: [&'static str; 5] = ["r", "theta", "h", "lambda", "psi"];

    /// `[r, theta, h, lambda, psi]`.
    pub fn to_array(&self) -> [f64; 5] {
        [self.r, self.theta, self.h, self.lambda, self.psi]
    }

    /// From `[r, theta, h, lambda, psi]`.
    pub fn from_array(a: [f64; 5]) -> Self {
        Self {
            r: a[0],
            theta: a[1],
            h: a[2],
            lambda: a[3],
            psi: a[4],
        }
    }
}

/// How the raw features are turned into the SVM's input vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Encoding {
    /// `[r, theta, h, lambda, psi]` as they are (the paper's; seams at +/- pi).
    Raw,
    /// `[r, sin theta, cos theta, h, sin lambda, cos lambda, psi]`.
    SinCos,
    /// `[r, sin theta, cos theta, h, sin(lambda - theta), cos(lambda - theta), psi]`:
    /// the tool's azimuth relative to the direction of the last joint, which is what
    /// the arm's symmetry about its first axis leaves.
    RelativeSinCos,
    /// `[r, sin theta, cos theta, h, a_r, a_t, a_z]`: the last joint's axis as a unit
    /// vector in the frame turned by `theta` about the first axis (radial,
    /// tangential, axial components). Free of the seam at +/- pi and of the poles
    /// of (lambda, psi), where lambda is undefined for a vertical axis.
    AxisVector,
    /// `[x, y, h, a_x, a_y, a_z]`: the last joint's position and axis direction in
    /// Cartesian coordinates of the cylinder frame; no seams and no poles.
    Cartesian,
}

impl Encoding {
    /// Every encoding, in a fixed order.
    pub const ALL: [Encoding; 5] = [
        Encoding::Raw,
        Encoding::SinCos,
        Encoding::RelativeSinCos,
        Encoding::AxisVector,
        Encoding::Cartesian,
    ];

    /// Number of columns produced.
    pub fn dim(self) -> usize {
        match self {
            Encoding::Raw => 5,
            Encoding::Cartesian => 6,
            Encoding::SinCos | Encoding::RelativeSinCos | Encoding::AxisVector => 7,
        }
    }

    /// The name used in model files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Raw => "raw",
            Encoding::SinCos => "sin_cos",
            Encoding::RelativeSinCos => "relative_sin_cos",
            Encoding::AxisVector => "axis_vector",
            Encoding::Cartesian => "cartesian",
        }
    }

    /// The encoding called `name` (see [`Encoding::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// The columns that carry the azimuth `theta` of the last joint about the first
    /// axis (empty for [`Encoding::Cartesian`], where it is spread over `x` and `y`).
    /// An arm turns freely about its first axis, so `theta` matters only near the
    /// first joint's limits; giving these columns a smaller weight in the scaler
    /// (see [`crate::Scaler::weighted`]) lets the RBF kernel look along the others.
    ///
    /// ```
    /// use feasibility_svm::Encoding;
    /// assert_eq!(Encoding::AxisVector.azimuth_columns(), &[1, 2]);
    /// assert_eq!(Encoding::AxisVector.column_names()[1], "sin_theta");
    /// ```
    pub fn azimuth_columns(self) -> &'static [usize] {
        match self {
            Encoding::Raw => &[1],
            Encoding::SinCos | Encoding::RelativeSinCos | Encoding::AxisVector => &[1, 2],
            Encoding::Cartesian => &[],
        }
    }

    /// Names of the produced columns (CSV headers).
    pub fn column_names(self) -> &'static [&'static str] {
        match self {
            Encoding::Raw => &["r", "theta", "h", "lambda", "psi"],
            Encoding::SinCos => &[
                "r",
                "sin_theta",
                "cos_theta",
                "h",
                "sin_lambda",
                "cos_lambda",
                "psi",
            ],
            Encoding::RelativeSinCos => &[
                "r",
                "sin_theta",
                "cos_theta",
                "h",
                "sin_rel_lambda",
                "cos_rel_lambda",
                "psi",
            ],
            Encoding::AxisVector => &["r", "sin_theta", "cos_theta", "h", "a_r", "a_t", "a_z"],
            Encoding::Cartesian => &["x", "y", "h", "a_x", "a_y", "a_z"],
        }
    }

    /// Writes the encoded vector of `f` into `out[..self.dim()]` and returns the
    /// number of columns written. `out` must hold at least [`MAX_ENCODED_DIM`]
    /// entries (or `self.dim()`).
    ///
    /// ```
    /// use feasibility_svm::{Encoding, RawFeatures};
    /// let f = RawFeatures { r: 0.5, theta: 0.0, h: 0.2, lambda: std::f64::consts::FRAC_PI_2, psi: 0.1 };
    /// let mut out = [0.0; 7];
    /// assert_eq!(Encoding::SinCos.encode(&f, &mut out), 7);
    /// assert!((out[4] - 1.0).abs() < 1e-12); // sin lambda
    /// ```
    ///
    /// # Panics
    /// When `out` is shorter than `self.dim()` (a programming error, not user input).
    pub fn encode(self, f: &RawFeatures, out: &mut [f64]) -> usize {
        match self {
            Encoding::Raw => {
                out[..5].copy_from_slice(&f.to_array());
            }
            Encoding::SinCos => {
                let (st, ct) = f.theta.sin_cos();
                let (sl, cl) = f.lambda.sin_cos();
                out[..7].copy_from_slice(&[f.r, st, ct, f.h, sl, cl, f.psi]);
            }
            Encoding::RelativeSinCos => {
                let (st, ct) = f.theta.sin_cos();
                let (sl, cl) = (f.lambda - f.theta).sin_cos();
                out[..7].copy_from_slice(&[f.r, st, ct, f.h, sl, cl, f.psi]);
            }
            Encoding::AxisVector => {
                let (st, ct) = f.theta.sin_cos();
                let (sl, cl) = (f.lambda - f.theta).sin_cos();
                let (sp, cp) = f.psi.sin_cos();
                out[..7].copy_from_slice(&[f.r, st, ct, f.h, cp * cl, cp * sl, sp]);
            }
            Encoding::Cartesian => {
                let (st, ct) = f.theta.sin_cos();
                let (sl, cl) = f.lambda.sin_cos();
                let (sp, cp) = f.psi.sin_cos();
                out[..6].copy_from_slice(&[f.r * ct, f.r * st, f.h, cp * cl, cp * sl, sp]);
            }
        }
        self.dim()
    }
}

/// The numbers that define a [`FeatureMap`], as stored in a model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeatureMapSpec {
    /// A point on the first joint's axis (base frame, m).
    pub axis_origin: [f64; 3],
    /// Direction of the first joint's axis (base frame; normalised on use).
    pub axis_direction: [f64; 3],
    /// Direction of `theta = 0` (base frame; projected onto the plane normal to the
    /// axis on use).
    pub reference_direction: [f64; 3],
    /// Translation of the last joint's frame in the tool frame (m).
    pub tool_to_last_translation: [f64; 3],
    /// Rotation of the last joint's frame in the tool frame, quaternion `[w, x, y, z]`.
    pub tool_to_last_rotation: [f64; 4],
    /// The last joint's rotation axis in its own frame.
    pub last_axis: [f64; 3],
}

/// Maps tool poses (arm base frame) to [`RawFeatures`].
///
/// ```
/// use feasibility_svm::FeatureMap;
/// use nalgebra::{Isometry3, Vector3};
/// // First axis: the base z axis through the origin; the last joint sits 0.1 m
/// // behind the tool along the tool's z axis and turns about its own z axis.
/// let map = FeatureMap::new(
///     Vector3::zeros(), Vector3::z(), Vector3::x(),
///     Isometry3::translation(0.0, 0.0, -0.1), Vector3::z(),
/// ).unwrap();
/// let tool = Isometry3::translation(0.3, 0.4, 0.6); // tool pointing up
/// let f = map.features(&tool);
/// assert!((f.r - 0.5).abs() < 1e-12);
/// assert!((f.h - 0.5).abs() < 1e-12);
/// assert!((f.psi - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureMap {
    spec: FeatureMapSpec,
    /// Base frame -> cylinder frame (z along the first axis, x towards theta = 0).
    base_to_cylinder: Isometry3<f64>,
    tool_to_last: Isometry3<f64>,
    last_axis: Unit<Vector3<f64>>,
}

fn unit(v: Vector3<f64>, what: &'static str) -> Result<Unit<Vector3<f64>>> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(Error::DegenerateMap(what));
    }
    Unit::try_new(v, 1e-9).ok_or(Error::DegenerateMap(what))
}

impl FeatureMap {
    /// A feature map from the first axis (a point on it and its direction, base
    /// frame), the direction of `theta = 0`, the pose of the last joint's frame in
    /// the tool frame (`last = tool * tool_to_last`) and the last joint's axis in its
    /// own frame.
    pub fn new(
        axis_origin: Vector3<f64>,
        axis_direction: Vector3<f64>,
        reference_direction: Vector3<f64>,
        tool_to_last: Pose,
        last_axis: Vector3<f64>,
    ) -> Result<Self> {
        let q = tool_to_last.rotation;
        Self::from_spec(FeatureMapSpec {
            axis_origin: axis_origin.into(),
            axis_direction: axis_direction.into(),
            reference_direction: reference_direction.into(),
            tool_to_last_translation: tool_to_last.translation.vector.into(),
            tool_to_last_rotation: [q.w, q.i, q.j, q.k],
            last_axis: last_axis.into(),
        })
    }

    /// A feature map from its stored numbers.
    pub fn from_spec(spec: FeatureMapSpec) -> Result<Self> {
        let origin = Vector3::from(spec.axis_origin);
        if !origin.iter().all(|x| x.is_finite()) {
            return Err(Error::DegenerateMap("axis origin is not finite"));
        }
        let z = unit(
            Vector3::from(spec.axis_direction),
            "first axis direction has zero length",
        )?;
        let r = Vector3::from(spec.reference_direction);
        let x = unit(
            r - z.into_inner() * z.dot(&r),
            "reference direction is parallel to the first axis",
        )?;
        let y = z.cross(&x);
        let rot = Rotation3::from_basis_unchecked(&[x.into_inner(), y, z.into_inner()]);
        let cylinder_in_base = Isometry3::from_parts(
            Translation3::from(origin),
            UnitQuaternion::from_rotation_matrix(&rot),
        );
        let t = Vector3::from(spec.tool_to_last_translation);
        let [w, i, j, k] = spec.tool_to_last_rotation;
        let qv = nalgebra::Quaternion::new(w, i, j, k);
        if !t.iter().all(|v| v.is_finite())
            || !qv.coords.iter().all(|v| v.is_finite())
            || qv.norm() < 1e-9
        {
            return Err(Error::DegenerateMap("tool offset is not a finite pose"));
        }
        let tool_to_last =
            Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_quaternion(qv));
        let last_axis = unit(Vector3::from(spec.last_axis), "last axis has zero length")?;
        Ok(Self {
            spec,
            base_to_cylinder: cylinder_in_base.inverse(),
            tool_to_last,
            last_axis,
        })
    }

    /// The stored numbers of this map.
    pub fn spec(&self) -> &FeatureMapSpec {
        &self.spec
    }

    /// The pose of the last joint's frame (base frame) for a tool pose.
    pub fn last_joint_pose(&self, tool_pose: &Pose) -> Pose {
        tool_pose * self.tool_to_last
    }

    /// The encoded features of a tool pose (arm base frame) in `out[..enc.dim()]`;
    /// returns the number of columns. The same numbers as
    /// `enc.encode(&self.features(tool_pose), out)` up to rounding (1e-15), but for
    /// [`Encoding::AxisVector`] and [`Encoding::Cartesian`] computed from the
    /// last joint's position and axis vectors without any trigonometric function
    /// (the cosines and sines of `theta`, `lambda - theta` and `psi` are the vectors'
    /// components): several times faster, which matters for microsecond predictions.
    ///
    /// # Panics
    /// When `out` is shorter than `enc.dim()`.
    pub fn encode(&self, tool_pose: &Pose, enc: Encoding, out: &mut [f64]) -> usize {
        match enc {
            Encoding::AxisVector | Encoding::Cartesian => {
                let (p, a) = self.position_and_axis(tool_pose);
                let r = p.x.hypot(p.y);
                let az = a.z.clamp(-1.0, 1.0);
                if enc == Encoding::Cartesian {
                    out[..6].copy_from_slice(&[p.x, p.y, p.z, a.x, a.y, az]);
                } else {
                    let (st, ct) = if r > 0.0 {
                        (p.y / r, p.x / r)
                    } else {
                        (0.0, 1.0)
                    };
                    let radial = a.x * ct + a.y * st;
                    let tangential = a.y * ct - a.x * st;
                    out[..7].copy_from_slice(&[r, st, ct, p.z, radial, tangential, az]);
                }
                enc.dim()
            }
            _ => enc.encode(&self.features(tool_pose), out),
        }
    }

    /// The last joint's position and rotation axis in the cylinder frame.
    fn position_and_axis(&self, tool_pose: &Pose) -> (Point3<f64>, Vector3<f64>) {
        let last = self.last_joint_pose(tool_pose);
        let p = self
            .base_to_cylinder
            .transform_point(&Point3::from(last.translation.vector));
        let a = self
            .base_to_cylinder
            .rotation
            .transform_vector(&(last.rotation * self.last_axis.into_inner()));
        (p, a)
    }

    /// The raw features of a tool pose given in the arm's base frame.
    pub fn features(&self, tool_pose: &Pose) -> RawFeatures {
        let (p, a) = self.position_and_axis(tool_pose);
        RawFeatures {
            r: p.x.hypot(p.y),
            theta: p.y.atan2(p.x),
            h: p.z,
            lambda: a.y.atan2(a.x),
            psi: a.z.clamp(-1.0, 1.0).asin(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn tilted_map() -> FeatureMap {
        // First axis through (0.1, 0, 0.2) along base y; theta = 0 towards base x.
        FeatureMap::new(
            Vector3::new(0.1, 0.0, 0.2),
            Vector3::y(),
            Vector3::new(1.0, 1.0, 0.0),
            Isometry3::new(Vector3::new(0.0, 0.02, -0.06), Vector3::new(0.0, 0.0, 0.3)),
            Vector3::z(),
        )
        .unwrap()
    }

    #[test]
    fn direct_encoding_matches_the_trigonometric_one() {
        let map = tilted_map();
        let mut state = 5u64;
        let mut u = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..2000 {
            let pose = Isometry3::new(
                Vector3::new(u(), u(), u()) * 2.0,
                Vector3::new(u(), u(), u()) * 6.0,
            );
            for enc in Encoding::ALL {
                let (mut a, mut b) = ([0.0; MAX_ENCODED_DIM], [0.0; MAX_ENCODED_DIM]);
                let n = map.encode(&pose, enc, &mut a);
                assert_eq!(n, enc.encode(&map.features(&pose), &mut b));
                for k in 0..n {
                    assert!(
                        (a[k] - b[k]).abs() < 1e-12,
                        "{enc:?} column {k}: {a:?} vs {b:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn cylindrical_coordinates_of_a_known_point() {
        let map = tilted_map();
        // Tool pose whose last joint lands at base (0.1 + 0.3, 0.5, 0.2 - 0.4) with
        // axis along base -z: choose the tool pose from the last pose.
        let last = Isometry3::from_parts(
            Translation3::new(0.4, 0.5, -0.2),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI),
        );
        let tool = last * map.tool_to_last.inverse();
        let f = map.features(&tool);
        // Cylinder frame: z = base y, x = base x, y = z cross x = base -z.
        // p_cyl = (0.3, 0.4, 0.5): r = 0.5, theta = atan2(0.4, 0.3), h = 0.5.
        assert!((f.r - 0.5).abs() < 1e-12, "{f:?}");
        assert!((f.theta - 0.4f64.atan2(0.3)).abs() < 1e-12);
        assert!((f.h - 0.5).abs() < 1e-12);
        // Axis base -z = cylinder +y: lambda = pi/2, psi = 0.
        assert!((f.lambda - FRAC_PI_2).abs() < 1e-12);
        assert!(f.psi.abs() < 1e-12);
    }

    #[test]
    fn spin_about_the_last_axis_does_not_change_features() {
        let map = tilted_map();
        let tool = Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.4, -1.0, 0.2));
        let f0 = map.features(&tool);
        // Spinning the last joint: last' = last * Rz(a); tool' = last' * tool_to_last^-1.
        let last = map.last_joint_pose(&tool);
        for a in [0.3, 1.7, -2.9] {
            let spun = last * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
            let tool2 = spun * map.tool_to_last.inverse();
            let f = map.features(&tool2);
            for (x, y) in f.to_array().iter().zip(f0.to_array()) {
                assert!((x - y).abs() < 1e-12, "{f:?} vs {f0:?}");
            }
        }
    }

    #[test]
    fn rotation_about_the_first_axis_shifts_both_azimuths() {
        let map = tilted_map();
        let tool = Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.4, -1.0, 0.2));
        let f0 = map.features(&tool);
        let axis = Unit::new_normalize(Vector3::y());
        let c = Vector3::new(0.1, 0.0, 0.2);
        let rot = Isometry3::from_parts(Translation3::from(c), UnitQuaternion::identity())
            * UnitQuaternion::from_axis_angle(&axis, 0.5)
            * Isometry3::from_parts(Translation3::from(-c), UnitQuaternion::identity());
        let f = map.features(&(rot * tool));
        assert!((f.r - f0.r).abs() < 1e-12);
        assert!((f.h - f0.h).abs() < 1e-12);
        assert!((f.psi - f0.psi).abs() < 1e-12);
        let wrap = |x: f64| (x + PI).rem_euclid(2.0 * PI) - PI;
        assert!((wrap(f.theta - f0.theta) - 0.5).abs() < 1e-12);
        assert!((wrap(f.lambda - f0.lambda) - 0.5).abs() < 1e-12);
        // The relative encodings are invariant to it apart from theta's own columns.
        for enc in [Encoding::RelativeSinCos, Encoding::AxisVector] {
            let (mut a, mut b) = ([0.0; 7], [0.0; 7]);
            enc.encode(&f, &mut a);
            enc.encode(&f0, &mut b);
            for k in [0, 3, 4, 5, 6] {
                assert!((a[k] - b[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn vector_encodings_are_continuous_through_the_poles() {
        // Two nearly vertical axes with very different lambda: close in the vector
        // encodings, far in the angle encodings.
        let a = RawFeatures {
            r: 0.4,
            theta: 0.3,
            h: 0.2,
            lambda: 0.0,
            psi: FRAC_PI_2 - 1e-4,
        };
        let b = RawFeatures { lambda: 3.0, ..a };
        let dist = |e: Encoding| {
            let (mut x, mut y) = ([0.0; 7], [0.0; 7]);
            let n = e.encode(&a, &mut x);
            e.encode(&b, &mut y);
            (0..n).map(|k| (x[k] - y[k]).powi(2)).sum::<f64>().sqrt()
        };
        assert!(dist(Encoding::AxisVector) < 1e-3);
        assert!(dist(Encoding::Cartesian) < 1e-3);
        assert!(dist(Encoding::SinCos) > 1.0);
        // Unit axis vectors.
        let mut x = [0.0; 7];
        Encoding::AxisVector.encode(&a, &mut x);
        assert!((x[4] * x[4] + x[5] * x[5] + x[6] * x[6] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_maps_are_errors() {
        let t = Isometry3::identity();
        assert!(
            FeatureMap::new(
                Vector3::zeros(),
                Vector3::zeros(),
                Vector3::x(),
                t,
                Vector3::z()
            )
            .is_err()
        );
        assert!(
            FeatureMap::new(
                Vector3::zeros(),
                Vector3::z(),
                Vector3::z(),
                t,
                Vector3::z()
            )
            .is_err()
        );
        assert!(
            FeatureMap::new(
                Vector3::new(f64::NAN, 0.0, 0.0),
                Vector3::z(),
                Vector3::x(),
                t,
                Vector3::z()
            )
            .is_err()
        );
    }

    #[test]
    fn spec_round_trips() {
        let map = tilted_map();
        let again = FeatureMap::from_spec(map.spec().clone()).unwrap();
        let tool = Isometry3::new(Vector3::new(0.3, -0.2, 0.5), Vector3::new(0.4, -1.0, 0.2));
        assert_eq!(map.features(&tool), again.features(&tool));
    }

    #[test]
    fn encodings_have_their_declared_width() {
        let f = RawFeatures {
            r: 0.4,
            theta: 3.0,
            h: 0.1,
            lambda: -3.0,
            psi: 0.2,
        };
        for e in Encoding::ALL {
            let mut out = [f64::NAN; MAX_ENCODED_DIM];
            let n = e.encode(&f, &mut out);
            assert_eq!(n, e.dim());
            assert_eq!(e.column_names().len(), n);
            assert!(out[..n].iter().all(|x| x.is_finite()));
            assert_eq!(Encoding::from_name(e.name()), Some(e));
        }
    }
}
