//! A small COLLADA reader: the vertex positions and triangles of every geometry that
//! the scene instantiates (directly, through `<instance_node>`, or as a skinned mesh in
//! its bind pose), with the nodes' transforms and the document's unit applied.
//! Materials, normals, texture coordinates and animation are ignored.

use super::TriMesh;
use nalgebra::{Matrix4, Point3, Rotation3, Unit, Vector3};
use roxmltree::{Document, Node};
use std::collections::HashMap;

type Res<T> = std::result::Result<T, String>;

fn name<'a>(n: &Node<'a, '_>) -> &'a str {
    n.tag_name().name()
}

fn children<'a, 'i>(n: Node<'a, 'i>, tag: &'static str) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == tag)
}

fn child<'a, 'i>(n: Node<'a, 'i>, tag: &'static str) -> Option<Node<'a, 'i>> {
    children(n, tag).next()
}

fn line(doc: &Document, n: &Node) -> u32 {
    doc.text_pos_at(n.range().start).row
}

fn floats(doc: &Document, n: &Node) -> Res<Vec<f64>> {
    n.text()
        .unwrap_or("")
        .split_ascii_whitespace()
        .map(|t| {
            t.parse::<f64>().map_err(|_| {
                format!(
                    "line {}: <{}>: `{t}` is not a number",
                    line(doc, n),
                    name(n)
                )
            })
        })
        .collect()
}

fn indices(doc: &Document, n: &Node) -> Res<Vec<usize>> {
    n.text()
        .unwrap_or("")
        .split_ascii_whitespace()
        .map(|t| {
            t.parse::<usize>().map_err(|_| {
                format!(
                    "line {}: <{}>: `{t}` is not an index",
                    line(doc, n),
                    name(n)
                )
            })
        })
        .collect()
}

fn url_id(url: &str) -> &str {
    url.strip_prefix('#').unwrap_or(url)
}

/// One `<geometry>`'s positions and triangles (indices into the positions).
#[derive(Default)]
struct Geometry {
    positions: Vec<Point3<f64>>,
    triangles: Vec<[u32; 3]>,
}

