// OMPL through our wrapper against OMPL called directly (docs/performance.md).
//
// The problem: a 100 x 100 grid (4-connected) with 40 random 4 x 4 squares
// of static cells (corners drawn with Boost.Random from a seeded
// mt19937_64; the first seed from kSeed whose map is solvable), from (0, 0)
// to (99, 99). RRTConnect, 2000 iterations at most, counted by a
// non-threaded termination condition built from a function.
//
// BM_OmplDirect  : what one writes with OMPL alone: RealVectorStateSpace(2)
//   over the grid, a validity checker that looks the state's cell up in the
//   grid, OMPL's DiscreteMotionValidator at 0.5 cell, OMPL's sampler; each
//   iteration clears the planner and solves (the tree is not reused).
// BM_OmplWrapper : foresight's `ompl` planner (RRTConnect, simplify off) on
//   the same grid and query, no forecast: the same clear-and-solve plus our
//   exact cell-walk motion check, the static reachability check and the
//   conversion to grid steps.
// BM_OmplWrapperDiscs : the same with 40 predicted obstacles (FCL discs)
//   parked away from the start and goal, and simplify on: the cost of FCL.
//
// Counters: iterations (termination-condition checks per solve), found
// (fraction of solves with a path).
#include <benchmark/benchmark.h>

#include <boost/random/uniform_int_distribution.hpp>

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>

#include "core/random.hpp"
#include "planners/astar.hpp"
#include "planners/ompl_planner.hpp"

namespace {

using namespace foresight;
using namespace foresight::planners;
namespace ob = ompl::base;
namespace og = ompl::geometric;

constexpr int kSize = 100;
constexpr long long kIterations = 2000;
constexpr std::uint64_t kSeed = 20261213;

Grid squares_map(std::uint64_t seed) {
  Grid g(kSize, kSize);
  Rng rng = make_rng(seed);
  boost::random::uniform_int_distribution<int> corner(0, kSize - 4);
  for (int n = 0; n < 40; ++n) {
    const int x0 = corner(rng), y0 = corner(rng);
    for (int y = y0; y < y0 + 4; ++y)
      for (int x = x0; x < x0 + 4; ++x) g.set_blocked({x, y}, true);
  }
  g.set_blocked({0, 0}, false);
  g.set_blocked({kSize - 1, kSize - 1}, false);
  return g;
}

const Grid& bench_map() {
  static const Grid map = [] {
    AStar a;
    RiskMap r;
    PlanResult res;
    for (std::uint64_t s = kSeed;; ++s) {
      Grid g = squares_map(s);
      r.reset(g, 1);
      a.solve({{0, 0}, {kSize - 1, kSize - 1}, 0}, r, {}, res);
      if (res.status == PlanStatus::found) return g;
    }
  }();
  return map;
}

void BM_OmplDirect(benchmark::State& state) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  const Grid& grid = bench_map();
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  space->setBounds(-0.5, kSize - 0.5 - 1e-9);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker([&grid](const ob::State* s) {
    const double* v = s->as<ob::RealVectorStateSpace::StateType>()->values;
    return grid.free(cell_of(Vec2(v[0], v[1])));
  });
  si->setStateValidityCheckingResolution(0.5 / space->getMaximumExtent());
  si->setup();
  ob::ScopedState<ob::RealVectorStateSpace> start(space), goal(space);
  start[0] = 0, start[1] = 0, goal[0] = kSize - 1, goal[1] = kSize - 1;
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal, 0.49);
  auto planner = std::make_shared<og::RRTConnect>(si);
  planner->setProblemDefinition(pdef);
  planner->setup();
  long long evaluations = 0, solves = 0, found = 0, total = 0;
  for (auto _ : state) {
    planner->clear();
    pdef->clearSolutionPaths();
    evaluations = 0;
    const ob::PlannerTerminationCondition ptc([&evaluations] { return evaluations++ >= kIterations; });
    const ob::PlannerStatus st = planner->solve(ptc);
    benchmark::DoNotOptimize(st);
    ++solves;
    found += st == ob::PlannerStatus::EXACT_SOLUTION;
    total += std::min(evaluations, kIterations);
  }
  state.counters["iterations"] = static_cast<double>(total) / static_cast<double>(solves);
  state.counters["found"] = static_cast<double>(found) / static_cast<double>(solves);
}
BENCHMARK(BM_OmplDirect)->Unit(benchmark::kMicrosecond);

void run_wrapper(benchmark::State& state, const Forecast* forecast, bool simplify) {
  const Grid& grid = bench_map();
  OmplPlanner planner(OmplSettings::from(Params(resolve_params(
      ompl_params(), {{"algorithm", "RRTConnect"}, {"max_iterations", kIterations}, {"simplify", simplify}},
      {}, {}))));
  planner.seed(kSeed);
  RiskMap risk;
  risk.reset(grid, 1, forecast);
  PlanResult r;
  long long solves = 0, found = 0, total = 0;
  int t0 = 0;
  for (auto _ : state) {
    planner.solve({{0, 0}, {kSize - 1, kSize - 1}, t0++}, risk, {}, r);  // t0: another stream each call
    ++solves;
    found += r.status == PlanStatus::found;
    total += r.stats.expansions;
  }
  state.counters["iterations"] = static_cast<double>(total) / static_cast<double>(solves);
  state.counters["found"] = static_cast<double>(found) / static_cast<double>(solves);
}

void BM_OmplWrapper(benchmark::State& state) { run_wrapper(state, nullptr, false); }
BENCHMARK(BM_OmplWrapper)->Unit(benchmark::kMicrosecond);

void BM_OmplWrapperDiscs(benchmark::State& state) {
  Forecast f;
  f.reset(0, 40, 0);
  Rng rng = make_rng(kSeed + 1);
  boost::random::uniform_int_distribution<int> u(10, kSize - 11);
  for (int i = 0; i < 40; ++i) {
    f.mean(0, i) = draws<2>(u, rng);
    f.cov(0, i) = Mat2::Identity() * 0.09;
  }
  run_wrapper(state, &f, true);
}
BENCHMARK(BM_OmplWrapperDiscs)->Unit(benchmark::kMicrosecond);

}  // namespace
