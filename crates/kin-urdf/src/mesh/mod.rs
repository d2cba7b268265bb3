//! Collision meshes: reading STL (binary and ASCII), OBJ and COLLADA (DAE) files into
//! vertices and triangles, and turning them into convex shapes (one hull, or an
//! approximate convex decomposition).

mod dae;

use crate::{Error, Result};
use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector3 as PVec;
use std::collections::HashMap;
use std::hash::BuildHasherDefault;
use std::path::Path;

/// A mesh file format the loader reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshFormat {
    /// STL, binary or ASCII.
    Stl,
    /// Wavefront OBJ.
    Obj,
    /// COLLADA (`.dae`): geometry positions, node transforms and the unit.
    Dae,
}

impl MeshFormat {
    /// The format of a file by its extension (case-insensitive), if supported.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "stl" => Some(Self::Stl),
            "obj" => Some(Self::Obj),
            "dae" => Some(Self::Dae),
            _ => None,
        }
    }
}

impl std::fmt::Display for MeshFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Stl => "STL",
            Self::Obj => "OBJ",
            Self::Dae => "DAE",
        })
    }
}

/// A triangle mesh in the file's own frame and unit (COLLADA's `<unit>` applied).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<Point3<f64>>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
    /// Remarks of the reader (e.g. a COLLADA up axis that was not applied).
    pub notes: Vec<String>,
}

fn mesh_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Mesh {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// Reads a mesh file of a supported format. Errors name the file.
pub fn read_mesh(path: &Path) -> Result<TriMesh> {
    let format = MeshFormat::from_path(path)
        .ok_or_else(|| mesh_err(path, "unsupported mesh format (supported: stl, obj, dae)"))?;
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_owned(),
        source,
    })?;
    let mesh = parse_mesh(&bytes, format).map_err(|m| mesh_err(path, m))?;
    check_mesh(&mesh).map_err(|m| mesh_err(path, m))?;
    Ok(mesh)
}

/// Parses mesh file contents of the given format; the error is a message (without the
/// file name).
pub fn parse_mesh(bytes: &[u8], format: MeshFormat) -> std::result::Result<TriMesh, String> {
    match format {
        MeshFormat::Stl => parse_stl(bytes),
        MeshFormat::Obj => parse_obj(bytes),
        MeshFormat::Dae => {
            let text = std::str::from_utf8(bytes).map_err(|e| format!("not UTF-8 text: {e}"))?;
            dae::parse(text)
        }
    }
}

fn check_mesh(m: &TriMesh) -> std::result::Result<(), String> {
    if let Some(p) = m.vertices.iter().find(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(format!("non-finite vertex {p:?}"));
    }
    let n = m.vertices.len();
    if let Some(t) = m
        .triangles
        .iter()
        .find(|t| t.iter().any(|&i| i as usize >= n))
    {
        return Err(format!("triangle {t:?} indexes past the {n} vertices"));
    }
    Ok(())
}

fn parse_stl(bytes: &[u8]) -> std::result::Result<TriMesh, String> {
    let mut data = bytes.to_vec();
    // A binary STL may start with "solid" too (many CAD exporters write it); its size
    // gives it away: 84 bytes of header and count plus 50 bytes per triangle.
    let is_binary = data.len() >= 84 && {
        let count = u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as usize;
        count
            .checked_mul(50)
            .and_then(|b| b.checked_add(84))
            .is_some_and(|len| len == data.len())
    };
    if is_binary && data.starts_with(b"solid") {
        data[..5].copy_from_slice(b"bin  ");
    } else if !is_binary && data.starts_with(b"solid") && !data.starts_with(b"solid ") {
        // `solid` with no name: stl_io wants "solid " on the first line.
        data.splice(5..5, *b" ");
    }
    if !is_binary && !data.starts_with(b"solid ") {
        return Err(format!(
            "not an STL file: {} bytes, neither ASCII (`solid ...`) nor binary (84 + 50 n bytes)",
            bytes.len()
        ));
    }
    let mut cursor = std::io::Cursor::new(data);
    let reader =
        stl_io::create_stl_reader(&mut cursor).map_err(|e| format!("malformed STL: {e}"))?;
    let mut corners: Vec<Point3<f64>> = Vec::with_capacity(3 * reader.size_hint().0);
    for t in reader {
        let t = t.map_err(|e| format!("malformed STL: {e}"))?;
        corners.extend(
            t.vertices
                .iter()
                .map(|v| Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))),
        );
    }
    // STL stores three corners per triangle: merge equal ones.
    let (vertices, index) = merge_equal(&corners);
    let triangles = index.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    Ok(TriMesh {
        vertices,
        triangles,
        notes: Vec::new(),
    })
}

