// OMPL's RRTConnect (C++, OMPL 1.5.2 from Debian's libompl-dev) against the project's
// RRT-Connect on the MotionBenchMaker problems, in one process, problem by problem.
//
// Both planners see the same problems (the ones valid in our model, as `cargo xtask
// bench-mbm` counts them) and the same state check: OMPL's StateValidityChecker calls
// the project's exact ArmChecker::is_valid (2.5 mm padding) through the C ABI of the
// ompl-mbm staticlib (src/lib.rs). Ours plans with RrtConnect + BatchChecker exactly
// as bench-mbm does (range 1.0, seed + index, 5 mm resolution) and, as a third column
// ("ours-d"), with OMPL's DiscreteMotionValidator scheme written in Rust over the same
// ArmChecker (src/lib.rs, OmplOrder: same step, end state first, then OMPL's bisection
// queue), which separates the planners' own overhead from the motion check's.
//
// OMPL side: RealVectorStateSpace(7) with the joint limits, RRTConnect with range 1.0,
// the default DiscreteMotionValidator with its longest valid segment set to
// resolution / ||reach||_2 in joint-space L2 distance: then no robot point moves more
// than sum_j |dq_j| reach_j <= ||dq||_2 ||reach||_2 <= 5 mm between checked states, the
// guarantee our checkers give. GoalStates with the valid goals, no simplification in
// the timed part (the solve call only), the same timeout and number of repeats. Each
// problem runs both planners `repeats` times, interleaved (the order flips from one
// problem to the next); a problem's time is its median run. The first run's paths are
// re-checked with the fine check of bench-mbm (no padding, 0.5 mm steps) and OMPL's
// waypoints with the planning check, so "solved" means the same on both sides.
//
// Build and run: bash crates/testbed/bench/ompl_mbm/run.sh [--repeats N] ...
#include "ompl_mbm.h"

#include <ompl/base/DiscreteMotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

struct Options {
  int repeats = 3;
  double timeout_s = 1.0;
  unsigned long seed = 1;
  size_t limit = static_cast<size_t>(-1);
  std::string csv;
  std::vector<std::string> files;
};

[[noreturn]] void fail(const std::string &what) {
  std::fprintf(stderr, "ompl_mbm: %s: %s\n", what.c_str(), mbm_last_error());
  std::exit(1);
}

// The project's planning check of one problem.
class Checker : public ob::StateValidityChecker {
 public:
  Checker(const ob::SpaceInformationPtr &si, const MbmScene *scene, size_t problem)
      : ob::StateValidityChecker(si), scene_(scene), problem_(problem) {}
  bool isValid(const ob::State *s) const override {
    ++calls;
    const int r = mbm_is_valid(scene_, problem_,
                               s->as<ob::RealVectorStateSpace::StateType>()->values);
    if (r < 0) ++errors;
    return r == 1;
  }
  mutable long calls = 0;
  mutable long errors = 0;

 private:
  const MbmScene *scene_;
  size_t problem_;
};

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::lround((v.size() - 1) * p))];
}

std::string loadavg() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

struct Run {
  bool solved = false;
  double us = 0.0;
  double checks = 0.0;
};

struct SceneStats {
  std::string name;
  size_t total = 0, marked_invalid = 0, valid = 0;
  size_t solved_ours = 0, solved_disc = 0, solved_ompl = 0;
  long failed_ours = 0, failed_disc = 0, failed_ompl = 0;  // runs, of valid * repeats
  std::vector<double> ours_us, disc_us, ompl_us, ratios, disc_ratios;
  std::vector<double> ours_states, disc_states, ompl_checks;
  long ours_fine = 0, ompl_fine = 0, ompl_bad_waypoints = 0, ompl_bad_ends = 0;
  long check_errors = 0;
};

