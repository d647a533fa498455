// Planner limits, for every registered planner through the Planner API
// (docs/reliability.md): 1x1, 1xN and Nx1 grids, start equal to goal, every
// cell blocked, a risk map of 1 layer (horizon 0) and of 10 002 layers
// (horizon 10 000), and a free 4096x4096 grid (the largest foresight
// accepts, core/grid.hpp kMaxCells). Each call ends with a status; a found
// path is checked. OMPL planners get an expansion limit on the big grid
// (limit_reached is a status too). Peak memory of the same cases through
// the program: tests/experiments/limits_test.cpp.
#include <gtest/gtest.h>

#include "planners/planner.hpp"
#include "tables.hpp"

using namespace foresight;
using namespace foresight::planners;

using foresight::testing::make_planner;

namespace {

class PlannerLimits : public ::testing::TestWithParam<std::string> {
 protected:
  std::unique_ptr<Planner> make() {
    return make_planner(json(GetParam()));
  }
  bool ompl() const { return GetParam().rfind("ompl", 0) == 0 || GetParam().find("rrt") != std::string::npos; }
  // A found path starts at the start and ends at the goal on free cells.
  static void expect_valid(const PlanResult& r, const Grid& g, Cell s, Cell t) {
    ASSERT_FALSE(r.path.empty());
    EXPECT_EQ(r.path.front().cell, s);
    EXPECT_EQ(r.path.back().cell, t);
    for (const auto& step : r.path) EXPECT_TRUE(g.free(step.cell));
  }
};

TEST_P(PlannerLimits, OneByOneGrid) {
  auto p = make();
  Grid g(1, 1);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  p->solve({{0, 0}, {0, 0}, 0}, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  ASSERT_EQ(r.path.size(), 1u);
  EXPECT_DOUBLE_EQ(r.cost, 0.0);
  p->solve({{0, 0}, {1, 0}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_goal);
}

TEST_P(PlannerLimits, OneByNAndNByOne) {
  auto p = make();
  for (const auto& [w, h] : {std::pair{1000, 1}, std::pair{1, 1000}}) {
    Grid g(w, h);
    RiskMap risk;
    risk.reset(g, 1);
    PlanResult r;
    const Cell s{0, 0}, t{w - 1, h - 1};
    p->solve({s, t, 0}, risk, {200000, 0.0}, r);
    ASSERT_TRUE(r.status == PlanStatus::found || (ompl() && r.status == PlanStatus::limit_reached))
        << status_name(r.status);
    if (r.status == PlanStatus::found) {
      expect_valid(r, g, s, t);
      if (!ompl()) {
        EXPECT_DOUBLE_EQ(r.cost, 999.0);
      }
    }
    // A wall across the corridor: no path, said so.
    g.set_blocked({w / 2 * (w > 1), h / 2 * (h > 1)}, true);
    risk.reset(g, 1);
    p->clear();
    p->solve({s, t, 0}, risk, {200000, 0.0}, r);
    EXPECT_TRUE(r.status == PlanStatus::no_path || r.status == PlanStatus::limit_reached) << status_name(r.status);
    EXPECT_TRUE(r.path.empty());
  }
}

TEST_P(PlannerLimits, StartEqualsGoal) {
  auto p = make();
  Grid g(30, 20);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  p->solve({{7, 5}, {7, 5}, 3}, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  ASSERT_EQ(r.path.size(), 1u);
  EXPECT_EQ(r.path[0].tick, 3);
}

TEST_P(PlannerLimits, EveryCellBlocked) {
  auto p = make();
  Grid g(20, 20);
  for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), true);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  p->solve({{0, 0}, {19, 19}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_start);
  // All but start and goal: nothing to search, no path.
  g.set_blocked({0, 0}, false);
  g.set_blocked({19, 19}, false);
  risk.reset(g, 1);
  p->clear();
  p->solve({{0, 0}, {19, 19}, 0}, risk, {200000, 0.0}, r);
  EXPECT_TRUE(r.status == PlanStatus::no_path || r.status == PlanStatus::limit_reached) << status_name(r.status);
  EXPECT_TRUE(r.path.empty());
}

// Horizon 0 is one layer; horizon 10 000 is 10 002 layers (timed risk models
// add a layer beyond the horizon). A wall on row 5 stands for the first 50
// ticks: timed planners may wait or detour, untimed ones see layer 0.
TEST_P(PlannerLimits, RiskHorizonsZeroAndTenThousand) {
  auto p = make();
  Grid g(12, 12);
  for (const int layers : {1, 10002}) {
    RiskMap risk;
    risk.reset(g, layers);
    for (int k = 0; k < std::min(layers, 50); ++k)
      for (int x = 0; x < 11; ++x) risk.block(g.index({x, 5}), k);
    PlanResult r;
    p->clear();
    p->solve({{0, 0}, {0, 11}, 0}, risk, {2000000, 0.0}, r);
    ASSERT_TRUE(r.status == PlanStatus::found || r.status == PlanStatus::limit_reached) << status_name(r.status);
    if (r.status == PlanStatus::found) expect_valid(r, g, {0, 0}, {0, 11});
  }
}

TEST_P(PlannerLimits, LargestGrid) {
  auto p = make();
  Grid g(4096, 4096, Connectivity::eight);
  ASSERT_EQ(static_cast<long long>(g.size()), kMaxCells);
  for (int y = 1; y < 4095; y += 64) g.set_blocked({2048, y}, true);  // a few obstacles
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  const Cell s{0, 0}, t{4095, 4095};
  p->solve({s, t, 0}, risk, {ompl() ? 20000 : 0, 0.0}, r);
  ASSERT_TRUE(r.status == PlanStatus::found || (ompl() && r.status == PlanStatus::limit_reached))
      << status_name(r.status);
  if (r.status == PlanStatus::found) expect_valid(r, g, s, t);
}

INSTANTIATE_TEST_SUITE_P(Every, PlannerLimits, ::testing::ValuesIn(foresight::testing::planner_names()),
                         [](const auto& info) { return info.param; });

}  // namespace
