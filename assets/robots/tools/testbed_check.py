#!/usr/bin/env python3
"""Reachability and clearance check of assets/scenes/testbed.toml (Pinocchio + coal).

    python3 assets/robots/tools/testbed_check.py [--seed 0] [--grid 7x11] [--json OUT]

Run from the repository root. What it checks (all with the URDFs' collision primitives,
5 mm margin, and the allowed-collision lists beside the URDFs):
  Indy7 (wiper): the wiper_pad frame on the surface (z = surface top) at the start, middle
    and end of every strip, pad +z pointing down into the surface and the pad's 14 cm x
    axis across the strip (either sign); then the whole strip in 1 cm steps seeded from the
    previous solution (one continuous IK branch: the wipe is a constrained motion).
    Margins: joint-limit margin, how far every target can be pushed further away from the
    base (horizontally) and stay reachable, clearance to table/whiteboard (sponge excepted).
  Panda (gripper): panda_hand_tcp pointing down at 5, 10 and 15 cm above a grid of region
    points, for 4 gripper yaws (0, 45, 90, 135 deg; +180 deg counts as the same grasp),
    fingers at 0.04. Same margins.
  Every accepted IK solution is collision free: self (minus the allowed pairs), table and
  whiteboard, and the other arm at its home configuration.
  Homes: clearance of each arm to the region's prism (footprint x 0.40 m above the surface),
  to the table/whiteboard, and to the other arm.
"""
import argparse
import json
import math
import os
import sys
import tomllib

import numpy as np
import pinocchio as pin

sys.path.insert(0, os.path.dirname(__file__))
import rbtools  # noqa: E402

PRISM_H = 0.40


def load_acm(path):
    with open(path, "rb") as fh:
        d = tomllib.load(fh)
    return {frozenset((p["a"], p["b"])) for p in d.get("pair", [])}


class Arm:
    def __init__(self, spec):
        self.spec = spec
        base = pin.SE3(pin.rpy.rpyToMatrix(*spec["base_rpy"]), np.array(spec["base_xyz"], dtype=float))
        urdf = os.path.join(rbtools.ASSETS, spec["urdf"])
        self.r = rbtools.Robot(urdf, base)
        self.m = self.r.model
        self.d = self.r.data
        self.tool = spec["tool_link"]
        self.fid = self.m.getFrameId(self.tool)
        self.acm = load_acm(os.path.join(os.path.dirname(urdf), "allowed_collisions.toml"))
        locked = spec.get("locked_joints", {})
        self.q_fixed = np.zeros(self.m.nq)
        self.free = []
        for i, n in enumerate(self.r.q_names):
            if n in locked:
                self.q_fixed[i] = locked[n]
            else:
                self.free.append(i)
        self.free = np.array(self.free)
        self.lo = self.m.lowerPositionLimit[self.free]
        self.hi = self.m.upperPositionLimit[self.free]
        self.home = self.full(np.array(spec["home"], dtype=float))
        self.pairs = [(a, b) for i, a in enumerate(self.r.shapes) for b in list(self.r.shapes)[i + 1:]
                      if frozenset((a, b)) not in self.acm]

    def full(self, qf):
        q = self.q_fixed.copy()
        q[self.free] = qf
        return q

    def tool_pose(self, q):
        pin.framesForwardKinematics(self.m, self.d, q)
        return self.r.base * self.d.oMf[self.fid]

    def ik(self, T_goal, rng, seeds=(), restarts=60, iters=200, tol=1e-6):
        """Levenberg-Marquardt on the LOCAL 6-D error log6(T^-1 T_goal), steps capped at
        0.4 rad, joint limits by clamping; yields every converged solution (|e| < 1e-5)."""
        tries = list(seeds) + [self.home[self.free]] + [rng.uniform(self.lo, self.hi) for _ in range(restarts)]
        n = len(self.free)
        for qf in tries:
            qf = np.clip(np.array(qf, dtype=float), self.lo, self.hi)
            lam = 1e-2
            q = self.full(qf)
            T = self.tool_pose(q)
            e = pin.log6(T.actInv(T_goal)).vector
            err = np.linalg.norm(e)
            for _ in range(iters):
                if err < tol:
                    break
                pin.computeJointJacobians(self.m, self.d, q)
                J = pin.getFrameJacobian(self.m, self.d, self.fid, pin.ReferenceFrame.LOCAL)[:, self.free]
                Je = pin.Jlog6(T.actInv(T_goal).inverse()) @ J
                H, gr = Je.T @ Je, Je.T @ e
                while True:
                    dq = np.linalg.solve(H + lam * np.eye(n), gr)
                    mx = np.max(np.abs(dq))
                    if mx > 0.4:
                        dq *= 0.4 / mx
                    qn = np.clip(qf + dq, self.lo, self.hi)
                    Tn = self.tool_pose(self.full(qn))
                    en = pin.log6(Tn.actInv(T_goal)).vector
                    if np.linalg.norm(en) < err:
                        qf, T, e, err = qn, Tn, en, np.linalg.norm(en)
                        q = self.full(qf)
                        lam = max(lam * 0.3, 1e-6)
                        break
                    lam *= 4
                    if lam > 1e4:
                        break
                if lam > 1e4:
                    break
            if err < 1e-5:
                yield self.full(qf)

    def limit_margin(self, q):
        qf = q[self.free]
        return float(np.min(np.minimum(qf - self.lo, self.hi - qf)))

    def shapes(self, q):
        return self.r.world_shapes(q)

    def self_free(self, ws):
        return not any(rbtools.collide(ws[a], ws[b]) for a, b in self.pairs)


