//! Mesh collision geometry with small meshes written by the tests themselves: STL
//! (binary and ASCII), OBJ and DAE cubes, `package://` resolution through the options
//! and through `ROS_PACKAGE_PATH`, hulls, decompositions, the load report, bad files.

mod common;

use common::mesh::{
    assert_hull_contains, cube, write_ascii_stl, write_binary_stl, write_dae, write_obj,
};
use kin_urdf::{Error, LoadOptions, MeshMode, PackagePath, Resolved, RobotModel, WarningKind};
use nalgebra::Point3;
use std::path::{Path, PathBuf};
use tamp_core::Shape;

/// A fresh, empty directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kin-urdf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// A one-link URDF with one `<mesh>` collision per filename (scale optional).
fn urdf(meshes: &[(&str, Option<&str>)]) -> String {
    let mut c = String::new();
    for (f, s) in meshes {
        let scale = s.map(|s| format!(" scale=\"{s}\"")).unwrap_or_default();
        c.push_str(&format!(
            "<collision><origin xyz=\"0 0 0.5\"/><geometry><mesh filename=\"{f}\"{scale}/></geometry></collision>"
        ));
    }
    format!(r#"<robot name="m"><link name="base">{c}</link></robot>"#)
}

fn no_env() -> LoadOptions {
    LoadOptions::new().without_ros_package_path()
}

fn convex(s: &Shape) -> &[Point3<f64>] {
    match s {
        Shape::Convex { points } => points,
        other => panic!("expected a hull, got {other:?}"),
    }
}

#[test]
fn cube_in_every_format_becomes_its_eight_corners() {
    let dir = scratch("formats");
    let (v, t) = cube(0.1);
    write_binary_stl(&dir.join("cube_bin.stl"), &v, &t);
    write_ascii_stl(&dir.join("cube_ascii.STL"), &v, &t);
    write_obj(&dir.join("cube.obj"), &v, &t);
    write_dae(&dir.join("cube.dae"), &v, &t);
    let xml = urdf(&[
        ("cube_bin.stl", None),
        ("cube_ascii.STL", Some("2 2 2")),
        ("cube.obj", None),
        ("cube.dae", Some("1 1 0.5")),
    ]);
    let (m, report) = RobotModel::from_urdf_str_with(&xml, Some(&dir), &no_env()).expect("loads");
    let g = m.geometry();
    assert_eq!(g.shapes.len(), 4, "{report}");
    let scales = [1.0, 2.0, 1.0, 1.0];
    for (i, s) in g.shapes.iter().enumerate() {
        let pts = convex(&s.shape);
        assert_eq!(pts.len(), 8, "shape {i}: {pts:?}");
        assert!(s.shape.is_valid());
        assert!((s.origin.translation.z - 0.5).abs() < 1e-15);
        let k = scales[i] * 0.1;
        let zk = if i == 3 { 0.05 } else { k };
        for p in pts {
            assert!(
                (p.x.abs() - k).abs() < 1e-6 && (p.z.abs() - zk).abs() < 1e-6,
                "{p}"
            );
        }
    }
    assert_eq!(report.warnings.len(), 4);
    assert_eq!(report.meshes_converted(), 4);
    assert_eq!(report.skipped().count(), 0);
    for (i, w) in report.warnings.iter().enumerate() {
        assert_eq!((w.link.as_str(), w.collision), ("base", i));
        let WarningKind::MeshHull {
            hull_points,
            mesh_vertices,
            triangles,
            ..
        } = &w.kind
        else {
            panic!("{w}");
        };
        assert_eq!(
            (*hull_points, *mesh_vertices, *triangles),
            (8, 8, 12),
            "{w}"
        );
        assert!(
            w.to_string()
                .contains("-> hull of 8 points from 8 vertices"),
            "{w}"
        );
    }
    // The old API gives the same shapes and keeps the report on the model.
    let base = dir.join("m.urdf");
    std::fs::write(&base, &xml).expect("write urdf");
    let old = RobotModel::from_urdf_file(&base).expect("loads");
    assert_eq!(old.geometry(), g);
    assert_eq!(old.load_report(), &report);
}

#[test]
fn hull_keeps_only_hull_vertices_and_contains_the_mesh() {
    let dir = scratch("sphere");
    let (v, t) = common::mesh::uv_sphere(0.2, 40, 60);
    // What the STL stores.
    let v: Vec<Point3<f64>> = v.iter().map(|p| p.map(|x| f64::from(x as f32))).collect();
    assert!(t.len() > 4000);
    write_binary_stl(&dir.join("ball.stl"), &v, &t);
    let (m, report) = RobotModel::from_urdf_str_with(
        &urdf(&[("ball.stl", Some("1 2 3"))]),
        Some(&dir),
        &no_env(),
    )
    .expect("loads");
    let g = m.geometry();
    let pts = convex(&g.shapes[0].shape);
    let scaled: Vec<Point3<f64>> = v
        .iter()
        .map(|p| Point3::new(p.x, 2.0 * p.y, 3.0 * p.z))
        .collect();
    assert_hull_contains(pts, &scaled, 1e-9);
    // Interior points (none here: every sphere vertex is on the hull) and duplicates
    // are dropped; the STL has 3 corners per triangle.
    assert!(pts.len() <= v.len());
    assert!(report.to_string().contains("ball.stl"));
}

#[test]
fn interior_vertices_are_dropped() {
    let dir = scratch("interior");
    let (mut v, mut t) = cube(0.1);
    // A small tetrahedron inside the cube.
    let base = v.len() as u32;
    v.extend([
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.01, 0.0, 0.0),
        Point3::new(0.0, 0.01, 0.0),
        Point3::new(0.0, 0.0, 0.01),
    ]);
    t.extend([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]].map(|f| f.map(|i| base + i)));
    write_obj(&dir.join("c.obj"), &v, &t);
    let (m, report) =
        RobotModel::from_urdf_str_with(&urdf(&[("c.obj", None)]), Some(&dir), &no_env())
            .expect("loads");
    assert_eq!(convex(&m.geometry().shapes[0].shape).len(), 8);
    assert!(
        report.warnings[0]
            .to_string()
            .contains("hull of 8 points from 12 vertices"),
        "{report}"
    );
}

