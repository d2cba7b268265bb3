#!/usr/bin/env python3
"""Panda URDF vs Franka's modified-DH table (shared/robots/panda.toml `dh_modified_a_d_alpha`).

    python3 assets/robots/tools/dh_check.py [--n 200] [--seed 7]

FK of panda_link8 (flange) by Pinocchio from assets/robots/panda/panda.urdf against the
Craig chain T = prod_i RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i) * TransZ(0.107)
at seeded random q within the limits; prints the largest element-wise difference.
"""
import argparse
import os
import sys
import tomllib

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.dirname(__file__))
import rbtools  # noqa: E402


def rx(a):
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def rz(a):
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    return T


def tr(x, y, z):
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--toml", default="../shared/robots/panda.toml")
    a = ap.parse_args()
    with open(a.toml, "rb") as fh:
        t = tomllib.load(fh)
    rows = [j["dh_modified_a_d_alpha"] for j in t["joint"] if "dh_modified_a_d_alpha" in j]
    r = rbtools.Robot(os.path.join(rbtools.ASSETS, "robots", "panda", "panda.urdf"))
    fid = r.model.getFrameId("panda_link8")
    rng = np.random.default_rng(a.seed)
    worst = 0.0
    for _ in range(a.n):
        q = rng.uniform(r.model.lowerPositionLimit, r.model.upperPositionLimit)
        pin.framesForwardKinematics(r.model, r.data, q)
        T = np.eye(4)
        for (aa, d, al), qi in zip(rows, q[:7]):
            T = T @ rx(al) @ tr(aa, 0, 0) @ rz(qi) @ tr(0, 0, d)
        T = T @ tr(0, 0, 0.107)
        worst = max(worst, float(np.max(np.abs(r.data.oMf[fid].homogeneous - T))))
    print(f"Panda FK(panda_link8) vs modified-DH chain, {a.n} seeded q: max |dT| = {worst:.3e}")
    sys.exit(0 if worst < 1e-12 else 1)


if __name__ == "__main__":
    main()