/// The bits of a point, equal for equal points (+0.0 and -0.0 alike).
fn key(p: &Point3<f64>) -> (u64, u64, u64) {
    let b = |x: f64| (x + 0.0).to_bits();
    (b(p.x), b(p.y), b(p.z))
}

/// A fast multiplicative hasher for point bits (the keys are not attacker-chosen
/// in a way that matters: a bad file can only slow its own load down).
#[derive(Default)]
struct PointHasher(u64);

impl std::hash::Hasher for PointHasher {
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(26) ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
    fn finish(&self) -> u64 {
        self.0 ^ (self.0 >> 29)
    }
}

/// The distinct points of `points` in first-occurrence order and, for each input
/// point, the index of its distinct point.
fn merge_equal(points: &[Point3<f64>]) -> (Vec<Point3<f64>>, Vec<u32>) {
    let mut ids: HashMap<(u64, u64, u64), u32, BuildHasherDefault<PointHasher>> =
        HashMap::with_capacity_and_hasher(points.len() / 2, Default::default());
    let mut unique = Vec::with_capacity(points.len() / 2);
    let index = points
        .iter()
        .map(|p| {
            *ids.entry(key(p)).or_insert_with(|| {
                unique.push(*p);
                unique.len() as u32 - 1
            })
        })
        .collect();
    (unique, index)
}

fn parse_obj(bytes: &[u8]) -> std::result::Result<TriMesh, String> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &opts, |_| {
        Ok(Default::default())
    })
    .map_err(|e| format!("malformed OBJ: {e}"))?;
    let mut out = TriMesh::default();
    for m in &models {
        let base = out.vertices.len() as u32;
        out.vertices.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|c| Point3::new(c[0], c[1], c[2])),
        );
        out.triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|c| [base + c[0], base + c[1], base + c[2]]),
        );
    }
    Ok(out)
}

/// Why no convex shape could be made from a mesh.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum HullError {
    /// Fewer than four distinct points, or all on one plane.
    Degenerate(String),
}

/// Distinct points of `vertices` (exact duplicates removed), each multiplied by `scale`.
fn scaled_unique(vertices: &[Point3<f64>], scale: &Vector3<f64>) -> Vec<PVec> {
    let scaled: Vec<Point3<f64>> = vertices
        .iter()
        .map(|v| Point3::new(v.x * scale.x, v.y * scale.y, v.z * scale.z))
        .collect();
    merge_equal(&scaled)
        .0
        .iter()
        .map(|p| PVec::new(p.x, p.y, p.z))
        .collect()
}

/// Checks that the points span 3-D space: the smallest extent across the best-fit
/// plane must be above a small fraction of the largest extent.
fn check_solid(points: &[PVec]) -> std::result::Result<(), HullError> {
    if points.len() < 4 {
        return Err(HullError::Degenerate(format!(
            "{} distinct point(s), a hull needs 4",
            points.len()
        )));
    }
    let n = points.len() as f64;
    let c = points.iter().fold(PVec::ZERO, |a, p| a + *p) / n;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in points {
        let d = *p - c;
        let d = Vector3::new(d.x, d.y, d.z);
        cov += d * d.transpose();
    }
    let ev = cov.symmetric_eigen();
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for i in 0..3 {
        let axis = ev.eigenvectors.column(i);
        let (mut mn, mut mx) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in points {
            let t = (p.x - c.x) * axis[0] + (p.y - c.y) * axis[1] + (p.z - c.z) * axis[2];
            mn = mn.min(t);
            mx = mx.max(t);
        }
        lo = lo.min(mx - mn);
        hi = hi.max(mx - mn);
    }
    if hi <= 0.0 || lo <= 1e-9 * hi {
        return Err(HullError::Degenerate(format!(
            "the points are flat (thickness {lo:.3e} against extent {hi:.3e})"
        )));
    }
    Ok(())
}