fn read_geometry(doc: &Document, ids: &HashMap<&str, Node>, g: Node) -> Res<Geometry> {
    let mut out = Geometry::default();
    let Some(mesh) = child(g, "mesh") else {
        return Ok(out); // convex_mesh, spline, brep: nothing to read here
    };
    // <vertices id> -> offset of its positions in `out.positions`.
    let mut vertex_base: HashMap<&str, (u32, u32)> = HashMap::new();
    for v in children(mesh, "vertices") {
        let Some(input) =
            children(v, "input").find(|i| i.attribute("semantic") == Some("POSITION"))
        else {
            continue;
        };
        let src_id = url_id(input.attribute("source").unwrap_or(""));
        let src = ids.get(src_id).copied().ok_or_else(|| {
            format!(
                "line {}: <vertices> POSITION source `{src_id}` not found",
                line(doc, &input)
            )
        })?;
        let arr = child(src, "float_array").ok_or_else(|| {
            format!(
                "line {}: <source id=\"{src_id}\"> has no <float_array>",
                line(doc, &src)
            )
        })?;
        let data = floats(doc, &arr)?;
        let stride = child(src, "technique_common")
            .and_then(|t| child(t, "accessor"))
            .and_then(|a| a.attribute("stride"))
            .and_then(|s| s.parse::<usize>().ok())
            .unwrap_or(3);
        if stride < 3 {
            return Err(format!(
                "line {}: position accessor stride {stride} < 3",
                line(doc, &src)
            ));
        }
        let base = out.positions.len() as u32;
        out.positions.extend(
            data.chunks_exact(stride)
                .map(|c| Point3::new(c[0], c[1], c[2])),
        );
        let count = out.positions.len() as u32 - base;
        if let Some(id) = v.attribute("id") {
            vertex_base.insert(id, (base, count));
        }
    }
    for prim in mesh.children().filter(|c| c.is_element()) {
        let kind = name(&prim);
        if !matches!(
            kind,
            "triangles" | "polylist" | "polygons" | "trifans" | "tristrips"
        ) {
            continue;
        }
        let inputs: Vec<Node> = children(prim, "input").collect();
        let stride = inputs
            .iter()
            .filter_map(|i| i.attribute("offset")?.parse::<usize>().ok())
            .max()
            .unwrap_or(0)
            + 1;
        let Some(vin) = inputs
            .iter()
            .find(|i| i.attribute("semantic") == Some("VERTEX"))
        else {
            continue;
        };
        let offset = vin
            .attribute("offset")
            .and_then(|o| o.parse::<usize>().ok())
            .unwrap_or(0);
        let vid = url_id(vin.attribute("source").unwrap_or(""));
        let &(base, count) = vertex_base.get(vid).ok_or_else(|| {
            format!(
                "line {}: <{kind}> VERTEX source `{vid}` is not a <vertices> of this mesh",
                line(doc, vin)
            )
        })?;
        let here = line(doc, &prim);
        let vert = |idx: &[usize], k: usize| -> Res<u32> {
            let i = idx
                .get(k * stride + offset)
                .copied()
                .ok_or_else(|| format!("line {here}: <{kind}> <p> ends early"))?;
            if i >= count as usize {
                return Err(format!(
                    "line {here}: <{kind}> vertex index {i} past the {count} positions"
                ));
            }
            Ok(base + i as u32)
        };
        let mut polygon = |idx: &[usize], first: usize, n: usize, fan: bool| -> Res<()> {
            // Fan (polygons, trifans) or strip (tristrips) triangulation.
            for t in 2..n {
                let tri = if fan {
                    [
                        vert(idx, first)?,
                        vert(idx, first + t - 1)?,
                        vert(idx, first + t)?,
                    ]
                } else {
                    [
                        vert(idx, first + t - 2)?,
                        vert(idx, first + t - 1)?,
                        vert(idx, first + t)?,
                    ]
                };
                out.triangles.push(tri);
            }
            Ok(())
        };
        match kind {
            "triangles" => {
                for p in children(prim, "p") {
                    let idx = indices(doc, &p)?;
                    for t in 0..idx.len() / (3 * stride) {
                        polygon(&idx, 3 * t, 3, true)?;
                    }
                }
            }
            "polylist" => {
                let vcount = child(prim, "vcount")
                    .map(|v| indices(doc, &v))
                    .transpose()?
                    .unwrap_or_default();
                if let Some(p) = child(prim, "p") {
                    let idx = indices(doc, &p)?;
                    let mut first = 0;
                    for &n in &vcount {
                        polygon(&idx, first, n, true)?;
                        first += n;
                    }
                }
            }
            _ => {
                for p in children(prim, "p") {
                    let idx = indices(doc, &p)?;
                    polygon(&idx, 0, idx.len() / stride, kind != "tristrips")?;
                }
            }
        }
    }
    Ok(out)
}

/// The local transform of a `<node>`: its transform elements multiplied in order.
fn node_transform(doc: &Document, n: Node, notes: &mut Vec<String>) -> Res<Matrix4<f64>> {
    let mut m = Matrix4::identity();
    for t in n.children().filter(|c| c.is_element()) {
        let v = || floats(doc, &t);
        let want = |v: &[f64], k: usize| -> Res<()> {
            if v.len() == k {
                Ok(())
            } else {
                Err(format!(
                    "line {}: <{}> needs {k} numbers, has {}",
                    line(doc, &t),
                    name(&t),
                    v.len()
                ))
            }
        };
        let local = match name(&t) {
            "matrix" => {
                let v = v()?;
                want(&v, 16)?;
                Matrix4::from_row_slice(&v)
            }
            "translate" => {
                let v = v()?;
                want(&v, 3)?;
                Matrix4::new_translation(&Vector3::new(v[0], v[1], v[2]))
            }
            "rotate" => {
                let v = v()?;
                want(&v, 4)?;
                let axis = Vector3::new(v[0], v[1], v[2]);
                if axis.norm() < 1e-12 {
                    Matrix4::identity()
                } else {
                    Rotation3::from_axis_angle(&Unit::new_normalize(axis), v[3].to_radians())
                        .to_homogeneous()
                }
            }
            "scale" => {
                let v = v()?;
                want(&v, 3)?;
                Matrix4::new_nonuniform_scaling(&Vector3::new(v[0], v[1], v[2]))
            }
            "lookat" | "skew" => {
                notes.push(format!(
                    "line {}: <{}> transform not applied",
                    line(doc, &t),
                    name(&t)
                ));
                Matrix4::identity()
            }
            _ => continue,
        };
        m *= local;
    }
    Ok(m)
}

