//! SRDF reading, writing and checking with inline SRDF text.

mod common;

use kin_urdf::srdf::{Chain, DisabledCollision, Group, GroupState, Srdf};
use kin_urdf::{Error, Reason};

const ARM: &str = r#"<?xml version="1.0"?>
<!-- a comment -->
<robot name="wiper_arm6">
  <group name="arm">
    <chain base_link="base_link" tip_link="wiper_pad"/>
  </group>
  <group name="wrist">
    <joint name="j5"/>
    <joint name="j6"/>
    <link name="link6"/>
  </group>
  <group name="all"><group name="arm"/><group name="wrist"/></group>
  <group_state name="home" group="arm">
    <joint name="j1" value="0"/>
    <joint name="j2" value="-0.5"/>
    <joint name="j3" value="1.25e-1"/>
  </group_state>
  <end_effector name="pad" parent_link="link6" group="wrist" parent_group="arm"/>
  <virtual_joint name="world_joint" type="fixed" parent_frame="world" child_link="base_link"/>
  <passive_joint name="j6"/>
  <disable_collisions link1="base_link" link2="link1" reason="Adjacent"/>
  <disable_collisions link1="link1" link2="link2" reason="Never"/>
  <disable_collisions link1="link5" link2="wiper_pad" reason="User"/>
  <disable_collisions link1="link4" link2="link6"/>
</robot>
"#;

#[test]
fn inline_srdf_is_read_completely() {
    let s: Srdf = ARM.parse().expect("reads");
    assert_eq!(s.robot_name, "wiper_arm6");
    assert_eq!(
        s.groups[0],
        Group {
            name: "arm".into(),
            chains: vec![Chain {
                base_link: "base_link".into(),
                tip_link: "wiper_pad".into()
            }],
            ..Default::default()
        }
    );
    assert_eq!(s.group("wrist").expect("wrist").links, ["link6"]);
    assert_eq!(s.group("all").expect("all").subgroups, ["arm", "wrist"]);
    assert_eq!(
        s.group_states[0],
        GroupState {
            name: "home".into(),
            group: "arm".into(),
            joints: vec![
                ("j1".into(), vec![0.0]),
                ("j2".into(), vec![-0.5]),
                ("j3".into(), vec![0.125]),
            ],
        }
    );
    assert_eq!(s.end_effectors[0].parent_group.as_deref(), Some("arm"));
    assert_eq!(s.virtual_joints[0].child_link, "base_link");
    assert_eq!(s.passive_joints, ["j6"]);
    assert_eq!(s.disabled_collisions.len(), 4);
    assert_eq!(
        s.disabled_collisions[3],
        DisabledCollision {
            link1: "link4".into(),
            link2: "link6".into(),
            reason: None
        }
    );
    let acm = s.allowed_collisions();
    assert_eq!(acm.len(), 4);
    assert!(acm.is_allowed("link1", "base_link"));
    assert!(!acm.is_allowed("link1", "link3"));
    let kinds: Vec<_> = s
        .disabled_collisions
        .iter()
        .map(|d| d.reason_kind())
        .collect();
    assert_eq!(
        kinds,
        [Some(Reason::Adjacent), Some(Reason::Never), None, None]
    );
    assert!(s.unsupported.is_empty());
}

#[test]
fn written_srdf_reads_back_equal() {
    let s: Srdf = ARM.parse().expect("reads");
    let text = s.to_xml();
    let again: Srdf = text.parse().expect("reads back");
    assert_eq!(again, s);
    // Through a file, with a name that needs escaping and awkward numbers.
    let mut s2 = s.clone();
    s2.robot_name = "a<b>&\"c\"".into();
    s2.group_states[0]
        .joints
        .push(("j4".into(), vec![0.1 + 0.2, -1e-300, 3.0]));
    let path = std::env::temp_dir().join(format!("kin-urdf-srdf-{}.srdf", std::process::id()));
    s2.write_file(&path).expect("write");
    assert_eq!(Srdf::from_file(&path).expect("read"), s2);
    // Sidecar pairs in and out.
    let pairs = s.allowed_pairs();
    assert_eq!(
        pairs[2].reason,
        Reason::Never,
        "unknown reasons become Never"
    );
    let from_pairs = Srdf::from_allowed_pairs("wiper_arm6", &pairs);
    assert_eq!(from_pairs.allowed_collisions(), s.allowed_collisions());
    assert_eq!(
        from_pairs.disabled_collisions[0].reason.as_deref(),
        Some("Adjacent")
    );
}