def min_dist(ws, obstacles, skip=()):
    best = np.inf
    for n, lst in ws.items():
        if n in skip:
            continue
        for obs in obstacles:
            best = min(best, rbtools.distance(lst, obs))
    return best


def arm_dist(wa, wb):
    return min(rbtools.distance(a, b) for a in wa.values() for b in wb.values())


def down_rot(yaw):
    """Tool z = -world z, tool x = (cos yaw, sin yaw, 0)."""
    x = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    z = np.array([0.0, 0.0, -1.0])
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def solve_valid(arm, T, rng, env, other_ws, env_skip=(), seeds=(), want=3, env_clear=0.0, all_=False):
    """First `want` valid IK solutions; returns the one with the largest joint-limit margin
    (or all of them, best first, with all_=True)."""
    sols = []
    for q in arm.ik(T, rng, seeds=seeds):
        ws = arm.shapes(q)
        if not arm.self_free(ws):
            continue
        if min_dist(ws, env, env_skip) <= env_clear:
            continue
        if other_ws is not None and arm_dist(ws, other_ws) <= 0.0:
            continue
        sols.append(q)
        if len(sols) >= want:
            break
    sols.sort(key=arm.limit_margin, reverse=True)
    if all_:
        return sols
    return sols[0] if sols else None


