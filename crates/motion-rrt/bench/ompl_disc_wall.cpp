// OMPL's RRT-Connect (C++) on the DiscWorld wall problem of motion-rrt's `disc_wall`
// example: the like-for-like comparison (the validity check is compiled C++ too).
//
// Same world (tamp_core::testing::DiscWorld::wall(): discs of radius 0.06 at x = 0,
// y = -1.0 .. 0.8 step 0.1, box [-1, 1]^2), same query ((-0.5, 0) -> (0.5, 0)), same
// range (0.5) and segment resolution (0.005 in joint-space distance), no simplification.
//
//   apt-get install libompl-dev   # OMPL 1.5 on Debian 12
//   g++ -O3 -std=c++17 -I/usr/include/ompl-1.5 -I/usr/include/eigen3 \
//       crates/motion-rrt/bench/ompl_disc_wall.cpp -lompl -o /tmp/ompl_disc_wall
//   /tmp/ompl_disc_wall [RUNS]
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;

static long checks = 0;

static bool valid(const ob::State *s) {
  ++checks;
  const auto *v = s->as<ob::RealVectorStateSpace::StateType>();
  const double x = v->values[0], y = v->values[1];
  if (x < -1.0 || x > 1.0 || y < -1.0 || y > 1.0) return false;
  for (int i = 0; i < 19; ++i) {
    const double cy = -1.0 + 0.1 * i;
    if (x * x + (y - cy) * (y - cy) <= 0.06 * 0.06) return false;
  }
  return true;
}

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int main(int argc, char **argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 2000;
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  ompl::RNG::setSeed(1);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(-1.0);
  bounds.setHigh(1.0);
  space->setBounds(bounds);
  std::vector<double> times, counts;
  int solved = 0;
  for (int run = 0; run < runs; ++run) {
    og::SimpleSetup ss(space);
    ss.setStateValidityChecker(valid);
    auto si = ss.getSpaceInformation();
    si->setStateValidityCheckingResolution(0.005 / space->getMaximumExtent());
    ob::ScopedState<> start(space), goal(space);
    start[0] = -0.5;
    start[1] = 0.0;
    goal[0] = 0.5;
    goal[1] = 0.0;
    ss.setStartAndGoalStates(start, goal);
    auto planner = std::make_shared<og::RRTConnect>(si);
    planner->setRange(0.5);
    ss.setPlanner(planner);
    ss.setup();
    checks = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const auto status = ss.getPlanner()->solve(ob::timedPlannerTerminationCondition(5.0));
    const auto t1 = std::chrono::steady_clock::now();
    if (status != ob::PlannerStatus::EXACT_SOLUTION) continue;
    ++solved;
    times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    counts.push_back(static_cast<double>(checks));
  }
  std::printf("OMPL %s RRTConnect (C++) disc_wall: %d/%d solved, median %.1f us, median checks %.0f\n",
              OMPL_VERSION, solved, runs, median(times), median(counts));
  return 0;
}