/// A package tree: `root/src/robots/my_description/package.xml` naming
/// `my_description`, its mesh in `meshes/`, and `root/plain_pkg/` without a package.xml.
fn package_tree(root: &Path) {
    let (v, t) = cube(0.05);
    let pkg = root.join("src/robots/my_description");
    std::fs::create_dir_all(pkg.join("meshes")).expect("dirs");
    std::fs::write(
        pkg.join("package.xml"),
        "<?xml version=\"1.0\"?>\n<package format=\"3\"><name> my_description </name><version>1.0.0</version></package>",
    )
    .expect("package.xml");
    write_binary_stl(&pkg.join("meshes/box.stl"), &v, &t);
    std::fs::create_dir_all(root.join("plain_pkg/m")).expect("dirs");
    write_binary_stl(&root.join("plain_pkg/m/box.stl"), &v, &t);
}

const PKG_URDF: &[(&str, Option<&str>)] = &[
    ("package://my_description/meshes/box.stl", None),
    ("package://plain_pkg/m/box.stl", None),
];

#[test]
fn package_urls_resolve_through_options() {
    let root = scratch("pkg-opts");
    package_tree(&root);
    // Through a search root: crawled package.xml, and a directory named like the package.
    let opts = no_env().with_package_root(&root);
    let (m, report) = RobotModel::from_urdf_str_with(&urdf(PKG_URDF), None, &opts).expect("loads");
    assert_eq!(m.geometry().shapes.len(), 2, "{report}");
    assert_eq!(report.skipped().count(), 0, "{report}");
    // Through an explicit mapping (checked before roots).
    let other = scratch("pkg-map");
    package_tree(&other);
    let opts = no_env()
        .with_package("my_description", other.join("src/robots/my_description"))
        .with_package_root(&root);
    let pp = opts.effective_package_path();
    assert_eq!(
        pp.resolve(PKG_URDF[0].0, None),
        Resolved::Found(other.join("src/robots/my_description/meshes/box.stl"))
    );
    // Without any path: reported, with what was searched.
    let (m, report) =
        RobotModel::from_urdf_str_with(&urdf(PKG_URDF), None, &no_env()).expect("loads");
    assert!(m.geometry().shapes.is_empty());
    assert_eq!(report.skipped().count(), 2);
    assert!(matches!(
        &report.warnings[0].kind,
        WarningKind::MeshNotFound { note: Some(n), .. } if n.contains("no package `my_description`")
    ));
    // A package that exists, a file that does not: the tried path is listed.
    let (_, report) = RobotModel::from_urdf_str_with(
        &urdf(&[("package://plain_pkg/m/missing.stl", None)]),
        None,
        &no_env().with_package_root(&root),
    )
    .expect("loads");
    let text = report.to_string();
    assert!(
        text.contains("mesh not found") && text.contains("plain_pkg/m/missing.stl"),
        "{text}"
    );
    // Strict: the same is an error.
    let e = RobotModel::from_urdf_str_with(&urdf(PKG_URDF), None, &no_env().strict()).unwrap_err();
    assert!(matches!(e, Error::MeshUnusable(_)), "{e}");
    assert!(e.to_string().contains("my_description"), "{e}");
}

