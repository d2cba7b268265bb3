"""OMPL's RRT-Connect on the DiscWorld wall problem of motion-rrt's `disc_wall` example.

Same world (tamp_core::testing::DiscWorld::wall(): discs of radius 0.06 at x = 0,
y = -1.0 .. 0.8 step 0.1, box [-1, 1]^2), same query ((-0.5, 0) -> (0.5, 0)), same range
(0.5) and the same segment resolution (0.005 in joint-space distance). The validity
check is a Python callback, so the figure includes the callback overhead; the number of
checks is printed so that it can be separated.

    pip install ompl
    python3 crates/motion-rrt/bench/ompl_disc_wall.py [RUNS]
"""
import statistics
import sys
import time

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

OBSTACLES = [(0.0, -1.0 + 0.1 * i) for i in range(19)]
R2 = 0.06 * 0.06
checks = 0


def valid(state):
    global checks
    checks += 1
    x, y = state[0], state[1]
    if not (-1.0 <= x <= 1.0 and -1.0 <= y <= 1.0):
        return False
    for cx, cy in OBSTACLES:
        if (x - cx) ** 2 + (y - cy) ** 2 <= R2:
            return False
    return True


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    ou.setLogLevel(ou.LogLevel.LOG_WARN)
    ou.RNG.setSeed(1)
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(-1.0)
    bounds.setHigh(1.0)
    space.setBounds(bounds)
    times, counts = [], []
    for seed in range(1, runs + 1):
        global checks
        checks = 0
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(0.005 / space.getMaximumExtent())
        start = space.allocState()
        goal = space.allocState()
        start[0], start[1] = -0.5, 0.0
        goal[0], goal[1] = 0.5, 0.0
        ss.setStartAndGoalStates(start, goal)
        planner = og.RRTConnect(si)
        planner.setRange(0.5)
        ss.setPlanner(planner)
        ss.setup()
        t0 = time.perf_counter()
        solved = ss.solve(5.0)
        dt = time.perf_counter() - t0
        if not solved or not ss.haveExactSolutionPath():
            print(f"seed {seed}: not solved")
            continue
        times.append(dt * 1e6)
        counts.append(checks)
    # Cost of the Python check itself (called from Python, a lower bound of the
    # callback cost from C++), to separate OMPL's own time.
    probe = space.allocState()
    probe[0], probe[1] = 0.5, 0.3
    n = 20000
    t0 = time.perf_counter()
    for _ in range(n):
        valid(probe)
    per_check = (time.perf_counter() - t0) / n * 1e6
    print(f"one Python check called from Python: {per_check:.2f} us")
    print(
        f"OMPL RRTConnect disc_wall: {len(times)}/{runs} solved, median {statistics.median(times):.1f} us,"
        f" median checks {statistics.median(counts):.0f}"
    )


if __name__ == "__main__":
    main()
