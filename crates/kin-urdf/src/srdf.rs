//! MoveIt SRDF files: disabled collision pairs (with their reasons), planning groups,
//! named group states, end effectors, virtual and passive joints. Read, written, and
//! checked against a loaded [`RobotModel`].
//!
//! ```
//! use kin_urdf::Srdf;
//! let srdf: Srdf = r#"<robot name="arm">
//!   <group name="arm"><chain base_link="base" tip_link="tool"/></group>
//!   <group_state name="home" group="arm"><joint name="j1" value="0.5"/></group_state>
//!   <disable_collisions link1="base" link2="upper" reason="Adjacent"/>
//! </robot>"#.parse()?;
//! let acm = srdf.allowed_collisions();
//! assert!(acm.is_allowed("upper", "base"));
//! assert_eq!(srdf.disabled_collisions[0].reason.as_deref(), Some("Adjacent"));
//! assert_eq!(srdf.group_state("arm", "home").unwrap().value("j1"), Some(0.5));
//! let again: Srdf = srdf.to_xml().parse()?;
//! assert_eq!(again, srdf);
//! # Ok::<(), kin_urdf::Error>(())
//! ```

use crate::sidecar::{AllowedPair, Reason};
use crate::{Error, Result, RobotModel};
use roxmltree::{Document, Node};
use std::fmt::Write as _;
use std::path::Path;
use tamp_core::{AllowedCollisions, Kinematics};

/// A kinematic chain of a group, from `base_link` to `tip_link`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Chain {
    /// The first link.
    pub base_link: String,
    /// The last link.
    pub tip_link: String,
}

/// A planning group.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Group {
    /// Its name.
    pub name: String,
    /// `<link name>` members.
    pub links: Vec<String>,
    /// `<joint name>` members.
    pub joints: Vec<String>,
    /// `<chain>` members.
    pub chains: Vec<Chain>,
    /// `<group name>` members (other groups).
    pub subgroups: Vec<String>,
}

/// A named configuration of a group.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GroupState {
    /// Its name.
    pub name: String,
    /// The group.
    pub group: String,
    /// Joint name and value(s) (one value for a 1-dof joint, several for multi-dof
    /// virtual joints), in file order.
    pub joints: Vec<(String, Vec<f64>)>,
}

impl GroupState {
    /// The (first) value of `joint`, if the state lists it.
    pub fn value(&self, joint: &str) -> Option<f64> {
        self.joints
            .iter()
            .find(|(n, _)| n == joint)
            .and_then(|(_, v)| v.first().copied())
    }
}

/// An end effector.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EndEffector {
    /// Its name.
    pub name: String,
    /// The group of the end effector's links.
    pub group: String,
    /// The link it is attached to.
    pub parent_link: String,
    /// The group the parent link belongs to, if given.
    pub parent_group: Option<String>,
}

/// A joint between the robot's root and a fixed outside frame.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct VirtualJoint {
    /// Its name.
    pub name: String,
    /// `fixed`, `floating` or `planar`.
    pub joint_type: String,
    /// The outside frame.
    pub parent_frame: String,
    /// The robot link.
    pub child_link: String,
}

/// A link pair never checked for collision.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DisabledCollision {
    /// One link.
    pub link1: String,
    /// The other link.
    pub link2: String,
    /// The reason as written (MoveIt: `Adjacent`, `Never`, `Default`, `Always`, `User`).
    pub reason: Option<String>,
}

impl DisabledCollision {
    /// The reason as a sidecar [`Reason`], when it is one of the four it knows
    /// (case-insensitive).
    pub fn reason_kind(&self) -> Option<Reason> {
        match self.reason.as_deref()?.to_ascii_lowercase().as_str() {
            "adjacent" => Some(Reason::Adjacent),
            "always" => Some(Reason::Always),
            "never" => Some(Reason::Never),
            "default" => Some(Reason::Default),
            _ => None,
        }
    }
}