#[test]
fn ros_package_path_value_is_split_into_roots() {
    let root = scratch("pkg-value");
    package_tree(&root);
    let value = format!("/does/not/exist::{}", root.display());
    let pp = PackagePath::from_ros_package_path(&value);
    assert_eq!(pp.roots().len(), 2);
    let opts = no_env().with_package_path(pp);
    let (m, report) = RobotModel::from_urdf_str_with(&urdf(PKG_URDF), None, &opts).expect("loads");
    assert_eq!(m.geometry().shapes.len(), 2, "{report}");
}

/// Runs in a child process (re-running this test binary) so that the environment
/// variable is set for that process only; the parent checks the child's outcome.
#[test]
fn ros_package_path_environment_variable_is_read() {
    if std::env::var_os("KIN_URDF_ENV_CHILD").is_some() {
        let (m, report) =
            RobotModel::from_urdf_str_with(&urdf(PKG_URDF), None, &LoadOptions::new())
                .expect("loads");
        assert_eq!(m.geometry().shapes.len(), 2, "{report}");
        // The plain constructor reads it too.
        assert_eq!(
            RobotModel::from_urdf_str(&urdf(PKG_URDF))
                .expect("loads")
                .geometry()
                .shapes
                .len(),
            2
        );
        // And it can be switched off.
        let (m, _) =
            RobotModel::from_urdf_str_with(&urdf(PKG_URDF), None, &no_env()).expect("loads");
        assert!(m.geometry().shapes.is_empty());
        return;
    }
    let root = scratch("pkg-env");
    package_tree(&root);
    let out = std::process::Command::new(std::env::current_exe().expect("test binary"))
        .args([
            "--exact",
            "ros_package_path_environment_variable_is_read",
            "--test-threads=1",
        ])
        .env("KIN_URDF_ENV_CHILD", "1")
        .env("ROS_PACKAGE_PATH", format!("/nowhere:{}", root.display()))
        .output()
        .expect("run the child");
    let log = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "child failed:\n{log}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(log.contains("1 passed"), "{log}");
}

#[test]
fn file_urls_and_absolute_paths() {
    let dir = scratch("fileurl");
    let (v, t) = cube(0.1);
    write_ascii_stl(&dir.join("c.stl"), &v, &t);
    let abs = dir.join("c.stl").display().to_string();
    let url = format!("file://{abs}");
    let (m, report) = RobotModel::from_urdf_str_with(
        &urdf(&[(url.as_str(), None), (abs.as_str(), None)]),
        None,
        &no_env(),
    )
    .expect("loads");
    assert_eq!(m.geometry().shapes.len(), 2, "{report}");
    // A relative path without a directory is reported as such.
    let (_, report) =
        RobotModel::from_urdf_str_with(&urdf(&[("c.stl", None)]), None, &no_env()).expect("loads");
    assert!(report.to_string().contains("relative path"), "{report}");
}

