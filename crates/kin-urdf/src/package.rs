//! Where `package://NAME/...` mesh paths point: explicit package directories, search
//! roots, and the `ROS_PACKAGE_PATH` environment variable.
//!
//! In a search root, the package `NAME` is the root itself when its `package.xml` says
//! `<name>NAME</name>`, the sub-directory called `NAME`, or else a directory below the
//! root (up to [`CRAWL_DEPTH`] levels) whose `package.xml` names `NAME`, as ROS finds
//! packages. When a package is found in several places, the first one holding the
//! requested file is used.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// How many directory levels below a search root are crawled for `package.xml` files.
pub const CRAWL_DEPTH: usize = 4;

/// Package directories and search roots for `package://` paths.
///
/// ```
/// use kin_urdf::PackagePath;
/// let pp = PackagePath::new()
///     .with_package("my_robot", "/opt/robots/my_robot")
///     .with_root("/opt/ros/share");
/// assert_eq!(pp.packages().len(), 1);
/// let from_env = PackagePath::from_ros_package_path("/a:/b::/c");
/// assert_eq!(from_env.roots().len(), 3);
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PackagePath {
    packages: Vec<(String, PathBuf)>,
    roots: Vec<PathBuf>,
}

impl PackagePath {
    /// No packages, no roots.
    pub fn new() -> Self {
        Self::default()
    }

    /// Maps the package `name` to the directory `dir` (checked before any root).
    pub fn with_package(mut self, name: impl Into<String>, dir: impl Into<PathBuf>) -> Self {
        self.packages.push((name.into(), dir.into()));
        self
    }

    /// Adds a search root (searched in the order added).
    pub fn with_root(mut self, dir: impl Into<PathBuf>) -> Self {
        self.roots.push(dir.into());
        self
    }

    /// The roots of a `ROS_PACKAGE_PATH` value: colon-separated, empty entries skipped.
    pub fn from_ros_package_path(value: &str) -> Self {
        Self {
            packages: Vec::new(),
            roots: value
                .split(':')
                .filter(|s| !s.trim().is_empty())
                .map(PathBuf::from)
                .collect(),
        }
    }

    /// The roots of the `ROS_PACKAGE_PATH` environment variable (none when unset).
    pub fn from_env() -> Self {
        std::env::var("ROS_PACKAGE_PATH")
            .map(|v| Self::from_ros_package_path(&v))
            .unwrap_or_default()
    }

    /// `self`'s packages and roots followed by `other`'s.
    pub fn chain(mut self, other: &PackagePath) -> Self {
        self.packages.extend(other.packages.iter().cloned());
        self.roots.extend(other.roots.iter().cloned());
        self
    }

    /// The explicit package mappings, in order.
    pub fn packages(&self) -> &[(String, PathBuf)] {
        &self.packages
    }

    /// The search roots, in order.
    pub fn roots(&self) -> &[PathBuf] {
        &self.roots
    }

    /// Every directory that is the package `name`: explicit mappings first, then per
    /// root the root itself (its `package.xml` names it) and `root/name`, or, when
    /// neither is, the crawled `package.xml` matches below the root.
    pub fn package_dirs(&self, name: &str) -> Vec<PathBuf> {
        let mut out: Vec<PathBuf> = self
            .packages
            .iter()
            .filter(|(n, _)| n == name)
            .map(|(_, d)| d.clone())
            .collect();
        for root in &self.roots {
            let before = out.len();
            if package_xml_name(root).as_deref() == Some(name) {
                out.push(root.clone());
            }
            let direct = root.join(name);
            if direct.is_dir() {
                out.push(direct);
            }
            // Crawl only roots where the package is not found at the top.
            if out.len() == before {
                crawl(root, name, CRAWL_DEPTH, &mut out);
            }
        }
        let mut seen = Vec::new();
        out.retain(|d| {
            let fresh = !seen.contains(d);
            if fresh {
                seen.push(d.clone());
            }
            fresh
        });
        out
    }