/// The contents of an SRDF. Elements this type does not hold (e.g.
/// `<link_sphere_approximation>`, or a `<passive_joint>` inside a `<group>`) are
/// listed in `unsupported` and not written back.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Srdf {
    /// The `<robot name>`.
    pub robot_name: String,
    /// Planning groups, in file order.
    pub groups: Vec<Group>,
    /// Named states, in file order.
    pub group_states: Vec<GroupState>,
    /// End effectors.
    pub end_effectors: Vec<EndEffector>,
    /// Virtual joints.
    pub virtual_joints: Vec<VirtualJoint>,
    /// Passive joints (by name).
    pub passive_joints: Vec<String>,
    /// Disabled collision pairs, in file order.
    pub disabled_collisions: Vec<DisabledCollision>,
    /// Elements that were skipped, as `"<name> (line N)"` (with the group or state
    /// they were in, if any).
    pub unsupported: Vec<String>,
}

struct Ctx<'a, 'i> {
    doc: &'a Document<'i>,
    path: Option<&'a Path>,
}

impl Ctx<'_, '_> {
    fn err(&self, n: &Node, message: String) -> Error {
        let pos = self.doc.text_pos_at(n.range().start);
        Error::Srdf {
            path: self.path.map(Path::to_owned),
            line: pos.row,
            column: pos.col,
            message,
        }
    }

    fn attr(&self, n: &Node, name: &str) -> Result<String> {
        match n.attribute(name) {
            Some(v) if !v.trim().is_empty() => Ok(v.trim().to_owned()),
            _ => Err(self.err(
                n,
                format!(
                    "<{}> needs a non-empty `{name}` attribute",
                    n.tag_name().name()
                ),
            )),
        }
    }
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

impl Srdf {
    /// Reads an SRDF file. Errors name the file, the line and the element.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::parse_impl(&text, Some(path))
    }

    fn parse_impl(text: &str, path: Option<&Path>) -> Result<Self> {
        let doc = Document::parse(text).map_err(|e| {
            let pos = e.pos();
            Error::Srdf {
                path: path.map(Path::to_owned),
                line: pos.row,
                column: pos.col,
                message: format!("malformed XML: {e}"),
            }
        })?;
        let cx = Ctx { doc: &doc, path };
        let root = doc.root_element();
        if root.tag_name().name() != "robot" {
            return Err(cx.err(
                &root,
                format!(
                    "the root element is <{}>, an SRDF's is <robot>",
                    root.tag_name().name()
                ),
            ));
        }
        let mut s = Srdf {
            robot_name: cx.attr(&root, "name")?,
            ..Default::default()
        };
        for e in elements(root) {
            match e.tag_name().name() {
                "group" => s.groups.push(read_group(&cx, &e, &mut s.unsupported)?),
                "group_state" => {
                    let mut st = GroupState {
                        name: cx.attr(&e, "name")?,
                        group: cx.attr(&e, "group")?,
                        joints: Vec::new(),
                    };
                    for j in elements(e) {
                        if j.tag_name().name() != "joint" {
                            s.unsupported.push(format!(
                                "<{}> in <group_state name=\"{}\"> (line {})",
                                j.tag_name().name(),
                                st.name,
                                doc.text_pos_at(j.range().start).row
                            ));
                            continue;
                        }
                        let name = cx.attr(&j, "name")?;
                        let raw = cx.attr(&j, "value")?;
                        let values = raw
                            .split_ascii_whitespace()
                            .map(|t| t.parse::<f64>().ok().filter(|x| x.is_finite()))
                            .collect::<Option<Vec<f64>>>()
                            .ok_or_else(|| {
                                cx.err(
                                    &j,
                                    format!(
                                        "<joint name=\"{name}\"> in <group_state name=\"{}\">: value `{raw}` is not a list of finite numbers",
                                        st.name
                                    ),
                                )
                            })?;
                        st.joints.push((name, values));
                    }
                    s.group_states.push(st);
                }
                "end_effector" => s.end_effectors.push(EndEffector {
                    name: cx.attr(&e, "name")?,
                    group: cx.attr(&e, "group")?,
                    parent_link: cx.attr(&e, "parent_link")?,
                    parent_group: e.attribute("parent_group").map(str::to_owned),
                }),
                "virtual_joint" => s.virtual_joints.push(VirtualJoint {
                    name: cx.attr(&e, "name")?,
                    joint_type: cx.attr(&e, "type")?,
                    parent_frame: cx.attr(&e, "parent_frame")?,
                    child_link: cx.attr(&e, "child_link")?,
                }),
                "passive_joint" => s.passive_joints.push(cx.attr(&e, "name")?),
                "disable_collisions" => s.disabled_collisions.push(DisabledCollision {
                    link1: cx.attr(&e, "link1")?,
                    link2: cx.attr(&e, "link2")?,
                    reason: e.attribute("reason").map(str::to_owned),
                }),
                other => s.unsupported.push(format!(
                    "<{other}> (line {})",
                    doc.text_pos_at(e.range().start).row
                )),
            }
        }
        Ok(s)
    }