struct Walk<'d, 'a, 'i> {
    doc: &'d Document<'i>,
    ids: &'d HashMap<&'a str, Node<'a, 'i>>,
    geometries: HashMap<&'a str, Geometry>,
    out: TriMesh,
}

impl<'a, 'i> Walk<'_, 'a, 'i> {
    fn add(&mut self, id: &'a str, m: &Matrix4<f64>) -> Res<()> {
        if !self.geometries.contains_key(id) {
            let g = self.ids.get(id).copied().ok_or_else(|| {
                format!("<instance_geometry url=\"#{id}\">: no element with that id")
            })?;
            self.geometries
                .insert(id, read_geometry(self.doc, self.ids, g)?);
        }
        let g = &self.geometries[id];
        let base = self.out.vertices.len() as u32;
        self.out
            .vertices
            .extend(g.positions.iter().map(|p| m.transform_point(p)));
        self.out
            .triangles
            .extend(g.triangles.iter().map(|t| t.map(|i| base + i)));
        Ok(())
    }

    /// A skinned (or morphed) mesh: its source geometry in the bind pose.
    fn controller(&mut self, inst: &Node<'a, 'i>, m: &Matrix4<f64>) -> Res<()> {
        let id = url_id(inst.attribute("url").unwrap_or(""));
        let Some(&ctrl) = self.ids.get(id) else {
            return Err(format!(
                "line {}: <instance_controller url=\"#{id}\">: no element with that id",
                line(self.doc, inst)
            ));
        };
        let Some(skin) = ctrl
            .children()
            .find(|c| c.is_element() && matches!(name(c), "skin" | "morph"))
        else {
            return Ok(());
        };
        let mut bind = Matrix4::identity();
        if let Some(b) = child(skin, "bind_shape_matrix") {
            let v = floats(self.doc, &b)?;
            if v.len() == 16 {
                bind = Matrix4::from_row_slice(&v);
            }
        }
        self.out.notes.push(format!(
            "line {}: controller `{id}`: the mesh in its bind pose",
            line(self.doc, inst)
        ));
        self.add(url_id(skin.attribute("source").unwrap_or("")), &(m * bind))
    }

    fn node(&mut self, n: Node<'a, 'i>, parent: &Matrix4<f64>, depth: usize) -> Res<()> {
        if depth > 64 {
            return Err("node hierarchy deeper than 64 (an <instance_node> cycle?)".to_owned());
        }
        let m = parent * node_transform(self.doc, n, &mut self.out.notes)?;
        for c in n.children().filter(|c| c.is_element()) {
            match name(&c) {
                "instance_geometry" => self.add(url_id(c.attribute("url").unwrap_or("")), &m)?,
                "node" => self.node(c, &m, depth + 1)?,
                "instance_controller" => self.controller(&c, &m)?,
                "instance_node" => {
                    let id = url_id(c.attribute("url").unwrap_or(""));
                    if let Some(&target) = self.ids.get(id) {
                        self.node(target, &m, depth + 1)?;
                    }
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// Parses COLLADA text into one triangle mesh.
pub(super) fn parse(text: &str) -> Res<TriMesh> {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc =
        Document::parse_with_options(text, opts).map_err(|e| format!("malformed XML: {e}"))?;
    let root = doc.root_element();
    if name(&root) != "COLLADA" {
        return Err(format!(
            "not a COLLADA document (root element <{}>)",
            name(&root)
        ));
    }
    let ids: HashMap<&str, Node> = doc
        .descendants()
        .filter_map(|n| Some((n.attribute("id")?, n)))
        .collect();
    let mut unit = 1.0;
    let mut notes = Vec::new();
    if let Some(asset) = child(root, "asset") {
        if let Some(u) = child(asset, "unit").and_then(|u| u.attribute("meter")) {
            unit = u
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| format!("<unit meter=\"{u}\"> is not a positive number"))?;
        }
        if let Some(up) = child(asset, "up_axis").and_then(|u| u.text()) {
            let up = up.trim();
            if up != "Z_UP" {
                notes.push(format!(
                    "up_axis {up} not applied (vertices used as written)"
                ));
            }
        }
    }
    let scene_id = child(root, "scene")
        .and_then(|s| child(s, "instance_visual_scene"))
        .and_then(|i| i.attribute("url"))
        .map(url_id);
    let scene = match scene_id {
        Some(id) => ids.get(id).copied(),
        None => child(root, "library_visual_scenes").and_then(|l| child(l, "visual_scene")),
    };
    let mut walk = Walk {
        doc: &doc,
        ids: &ids,
        geometries: HashMap::new(),
        out: TriMesh {
            notes,
            ..Default::default()
        },
    };
    let scale = Matrix4::new_scaling(unit);
    match scene {
        Some(s) => {
            for n in children(s, "node") {
                walk.node(n, &scale, 0)?;
            }
        }
        None => {
            // No scene: every geometry as written.
            let geoms: Vec<&str> = child(root, "library_geometries")
                .into_iter()
                .flat_map(|l| children(l, "geometry"))
                .filter_map(|g| g.attribute("id"))
                .collect();
            for id in geoms {
                walk.add(id, &scale)?;
            }
        }
    }
    Ok(walk.out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRI: &str = r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter="0.01"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="12">0 0 0 1 0 0 0 1 0 0 0 1</float_array>
      <technique_common><accessor source="#pa" count="4" stride="3"/></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <polylist count="2"><input semantic="VERTEX" source="#v" offset="0"/>
      <vcount>3 4</vcount><p>0 1 2 0 1 3 2</p></polylist>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s">
    <node><translate>100 0 0</translate><instance_geometry url="#g"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##;

    #[test]
    fn polylist_with_transform_and_unit() {
        let m = parse(TRI).unwrap();
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles.len(), 3);
        assert!((m.vertices[1] - Point3::new(1.01, 0.0, 0.0)).norm() < 1e-12);
        assert_eq!(m.notes.len(), 1, "{:?}", m.notes);
    }

    #[test]
    fn skinned_mesh_in_its_bind_pose() {
        let skinned = TRI
            .replace(
                "<library_visual_scenes>",
                r##"<library_controllers><controller id="c"><skin source="#g">
                <bind_shape_matrix>1 0 0 0 0 1 0 5 0 0 1 0 0 0 0 1</bind_shape_matrix>
                </skin></controller></library_controllers><library_visual_scenes>"##,
            )
            .replace(
                r##"<instance_geometry url="#g"/>"##,
                r##"<instance_controller url="#c"/>"##,
            );
        let m = parse(&skinned).unwrap();
        assert_eq!(m.vertices.len(), 4);
        // Translated 100 in x by the node, 5 in y by the bind shape, then cm -> m.
        assert!((m.vertices[0] - Point3::new(1.0, 0.05, 0.0)).norm() < 1e-12);
        assert_eq!(m.notes.len(), 2, "{:?}", m.notes);
    }

    #[test]
    fn bad_number_names_the_line() {
        let bad = TRI.replace("0 0 0 1 0 0", "0 0 zero 1 0 0");
        let e = parse(&bad).unwrap_err();
        assert!(e.contains("line 5") && e.contains("zero"), "{e}");
    }
}