/// The result of hulling one mesh.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Hull {
    /// The hull's vertices (a subset of the scaled mesh vertices).
    pub points: Vec<Point3<f64>>,
    /// Whether parry's quickhull failed and the bounding box was used instead.
    pub bounding_box_fallback: bool,
}

fn to_points(v: &[PVec]) -> Vec<Point3<f64>> {
    v.iter().map(|p| Point3::new(p.x, p.y, p.z)).collect()
}

fn bounding_box(points: &[PVec]) -> Vec<Point3<f64>> {
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let mut out = Vec::with_capacity(8);
    for i in 0..8 {
        out.push(Point3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        ));
    }
    out
}

/// Unit directions spread over the sphere (a Fibonacci lattice).
fn directions(n: usize) -> Vec<PVec> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let a = golden * i as f64;
            PVec::new(r * a.cos(), r * a.sin(), z)
        })
        .collect()
}

/// The points that can be hull vertices: all but those strictly inside the hull of the
/// extreme points along 64 directions (that hull lies inside the full one, so nothing
/// on the full hull is lost). Quickhull's cost grows with the number of input points
/// times the number of hull points; this removes most interior points cheaply.
fn drop_interior(points: &[PVec]) -> Vec<PVec> {
    if points.len() < 256 {
        return points.to_vec();
    }
    let mut extreme: Vec<usize> = directions(64)
        .iter()
        .map(|d| {
            let mut best = (f64::NEG_INFINITY, 0);
            for (i, p) in points.iter().enumerate() {
                let s = d.dot(*p);
                if s > best.0 {
                    best = (s, i);
                }
            }
            best.1
        })
        .collect();
    extreme.sort_unstable();
    extreme.dedup();
    let seed: Vec<PVec> = extreme.iter().map(|&i| points[i]).collect();
    let Ok((v, faces)) = parry3d_f64::transformation::try_convex_hull(&seed) else {
        return points.to_vec();
    };
    if v.len() < 4 {
        return points.to_vec();
    }
    let c = v.iter().fold(PVec::ZERO, |a, p| a + *p) / v.len() as f64;
    let extent = v.iter().map(|p| (*p - c).length()).fold(0.0, f64::max);
    let eps = 1e-9 * extent;
    // Outward planes n . x <= d of the seed hull.
    let planes: Vec<(PVec, f64)> = faces
        .iter()
        .filter_map(|f| {
            let [a, b, cc] = f.map(|i| v[i as usize]);
            let n = (b - a).cross(cc - a);
            let len = n.length();
            if len <= 1e-12 * extent * extent {
                return None;
            }
            let mut n = n / len;
            if n.dot(c - a) > 0.0 {
                n = -n;
            }
            Some((n, n.dot(a)))
        })
        .collect();
    // The seed points lie on their own hull's boundary, so they are kept too.
    points
        .iter()
        .copied()
        .filter(|p| planes.iter().any(|(n, d)| n.dot(*p) >= d - eps))
        .collect()
}

/// The convex hull of the mesh's vertices, each scaled by `scale`.
pub(crate) fn hull(
    vertices: &[Point3<f64>],
    scale: &Vector3<f64>,
) -> std::result::Result<Hull, HullError> {
    let pts = scaled_unique(vertices, scale);
    check_solid(&pts)?;
    let candidates = drop_interior(&pts);
    match parry3d_f64::transformation::try_convex_hull(&candidates) {
        Ok((v, _)) if v.len() >= 4 => Ok(Hull {
            points: to_points(&v),
            bounding_box_fallback: false,
        }),
        _ => Ok(Hull {
            points: bounding_box(&pts),
            bounding_box_fallback: true,
        }),
    }
}