    /// The disabled pairs as a tamp-core [`AllowedCollisions`] (reasons are in
    /// [`Srdf::disabled_collisions`]).
    pub fn allowed_collisions(&self) -> AllowedCollisions {
        let mut acm = AllowedCollisions::default();
        for d in &self.disabled_collisions {
            acm.allow(&d.link1, &d.link2);
        }
        acm
    }

    /// The disabled pairs as sidecar [`AllowedPair`]s; reasons other than the four
    /// sidecar reasons (e.g. `User`, or none) become [`Reason::Never`].
    pub fn allowed_pairs(&self) -> Vec<AllowedPair> {
        self.disabled_collisions
            .iter()
            .map(|d| AllowedPair {
                a: d.link1.clone(),
                b: d.link2.clone(),
                reason: d.reason_kind().unwrap_or(Reason::Never),
            })
            .collect()
    }

    /// An SRDF holding only the robot name and disabled pairs with their reasons
    /// (written as MoveIt spells them: `Adjacent`, `Always`, `Never`, `Default`).
    pub fn from_allowed_pairs(robot_name: &str, pairs: &[AllowedPair]) -> Self {
        Srdf {
            robot_name: robot_name.to_owned(),
            disabled_collisions: pairs
                .iter()
                .map(|p| DisabledCollision {
                    link1: p.a.clone(),
                    link2: p.b.clone(),
                    reason: Some(
                        match p.reason {
                            Reason::Adjacent => "Adjacent",
                            Reason::Always => "Always",
                            Reason::Never => "Never",
                            Reason::Default => "Default",
                        }
                        .to_owned(),
                    ),
                })
                .collect(),
            ..Default::default()
        }
    }

    /// The group called `name`.
    pub fn group(&self, name: &str) -> Option<&Group> {
        self.groups.iter().find(|g| g.name == name)
    }

    /// The state `name` of `group`.
    pub fn group_state(&self, group: &str, name: &str) -> Option<&GroupState> {
        self.group_states
            .iter()
            .find(|s| s.group == group && s.name == name)
    }

