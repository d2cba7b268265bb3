#!/usr/bin/env python3
"""Write assets/robots/{panda,indy7}/*.urdf from the neutral robot data in
../shared/robots/{panda,indy7}.toml (numbers only; no file is copied from anywhere).

    python3 assets/robots/generate.py [--shared ../shared/robots]

Run from the repository root. Deterministic: the same toml gives the same bytes.
Collision geometry: the toml's 1-3 capsule fits (which cover every mesh vertex with no
margin) with MARGIN added to every radius, so each primitive lies at least MARGIN
outside the mesh everywhere; base links use their bounding box (see comments written
into the URDFs). The Indy7 tool (F/T sensor + wiper) is designed here; its numbers are
the constants below and are repeated as comments in the URDF.
"""
import argparse
import math
import os
import tomllib

MARGIN = 0.005  # m, added to every collision primitive (radius / half-size)
PAD_MARGIN = 0.002  # m, sides of the wiper sponge's collision box (contact face: 0)
BASE_LIFT = 0.001  # m, base-link boxes start this far above the mounting face

# ---- Indy7 tool, designed here (not in any source) ----
FT_DIAM, FT_LEN, FT_MASS = 0.075, 0.035, 0.25  # F/T sensor body: cylinder on the flange
ADAPT_DIAM, ADAPT_LEN, ADAPT_MASS = 0.075, 0.010, 0.06  # wiper adapter disc
PLATE = (0.140, 0.050, 0.012)  # backing plate x (pad width), y (pad depth), z
PLATE_MASS = 0.14
SPONGE = (0.140, 0.050, 0.030)  # sponge pad, x = width (14 cm), y = depth, z = thickness
SPONGE_MASS = 0.06  # damp sponge (dry polyurethane ~30 kg/m^3 = 6 g, + ~55 g liquid)


def f(x):
    """Shortest exact decimal for a float, with -0 normalised."""
    if x == 0:
        return "0"
    r = repr(float(x))
    return r


def fr(x, nd=4):
    """Rounded for geometry (0.1 mm)."""
    v = round(x, nd)
    if v == 0:
        return "0"
    return repr(v)


def vec(v, fn=f):
    return " ".join(fn(x) for x in v)


# ---------- small linear algebra ----------
def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def scale(a, s):
    return [x * s for x in a]


def norm(a):
    return math.sqrt(sum(x * x for x in a))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def rot_z_to(d):
    """rpy (URDF: R = Rz(y) Ry(p) Rx(r)) of a rotation taking +z to unit vector d."""
    z = [0.0, 0.0, 1.0]
    c = d[2]
    ax = cross(z, d)
    s = norm(ax)
    if s < 1e-12:
        return [0.0, 0.0, 0.0] if c > 0 else [math.pi, 0.0, 0.0]
    k = scale(ax, 1.0 / s)
    ang = math.atan2(s, c)
    ca, sa, va = math.cos(ang), math.sin(ang), 1 - math.cos(ang)
    kx, ky, kz = k
    R = [
        [ca + kx * kx * va, kx * ky * va - kz * sa, kx * kz * va + ky * sa],
        [ky * kx * va + kz * sa, ca + ky * ky * va, ky * kz * va - kx * sa],
        [kz * kx * va - ky * sa, kz * ky * va + kx * sa, ca + kz * kz * va],
    ]
    pitch = math.asin(max(-1.0, min(1.0, -R[2][0])))
    roll = math.atan2(R[2][1], R[2][2])
    yaw = math.atan2(R[1][0], R[0][0])
    return [roll, pitch, yaw]


# ---------- primitives ----------
# Each primitive: dict(kind=capsule|sphere|box|cylinder, xyz, rpy, and sizes).
def capsule_prims(caps, margin):
    out = []
    for c in caps:
        p0, p1, r = c["p0"], c["p1"], c["radius"]
        d = sub(p1, p0)
        L = norm(d)
        mid = scale(add(p0, p1), 0.5)
        if L < 0.002:  # degenerate segment: a sphere that covers the capsule
            out.append(dict(kind="sphere", xyz=mid, rpy=[0, 0, 0], radius=r + L / 2 + margin))
        else:
            out.append(dict(kind="capsule", xyz=mid, rpy=rot_z_to(scale(d, 1 / L)),
                            radius=r + margin, length=L))
    return out


