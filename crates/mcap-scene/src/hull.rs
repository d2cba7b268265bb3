//! The triangles of a small point set's convex hull, for drawing `Shape::Convex` as a
//! Foxglove triangle list.
//!
//! Brute force: a triple of points is a hull face when every other point lies on one
//! side of its plane. That is O(n^4), so the point count is capped at [`MAX_POINTS`]
//! (64 points: about 2.7 M point-plane tests, a few milliseconds, once per scene
//! message). Coplanar faces with more than three points come out as every triangle of
//! their points (overlapping, which draws the same).

use nalgebra::Point3;

/// Most points a convex shape may have to be drawn.
pub const MAX_POINTS: usize = 64;

/// Why a hull could not be drawn.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum HullError {
    TooFewPoints(usize),
    TooManyPoints(usize),
    NonFinite,
    Degenerate,
}

impl std::fmt::Display for HullError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            HullError::TooFewPoints(n) => write!(f, "convex hull of {n} points (needs 4)"),
            HullError::TooManyPoints(n) => {
                write!(f, "convex hull of {n} points (at most {MAX_POINTS} drawn)")
            }
            HullError::NonFinite => write!(f, "convex hull point is not finite"),
            HullError::Degenerate => write!(f, "convex hull points are coplanar"),
        }
    }
}

/// Hull triangles as vertex triples, each wound counter-clockwise seen from outside
/// (its right-hand normal points out of the hull).
pub(crate) fn hull_triangles(points: &[Point3<f64>]) -> Result<Vec<[usize; 3]>, HullError> {
    let n = points.len();
    if n < 4 {
        return Err(HullError::TooFewPoints(n));
    }
    if n > MAX_POINTS {
        return Err(HullError::TooManyPoints(n));
    }
    if points.iter().any(|p| p.iter().any(|x| !x.is_finite())) {
        return Err(HullError::NonFinite);
    }
    let mut lo = points[0].coords;
    let mut hi = points[0].coords;
    for p in points {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let scale = (hi - lo).amax();
    if scale <= 0.0 {
        return Err(HullError::Degenerate);
    }
    // Distances below this (relative to the hull's size) count as "on the plane".
    let tol = 1e-9 * scale;
    let mut tris = Vec::new();
    for i in 0..n {
        for j in (i + 1)..n {
            for k in (j + 1)..n {
                let (a, b, c) = (points[i], points[j], points[k]);
                let normal = (b - a).cross(&(c - a));
                let len = normal.norm();
                if len <= 1e-12 * scale * scale {
                    continue; // collinear triple
                }
                let unit = normal / len;
                let (mut above, mut below) = (false, false);
                for (m, p) in points.iter().enumerate() {
                    if m == i || m == j || m == k {
                        continue;
                    }
                    let d = unit.dot(&(p - a));
                    above |= d > tol;
                    below |= d < -tol;
                    if above && below {
                        break;
                    }
                }
                match (above, below) {
                    (false, true) => tris.push([i, j, k]),
                    (true, false) => tris.push([i, k, j]),
                    // All coplanar (no side): a flat point set, rejected below.
                    _ => {}
                }
            }
        }
    }
    if tris.is_empty() {
        return Err(HullError::Degenerate);
    }
    Ok(tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn centroid(points: &[Point3<f64>]) -> Point3<f64> {
        let sum = points
            .iter()
            .fold(nalgebra::Vector3::zeros(), |s, p| s + p.coords);
        Point3::from(sum / points.len() as f64)
    }

    #[test]
    fn tetrahedron_has_four_outward_faces() {
        let pts = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(0.0, 0.0, 1.0),
        ];
        let tris = hull_triangles(&pts).unwrap();
        assert_eq!(tris.len(), 4);
        let c = centroid(&pts);
        for t in &tris {
            let (a, b, cc) = (pts[t[0]], pts[t[1]], pts[t[2]]);
            let n = (b - a).cross(&(cc - a));
            assert!(n.dot(&(a - c)) > 0.0, "face {t:?} points inwards");
        }
    }

    #[test]
    fn interior_point_is_never_a_vertex() {
        let mut pts: Vec<Point3<f64>> = (0..8)
            .map(|m| {
                Point3::new(
                    f64::from(m & 1),
                    f64::from((m >> 1) & 1),
                    f64::from((m >> 2) & 1),
                )
            })
            .collect();
        pts.push(Point3::new(0.5, 0.4, 0.6));
        let tris = hull_triangles(&pts).unwrap();
        assert!(tris.iter().all(|t| !t.contains(&8)));
        // Each square face has 4 coplanar points: all 4 of its triangles are kept.
        assert_eq!(tris.len(), 6 * 4);
        // Every triangle lies on one of the cube's faces.
        for t in &tris {
            let on_face = (0..3).any(|ax| {
                let v: Vec<f64> = t.iter().map(|&m| pts[m][ax]).collect();
                v.iter().all(|x| *x == v[0])
            });
            assert!(on_face, "{t:?}");
        }
    }

    #[test]
    fn bad_point_sets_are_errors() {
        let p = Point3::new(0.0, 0.0, 0.0);
        assert_eq!(hull_triangles(&[p; 3]), Err(HullError::TooFewPoints(3)));
        assert_eq!(
            hull_triangles(&vec![p; MAX_POINTS + 1]),
            Err(HullError::TooManyPoints(MAX_POINTS + 1))
        );
        let flat = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
            Point3::new(1.0, 1.0, 0.0),
        ];
        assert_eq!(hull_triangles(&flat), Err(HullError::Degenerate));
        let mut nan = flat;
        nan[3].z = f64::NAN;
        assert_eq!(hull_triangles(&nan), Err(HullError::NonFinite));
    }
}
