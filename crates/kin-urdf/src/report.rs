//! Options of the URDF loader and its report: what happened to every collision
//! element that is not used as written (meshes made convex, meshes skipped).

use crate::mesh::{Decomposition, MeshFormat};
use crate::package::PackagePath;
use std::path::PathBuf;

/// What the loader makes of a `<mesh>` collision element.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub enum MeshMode {
    /// The convex hull of the mesh's vertices, one `Shape::Convex` (the default).
    #[default]
    Hull,
    /// An approximate convex decomposition (V-HACD), several `Shape::Convex`.
    Decompose(Decomposition),
    /// Mesh elements are skipped (and reported).
    Skip,
}

/// Options of [`crate::RobotModel::from_urdf_file_with`] and
/// [`crate::RobotModel::from_urdf_str_with`].
///
/// ```
/// use kin_urdf::{LoadOptions, MeshMode};
/// let opts = LoadOptions::new()
///     .with_package("example-robot-data", "/data/example-robot-data")
///     .with_package_root("/opt/ros/share")
///     .with_mesh_mode(MeshMode::Hull);
/// assert!(opts.use_ros_package_path);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LoadOptions {
    /// Package directories and search roots for `package://` paths, searched before
    /// `ROS_PACKAGE_PATH`.
    pub package_path: PackagePath,
    /// Whether the roots of the `ROS_PACKAGE_PATH` environment variable are searched
    /// too (after `package_path`). Default true.
    pub use_ros_package_path: bool,
    /// Hull, decomposition or skip.
    pub mesh_mode: MeshMode,
    /// Whether a mesh that cannot be used (not found, unsupported format, flat) is an
    /// error instead of a reported skip. Default false.
    pub strict_meshes: bool,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            package_path: PackagePath::default(),
            use_ros_package_path: true,
            mesh_mode: MeshMode::Hull,
            strict_meshes: false,
        }
    }
}

impl LoadOptions {
    /// The defaults: hulls, `ROS_PACKAGE_PATH` searched, unusable meshes reported.
    pub fn new() -> Self {
        Self::default()
    }

    /// Maps the package `name` to the directory `dir`.
    pub fn with_package(mut self, name: impl Into<String>, dir: impl Into<PathBuf>) -> Self {
        self.package_path = self.package_path.with_package(name, dir);
        self
    }

    /// Adds a search root for packages.
    pub fn with_package_root(mut self, dir: impl Into<PathBuf>) -> Self {
        self.package_path = self.package_path.with_root(dir);
        self
    }

    /// Replaces the package path.
    pub fn with_package_path(mut self, package_path: PackagePath) -> Self {
        self.package_path = package_path;
        self
    }

    /// Does not read `ROS_PACKAGE_PATH`.
    pub fn without_ros_package_path(mut self) -> Self {
        self.use_ros_package_path = false;
        self
    }

    /// Sets what meshes become.
    pub fn with_mesh_mode(mut self, mode: MeshMode) -> Self {
        self.mesh_mode = mode;
        self
    }

    /// Makes unusable meshes errors.
    pub fn strict(mut self) -> Self {
        self.strict_meshes = true;
        self
    }

    /// The package path in effect: `package_path`, then `ROS_PACKAGE_PATH` if enabled.
    pub fn effective_package_path(&self) -> PackagePath {
        if self.use_ros_package_path {
            self.package_path.clone().chain(&PackagePath::from_env())
        } else {
            self.package_path.clone()
        }
    }
}

/// One collision element that was approximated or skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadWarning {
    /// The link.
    pub link: String,
    /// Index of the `<collision>` element within the link (file order, from 0).
    pub collision: usize,
    /// What was done.
    pub kind: WarningKind,
}

/// What happened to a collision element.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum WarningKind {
    /// The mesh was replaced by its convex hull (approximation).
    MeshHull {
        /// The mesh file.
        file: PathBuf,
        /// Its format.
        format: MeshFormat,
        /// Vertices of the hull.
        hull_points: usize,
        /// Vertices of the mesh (as stored in the file, duplicates merged for STL).
        mesh_vertices: usize,
        /// Triangles of the mesh.
        triangles: usize,
    },
    /// The mesh was replaced by the union of several convex parts (approximation).
    MeshDecomposed {
        /// The mesh file.
        file: PathBuf,
        /// Number of parts (one `Shape::Convex` each).
        parts: usize,
        /// Vertices of all parts together.
        hull_points: usize,
        /// Vertices of the mesh.
        mesh_vertices: usize,
        /// Triangles of the mesh.
        triangles: usize,
    },
    /// Quickhull failed on the mesh; its axis-aligned bounding box (8 points) was used.
    MeshBoundingBox {
        /// The mesh file.
        file: PathBuf,
        /// Vertices of the mesh.
        mesh_vertices: usize,
    },
    /// A remark of the mesh reader that does not change the shape's use (e.g. a
    /// COLLADA up axis that was not applied).
    MeshNote {
        /// The mesh file.
        file: PathBuf,
        /// The remark.
        message: String,
    },
    /// Skipped: the mesh file was not found.
    MeshNotFound {
        /// The path as written in the URDF.
        filename: String,
        /// Every path tried.
        searched: Vec<PathBuf>,
        /// Why nothing could be tried (no such package, relative path without a
        /// directory), when `searched` is empty.
        note: Option<String>,
    },
    /// Skipped: a URI scheme other than `package://` and `file://`.
    UnsupportedScheme {
        /// The path as written.
        filename: String,
    },
    /// Skipped: a mesh format other than STL, OBJ and DAE.
    UnsupportedFormat {
        /// The path as written.
        filename: String,
        /// The file.
        file: PathBuf,
    },
    /// Skipped: the mesh is flat or has fewer than 4 distinct vertices.
    DegenerateMesh {
        /// The mesh file.
        file: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Skipped because [`MeshMode::Skip`] was asked for.
    MeshSkipped {
        /// The path as written.
        filename: String,
    },
}