SceneStats bench(const std::string &path, const Options &opt, std::FILE *csv) {
  MbmScene *s = mbm_open(path.c_str());
  if (!s) fail("loading " + path);
  SceneStats out;
  out.name = mbm_scene_name(s);
  if (mbm_counts(s, &out.total, &out.marked_invalid, &out.valid) != 0) fail("counts");
  const size_t dof = mbm_dof(s);
  std::vector<double> lower(dof), upper(dof), reach(dof), q(dof);
  if (mbm_limits(s, lower.data(), upper.data()) != 0) fail("limits");
  double padding = 0.0;
  const double resolution = mbm_resolution(&padding);
  const size_t n = std::min(out.valid, opt.limit);
  const bool tty = isatty(2) != 0;
  out.valid = n;

  for (size_t i = 0; i < n; ++i) {
    const size_t index = mbm_index(s, i);
    // The OMPL problem.
    auto space = std::make_shared<ob::RealVectorStateSpace>(dof);
    ob::RealVectorBounds bounds(dof);
    for (size_t j = 0; j < dof; ++j) {
      bounds.setLow(j, lower[j]);
      bounds.setHigh(j, upper[j]);
    }
    space->setBounds(bounds);
    if (mbm_reach(s, i, reach.data()) != 0) fail("reach");
    double norm = 0.0;
    for (double r : reach) norm += r * r;
    norm = std::sqrt(norm);
    const double step = resolution / norm;  // joint-space L2 (rad)
    space->setup();
    space->setLongestValidSegmentFraction(step / space->getMaximumExtent());
    space->setup();
    if (space->getLongestValidSegmentLength() > step * (1.0 + 1e-12)) {
      std::fprintf(stderr, "ompl_mbm: longest valid segment %.6g > %.6g\n",
                   space->getLongestValidSegmentLength(), step);
      std::exit(1);
    }
    auto si = std::make_shared<ob::SpaceInformation>(space);
    auto checker = std::make_shared<Checker>(si, s, i);
    si->setStateValidityChecker(checker);
    si->setMotionValidator(std::make_shared<ob::DiscreteMotionValidator>(si));
    si->setup();
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    ob::ScopedState<> start(space);
    if (mbm_start(s, i, q.data()) != 0) fail("start");
    for (size_t j = 0; j < dof; ++j) start[j] = q[j];
    pdef->addStartState(start);
    auto goals = std::make_shared<ob::GoalStates>(si);
    std::vector<std::vector<double>> goal_list;
    for (size_t g = 0; g < mbm_num_valid_goals(s, i); ++g) {
      if (mbm_valid_goal(s, i, g, q.data()) != 0) fail("goal");
      ob::ScopedState<> gs(space);
      for (size_t j = 0; j < dof; ++j) gs[j] = q[j];
      goals->addState(gs);
      goal_list.push_back(q);
    }
    pdef->setGoal(goals);
    auto planner = std::make_shared<og::RRTConnect>(si);
    planner->setRange(1.0);
    planner->setProblemDefinition(pdef);
    planner->setup();

    std::vector<Run> ours, discrete, ompl;
    for (int r = 0; r < opt.repeats; ++r) {
      // The three planners in turn, the order rotating from one problem to the next.
      for (int turn = 0; turn < 3; ++turn) {
        const int who = static_cast<int>((i + turn) % 3);
        if (who == 0 || who == 1) {
          MbmOursResult res;
          const int check = r == 0 ? 1 : 0;
          const int rc = who == 0 ? mbm_plan_ours(s, i, opt.seed, opt.timeout_s, check, &res)
                                  : mbm_plan_ours_ompl_order(s, i, opt.seed, opt.timeout_s,
                                                             check, &res);
          if (rc != 0) fail("plan ours");
          (who == 0 ? ours : discrete)
              .push_back({res.solved == 1, res.plan_us, static_cast<double>(res.states)});
          if (r == 0 && res.solved == 1) out.ours_fine += res.fine_failures;
        } else {
          planner->clear();
          pdef->clearSolutionPaths();
          checker->calls = 0;
          const auto ptc = ob::timedPlannerTerminationCondition(opt.timeout_s);
          const auto t0 = std::chrono::steady_clock::now();
          const ob::PlannerStatus status = planner->solve(ptc);
          const auto t1 = std::chrono::steady_clock::now();
          const bool solved = status == ob::PlannerStatus::EXACT_SOLUTION;
          ompl.push_back({solved, std::chrono::duration<double, std::micro>(t1 - t0).count(),
                          static_cast<double>(checker->calls)});
          if (r == 0 && solved) {
            // The path OMPL returns, re-checked on our side.
            auto *p = pdef->getSolutionPath()->as<og::PathGeometric>();
            std::vector<double> flat;
            for (size_t w = 0; w < p->getStateCount(); ++w) {
              const double *v = p->getState(w)->as<ob::RealVectorStateSpace::StateType>()->values;
              flat.insert(flat.end(), v, v + dof);
              if (mbm_is_valid(s, i, v) != 1) ++out.ompl_bad_waypoints;
            }
            const size_t m = p->getStateCount();
            bool ends = m >= 2;
            if (ends) {
              mbm_start(s, i, q.data());
              ends = std::equal(q.begin(), q.end(), flat.begin());
              bool at_goal = false;
              for (const auto &g : goal_list)
                at_goal = at_goal || std::equal(g.begin(), g.end(), flat.end() - dof);
              ends = ends && at_goal;
            }
            if (!ends) ++out.ompl_bad_ends;
            const int64_t bad = mbm_fine_check(s, i, flat.data(), m);
            if (bad < 0) fail("fine check");
            out.ompl_fine += bad;
          }
        }
      }
    }
    out.check_errors += checker->errors;
    auto med = [](const std::vector<Run> &runs, bool &all_solved, double &checks) {
      std::vector<double> t, c;
      all_solved = true;
      for (const auto &r : runs) {
        all_solved = all_solved && r.solved;
        t.push_back(r.us);
        c.push_back(r.checks);
      }
      checks = quantile(c, 0.5);
      return quantile(t, 0.5);
    };
    bool ours_ok = false, disc_ok = false, ompl_ok = false;
    double ours_states = 0.0, disc_states = 0.0, ompl_checks = 0.0;
    const double ours_us = med(ours, ours_ok, ours_states);
    const double disc_us = med(discrete, disc_ok, disc_states);
    const double ompl_us = med(ompl, ompl_ok, ompl_checks);
    auto failures = [](const std::vector<Run> &runs) {
      return std::count_if(runs.begin(), runs.end(), [](const Run &r) { return !r.solved; });
    };
    out.failed_ours += failures(ours);
    out.failed_disc += failures(discrete);
    out.failed_ompl += failures(ompl);
    if (disc_ok) {
      ++out.solved_disc;
      out.disc_us.push_back(disc_us);
      out.disc_states.push_back(disc_states);
    }
    if (disc_ok && ompl_ok) out.disc_ratios.push_back(ompl_us / disc_us);
    if (ours_ok) {
      ++out.solved_ours;
      out.ours_us.push_back(ours_us);
      out.ours_states.push_back(ours_states);
    }
    if (ompl_ok) {
      ++out.solved_ompl;
      out.ompl_us.push_back(ompl_us);
      out.ompl_checks.push_back(ompl_checks);
    }
    if (ours_ok && ompl_ok) out.ratios.push_back(ompl_us / ours_us);
    if (csv)
      std::fprintf(csv, "%s,%zu,%d,%.3f,%.0f,%d,%.3f,%.0f,%d,%.3f,%.0f\n", out.name.c_str(),
                   index, ours_ok ? 1 : 0, ours_us, ours_states, disc_ok ? 1 : 0, disc_us,
                   disc_states, ompl_ok ? 1 : 0, ompl_us, ompl_checks);
    if (tty) std::fprintf(stderr, "\r%s %zu/%zu", out.name.c_str(), i + 1, n);
  }
  if (tty) std::fprintf(stderr, "\r%*s\r", 40, "");
  mbm_close(s);
  return out;
}

}  // namespace