    /// The SRDF as XML text (what [`str::parse`] reads back equal, except
    /// `unsupported`).
    pub fn to_xml(&self) -> String {
        let mut o = String::new();
        let q = escape;
        // Writing into a String cannot fail.
        let _ = writeln!(o, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
        let _ = writeln!(o, "<robot name=\"{}\">", q(&self.robot_name));
        for g in &self.groups {
            let _ = writeln!(o, "  <group name=\"{}\">", q(&g.name));
            for l in &g.links {
                let _ = writeln!(o, "    <link name=\"{}\"/>", q(l));
            }
            for j in &g.joints {
                let _ = writeln!(o, "    <joint name=\"{}\"/>", q(j));
            }
            for c in &g.chains {
                let _ = writeln!(
                    o,
                    "    <chain base_link=\"{}\" tip_link=\"{}\"/>",
                    q(&c.base_link),
                    q(&c.tip_link)
                );
            }
            for s in &g.subgroups {
                let _ = writeln!(o, "    <group name=\"{}\"/>", q(s));
            }
            let _ = writeln!(o, "  </group>");
        }
        for s in &self.group_states {
            let _ = writeln!(
                o,
                "  <group_state name=\"{}\" group=\"{}\">",
                q(&s.name),
                q(&s.group)
            );
            for (j, v) in &s.joints {
                let v: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
                let _ = writeln!(
                    o,
                    "    <joint name=\"{}\" value=\"{}\"/>",
                    q(j),
                    v.join(" ")
                );
            }
            let _ = writeln!(o, "  </group_state>");
        }
        for e in &self.end_effectors {
            let _ = write!(
                o,
                "  <end_effector name=\"{}\" group=\"{}\" parent_link=\"{}\"",
                q(&e.name),
                q(&e.group),
                q(&e.parent_link)
            );
            if let Some(pg) = &e.parent_group {
                let _ = write!(o, " parent_group=\"{}\"", q(pg));
            }
            let _ = writeln!(o, "/>");
        }
        for v in &self.virtual_joints {
            let _ = writeln!(
                o,
                "  <virtual_joint name=\"{}\" type=\"{}\" parent_frame=\"{}\" child_link=\"{}\"/>",
                q(&v.name),
                q(&v.joint_type),
                q(&v.parent_frame),
                q(&v.child_link)
            );
        }
        for p in &self.passive_joints {
            let _ = writeln!(o, "  <passive_joint name=\"{}\"/>", q(p));
        }
        for d in &self.disabled_collisions {
            let _ = write!(
                o,
                "  <disable_collisions link1=\"{}\" link2=\"{}\"",
                q(&d.link1),
                q(&d.link2)
            );
            if let Some(r) = &d.reason {
                let _ = write!(o, " reason=\"{}\"", q(r));
            }
            let _ = writeln!(o, "/>");
        }
        o.push_str("</robot>\n");
        o
    }

    /// Writes [`Srdf::to_xml`] to a file.
    pub fn write_file(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_xml()).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })
    }

    /// Every link, joint and group name the SRDF uses that `model` (or the SRDF itself,
    /// for groups) does not define. Joint names are matched against all URDF joints,
    /// fixed ones included; virtual joints count as joints.
    pub fn check(&self, model: &RobotModel) -> SrdfCheck {
        let mut c = SrdfCheck::default();
        if self.robot_name != model.name() {
            c.robot_name = Some((self.robot_name.clone(), model.name().to_owned()));
        }
        let joints: Vec<&str> = model
            .desc
            .joints
            .iter()
            .flatten()
            .map(|j| j.name.as_str())
            .chain(self.virtual_joints.iter().map(|v| v.name.as_str()))
            .collect();
        let link = |c: &mut SrdfCheck, name: &str, context: String| {
            if model.link_index(name).is_none() {
                c.unknown_links.push(NameUse {
                    name: name.to_owned(),
                    context,
                });
            }
        };
        let joint = |c: &mut SrdfCheck, name: &str, context: String| {
            if !joints.contains(&name) {
                c.unknown_joints.push(NameUse {
                    name: name.to_owned(),
                    context,
                });
            }
        };
        let group = |c: &mut SrdfCheck, name: &str, context: String| {
            if self.group(name).is_none() {
                c.unknown_groups.push(NameUse {
                    name: name.to_owned(),
                    context,
                });
            }
        };
        for g in &self.groups {
            let cx = format!("group `{}`", g.name);
            for l in &g.links {
                link(&mut c, l, cx.clone());
            }
            for j in &g.joints {
                joint(&mut c, j, cx.clone());
            }
            for ch in &g.chains {
                link(&mut c, &ch.base_link, format!("{cx} chain base"));
                link(&mut c, &ch.tip_link, format!("{cx} chain tip"));
            }
            for s in &g.subgroups {
                group(&mut c, s, format!("{cx} subgroup"));
            }
        }
        for s in &self.group_states {
            let cx = format!("group_state `{}`", s.name);
            group(&mut c, &s.group, cx.clone());
            for (j, _) in &s.joints {
                joint(&mut c, j, cx.clone());
            }
        }
        for e in &self.end_effectors {
            let cx = format!("end_effector `{}`", e.name);
            group(&mut c, &e.group, cx.clone());
            link(&mut c, &e.parent_link, cx.clone());
            if let Some(pg) = &e.parent_group {
                group(&mut c, pg, format!("{cx} parent_group"));
            }
        }
        for v in &self.virtual_joints {
            link(&mut c, &v.child_link, format!("virtual_joint `{}`", v.name));
        }
        for p in &self.passive_joints {
            joint(&mut c, p, "passive_joint".to_owned());
        }
        for d in &self.disabled_collisions {
            let cx = format!("disable_collisions {} / {}", d.link1, d.link2);
            link(&mut c, &d.link1, cx.clone());
            link(&mut c, &d.link2, cx);
        }
        c
    }
}