impl LoadWarning {
    /// Whether the collision element was dropped (no shape was made for it).
    pub fn is_skip(&self) -> bool {
        matches!(
            self.kind,
            WarningKind::MeshNotFound { .. }
                | WarningKind::UnsupportedScheme { .. }
                | WarningKind::UnsupportedFormat { .. }
                | WarningKind::DegenerateMesh { .. }
                | WarningKind::MeshSkipped { .. }
        )
    }
}

impl std::fmt::Display for LoadWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "link `{}` collision {}: ", self.link, self.collision)?;
        let list = |v: &[PathBuf]| {
            v.iter()
                .map(|p| p.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        };
        match &self.kind {
            WarningKind::MeshHull {
                file,
                format,
                hull_points,
                mesh_vertices,
                triangles,
            } => write!(
                f,
                "mesh {} ({format}, {triangles} triangles) -> hull of {hull_points} points from {mesh_vertices} vertices",
                file.display()
            ),
            WarningKind::MeshDecomposed {
                file,
                parts,
                hull_points,
                mesh_vertices,
                triangles,
            } => write!(
                f,
                "mesh {} ({triangles} triangles) -> {parts} convex parts, {hull_points} points from {mesh_vertices} vertices",
                file.display()
            ),
            WarningKind::MeshBoundingBox {
                file,
                mesh_vertices,
            } => write!(
                f,
                "mesh {}: convex hull failed, bounding box of its {mesh_vertices} vertices used",
                file.display()
            ),
            WarningKind::MeshNote { file, message } => {
                write!(f, "mesh {}: {message}", file.display())
            }
            WarningKind::MeshNotFound {
                filename,
                searched,
                note,
            } => {
                write!(f, "mesh not found, skipped: `{filename}`")?;
                if !searched.is_empty() {
                    write!(f, "; searched {}", list(searched))?;
                }
                if let Some(n) = note {
                    write!(f, "; {n}")?;
                }
                Ok(())
            }
            WarningKind::UnsupportedScheme { filename } => {
                write!(f, "unsupported URI scheme, skipped: `{filename}`")
            }
            WarningKind::UnsupportedFormat { filename, file } => write!(
                f,
                "unsupported mesh format (supported: stl, obj, dae), skipped: `{filename}` ({})",
                file.display()
            ),
            WarningKind::DegenerateMesh { file, reason } => {
                write!(f, "degenerate mesh {}, skipped: {reason}", file.display())
            }
            WarningKind::MeshSkipped { filename } => {
                write!(f, "mesh skipped (MeshMode::Skip): `{filename}`")
            }
        }
    }
}

/// Everything the loader approximated or skipped, in link order (depth-first from the
/// root), collision elements in file order. `Display` prints one line per warning.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LoadReport {
    /// The findings.
    pub warnings: Vec<LoadWarning>,
}

impl LoadReport {
    /// Whether nothing was approximated or skipped.
    pub fn is_empty(&self) -> bool {
        self.warnings.is_empty()
    }

    /// The collision elements that were dropped.
    pub fn skipped(&self) -> impl Iterator<Item = &LoadWarning> {
        self.warnings.iter().filter(|w| w.is_skip())
    }

    /// Number of meshes turned into hulls, decompositions or bounding boxes.
    pub fn meshes_converted(&self) -> usize {
        self.warnings
            .iter()
            .filter(|w| {
                matches!(
                    w.kind,
                    WarningKind::MeshHull { .. }
                        | WarningKind::MeshDecomposed { .. }
                        | WarningKind::MeshBoundingBox { .. }
                )
            })
            .count()
    }
}

impl std::fmt::Display for LoadReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for w in &self.warnings {
            writeln!(f, "{w}")?;
        }
        Ok(())
    }
}