int main(int argc, char **argv) {
  Options opt;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "ompl_mbm: %s needs a value\n", arg.c_str());
        std::exit(2);
      }
      return argv[++a];
    };
    if (arg == "--repeats") opt.repeats = std::max(1, std::atoi(value().c_str()));
    else if (arg == "--timeout") opt.timeout_s = std::atof(value().c_str());
    else if (arg == "--seed") opt.seed = std::strtoul(value().c_str(), nullptr, 10);
    else if (arg == "--limit") opt.limit = std::strtoul(value().c_str(), nullptr, 10);
    else if (arg == "--csv") opt.csv = value();
    else if (arg.rfind("--", 0) == 0) {
      std::fprintf(stderr,
                   "usage: ompl_mbm [--repeats N] [--timeout S] [--seed S] [--limit N] "
                   "[--csv OUT] PROBLEMS.json...\n");
      return 2;
    } else opt.files.push_back(arg);
  }
  if (opt.files.empty() || !(opt.timeout_s > 0.0)) {
    std::fprintf(stderr, "ompl_mbm: problem files and a positive timeout are needed\n");
    return 2;
  }
  ompl::msg::setLogLevel(ompl::msg::LOG_ERROR);
  ompl::RNG::setSeed(opt.seed);
  std::FILE *csv = nullptr;
  if (!opt.csv.empty()) {
    csv = std::fopen(opt.csv.c_str(), "w");
    if (!csv) {
      std::fprintf(stderr, "ompl_mbm: cannot write %s\n", opt.csv.c_str());
      return 1;
    }
    std::fprintf(csv, "scene,index,ours_solved,ours_us,ours_states,ours_ompl_order_solved,"
                      "ours_ompl_order_us,ours_ompl_order_states,ompl_solved,ompl_us,ompl_checks\n");
  }
  std::printf("load before: %s; repeats %d, timeout %.3g s, seed %lu\n", loadavg().c_str(),
              opt.repeats, opt.timeout_s, opt.seed);
  std::vector<SceneStats> scenes;
  for (const auto &f : opt.files) scenes.push_back(bench(f, opt, csv));
  if (csv) std::fclose(csv);

  std::printf("\nours = our RrtConnect + BatchChecker (bench-mbm); ours-d = our RrtConnect + "
              "OMPL's discrete motion check over the same ArmChecker; OMPL = RRTConnect + "
              "DiscreteMotionValidator. Times: median over problems of each problem's median "
              "run (us), problems every run of which solved.\n");
  std::printf("%-17s %5s %14s %9s %9s %9s %9s %9s %9s %8s %8s %8s %7s %7s %7s\n", "scene",
              "valid", "solved o/d/O", "ours med", "ours p95", "ours-d md", "ours-d 95",
              "OMPL med", "OMPL p95", "med/med", "med(q/q)", "O/d q/q", "st ours",
              "st ours-d", "st OMPL");
  std::vector<double> all_ratios, all_disc;
  bool bad = false;
  for (const auto &sc : scenes) {
    char solved[48];
    std::snprintf(solved, sizeof solved, "%zu/%zu/%zu", sc.solved_ours, sc.solved_disc,
                  sc.solved_ompl);
    const double ours_med = quantile(sc.ours_us, 0.5), ompl_med = quantile(sc.ompl_us, 0.5);
    std::printf("%-17s %5zu %14s %9.1f %9.1f %9.1f %9.1f %9.1f %9.1f %7.1fx %7.1fx %7.2fx %7.0f "
                "%7.0f %7.0f\n",
                sc.name.c_str(), sc.valid, solved, ours_med, quantile(sc.ours_us, 0.95),
                quantile(sc.disc_us, 0.5), quantile(sc.disc_us, 0.95), ompl_med,
                quantile(sc.ompl_us, 0.95), ompl_med / ours_med, quantile(sc.ratios, 0.5),
                quantile(sc.disc_ratios, 0.5), quantile(sc.ours_states, 0.5),
                quantile(sc.disc_states, 0.5), quantile(sc.ompl_checks, 0.5));
    all_ratios.insert(all_ratios.end(), sc.ratios.begin(), sc.ratios.end());
    all_disc.insert(all_disc.end(), sc.disc_ratios.begin(), sc.disc_ratios.end());
    std::printf("  %s: file %zu problems (%zu marked invalid); runs unsolved ours %ld, ours-d "
                "%ld, OMPL %ld (of %zu); fine-check failures ours+ours-d %ld, OMPL %ld; OMPL "
                "waypoints invalid %ld, paths not start-to-goal %ld; check errors %ld; "
                "per-problem OMPL/ours min %.1fx max %.1fx\n",
                sc.name.c_str(), sc.total, sc.marked_invalid, sc.failed_ours, sc.failed_disc,
                sc.failed_ompl, sc.valid * static_cast<size_t>(opt.repeats), sc.ours_fine,
                sc.ompl_fine, sc.ompl_bad_waypoints, sc.ompl_bad_ends, sc.check_errors,
                quantile(sc.ratios, 0.0), quantile(sc.ratios, 1.0));
    bad = bad || sc.ours_fine || sc.ompl_fine || sc.ompl_bad_waypoints || sc.ompl_bad_ends ||
          sc.check_errors;
  }
  std::printf("all scenes: median of per-problem ratios OMPL / ours-d %.2fx over %zu problems\n",
              quantile(all_disc, 0.5), all_disc.size());
  std::printf("all scenes: median of per-problem ratios (OMPL time / ours) %.1fx over %zu "
              "problems solved by both\n",
              quantile(all_ratios, 0.5), all_ratios.size());
  std::printf("load after: %s\n", loadavg().c_str());
  if (bad) {
    std::fprintf(stderr, "ompl_mbm: a path failed a re-check (see above)\n");
    return 1;
  }
  return 0;
}
