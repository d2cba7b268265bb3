//! Collision meshes: reading STL (binary and ASCII), OBJ and COLLADA (DAE) files into
//! vertices and triangles, and turning them into convex shapes (one hull, or an
//! approximate convex decomposition).

mod dae;

use crate::{Error, Result};
use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector3 as PVec;
use std::collections::HashSet;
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
    let mesh = stl_io::read_stl(&mut std::io::Cursor::new(data))
        .map_err(|e| format!("malformed STL: {e}"))?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| Point3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2])))
        .collect();
    let triangles = mesh
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect();
    Ok(TriMesh {
        vertices,
        triangles,
        notes: Vec::new(),
    })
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
    let mut seen = HashSet::with_capacity(vertices.len());
    let mut out = Vec::with_capacity(vertices.len());
    for v in vertices {
        let p = [v.x * scale.x, v.y * scale.y, v.z * scale.z];
        // +0.0 and -0.0 are the same point.
        let key = p.map(|x| (x + 0.0).to_bits());
        if seen.insert(key) {
            out.push(PVec::new(p[0], p[1], p[2]));
        }
    }
    out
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

/// The convex hull of the mesh's vertices, each scaled by `scale`.
pub(crate) fn hull(
    vertices: &[Point3<f64>],
    scale: &Vector3<f64>,
) -> std::result::Result<Hull, HullError> {
    let pts = scaled_unique(vertices, scale);
    check_solid(&pts)?;
    match parry3d_f64::transformation::try_convex_hull(&pts) {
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
