//! Small meshes and writers for them (STL binary / ASCII, OBJ, DAE), and a containment
//! check for hulls.

use nalgebra::{Point3, Vector3};
use std::fmt::Write as _;
use std::path::Path;

/// Vertices and triangles.
pub type Mesh = (Vec<Point3<f64>>, Vec<[u32; 3]>);

/// An axis-aligned cube of half side `h` about the origin (8 vertices, 12 triangles,
/// outward winding).
pub fn cube(h: f64) -> Mesh {
    let v = (0..8)
        .map(|i| {
            Point3::new(
                if i & 1 == 0 { -h } else { h },
                if i & 2 == 0 { -h } else { h },
                if i & 4 == 0 { -h } else { h },
            )
        })
        .collect();
    let t = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6], // -z, +z
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7], // -y, +y
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5], // -x, +x
    ];
    (v, t)
}

/// A UV sphere of radius `r` with `rings` x `segments` quads (poles as fans).
pub fn uv_sphere(r: f64, rings: u32, segments: u32) -> Mesh {
    let mut v = vec![Point3::new(0.0, 0.0, r)];
    for i in 1..rings {
        let th = std::f64::consts::PI * f64::from(i) / f64::from(rings);
        for j in 0..segments {
            let ph = 2.0 * std::f64::consts::PI * f64::from(j) / f64::from(segments);
            v.push(Point3::new(
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ));
        }
    }
    v.push(Point3::new(0.0, 0.0, -r));
    let south = v.len() as u32 - 1;
    let at = |i: u32, j: u32| 1 + (i - 1) * segments + j % segments;
    let mut t = Vec::new();
    for j in 0..segments {
        t.push([0, at(1, j), at(1, j + 1)]);
        t.push([south, at(rings - 1, j + 1), at(rings - 1, j)]);
    }
    for i in 1..rings - 1 {
        for j in 0..segments {
            t.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            t.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (v, t)
}

/// A concave L-shaped prism: two 0.4 x 0.1 x 0.1 bars meeting at a corner.
pub fn l_shape() -> Mesh {
    // Outline in the xy plane (counter-clockwise), extruded along z by 0.1.
    let outline = [
        (0.0, 0.0),
        (0.4, 0.0),
        (0.4, 0.1),
        (0.1, 0.1),
        (0.1, 0.4),
        (0.0, 0.4),
    ];
    let n = outline.len() as u32;
    let mut v: Vec<Point3<f64>> = outline
        .iter()
        .map(|&(x, y)| Point3::new(x, y, 0.0))
        .collect();
    v.extend(outline.iter().map(|&(x, y)| Point3::new(x, y, 0.1)));
    // Caps: the L as two convex quads (0 1 2 3) and (0 3 4 5).
    let mut t = vec![[0, 2, 1], [0, 3, 2], [0, 4, 3], [0, 5, 4]];
    t.extend([
        [n, n + 1, n + 2],
        [n, n + 2, n + 3],
        [n, n + 3, n + 4],
        [n, n + 4, n + 5],
    ]);
    for i in 0..n {
        let j = (i + 1) % n;
        t.push([i, j, j + n]);
        t.push([i, j + n, i + n]);
    }
    (v, t)
}

fn normal(v: &[Point3<f64>], t: &[u32; 3]) -> Vector3<f64> {
    let (a, b, c) = (v[t[0] as usize], v[t[1] as usize], v[t[2] as usize]);
    (b - a)
        .cross(&(c - a))
        .try_normalize(0.0)
        .unwrap_or_else(Vector3::z)
}

/// Writes a binary STL (its header starts with "solid", as many exporters write it).
pub fn write_binary_stl(path: &Path, v: &[Point3<f64>], t: &[[u32; 3]]) {
    let mut b = b"solid written by kin-urdf tests (binary)".to_vec();
    b.resize(80, 0);
    b.extend_from_slice(&(t.len() as u32).to_le_bytes());
    for tri in t {
        let n = normal(v, tri);
        for x in n
            .iter()
            .chain(tri.iter().flat_map(|&i| v[i as usize].coords.iter()))
        {
            b.extend_from_slice(&(*x as f32).to_le_bytes());
        }
        b.extend_from_slice(&[0, 0]);
    }
    std::fs::write(path, b).expect("write binary STL");
}

/// Writes an ASCII STL.
pub fn write_ascii_stl(path: &Path, v: &[Point3<f64>], t: &[[u32; 3]]) {
    let mut s = String::from("solid cube\n");
    for tri in t {
        let n = normal(v, tri);
        let _ = writeln!(s, "  facet normal {} {} {}\n    outer loop", n.x, n.y, n.z);
        for &i in tri {
            let p = v[i as usize];
            let _ = writeln!(s, "      vertex {:e} {:e} {:e}", p.x, p.y, p.z);
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid cube\n");
    std::fs::write(path, s).expect("write ASCII STL");
}

/// Writes a Wavefront OBJ (with a material library that does not exist, as exported
/// files often have).
pub fn write_obj(path: &Path, v: &[Point3<f64>], t: &[[u32; 3]]) {
    let mut s = String::from("# cube\nmtllib missing.mtl\no cube\n");
    for p in v {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    s.push_str("usemtl none\n");
    for f in t {
        let _ = writeln!(s, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    std::fs::write(path, s).expect("write OBJ");
}

/// Writes a COLLADA file: the mesh in millimetres (`<unit meter="0.001">`), placed by
/// a node with a `<matrix>` that scales by 1000 back and a `<translate>` of zero, with
/// a normal input interleaved in `<p>`.
pub fn write_dae(path: &Path, v: &[Point3<f64>], t: &[[u32; 3]]) {
    let pos: Vec<String> = v
        .iter()
        .map(|p| format!("{} {} {}", p.x, p.y, p.z))
        .collect();
    let mut p = String::new();
    for (k, tri) in t.iter().enumerate() {
        for &i in tri {
            let _ = write!(p, "{i} {k} ");
        }
    }
    let normals: Vec<String> = t
        .iter()
        .map(|tri| {
            let n = normal(v, tri);
            format!("{} {} {}", n.x, n.y, n.z)
        })
        .collect();
    let s = format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="cube-mesh" name="cube"><mesh>
      <source id="cube-pos"><float_array id="cube-pos-array" count="{pc}">{pos}</float_array>
        <technique_common><accessor source="#cube-pos-array" count="{vc}" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <source id="cube-nrm"><float_array id="cube-nrm-array" count="{nc}">{nrm}</float_array>
        <technique_common><accessor source="#cube-nrm-array" count="{tc}" stride="3"/></technique_common></source>
      <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
      <triangles count="{tc}">
        <input semantic="VERTEX" source="#cube-vtx" offset="0"/>
        <input semantic="NORMAL" source="#cube-nrm" offset="1"/>
        <p>{p}</p>
      </triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="root"><matrix>1000 0 0 0 0 1000 0 0 0 0 1000 0 0 0 0 1</matrix>
        <node id="cube"><translate>0 0 0</translate><instance_geometry url="#cube-mesh"/></node>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        pc = 3 * v.len(),
        vc = v.len(),
        nc = 3 * t.len(),
        tc = t.len(),
        pos = pos.join(" "),
        nrm = normals.join(" "),
    );
    std::fs::write(path, s).expect("write DAE");
}

/// The outward face planes (unit normal, point on the plane) of the hull of `hull`.
pub fn hull_planes(hull: &[Point3<f64>]) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let pts: Vec<parry3d_f64::math::Vector3> = hull
        .iter()
        .map(|q| parry3d_f64::math::Vector3::new(q.x, q.y, q.z))
        .collect();
    let (v, faces) = parry3d_f64::transformation::convex_hull(&pts);
    let v: Vec<Vector3<f64>> = v.iter().map(|q| Vector3::new(q.x, q.y, q.z)).collect();
    let c = v.iter().sum::<Vector3<f64>>() / v.len() as f64;
    faces
        .iter()
        .filter_map(|f| {
            let [a, b, cc] = f.map(|i| v[i as usize]);
            let n = (b - a).cross(&(cc - a)).try_normalize(1e-300)?;
            Some((if n.dot(&(c - a)) > 0.0 { -n } else { n }, a))
        })
        .collect()
}

/// How far `p` lies outside the convex hull of `hull` (<= 0 inside).
pub fn hull_distance(hull: &[Point3<f64>], p: &Point3<f64>) -> f64 {
    distance(&hull_planes(hull), p)
}

fn distance(planes: &[(Vector3<f64>, Vector3<f64>)], p: &Point3<f64>) -> f64 {
    planes
        .iter()
        .map(|(n, a)| n.dot(&(p.coords - a)))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Asserts that every point of `mesh` is inside the hull of `hull` (within `tol`);
/// returns the largest distance outside (or the smallest inside, negative).
pub fn assert_hull_contains(hull: &[Point3<f64>], mesh: &[Point3<f64>], tol: f64) -> f64 {
    let planes = hull_planes(hull);
    let worst = mesh
        .iter()
        .map(|p| distance(&planes, p))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        worst <= tol,
        "a mesh vertex lies {worst:e} outside the hull"
    );
    worst
}