/// Parameters of the approximate convex decomposition (parry's V-HACD).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decomposition {
    /// Voxel grid resolution along the longest axis.
    pub resolution: u32,
    /// Largest concavity (relative to the mesh size) a part may keep.
    pub concavity: f64,
    /// Most parts per mesh.
    pub max_hulls: u32,
}

impl Default for Decomposition {
    fn default() -> Self {
        Self {
            resolution: 64,
            concavity: 0.01,
            max_hulls: 16,
        }
    }
}

/// An approximate convex decomposition: one point set (hull vertices) per part.
pub(crate) fn decompose(
    mesh: &TriMesh,
    scale: &Vector3<f64>,
    params: &Decomposition,
) -> std::result::Result<Vec<Vec<Point3<f64>>>, HullError> {
    let pts: Vec<PVec> = mesh
        .vertices
        .iter()
        .map(|v| PVec::new(v.x * scale.x, v.y * scale.y, v.z * scale.z))
        .collect();
    check_solid(&scaled_unique(&mesh.vertices, scale))?;
    if mesh.triangles.is_empty() {
        return Err(HullError::Degenerate(
            "no triangles to decompose".to_owned(),
        ));
    }
    let vh_params = parry3d_f64::transformation::vhacd::VHACDParameters {
        resolution: params.resolution.max(8),
        concavity: params.concavity,
        max_convex_hulls: params.max_hulls.max(1),
        ..Default::default()
    };
    let vh = parry3d_f64::transformation::vhacd::VHACD::decompose(
        &vh_params,
        &pts,
        &mesh.triangles,
        true,
    );
    let parts: Vec<Vec<Point3<f64>>> = vh
        .compute_exact_convex_hulls(&pts, &mesh.triangles)
        .into_iter()
        .filter(|(v, _)| v.len() >= 4 && check_solid(v).is_ok())
        .map(|(v, _)| to_points(&v))
        .collect();
    if parts.is_empty() {
        return Err(HullError::Degenerate(
            "the decomposition produced no solid part".to_owned(),
        ));
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_stl_starting_with_solid_is_read_as_binary() {
        let mut data = b"solid exported by some CAD tool".to_vec();
        data.resize(80, b' ');
        data.extend_from_slice(&1u32.to_le_bytes());
        data.extend_from_slice(&[0u8; 12]);
        for v in [[0f32, 0., 0.], [1., 0., 0.], [0., 1., 0.]] {
            for x in v {
                data.extend_from_slice(&x.to_le_bytes());
            }
        }
        data.extend_from_slice(&[0, 0]);
        let m = parse_mesh(&data, MeshFormat::Stl).unwrap();
        assert_eq!(m.vertices.len(), 3);
        assert_eq!(m.triangles.len(), 1);
    }

    #[test]
    fn dropping_interior_points_keeps_the_hull() {
        // Points in a ball, plus some on its surface (a cheap LCG, fixed seed).
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut pts = Vec::new();
        while pts.len() < 3000 {
            let p = PVec::new(next(), next(), next());
            if p.length() <= 1.0 {
                pts.push(if pts.len() % 10 == 0 {
                    p.normalize()
                } else {
                    p
                });
            }
        }
        let kept = drop_interior(&pts);
        assert!(
            kept.len() < pts.len() / 2,
            "{} of {} kept",
            kept.len(),
            pts.len()
        );
        let sorted = |v: Vec<PVec>| {
            let mut k: Vec<[u64; 3]> = v.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
            k.sort_unstable();
            k
        };
        let full = parry3d_f64::transformation::convex_hull(&pts).0;
        let fast = parry3d_f64::transformation::convex_hull(&kept).0;
        assert_eq!(sorted(full), sorted(fast));
    }

    #[test]
    fn flat_points_are_degenerate() {
        let v: Vec<Point3<f64>> = (0..10)
            .map(|i| Point3::new(i as f64, (i * i) as f64, 0.0))
            .collect();
        assert!(matches!(
            hull(&v, &Vector3::repeat(1.0)),
            Err(HullError::Degenerate(_))
        ));
    }
}