def box_from_bbox(bb, margin, lift_bottom=None):
    lo = [x - margin for x in bb["min"]]
    hi = [x + margin for x in bb["max"]]
    if lift_bottom is not None:
        lo[2] = lift_bottom
    size = sub(hi, lo)
    return dict(kind="box", xyz=scale(add(lo, hi), 0.5), rpy=[0, 0, 0], size=size)


def fc(x):
    """Rounded UP to 0.1 mm (radii, lengths, sizes: never smaller than computed)."""
    return fr(math.ceil(x * 1e4 - 1e-9) / 1e4)


def geom_xml(p):
    k = p["kind"]
    if k == "capsule":
        return f'<capsule radius="{fc(p["radius"])}" length="{fc(p["length"])}"/>'
    if k == "sphere":
        return f'<sphere radius="{fc(p["radius"])}"/>'
    if k == "cylinder":
        return f'<cylinder radius="{fc(p["radius"])}" length="{fc(p["length"])}"/>'
    if k == "box":
        return f'<box size="{vec(p["size"], fc)}"/>'
    raise ValueError(k)


def shapes_xml(prims, material):
    lines = []
    for p in prims:
        o = f'<origin xyz="{vec(p["xyz"], lambda x: fr(x, 6))}" rpy="{vec(p["rpy"], lambda x: fr(x, 7))}"/>'
        g = geom_xml(p)
        lines.append(f"    <visual>{o}<geometry>{g}</geometry><material name=\"{material}\"/></visual>")
    for p in prims:
        o = f'<origin xyz="{vec(p["xyz"], lambda x: fr(x, 6))}" rpy="{vec(p["rpy"], lambda x: fr(x, 7))}"/>'
        lines.append(f"    <collision>{o}<geometry>{geom_xml(p)}</geometry></collision>")
    return lines


def inertial_xml(ine):
    return [
        "    <inertial>",
        f'      <origin xyz="{vec(ine["com_xyz"])}" rpy="{vec(ine.get("com_rpy", [0, 0, 0]))}"/>',
        f'      <mass value="{f(ine["mass"])}"/>',
        f'      <inertia ixx="{f(ine["ixx"])}" ixy="{f(ine["ixy"])}" ixz="{f(ine["ixz"])}" '
        f'iyy="{f(ine["iyy"])}" iyz="{f(ine["iyz"])}" izz="{f(ine["izz"])}"/>',
        "    </inertial>",
    ]


def joint_xml(j):
    lines = [f'  <joint name="{j["name"]}" type="{j["type"]}">',
             f'    <parent link="{j["parent"]}"/>',
             f'    <child link="{j["child"]}"/>',
             f'    <origin xyz="{vec(j["origin_xyz"])}" rpy="{vec(j["origin_rpy"])}"/>']
    if j["type"] != "fixed":
        lines.append(f'    <axis xyz="{vec(j["axis"])}"/>')
        lines.append(f'    <limit lower="{f(j["lower"])}" upper="{f(j["upper"])}" '
                     f'velocity="{f(j["velocity"])}" effort="{f(j["effort"])}"/>')
        if "damping" in j:
            lines.append(f'    <dynamics damping="{f(j["damping"])}" friction="0"/>')
        if "mimic" in j:
            lines.append(f'    <mimic joint="{j["mimic"]}" multiplier="{f(j.get("mimic_multiplier", 1.0))}" '
                         f'offset="{f(j.get("mimic_offset", 0.0))}"/>')
    lines.append("  </joint>")
    return lines