    /// Resolves a mesh path as written in a URDF: `package://NAME/rest`, `file://path`,
    /// an absolute path, or a path relative to `base_dir` (the URDF's folder). Returns
    /// the existing file, or every path that was tried.
    pub fn resolve(&self, uri: &str, base_dir: Option<&Path>) -> Resolved {
        Resolver::new(self).resolve(uri, base_dir)
    }
}

/// The outcome of resolving a mesh path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Resolved {
    /// The file exists.
    Found(PathBuf),
    /// No candidate exists; these were tried (empty when there was nothing to try).
    NotFound {
        /// The candidate paths, in the order tried.
        searched: Vec<PathBuf>,
        /// Why nothing was tried, when `searched` is empty.
        note: Option<String>,
    },
    /// A URI scheme other than `package://` and `file://`.
    UnsupportedScheme(String),
}

/// Resolves many paths against one [`PackagePath`], caching package look-ups.
#[derive(Debug)]
pub(crate) struct Resolver<'a> {
    path: &'a PackagePath,
    cache: HashMap<String, Vec<PathBuf>>,
}

impl<'a> Resolver<'a> {
    pub(crate) fn new(path: &'a PackagePath) -> Self {
        Self {
            path,
            cache: HashMap::new(),
        }
    }

    pub(crate) fn resolve(&mut self, uri: &str, base_dir: Option<&Path>) -> Resolved {
        if let Some(rest) = uri.strip_prefix("package://") {
            let (name, rel) = rest.split_once('/').unwrap_or((rest, ""));
            let path = self.path;
            let dirs = self
                .cache
                .entry(name.to_owned())
                .or_insert_with(|| path.package_dirs(name));
            if dirs.is_empty() {
                return Resolved::NotFound {
                    searched: Vec::new(),
                    note: Some(format!(
                        "no package `{name}` in {} package mapping(s) and {} root(s) ({})",
                        path.packages.len(),
                        path.roots.len(),
                        path.roots
                            .iter()
                            .map(|r| r.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )),
                };
            }
            let searched: Vec<PathBuf> = dirs.iter().map(|d| d.join(rel)).collect();
            return match searched.iter().find(|p| p.is_file()) {
                Some(p) => Resolved::Found(p.clone()),
                None => Resolved::NotFound {
                    searched,
                    note: None,
                },
            };
        }
        let path = match uri.strip_prefix("file://") {
            Some(p) => p,
            None if uri.contains("://") => {
                return Resolved::UnsupportedScheme(
                    uri.split("://").next().unwrap_or_default().to_owned(),
                );
            }
            None => uri,
        };
        let p = Path::new(path);
        let candidate = if p.is_absolute() {
            p.to_owned()
        } else if let Some(d) = base_dir {
            d.join(p)
        } else {
            return Resolved::NotFound {
                searched: Vec::new(),
                note: Some("relative path and no URDF directory to resolve it in".to_owned()),
            };
        };
        if candidate.is_file() {
            Resolved::Found(candidate)
        } else {
            Resolved::NotFound {
                searched: vec![candidate],
                note: None,
            }
        }
    }
}

/// The `<name>` of `dir/package.xml`, if there is one.
fn package_xml_name(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("package.xml")).ok()?;
    let doc = roxmltree::Document::parse(&text).ok()?;
    let name = doc
        .root_element()
        .children()
        .find(|n| n.has_tag_name("name"))?
        .text()?
        .trim()
        .to_owned();
    Some(name)
}

/// Directories below `dir` (not `dir` itself) whose `package.xml` names `name`. Does
/// not descend into packages or hidden directories.
fn crawl(dir: &Path, name: &str, depth: usize, out: &mut Vec<PathBuf>) {
    if depth == 0 {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut subdirs: Vec<PathBuf> = entries
        .flatten()
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| e.path())
        .collect();
    subdirs.sort();
    for sub in subdirs {
        match package_xml_name(&sub) {
            Some(n) if n == name => out.push(sub),
            Some(_) => {}
            None => crawl(&sub, name, depth - 1, out),
        }
    }
}
