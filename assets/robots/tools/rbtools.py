"""Shared helpers for the robot-asset scripts (Python, needs pip `pin`, which brings `coal`).

Loads one of the project's URDFs with Pinocchio (kinematics) and reads its collision
primitives (box, capsule, cylinder, sphere) with our own XML reader, because urdfdom
skips <capsule>. Collision queries go through coal (hpp-fcl).
"""
import os
import sys
import xml.etree.ElementTree as ET
from contextlib import contextmanager

import coal
import numpy as np
import pinocchio as pin

ASSETS = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))


@contextmanager
def quiet_stderr():
    """urdfdom logs an error for every <capsule>; silence the C-level stderr while loading."""
    fd = sys.stderr.fileno()
    saved = os.dup(fd)
    with open(os.devnull, "w") as dn:
        os.dup2(dn.fileno(), fd)
        try:
            yield
        finally:
            os.dup2(saved, fd)
            os.close(saved)


def rpy_to_R(r, p, y):
    return pin.rpy.rpyToMatrix(r, p, y)


def _vec(s, n=3):
    v = [float(x) for x in s.split()]
    assert len(v) == n
    return np.array(v)


class Robot:
    """Kinematics (Pinocchio) + collision primitives (coal) of one URDF, on a base pose."""

    def __init__(self, urdf_path, base=None):
        self.path = urdf_path
        with quiet_stderr():
            self.model = pin.buildModelFromUrdf(urdf_path)
        self.data = self.model.createData()
        self.base = base if base is not None else pin.SE3.Identity()
        root = ET.parse(urdf_path).getroot()
        self.link_names = [l.get("name") for l in root.findall("link")]
        self.parent = {}  # child link -> (parent link, joint type)
        for j in root.findall("joint"):
            self.parent[j.find("child").get("link")] = (j.find("parent").get("link"), j.get("type"))
        self.shapes = {}  # link -> list of (coal geometry, SE3 in link frame)
        for l in root.findall("link"):
            lst = []
            for c in l.findall("collision"):
                o = c.find("origin")
                xyz = _vec(o.get("xyz")) if o is not None else np.zeros(3)
                rpy = _vec(o.get("rpy")) if o is not None and o.get("rpy") else np.zeros(3)
                g = c.find("geometry")[0]
                if g.tag == "box":
                    shp = coal.Box(*_vec(g.get("size")))
                elif g.tag == "capsule":
                    shp = coal.Capsule(float(g.get("radius")), float(g.get("length")))
                elif g.tag == "cylinder":
                    shp = coal.Cylinder(float(g.get("radius")), float(g.get("length")))
                elif g.tag == "sphere":
                    shp = coal.Sphere(float(g.get("radius")))
                else:
                    raise ValueError(f"{l.get('name')}: unsupported collision geometry {g.tag}")
                lst.append((shp, pin.SE3(rpy_to_R(*rpy), xyz)))
            if lst:
                self.shapes[l.get("name")] = lst
        self.fid = {n: self.model.getFrameId(n, pin.FrameType.BODY) for n in self.link_names}
        self.q_names = [self.model.names[i] for i in range(1, self.model.njoints)]

    def fk(self, q):
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return {n: self.base * self.data.oMf[f] for n, f in self.fid.items()}

    def world_shapes(self, q):
        poses = self.fk(q)
        return {n: [(s, poses[n] * T) for s, T in lst] for n, lst in self.shapes.items()}

    def frame(self, q, name):
        return self.fk(q)[name]

    def rigid_group(self, link):
        """Walk up through fixed joints to the first link moved by a movable joint."""
        while link in self.parent and self.parent[link][1] == "fixed":
            link = self.parent[link][0]
        return link

    def geometric_parent(self, link):
        """Nearest ancestor that carries collision geometry, and whether the path holds a movable joint count."""
        moves = 0
        cur = link
        while cur in self.parent:
            p, jt = self.parent[cur]
            if jt != "fixed":
                moves += 1
            cur = p
            if cur in self.shapes:
                return cur, moves
        return None, moves


def se3_to_coal(T):
    return coal.Transform3s(T.rotation, T.translation)


def distance(a, b):
    """Signed-ish distance between two lists of (shape, world SE3): min over pairs (coal)."""
    best = np.inf
    req = coal.DistanceRequest()
    for sa, Ta in a:
        for sb, Tb in b:
            res = coal.DistanceResult()
            d = coal.distance(sa, se3_to_coal(Ta), sb, se3_to_coal(Tb), req, res)
            best = min(best, d)
    return best


def collide(a, b):
    req = coal.CollisionRequest()
    for sa, Ta in a:
        for sb, Tb in b:
            res = coal.CollisionResult()
            if coal.collide(sa, se3_to_coal(Ta), sb, se3_to_coal(Tb), req, res):
                return True
    return False


def box(size, center, R=None):
    return [(coal.Box(*size), pin.SE3(np.eye(3) if R is None else R, np.asarray(center, dtype=float)))]
