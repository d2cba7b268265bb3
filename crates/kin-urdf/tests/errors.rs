//! Bad URDF input: each case is a typed error, never a panic.

use kin_urdf::{Error, RobotModel, WarningKind};

const INERTIA: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

/// A three-link chain `a -j1-> b -j2-> c` with `j1` and `j2` given as XML.
fn chain(j1: &str, j2: &str) -> String {
    format!(
        r#"<robot name="t"><link name="a"/><link name="b">{INERTIA}</link><link name="c">{INERTIA}</link>{j1}{j2}</robot>"#
    )
}

fn joint(name: &str, ty: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{ty}"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{extra}</joint>"#
    )
}

fn load(xml: &str) -> Result<RobotModel, Error> {
    RobotModel::from_urdf_str(xml)
}

#[test]
fn a_valid_chain_loads() {
    let m = load(&chain(
        &joint("j1", "revolute", "a", "b", ""),
        &joint("j2", "prismatic", "b", "c", ""),
    ))
    .expect("valid");
    assert_eq!(m.dof(), 2);
}

#[test]
fn malformed_xml() {
    for xml in [
        "",
        "<robot",
        "<robot name='x'><link name='a'></robot>",
        "not xml at all",
        "<robot name='x'><link/></robot>",
    ] {
        let e = load(xml).expect_err(xml);
        assert!(
            matches!(e, Error::MalformedXml { .. } | Error::NoLinks),
            "{xml}: {e:?}"
        );
    }
}

#[test]
fn unknown_joint_type() {
    let e = load(&chain(
        &joint("j1", "hinge", "a", "b", ""),
        &joint("j2", "fixed", "b", "c", ""),
    ))
    .expect_err("hinge");
    assert!(
        matches!(&e, Error::UnknownJointType { joint, joint_type } if joint == "j1" && joint_type == "hinge"),
        "{e:?}"
    );
    let e = load(&chain(
        &joint("j1", "floating", "a", "b", ""),
        &joint("j2", "fixed", "b", "c", ""),
    ))
    .expect_err("floating");
    assert!(matches!(e, Error::UnsupportedJointType { .. }), "{e:?}");
}

#[test]
fn missing_parent_or_child_link() {
    let e = load(&chain(
        &joint("j1", "revolute", "nope", "b", ""),
        &joint("j2", "fixed", "b", "c", ""),
    ))
    .expect_err("parent");
    assert!(
        matches!(&e, Error::MissingLink { role: "parent", link, .. } if link == "nope"),
        "{e:?}"
    );
    let e = load(&chain(
        &joint("j1", "revolute", "a", "b", ""),
        &joint("j2", "fixed", "b", "ghost", ""),
    ))
    .expect_err("child");
    assert!(
        matches!(&e, Error::MissingLink { role: "child", .. }),
        "{e:?}"
    );
}

#[test]
fn cycle() {
    // a -> b -> c -> b: b has two parents.
    let xml = chain(
        &joint("j1", "revolute", "a", "b", ""),
        &format!(
            "{}{}",
            joint("j2", "revolute", "b", "c", ""),
            joint("j3", "revolute", "c", "b", "")
        ),
    );
    let e = load(&xml).expect_err("two parents");
    assert!(matches!(e, Error::MultipleParents { .. }), "{e:?}");
    // a -> b, b -> c, c -> a: no root at all.
    let xml = chain(
        &format!(
            "{}{}",
            joint("j1", "revolute", "a", "b", ""),
            joint("j3", "revolute", "c", "a", "")
        ),
        &joint("j2", "revolute", "b", "c", ""),
    );
    let e = load(&xml).expect_err("cycle");
    assert!(matches!(e, Error::Cycle { .. }), "{e:?}");
    // A root plus a detached loop b <-> c.
    let xml = format!(
        r#"<robot name="t"><link name="a"/><link name="b"/><link name="c"/>{}{}</robot>"#,
        joint("j1", "revolute", "b", "c", ""),
        joint("j2", "revolute", "c", "b", "")
    );
    let e = load(&xml).expect_err("detached loop");
    assert!(
        matches!(e, Error::Cycle { .. } | Error::MultipleParents { .. }),
        "{e:?}"
    );
}

#[test]
fn two_roots() {
    let xml = chain(&joint("j1", "revolute", "a", "b", ""), "");
    let e = load(&xml).expect_err("c is a second root");
    assert!(
        matches!(&e, Error::MultipleRoots { roots } if roots.len() == 2),
        "{e:?}"
    );
}

#[test]
fn non_finite_numbers() {
    for bad in ["nan", "inf", "-inf", "NaN"] {
        let j1 = format!(
            r#"<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 {bad} 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
        );
        let e = load(&chain(&j1, &joint("j2", "fixed", "b", "c", ""))).expect_err(bad);
        assert!(
            matches!(&e, Error::NonFinite { location } if location.contains("j1")),
            "{bad}: {e:?}"
        );
    }
    let xml = r#"<robot name="t"><link name="a"><inertial><mass value="nan"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link></robot>"#;
    assert!(matches!(load(xml), Err(Error::NonFinite { .. })));
    let j1 = r#"<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="nan" upper="1" effort="1" velocity="1"/></joint>"#;
    let e = load(&chain(j1, &joint("j2", "fixed", "b", "c", ""))).expect_err("nan limit");
    assert!(
        matches!(e, Error::NonFinite { .. } | Error::MalformedXml { .. }),
        "{e:?}"
    );
}

