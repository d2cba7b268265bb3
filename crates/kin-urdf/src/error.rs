//! The crate's error type: everything that can go wrong loading a URDF or building a
//! derived model. Runtime errors of the tamp-core traits (a `q` of the wrong length)
//! are `tamp_core::Error`s; they convert into [`Error::Core`].

use std::path::PathBuf;

/// Errors of kin-urdf.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The text is not well-formed XML, or not a URDF `<robot>` urdf-rs can read.
    #[error("malformed URDF: {message}")]
    MalformedXml {
        /// The parser's message.
        message: String,
    },
    /// A joint type that URDF does not define.
    #[error("joint `{joint}` has unknown type `{joint_type}`")]
    UnknownJointType {
        /// The joint.
        joint: String,
        /// The type attribute as written.
        joint_type: String,
    },
    /// A URDF joint type this crate does not model (floating, planar, spherical).
    #[error(
        "joint `{joint}` has unsupported type `{joint_type}` (supported: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJointType {
        /// The joint.
        joint: String,
        /// The type.
        joint_type: String,
    },
    /// A joint names a parent or child link the file does not define.
    #[error("joint `{joint}`: {role} link `{link}` is not defined")]
    MissingLink {
        /// The joint.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The missing link's name.
        link: String,
    },
    /// Two links or two joints share a name.
    #[error("duplicate {kind} name `{name}`")]
    DuplicateName {
        /// `"link"` or `"joint"`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A link is the child of two joints.
    #[error("link `{link}` is the child of two joints (`{first}` and `{second}`)")]
    MultipleParents {
        /// The link.
        link: String,
        /// One joint.
        first: String,
        /// The other joint.
        second: String,
    },
    /// The joints form a cycle (links not reachable from a root).
    #[error("the kinematic graph has a cycle through link `{link}`")]
    Cycle {
        /// A link on (or below) the cycle.
        link: String,
    },
    /// More than one link has no parent joint.
    #[error("the URDF has several root links: {roots:?}")]
    MultipleRoots {
        /// The root links.
        roots: Vec<String>,
    },
    /// The URDF has no links.
    #[error("the URDF has no links")]
    NoLinks,
    /// A number in the file is NaN or infinite.
    #[error("non-finite number in {location}")]
    NonFinite {
        /// Where, e.g. "joint `j1` origin xyz".
        location: String,
    },
    /// A link's inertia is not physical.
    #[error(
        "link `{link}` has a non-physical inertia: {reason} (mass {mass}, principal moments {principal:?})"
    )]
    NonPhysicalInertia {
        /// The link.
        link: String,
        /// Why: negative mass, not positive definite, triangle inequality.
        reason: &'static str,
        /// The mass.
        mass: f64,
        /// Eigenvalues of the rotational inertia (ascending).
        principal: [f64; 3],
    },
    /// A joint axis of zero length.
    #[error("joint `{joint}` has a zero-length axis")]
    ZeroAxis {
        /// The joint.
        joint: String,
    },
    /// Joint limits with `lower > upper` or negative velocity / effort bounds.
    #[error("joint `{joint}` has invalid limits: {reason}")]
    InvalidLimits {
        /// The joint.
        joint: String,
        /// What is wrong.
        reason: String,
    },
    /// A collision primitive with a non-positive size.
    #[error("link `{link}`: invalid collision geometry ({reason})")]
    InvalidGeometry {
        /// The link.
        link: String,
        /// What is wrong.
        reason: String,
    },
    /// A vector of the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length that was passed.
        got: usize,
    },
    /// A value outside its allowed range.
    #[error("{what} = {value} is outside [{min}, {max}]")]
    OutOfRange {
        /// What the value is.
        what: String,
        /// The offending value.
        value: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// A link or joint name the model does not have.
    #[error("unknown {kind} `{name}`")]
    UnknownName {
        /// `"link"` or `"joint"`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A sidecar file (allowed_collisions.toml, extras.toml) is malformed.
    #[error("sidecar file `{path}`: {message}")]
    Sidecar {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A mesh file that cannot be read or parsed.
    #[error("mesh `{path}`: {message}")]
    Mesh {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A mesh collision element that could not be used, with
    /// [`crate::LoadOptions::strict_meshes`] set.
    #[error("{0}")]
    MeshUnusable(Box<crate::LoadWarning>),
    /// An SRDF that is not well-formed XML or not a valid SRDF.
    #[error("SRDF{}{}: line {line}, column {column}: {message}", if path.is_some() { " " } else { "" }, path.as_ref().map(|p| format!("`{}`", p.display())).unwrap_or_default())]
    Srdf {
        /// The file, when read from one.
        path: Option<PathBuf>,
        /// Line (from 1).
        line: u32,
        /// Column (from 1).
        column: u32,
        /// What is wrong, naming the element.
        message: String,
    },
    /// An error of the tamp-core traits (dimensions, non-finite input).
    #[error(transparent)]
    Core(#[from] tamp_core::Error),
}

/// `Result` with kin-urdf's [`Error`] as default error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
