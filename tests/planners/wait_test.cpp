// SIPP where it should win: a wait-heavy query (the corridor of
// tests/bench/grid_planners_bench.cpp, BM_WaitCorridor*): equal cost to
// space-time A*, at least 1000 times fewer expansions. Expansion counts are
// deterministic, so this is a known-answer test, not a timed one.
#include <gtest/gtest.h>

#include <cstdio>

#include "planners/sipp.hpp"
#include "planners/spacetime_astar.hpp"

using namespace foresight;
using namespace foresight::planners;

namespace {

// A 16 x 16 room opening into a corridor (y = 8, x in [16, 64)) whose cell
// (40, 8) is blocked at ticks 0 .. T - 1. 4-connected: every tick then costs
// 1 (a move or a wait), so one label per safe interval suffices; 8-connected,
// a diagonal costs sqrt 2 for one tick and SIPP keeps several arrivals
// (tick, cost) per interval that do not dominate each other (see the bench).
struct Corridor {
  Grid grid{64, 16, Connectivity::four};
  RiskMap risk;
  explicit Corridor(int ticks) {
    for (int y = 0; y < 16; ++y)
      for (int x = 16; x < 64; ++x) grid.set_blocked({x, y}, y != 8);
    risk.reset(grid, ticks + 2);
    for (int k = 0; k < ticks; ++k) risk.block(grid.index({40, 8}), k);
  }
};

TEST(WaitHeavy, SippExpandsAThousandTimesFewerStatesAtEqualCost) {
  const int ticks = 1500;
  const Corridor c(ticks);
  SpaceTimeAStar st(1.0);
  Sipp sipp(1.0);
  PlanResult a, b;
  st.solve({{0, 0}, {63, 8}, 0}, c.risk, {}, a);
  sipp.solve({{0, 0}, {63, 8}, 0}, c.risk, {}, b);
  ASSERT_EQ(a.status, PlanStatus::found);
  ASSERT_EQ(b.status, PlanStatus::found);
  EXPECT_NEAR(a.cost, b.cost, 1e-9);
  // The gate opens at tick T: the robot is there no earlier.
  for (const PlanResult* r : {&a, &b}) {
    bool passed = false;
    for (const auto& s : r->path)
      if (s.cell == Cell{40, 8}) {
        EXPECT_GE(s.tick, ticks);
        passed = true;
      }
    EXPECT_TRUE(passed);
  }
  EXPECT_GE(a.stats.expansions, 1000 * b.stats.expansions)
      << "space-time A* " << a.stats.expansions << ", SIPP " << b.stats.expansions;
  std::printf("wait corridor, T = %d: cost %.1f, expansions space-time A* %lld, SIPP %lld\n",
              ticks, b.cost, a.stats.expansions, b.stats.expansions);
}

}  // namespace