#[test]
fn unknown_names_against_a_model_are_reported() {
    let model = common::wiper_arm();
    let s: Srdf = ARM.parse().expect("reads");
    let check = s.check(&model);
    assert!(check.is_ok(), "{check}");
    let bad = ARM
        .replace("tip_link=\"wiper_pad\"", "tip_link=\"wiper_pda\"")
        .replace("<joint name=\"j5\"/>", "<joint name=\"j55\"/>")
        .replace("<group name=\"wrist\"/>", "<group name=\"wirst\"/>")
        .replace("robot name=\"wiper_arm6\"", "robot name=\"other\"");
    let s: Srdf = bad.parse().expect("reads");
    let check = s.check(&model);
    assert!(!check.is_ok());
    assert_eq!(check.unknown_links.len(), 1);
    assert_eq!(check.unknown_links[0].name, "wiper_pda");
    assert_eq!(check.unknown_links[0].context, "group `arm` chain tip");
    assert_eq!(check.unknown_joints[0].name, "j55");
    assert_eq!(check.unknown_groups[0].name, "wirst");
    assert_eq!(
        check.robot_name,
        Some(("other".into(), "wiper_arm6".into()))
    );
    let text = check.to_string();
    assert!(
        text.contains("unknown link `wiper_pda` in group `arm` chain tip"),
        "{text}"
    );
}

fn srdf_err(text: &str) -> (u32, String) {
    match text.parse::<Srdf>() {
        Err(Error::Srdf { line, message, .. }) => (line, message),
        other => panic!("expected an SRDF error, got {other:?}"),
    }
}

#[test]
fn malformed_srdf_errors_name_line_and_element() {
    // Not XML: the parser's position.
    let (line, msg) = srdf_err("<robot name=\"r\">\n  <group name=\"a\">\n</robot>");
    assert_eq!(line, 3, "{msg}");
    assert!(msg.contains("malformed XML"), "{msg}");
    // A missing attribute: the element and its line.
    let (line, msg) = srdf_err("<robot name=\"r\">\n  <disable_collisions link1=\"a\"/>\n</robot>");
    assert_eq!(line, 2);
    assert!(
        msg.contains("<disable_collisions>") && msg.contains("link2"),
        "{msg}"
    );
    // A value that is not a number.
    let (line, msg) = srdf_err(
        "<robot name=\"r\">\n<group_state name=\"s\" group=\"g\">\n\n<joint name=\"j\" value=\"abc\"/></group_state></robot>",
    );
    assert_eq!(line, 4);
    assert!(
        msg.contains("abc") && msg.contains("<group_state name=\"s\">"),
        "{msg}"
    );
    // Wrong root; an incomplete group member.
    let (_, msg) = srdf_err("<package/>");
    assert!(msg.contains("<package>"), "{msg}");
    let (line, msg) =
        srdf_err("<robot name=\"r\"><group name=\"g\">\n<chain base_link=\"x\"/></group></robot>");
    assert_eq!(line, 2);
    assert!(msg.contains("<chain>") && msg.contains("tip_link"), "{msg}");
    // The file name is in a file's errors.
    let path = std::env::temp_dir().join(format!("kin-urdf-bad-{}.srdf", std::process::id()));
    std::fs::write(&path, "<robot>").expect("write");
    let e = Srdf::from_file(&path).unwrap_err();
    assert!(e.to_string().contains(&*path.to_string_lossy()), "{e}");
}

#[test]
fn unsupported_elements_are_listed() {
    let s: Srdf = r#"<robot name="r">
  <link_sphere_approximation link="a"><sphere center="0 0 0" radius="0.1"/></link_sphere_approximation>
  <group name="hand"><joint name="f1"/>
    <passive_joint name="f2"/></group>
  <disable_collisions link1="a" link2="b" reason="Never"/>
</robot>"#
        .parse()
        .expect("reads");
    assert_eq!(
        s.unsupported,
        [
            "<link_sphere_approximation> (line 2)",
            "<passive_joint> in <group name=\"hand\"> (line 4)"
        ]
    );
    assert_eq!(s.disabled_collisions.len(), 1);
    assert_eq!(s.groups[0].joints, ["f1"]);
    // They are not written back.
    let again: Srdf = s.to_xml().parse().expect("reads back");
    assert!(again.unsupported.is_empty());
    assert_eq!(again.groups, s.groups);
}