#[test]
fn unsupported_and_degenerate_meshes_are_reported() {
    let dir = scratch("unsupported");
    std::fs::write(dir.join("thing.ply"), "ply\n").expect("write");
    let flat = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(1.0, 1.0, 0.0),
    ];
    write_binary_stl(&dir.join("flat.stl"), &flat, &[[0, 1, 2], [1, 3, 2]]);
    let xml = urdf(&[
        ("thing.ply", None),
        ("flat.stl", None),
        ("model://gazebo/thing.stl", None),
    ]);
    let (m, report) = RobotModel::from_urdf_str_with(&xml, Some(&dir), &no_env()).expect("loads");
    assert!(m.geometry().shapes.is_empty());
    let kinds: Vec<&WarningKind> = report.warnings.iter().map(|w| &w.kind).collect();
    assert!(
        matches!(kinds[0], WarningKind::UnsupportedFormat { .. }),
        "{report}"
    );
    assert!(
        matches!(kinds[1], WarningKind::DegenerateMesh { .. }),
        "{report}"
    );
    assert!(
        matches!(kinds[2], WarningKind::UnsupportedScheme { .. }),
        "{report}"
    );
    assert_eq!(report.skipped().count(), 3);
    // Skip mode skips and says so.
    let (v, t) = cube(0.1);
    write_obj(&dir.join("c.obj"), &v, &t);
    let (m, report) = RobotModel::from_urdf_str_with(
        &urdf(&[("c.obj", None)]),
        Some(&dir),
        &no_env().with_mesh_mode(MeshMode::Skip),
    )
    .expect("loads");
    assert!(m.geometry().shapes.is_empty());
    assert!(matches!(
        report.warnings[0].kind,
        WarningKind::MeshSkipped { .. }
    ));
}

#[test]
fn bad_mesh_files_are_errors_naming_the_file() {
    let dir = scratch("bad");
    std::fs::write(dir.join("junk.stl"), b"\x00\x01 definitely not an stl").expect("write");
    std::fs::write(dir.join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 7\n").expect("write");
    std::fs::write(dir.join("bad.dae"), "<COLLADA><library_geometries>").expect("write");
    std::fs::write(
        dir.join("trunc.stl"),
        b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n",
    )
    .expect("write");
    for f in ["junk.stl", "bad.obj", "bad.dae", "trunc.stl"] {
        let e = RobotModel::from_urdf_str_with(&urdf(&[(f, None)]), Some(&dir), &no_env())
            .expect_err(f);
        let msg = e.to_string();
        assert!(matches!(e, Error::Mesh { .. }), "{f}: {msg}");
        assert!(msg.contains(f), "{f}: {msg}");
    }
    // A non-finite scale is a URDF error.
    let e = RobotModel::from_urdf_str_with(
        &urdf(&[("junk.stl", Some("1 NaN 1"))]),
        Some(&dir),
        &no_env(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::NonFinite { .. }), "{e}");
}

#[test]
fn decomposition_splits_a_concave_mesh() {
    let dir = scratch("vhacd");
    let (v, t) = common::mesh::l_shape();
    write_binary_stl(&dir.join("l.stl"), &v, &t);
    let opts = no_env().with_mesh_mode(MeshMode::Decompose(Default::default()));
    let (m, report) = RobotModel::from_urdf_str_with(&urdf(&[("l.stl", None)]), Some(&dir), &opts)
        .expect("loads");
    let g = m.geometry();
    assert!(g.shapes.len() >= 2, "{} parts: {report}", g.shapes.len());
    assert!(g.shapes.iter().all(|s| s.shape.is_valid()));
    assert!(
        matches!(report.warnings[0].kind, WarningKind::MeshDecomposed { .. }),
        "{report}"
    );
    // Every vertex of the mesh is in (or on) some part.
    let parts: Vec<&[Point3<f64>]> = g.shapes.iter().map(|s| convex(&s.shape)).collect();
    for p in &v {
        assert!(
            parts
                .iter()
                .any(|h| common::mesh::hull_distance(h, p) < 1e-6),
            "vertex {p} outside every part"
        );
    }
    // The hull of the same mesh is one shape.
    let (m, _) = RobotModel::from_urdf_str_with(&urdf(&[("l.stl", None)]), Some(&dir), &no_env())
        .expect("loads");
    assert_eq!(m.geometry().shapes.len(), 1);
}