def reach_margin(arm, T, rng, env, other_ws, env_skip, q_seed, cap=0.15):
    """How far (m, up to cap) the target can be moved horizontally away from the base and stay reachable."""
    base = arm.r.base.translation
    d = T.translation[:2] - base[:2]
    d = d / np.linalg.norm(d)
    lo, hi = 0.0, cap
    Tc = pin.SE3(T.rotation, T.translation + np.array([d[0], d[1], 0.0]) * cap)
    if solve_valid(arm, Tc, rng, env, other_ws, env_skip, seeds=[q_seed[arm.free]], want=1) is not None:
        return cap
    for _ in range(6):
        mid = 0.5 * (lo + hi)
        Tm = pin.SE3(T.rotation, T.translation + np.array([d[0], d[1], 0.0]) * mid)
        if solve_valid(arm, Tm, rng, env, other_ws, env_skip, seeds=[q_seed[arm.free]], want=1) is not None:
            lo = mid
        else:
            hi = mid
    return lo


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=os.path.join(rbtools.ASSETS, "scenes", "testbed.toml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--grid", default="7x11")
    ap.add_argument("--json", default=None)
    ap.add_argument("--places", action="store_true",
                    help="also: Panda tcp down at 10 cm over a 5 cm grid of the whole whiteboard (any of 4 yaws)")
    a = ap.parse_args()
    with open(a.scene, "rb") as fh:
        sc = tomllib.load(fh)
    rng = np.random.default_rng(a.seed)
    table = rbtools.box(sc["table"]["size"], sc["table"]["center"])
    board = rbtools.box(sc["surface"]["size"], sc["surface"]["center"])
    env = [table, board]
    z_top = sc["surface"]["center"][2] + sc["surface"]["size"][2] / 2
    reg = sc["region"]
    cyaw, syaw = math.cos(reg["yaw"]), math.sin(reg["yaw"])
    Rreg = np.array([[cyaw, -syaw], [syaw, cyaw]])
    c = np.array(reg["center"], dtype=float)

    def region_pt(u, v):  # u across strips, v along strips, region-local
        return np.append(c + Rreg @ np.array([u, v]), z_top)

    prism = rbtools.box([reg["size"][0], reg["size"][1], PRISM_H], [c[0], c[1], z_top + PRISM_H / 2],
                        pin.rpy.rpyToMatrix(0, 0, reg["yaw"]))
    arms = {r["name"]: Arm(r) for r in sc["robot"]}
    wiper = next(x for x in arms.values() if x.spec["role"] == "wiper")
    grip = next(x for x in arms.values() if x.spec["role"] == "gripper")
    home_ws = {n: x.shapes(x.home) for n, x in arms.items()}
    report = {}

    # ---- homes ----
    for n, x in arms.items():
        ws = home_ws[n]
        other = [o for o in arms if o != n][0]
        report[f"{n}_home"] = {
            "self_collision_free": x.self_free(ws),
            "clearance_region_prism_m": round(min_dist(ws, [prism]), 4),
            "clearance_table_board_m": round(min_dist(ws, env, skip=tuple(x.r.link_names[:2])), 4),
            "clearance_other_arm_home_m": round(arm_dist(ws, home_ws[other]), 4),
            "limit_margin_rad": round(x.limit_margin(x.home), 4),
        }
        print(n, "home", report[f"{n}_home"])

    # ---- wiper on the strips ----
    w = reg["size"][0] / reg["strips"]
    L = reg["size"][1]
    skip = ("wiper_sponge",)
    wres = {"points": 0, "reached": 0, "min_limit_margin_rad": np.inf, "min_reach_margin_m": np.inf,
            "min_table_clearance_m": np.inf, "min_clearance_to_gripper_home_m": np.inf,
            "strip_paths_continuous": True, "max_joint_step_per_cm_rad": 0.0}
    for k in range(reg["strips"]):
        u = -reg["size"][0] / 2 + w * (k + 0.5)
        for v in (-L / 2, 0.0, L / 2):
            p = region_pt(u, v)
            best = None
            for yaw in (reg["yaw"], reg["yaw"] + math.pi):
                T = pin.SE3(down_rot(yaw), p)
                q = solve_valid(wiper, T, rng, env, home_ws[grip.spec["name"]], skip, want=4)
                if q is not None and (best is None or wiper.limit_margin(q) > wiper.limit_margin(best[0])):
                    best = (q, T)
            wres["points"] += 1
            if best is None:
                print(f"  wiper: strip {k} v={v:+.2f} UNREACHABLE")
                continue
            q, T = best
            wres["reached"] += 1
            ws = wiper.shapes(q)
            wres["min_limit_margin_rad"] = min(wres["min_limit_margin_rad"], wiper.limit_margin(q))
            wres["min_table_clearance_m"] = min(wres["min_table_clearance_m"], min_dist(ws, env, skip + tuple(wiper.r.link_names[:2])))
            wres["min_clearance_to_gripper_home_m"] = min(wres["min_clearance_to_gripper_home_m"], arm_dist(ws, home_ws[grip.spec["name"]]))
            rm = reach_margin(wiper, T, rng, env, home_ws[grip.spec["name"]], skip, q)
            wres["min_reach_margin_m"] = min(wres["min_reach_margin_m"], rm)
        # continuous strip: 1 cm steps from a start solution, each seeded from the previous
        # one; both pad yaws are tried, the strip passes if one of them gets through
        ok_any = False
        starts = []
        for yaw in (reg["yaw"], reg["yaw"] + math.pi):
            T0 = pin.SE3(down_rot(yaw), region_pt(u, -L / 2))
            starts += [(yaw, T0, q) for q in solve_valid(wiper, T0, rng, env, home_ws[grip.spec["name"]], skip, want=6, all_=True)]
        for yaw, T0, q_prev in starts:
            steps = int(round(L / 0.01))
            ok, worst = True, 0.0
            for s in range(1, steps + 1):
                v = -L / 2 + L * s / steps
                T = pin.SE3(T0.rotation, region_pt(u, v))
                qn = solve_valid(wiper, T, rng, env, home_ws[grip.spec["name"]], skip, seeds=[q_prev[wiper.free]], want=1)
                if qn is None or np.max(np.abs(qn - q_prev)) > 0.2:
                    ok = False
                    break
                worst = max(worst, float(np.max(np.abs(qn - q_prev))))
                q_prev = qn
            if ok:
                ok_any = True
                wres["max_joint_step_per_cm_rad"] = max(wres["max_joint_step_per_cm_rad"], worst)
                wres.setdefault("strip_yaw_rad", []).append(round(yaw, 4))
                break
        if not ok_any:
            wres["strip_paths_continuous"] = False
            print(f"  wiper: strip {k}: no continuous IK branch along the strip")
    report["wiper"] = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in wres.items()}
    print("wiper", report["wiper"])

    # ---- gripper over the region ----
    nx, ny = (int(t) for t in a.grid.split("x"))
    gres = {"targets": 0, "reached": 0, "min_limit_margin_rad": np.inf, "min_table_clearance_m": np.inf,
            "min_clearance_to_wiper_home_m": np.inf, "min_reach_margin_m_corners": np.inf}
    fails = []
    for i in range(nx):
        for j in range(ny):
            uu = -reg["size"][0] / 2 + reg["size"][0] * i / (nx - 1)
            vv = -reg["size"][1] / 2 + reg["size"][1] * j / (ny - 1)
            corner = i in (0, nx - 1) and j in (0, ny - 1)
            for h in (0.05, 0.10, 0.15):
                p = region_pt(uu, vv) + np.array([0, 0, h])
                for yd in (0, 45, 90, 135):
                    best = None
                    for flip in (0.0, math.pi):
                        T = pin.SE3(down_rot(reg["yaw"] + math.radians(yd) + flip), p)
                        q = solve_valid(grip, T, rng, env, home_ws[wiper.spec["name"]], want=4)
                        if q is not None and (best is None or grip.limit_margin(q) > grip.limit_margin(best[0])):
                            best = (q, T)
                    gres["targets"] += 1
                    if best is None:
                        fails.append((round(uu, 3), round(vv, 3), h, yd))
                        continue
                    q, T = best
                    gres["reached"] += 1
                    ws = grip.shapes(q)
                    gres["min_limit_margin_rad"] = min(gres["min_limit_margin_rad"], grip.limit_margin(q))
                    gres["min_table_clearance_m"] = min(gres["min_table_clearance_m"], min_dist(ws, env, tuple(grip.r.link_names[:2])))
                    gres["min_clearance_to_wiper_home_m"] = min(gres["min_clearance_to_wiper_home_m"], arm_dist(ws, home_ws[wiper.spec["name"]]))
                    if corner and h in (0.05, 0.15):
                        rm = reach_margin(grip, T, rng, env, home_ws[wiper.spec["name"]], (), q)
                        gres["min_reach_margin_m_corners"] = min(gres["min_reach_margin_m_corners"], rm)
    report["gripper"] = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in gres.items()}
    report["gripper"]["failures"] = fails[:20]
    print("gripper", report["gripper"])
    if a.places:
        sx, sy = sc["surface"]["size"][:2]
        cx, cy = sc["surface"]["center"][:2]
        rows = []
        n_in = n_out = r_in = r_out = 0
        for j in range(int(round(sy / 0.05)) + 1):
            y = cy - sy / 2 + 0.05 * j
            row = ""
            for i in range(int(round(sx / 0.05)) + 1):
                x = cx - sx / 2 + 0.05 * i
                p = np.array([x, y, z_top + 0.10])
                loc = Rreg.T @ (np.array([x, y]) - c)
                inside = abs(loc[0]) <= reg["size"][0] / 2 + 1e-9 and abs(loc[1]) <= reg["size"][1] / 2 + 1e-9
                ok = any(solve_valid(grip, pin.SE3(down_rot(math.radians(yd)), p), rng, env,
                                     home_ws[wiper.spec["name"]], want=1) is not None for yd in (0, 45, 90, 135))
                row += ("#" if ok else ".") if not inside else ("R" if ok else "r")
                if inside:
                    n_in, r_in = n_in + 1, r_in + ok
                else:
                    n_out, r_out = n_out + 1, r_out + ok
            rows.append(row)
        report["gripper_places"] = {"grid_m": 0.05, "height_m": 0.10, "outside_region_reached": f"{r_out}/{n_out}",
                                    "inside_region_reached": f"{r_in}/{n_in}",
                                    "map_rows_from_min_y": rows, "legend": "# . outside region reached / not; R r inside"}
        print("gripper places", report["gripper_places"]["outside_region_reached"], "outside the region reached")
        for row in reversed(rows):
            print("   ", row)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(report, fh, indent=1)


if __name__ == "__main__":
    main()