def link_xml(name, inertial=None, prims=(), material="grey", comment=None):
    lines = []
    if comment:
        lines.append(f"  <!-- {comment} -->")
    if inertial is None and not prims:
        lines.append(f'  <link name="{name}"/>')
        return lines
    lines.append(f'  <link name="{name}">')
    if inertial is not None:
        lines += inertial_xml(inertial)
    lines += shapes_xml(prims, material)
    lines.append("  </link>")
    return lines


# ---------- composite inertia helpers (tool design) ----------
def box_inertia(m, s):
    x, y, z = s
    return [m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12]


def cyl_inertia(m, r, h):
    ixx = m * (3 * r * r + h * h) / 12
    return [ixx, ixx, m * r * r / 2]


def combine(parts):
    """parts: (mass, com z, [ixx,iyy,izz] about own COM); all COMs on the z axis."""
    m = sum(p[0] for p in parts)
    cz = sum(p[0] * p[1] for p in parts) / m
    ixx = sum(p[2][0] + p[0] * (p[1] - cz) ** 2 for p in parts)
    iyy = sum(p[2][1] + p[0] * (p[1] - cz) ** 2 for p in parts)
    izz = sum(p[2][2] for p in parts)
    return dict(mass=m, com_xyz=[0.0, 0.0, cz], ixx=ixx, ixy=0.0, ixz=0.0, iyy=iyy, iyz=0.0, izz=izz)