#[test]
fn non_physical_inertia() {
    let link = |ixx: f64, izz: f64, mass: f64| {
        format!(
            r#"<robot name="t"><link name="a"><inertial><mass value="{mass}"/><inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{ixx}" iyz="0" izz="{izz}"/></inertial></link></robot>"#
        )
    };
    assert!(load(&link(0.1, 0.15, 1.0)).is_ok());
    // Triangle inequality: izz > ixx + iyy.
    let e = load(&link(0.1, 0.3, 1.0)).expect_err("triangle");
    assert!(
        matches!(&e, Error::NonPhysicalInertia { reason, .. } if reason.contains("triangle")),
        "{e:?}"
    );
    // Not positive definite.
    let e = load(&link(-0.1, 0.1, 1.0)).expect_err("indefinite");
    assert!(
        matches!(&e, Error::NonPhysicalInertia { reason, .. } if reason.contains("definite")),
        "{e:?}"
    );
    // Negative mass.
    let e = load(&link(0.1, 0.1, -2.0)).expect_err("mass");
    assert!(
        matches!(&e, Error::NonPhysicalInertia { reason, .. } if reason.contains("mass")),
        "{e:?}"
    );
    // Off-diagonal terms making it indefinite.
    let xml = r#"<robot name="t"><link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0.2" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link></robot>"#;
    assert!(matches!(load(xml), Err(Error::NonPhysicalInertia { .. })));
}

#[test]
fn out_of_range_values() {
    let j1 = r#"<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#;
    let e = load(&chain(j1, &joint("j2", "fixed", "b", "c", ""))).expect_err("lower > upper");
    assert!(matches!(e, Error::InvalidLimits { .. }), "{e:?}");
    let j1 = r#"<joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;
    let e = load(&chain(j1, &joint("j2", "fixed", "b", "c", ""))).expect_err("zero axis");
    assert!(matches!(e, Error::ZeroAxis { .. }), "{e:?}");
    let geom = r#"<robot name="t"><link name="a"><collision><geometry><sphere radius="-0.1"/></geometry></collision></link></robot>"#;
    let e = load(geom).expect_err("negative radius");
    assert!(
        matches!(
            e,
            Error::InvalidGeometry { .. } | Error::MalformedXml { .. }
        ),
        "{e:?}"
    );
    let geom = r#"<robot name="t"><link name="a"><collision><geometry><box size="0.1 0 0.1"/></geometry></collision></link></robot>"#;
    let e = load(geom).expect_err("flat box");
    assert!(
        matches!(
            e,
            Error::InvalidGeometry { .. } | Error::MalformedXml { .. }
        ),
        "{e:?}"
    );
}

#[test]
fn duplicate_names() {
    let xml = r#"<robot name="t"><link name="a"/><link name="a"/></robot>"#;
    assert!(matches!(
        load(xml),
        Err(Error::DuplicateName { kind: "link", .. })
    ));
    let xml = chain(
        &joint("j", "revolute", "a", "b", ""),
        &joint("j", "revolute", "b", "c", ""),
    );
    assert!(matches!(
        load(&xml),
        Err(Error::DuplicateName { kind: "joint", .. })
    ));
}

#[test]
fn meshes_are_reported_not_fatal() {
    let xml = r#"<robot name="t"><link name="a"><collision><geometry><mesh filename="package://nowhere/x.stl"/></geometry></collision>
        <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision></link></robot>"#;
    let m = load(xml).expect("mesh is not fatal");
    assert_eq!(m.warnings().len(), 1);
    let w = &m.warnings()[0];
    assert_eq!((w.link.as_str(), w.collision), ("a", 0));
    assert!(w.is_skip());
    assert!(
        matches!(&w.kind, WarningKind::MeshNotFound { filename, .. } if filename == "package://nowhere/x.stl"),
        "{w}"
    );
    let g = m.geometry();
    assert_eq!(g.shapes.len(), 1);
    assert!((g.shapes[0].origin.translation.z - 0.1).abs() < 1e-15);
}

#[test]
fn missing_file_is_an_io_error() {
    assert!(matches!(
        RobotModel::from_urdf_file("/definitely/not/here.urdf"),
        Err(Error::Io { .. })
    ));
}

#[test]
fn arbitrary_bytes_never_panic() {
    // A cheap, deterministic stand-in for the fuzz target: mutations of a valid file.
    let base = chain(
        &joint(
            "j1",
            "revolute",
            "a",
            "b",
            "<mimic joint=\"j2\" multiplier=\"2\"/>",
        ),
        &joint("j2", "continuous", "b", "c", ""),
    );
    let bytes = base.as_bytes();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..3000 {
        let mut b = bytes.to_vec();
        for _ in 0..1 + next() % 4 {
            let i = (next() as usize) % b.len();
            match next() % 3 {
                0 => b[i] = (next() % 128) as u8,
                1 => {
                    b.remove(i);
                }
                _ => b.insert(i, b"<>\"= /09.-e"[(next() % 11) as usize]),
            }
        }
        let _ = RobotModel::from_urdf_str(&String::from_utf8_lossy(&b));
    }
}