impl std::str::FromStr for Srdf {
    type Err = Error;
    /// Parses SRDF text (errors give the line, column and element).
    fn from_str(text: &str) -> Result<Self> {
        Self::parse_impl(text, None)
    }
}

/// Reads a `<group>`. Members other than link, joint, chain and group are skipped (as
/// MoveIt's parser does) and listed in `unsupported`.
fn read_group(cx: &Ctx, e: &Node, unsupported: &mut Vec<String>) -> Result<Group> {
    let mut g = Group {
        name: cx.attr(e, "name")?,
        ..Default::default()
    };
    for m in elements(*e) {
        match m.tag_name().name() {
            "link" => g.links.push(cx.attr(&m, "name")?),
            "joint" => g.joints.push(cx.attr(&m, "name")?),
            "chain" => g.chains.push(Chain {
                base_link: cx.attr(&m, "base_link")?,
                tip_link: cx.attr(&m, "tip_link")?,
            }),
            "group" => g.subgroups.push(cx.attr(&m, "name")?),
            other => unsupported.push(format!(
                "<{other}> in <group name=\"{}\"> (line {})",
                g.name,
                cx.doc.text_pos_at(m.range().start).row
            )),
        }
    }
    Ok(g)
}

fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// A name an SRDF uses, and where.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameUse {
    /// The name.
    pub name: String,
    /// The element that uses it, e.g. "group `arm` chain tip".
    pub context: String,
}

/// What [`Srdf::check`] found: names the model (or the SRDF's groups) do not define.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SrdfCheck {
    /// `(SRDF robot name, URDF robot name)` when they differ.
    pub robot_name: Option<(String, String)>,
    /// Links the URDF does not have.
    pub unknown_links: Vec<NameUse>,
    /// Joints the URDF does not have.
    pub unknown_joints: Vec<NameUse>,
    /// Groups the SRDF does not define.
    pub unknown_groups: Vec<NameUse>,
}

impl SrdfCheck {
    /// Whether every name resolves (a differing robot name alone still counts as ok).
    pub fn is_ok(&self) -> bool {
        self.unknown_links.is_empty()
            && self.unknown_joints.is_empty()
            && self.unknown_groups.is_empty()
    }
}

impl std::fmt::Display for SrdfCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some((s, u)) = &self.robot_name {
            writeln!(f, "robot name `{s}` in the SRDF, `{u}` in the URDF")?;
        }
        for (kind, list) in [
            ("link", &self.unknown_links),
            ("joint", &self.unknown_joints),
            ("group", &self.unknown_groups),
        ] {
            for n in list {
                writeln!(f, "unknown {kind} `{}` in {}", n.name, n.context)?;
            }
        }
        Ok(())
    }
}