def rounded_inertial(ine):
    out = dict(ine)
    for k in ("mass", "ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
        out[k] = float(f"{ine[k]:.6g}")
    out["com_xyz"] = [round(x, 6) for x in ine["com_xyz"]]
    return out


# ---------- Panda ----------
def panda(data):
    links = {l["name"]: l for l in data["link"]}
    joints = data["joint"]
    L = ['<?xml version="1.0"?>',
         "<!--",
         "  Franka Emika Panda (FER) arm + Franka Hand, written by this project from the numbers in",
         "  shared/robots/panda.toml by assets/robots/generate.py (do not edit by hand: re-run it).",
         "  Kinematics and limits: Franka's published values (reproduce Franka's modified-DH table).",
         "  Inertials: the toml's recommended `inertial` sets: links 1-7 Gaz et al. 2019 (RA-L)",
         "  identified values, link0 Franka CAD, hand and fingers Franka 2025 values.",
         "  Frames: panda_link0 (base, on the mounting face) .. panda_link7, panda_link8 (flange,",
         "  0.107 m past link7, fixed), panda_hand (fixed, -pi/4 about z), panda_hand_tcp (fixed,",
         "  0.1034 m along the hand z), panda_leftfinger / panda_rightfinger (prismatic",
         "  panda_finger_joint1 / 2, 0..0.04 m each, joint2 mimics joint1 with multiplier 1).",
         f"  COLLISION MARGIN: every primitive is the toml's covering capsule fit (mesh vertices,",
         f"  no margin) with {MARGIN * 1000:.0f} mm added to the radius, i.e. it lies >= {MARGIN * 1000:.0f} mm outside the",
         "  manufacturer's collision mesh everywhere. Capsule fits shorter than 2 mm are written as",
         "  a sphere of radius r + L/2 + margin. panda_link0 uses its bounding box grown by the",
         f"  margin on every side except the bottom, which starts {BASE_LIFT * 1000:.0f} mm above the mounting face so",
         "  that the base does not touch the table it stands on. Visuals repeat the collision shapes.",
         "  No meshes. Capsules (<capsule radius length>, axis = local z) need a URDF 1.2 reader",
         "  (urdf-rs reads them; urdfdom logs 'Could not parse collision element' and skips them,",
         "  which leaves the kinematic and inertial model intact).",
         "-->",
         '<robot name="panda">',
         '  <material name="white"><color rgba="0.95 0.95 0.95 1"/></material>',
         '  <material name="grey"><color rgba="0.3 0.3 0.3 1"/></material>']

    def prims_for(name):
        l = links[name]
        col = l.get("collision")
        if col is None:
            return []
        if name == "panda_link0":
            return [box_from_bbox(col["bbox"], MARGIN, lift_bottom=BASE_LIFT)]
        return capsule_prims(col["capsules"], MARGIN)

    order = ["panda_link0"]
    for j in joints:
        order.append(j["child"])
    for name in order:
        l = links[name]
        ine = l.get("inertial")
        mat = "grey" if name in ("panda_link0", "panda_leftfinger", "panda_rightfinger", "panda_link7") else "white"
        comment = None
        if name == "panda_link8":
            comment = "flange frame (Franka DH 'Flange', d = 0.107 m); massless, no geometry"
        if name == "panda_hand_tcp":
            comment = "tool centre point between the finger tips, 0.1034 m along the hand z; frame only"
        if name == "panda_link0":
            comment = (f"base: collision = bounding box + {MARGIN * 1000:.0f} mm, bottom lifted to z = "
                       f"{BASE_LIFT} (mounting face at z = 0)")
        L += link_xml(name, ine, prims_for(name), mat, comment)
    for j in joints:
        L += joint_xml(j)
    L.append("</robot>")
    return "\n".join(L) + "\n"


# ---------- Indy7 ----------
def indy7(data):
    links = {l["name"]: l for l in data["link"]}
    joints = [dict(j) for j in data["joint"]]
    for j in joints:
        if j["name"] == "tcp":
            j["name"] = "tcp_joint"  # joint and link both called "tcp" would clash as frame names
    # --- tool design ---
    ft_r = FT_DIAM / 2
    ft_inertial = dict(mass=FT_MASS, com_xyz=[0.0, 0.0, FT_LEN / 2],
                       **dict(zip(["ixx", "iyy", "izz"], cyl_inertia(FT_MASS, ft_r, FT_LEN))),
                       ixy=0.0, ixz=0.0, iyz=0.0)
    holder_len = ADAPT_LEN + PLATE[2]
    holder_inertial = combine([
        (ADAPT_MASS, ADAPT_LEN / 2, cyl_inertia(ADAPT_MASS, ADAPT_DIAM / 2, ADAPT_LEN)),
        (PLATE_MASS, ADAPT_LEN + PLATE[2] / 2, box_inertia(PLATE_MASS, PLATE)),
    ])
    sponge_inertial = dict(mass=SPONGE_MASS, com_xyz=[0.0, 0.0, SPONGE[2] / 2],
                           **dict(zip(["ixx", "iyy", "izz"], box_inertia(SPONGE_MASS, SPONGE))),
                           ixy=0.0, ixz=0.0, iyz=0.0)
    ft_inertial, holder_inertial, sponge_inertial = map(rounded_inertial, (ft_inertial, holder_inertial, sponge_inertial))
    tool_joints = [
        dict(name="ft_sensor_mount", type="fixed", parent="tcp", child="ft_sensor_link",
             origin_xyz=[0.0, 0.0, 0.0], origin_rpy=[0.0, 0.0, 0.0]),
        dict(name="ft_sensor_joint", type="fixed", parent="ft_sensor_link", child="ft_sensor",
             origin_xyz=[0.0, 0.0, FT_LEN], origin_rpy=[0.0, 0.0, 0.0]),
        dict(name="wiper_mount", type="fixed", parent="ft_sensor", child="wiper_holder",
             origin_xyz=[0.0, 0.0, 0.0], origin_rpy=[0.0, 0.0, 0.0]),
        dict(name="wiper_sponge_joint", type="fixed", parent="wiper_holder", child="wiper_sponge",
             origin_xyz=[0.0, 0.0, holder_len], origin_rpy=[0.0, 0.0, 0.0]),
        dict(name="wiper_pad_joint", type="fixed", parent="wiper_sponge", child="wiper_pad",
             origin_xyz=[0.0, 0.0, SPONGE[2]], origin_rpy=[0.0, 0.0, 0.0]),
    ]
    tool_len = FT_LEN + holder_len + SPONGE[2]
    tool_mass = FT_MASS + ADAPT_MASS + PLATE_MASS + SPONGE_MASS
    m = MARGIN
    ft_prims = [dict(kind="cylinder", xyz=[0, 0, FT_LEN / 2], rpy=[0, 0, 0], radius=ft_r + m, length=FT_LEN + 2 * m)]
    # one box around adapter disc + plate (the disc, 75 mm, is wider than the 50 mm plate in y)
    hb = [PLATE[0], max(PLATE[1], ADAPT_DIAM), holder_len]
    holder_prims = [dict(kind="box", xyz=[0, 0, holder_len / 2], rpy=[0, 0, 0], size=[hb[0] + 2 * m, hb[1] + 2 * m, hb[2] + 2 * m])]
    # sponge: sides PAD_MARGIN, contact face (z = SPONGE z) no margin, back face overlaps the holder anyway
    sponge_prims = [dict(kind="box", xyz=[0, 0, SPONGE[2] / 2 - PAD_MARGIN / 2], rpy=[0, 0, 0],
                         size=[SPONGE[0] + 2 * PAD_MARGIN, SPONGE[1] + 2 * PAD_MARGIN, SPONGE[2] + PAD_MARGIN])]

    L = ['<?xml version="1.0"?>',
         "<!--",
         "  Neuromeka Indy7 (6 dof) with an F/T sensor and a wiper, written by this project from the",
         "  numbers in shared/robots/indy7.toml by assets/robots/generate.py (do not edit by hand).",
         "  Kinematics/limits: Neuromeka indy-ros2 kinematics.yaml / joint_limits.yaml. Inertials: the",
         "  toml's recommended COM-centred `inertial` sets (derived from Neuromeka's published tensors).",
         "  Frames: link0 (base, on the mounting face) .. link6, tcp (tool flange, 0.06 m along link6 z;",
         "  the toml's joint 'tcp' is named tcp_joint here so that joint and link names differ),",
         "  ft_sensor_link (sensor body), ft_sensor (measuring face), wiper_holder, wiper_sponge,",
         "  wiper_pad (centre of the sponge's contact face). All tool frames are parallel to tcp:",
         "  +z points out of the flange, away from the arm (into the surface when wiping).",
         "",
         "  TOOL DESIGN (not in any source; chosen here, all along the tcp z axis):",
         f"    F/T sensor body: cylinder {FT_DIAM * 1000:.0f} mm dia x {FT_LEN * 1000:.0f} mm, {FT_MASS} kg (size class of",
         "      an ATI Mini58 / Robotous RFT80 with adapter), solid-cylinder inertia, mounted on tcp;",
         f"      measuring face (frame ft_sensor) at z = {FT_LEN} m past tcp.",
         f"    wiper holder: adapter disc {ADAPT_DIAM * 1000:.0f} mm dia x {ADAPT_LEN * 1000:.0f} mm ({ADAPT_MASS} kg) + backing",
         f"      plate {PLATE[0] * 1000:.0f} x {PLATE[1] * 1000:.0f} x {PLATE[2] * 1000:.0f} mm ({PLATE_MASS} kg, aluminium/PLA), total {holder_len * 1000:.0f} mm thick.",
         f"    sponge pad: {SPONGE[0] * 1000:.0f} mm wide (along wiper_pad x) x {SPONGE[1] * 1000:.0f} mm deep (along y) x",
         f"      {SPONGE[2] * 1000:.0f} mm thick, {SPONGE_MASS} kg (damp). Wipe along the pad's y axis: the 140 mm",
         "      width (x) spans a 10 cm strip with 2 cm to spare on each side.",
         f"    wiper_pad frame: {tool_len:.3f} m past tcp ({FT_LEN} + {holder_len:.3f} + {SPONGE[2]}), centre of the contact face.",
         f"    mass of the wiper (holder + sponge) {ADAPT_MASS + PLATE_MASS + SPONGE_MASS:.2f} kg; whole tool incl. sensor {tool_mass:.2f} kg.",
         "",
         f"  COLLISION MARGIN: arm links use the toml's covering capsule fits (mesh vertices, no",
         f"  margin) with {MARGIN * 1000:.0f} mm added to each radius; link0 uses its bounding box + {MARGIN * 1000:.0f} mm except",
         f"  at the bottom, which starts {BASE_LIFT * 1000:.0f} mm above the mounting face. Sensor body and holder:",
         f"  true size + {MARGIN * 1000:.0f} mm on every side. Sponge: + {PAD_MARGIN * 1000:.0f} mm on its four sides and its back, NO margin",
         "  on the contact face, so a pad resting on the surface touches it without penetrating.",
         "  Visuals repeat the collision shapes. No meshes. Capsules need a URDF 1.2 reader",
         "  (urdf-rs reads them; urdfdom logs and skips them).",
         "-->",
         '<robot name="indy7">',
         '  <material name="white"><color rgba="0.92 0.92 0.92 1"/></material>',
         '  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>',
         '  <material name="blue"><color rgba="0.2 0.4 0.9 1"/></material>',
         '  <material name="yellow"><color rgba="0.95 0.85 0.2 1"/></material>']
    for name in ["link0", "link1", "link2", "link3", "link4", "link5", "link6"]:
        l = links[name]
        col = l["collision"]
        if name == "link0":
            prims = [box_from_bbox(col["bbox"], MARGIN, lift_bottom=BASE_LIFT)]
            cm = f"base: collision = bounding box + {MARGIN * 1000:.0f} mm, bottom lifted to z = {BASE_LIFT}"
        else:
            prims = capsule_prims(col["capsules"], MARGIN)
            cm = None
        L += link_xml(name, l["inertial"], prims, "white" if name not in ("link0", "link6") else "dark", cm)
    L += link_xml("tcp", comment="tool flange (Neuromeka 'tcp', 0.06 m along link6 z); frame only")
    L += link_xml("ft_sensor_link", ft_inertial, ft_prims, "dark",
                  f"F/T sensor body: cylinder {FT_DIAM * 1000:.0f} mm x {FT_LEN * 1000:.0f} mm, {FT_MASS} kg; "
                  f"collision cylinder + {MARGIN * 1000:.0f} mm")
    L += link_xml("ft_sensor", comment="F/T sensor measuring frame, on the sensor's tool-side face; frame only")
    L += link_xml("wiper_holder", holder_inertial, holder_prims, "blue",
                  f"wiper holder: adapter disc + backing plate, {ADAPT_MASS + PLATE_MASS:.2f} kg; collision box "
                  f"{hb[0] * 1000:.0f} x {hb[1] * 1000:.0f} x {hb[2] * 1000:.0f} mm + {MARGIN * 1000:.0f} mm")
    L += link_xml("wiper_sponge", sponge_inertial, sponge_prims, "yellow",
                  f"sponge {SPONGE[0] * 1000:.0f} x {SPONGE[1] * 1000:.0f} x {SPONGE[2] * 1000:.0f} mm, {SPONGE_MASS} kg; "
                  f"collision + {PAD_MARGIN * 1000:.0f} mm on sides/back, 0 on the contact face")
    L += link_xml("wiper_pad", comment="centre of the pad's contact face; +z points out of the face (into the surface when wiping); frame only")
    for j in joints + tool_joints:
        L += joint_xml(j)
    L.append("</robot>")
    return "\n".join(L) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--shared", default="../shared/robots")
    ap.add_argument("--out", default="assets/robots")
    a = ap.parse_args()
    for name, fn in (("panda", panda), ("indy7", indy7)):
        with open(os.path.join(a.shared, f"{name}.toml"), "rb") as fh:
            data = tomllib.load(fh)
        os.makedirs(os.path.join(a.out, name), exist_ok=True)
        path = os.path.join(a.out, name, f"{name}.urdf")
        with open(path, "w") as fh:
            fh.write(fn(data))
        print("wrote", path)


if __name__ == "__main__":
    main()
