// JPS and JPS+ against A* (agreement between implementations): equal status
// and cost on every query of the MovingAI scenario files the repository
// ships (about 100 queries each of the three benchmark maps, or of a full set
// named by FORESIGHT_DATA), and on seeded random
// maps; valid paths (adjacent moves, no corner cut, free cells, the cost of
// their moves); layer 0's dynamic cells as walls; tables renewed when the
// layer changes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <boost/random/bernoulli_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>

#include "core/random.hpp"
#include "planners/astar.hpp"
#include "planners/jps.hpp"
#include "worlds/map_file.hpp"

using namespace foresight;
using namespace foresight::planners;
namespace fs = std::filesystem;

namespace {

// The path's own cost, and whether its moves are legal on layer 0 of `risk`
// (adjacent, free, no diagonal past a layer-0 cell).
double checked_cost(const PlanResult& r, const RiskMap& risk, bool* ok) {
  const Grid& g = risk.grid();
  double c = 0.0;
  *ok = true;
  for (size_t i = 1; i < r.path.size(); ++i) {
    const Cell a = r.path[i - 1].cell, b = r.path[i].cell;
    const int dx = b.x - a.x, dy = b.y - a.y;
    if (std::abs(dx) > 1 || std::abs(dy) > 1 || (dx == 0 && dy == 0) || !g.in_bounds(b) ||
        risk.blocked(g.index(b), 0) || r.path[i].tick != r.path[i - 1].tick + 1)
      *ok = false;
    if (dx != 0 && dy != 0) {
      if (risk.blocked(g.index({a.x + dx, a.y}), 0) || risk.blocked(g.index({a.x, a.y + dy}), 0))
        *ok = false;
      c += kSqrt2;
    } else {
      c += 1.0;
    }
  }
  return c;
}

struct Agreement {
  long long queries = 0, found = 0;
};

// Every `every`-th query of a scenario: JPS, JPS+ and A* agree.
Agreement agree_on_scenario(const std::string& scen, size_t every) {
  const worlds::Scenario sc = worlds::read_scenario(scen);
  const Grid grid = worlds::read_movingai_map(
      worlds::find_scenario_map(scen, sc.queries.front().map), Connectivity::eight);
  RiskMap risk;
  risk.reset(grid, 1);
  AStar astar;
  Jps jps(false), plus(true);
  plus.prepare(risk);
  PlanResult a, j, p;
  Agreement out;
  for (size_t k = 0; k < sc.queries.size(); k += every) {
    const auto& q = sc.queries[k];
    astar.solve({q.start, q.goal, 0}, risk, {}, a);
    jps.solve({q.start, q.goal, 0}, risk, {}, j);
    plus.solve({q.start, q.goal, 0}, risk, {}, p);
    ++out.queries;
    EXPECT_EQ(j.status, a.status) << scen << ":" << q.line;
    EXPECT_EQ(p.status, a.status) << scen << ":" << q.line;
    if (a.status != PlanStatus::found) continue;
    ++out.found;
    EXPECT_NEAR(j.cost, a.cost, 1e-9) << scen << ":" << q.line << " jps";
    EXPECT_NEAR(p.cost, a.cost, 1e-9) << scen << ":" << q.line << " jps_plus";
    for (const PlanResult* r : {&j, &p}) {
      bool ok = false;
      EXPECT_NEAR(checked_cost(*r, risk, &ok), a.cost, 1e-9) << scen << ":" << q.line;
      EXPECT_TRUE(ok) << scen << ":" << q.line;
      EXPECT_EQ(r->path.front().cell, q.start);
      EXPECT_EQ(r->path.back().cell, q.goal);
    }
  }
  return out;
}

fs::path source(const std::string& rel) { return fs::path(FORESIGHT_SOURCE_DIR) / rel; }

// The MovingAI folder to sample: $FORESIGHT_DATA/movingai when set (a full
// set), else the repository's data/movingai, whose subfolders hold the three
// benchmark maps of docs/performance.md.
fs::path sampled_movingai() {
  if (const char* d = std::getenv("FORESIGHT_DATA")) return fs::path(d) / "movingai";
  return source("data/movingai");
}

TEST(JpsAgreement, EveryQueryOfTheShippedScenarios) {
  int files = 0;
  for (const auto& e : fs::directory_iterator(source("data/movingai")))
    if (e.path().extension() == ".scen") {
      const Agreement a = agree_on_scenario(e.path().string(), 1);
      EXPECT_GT(a.found, 100) << e.path();
      ++files;
    }
  EXPECT_GE(files, 2);
}

// About 100 queries per file of the benchmark maps (every .scen below
// sampled_movingai()); FORESIGHT_JPS_ALL=1 runs every query (a local
// measurement: docs/performance.md gives the counts).
TEST(JpsAgreement, SampledScenarios) {
  std::error_code ec;
  if (!fs::is_directory(sampled_movingai(), ec)) GTEST_FAIL() << "not a folder: " << sampled_movingai();
  const bool all = std::getenv("FORESIGHT_JPS_ALL") != nullptr;
  long long queries = 0, found = 0;
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(sampled_movingai(), ec)) {
    if (e.path().extension() != ".scen") continue;
    const size_t n = worlds::read_scenario(e.path().string()).queries.size();
    const Agreement a = agree_on_scenario(e.path().string(), all ? 1 : (n + 99) / 100);
    EXPECT_GT(a.found, 0) << e.path();
    ++files;
    queries += a.queries;
    found += a.found;
  }
  EXPECT_GE(files, 5);  // the in-repository ones: 2 at the top, 3 benchmark maps
  std::printf("sampled scenarios: %d files, %lld queries, %lld with a path, compared (JPS, JPS+, A*)\n",
              files, queries, found);
}

TEST(JpsAgreement, SeededRandomMaps) {
  Rng rng(20261217);
  AStar astar;
  Jps jps(false), plus(true);
  PlanResult a, j, p;
  long long found = 0;
  for (int k = 0; k < 60; ++k) {
    const int w = 20 + 13 * (k % 7), h = 15 + 11 * (k % 5);
    boost::random::bernoulli_distribution<double> blocked(0.05 + 0.05 * (k % 8));
    Grid g(w, h, Connectivity::eight);
    for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), blocked(rng));
    RiskMap risk;
    risk.reset(g, 1);
    boost::random::uniform_int_distribution<int> rx(0, w - 1), ry(0, h - 1);
    for (int q = 0; q < 40; ++q) {
      const Cell s{rx(rng), ry(rng)}, t{rx(rng), ry(rng)};
      astar.solve({s, t, 2}, risk, {}, a);
      jps.solve({s, t, 2}, risk, {}, j);
      plus.solve({s, t, 2}, risk, {}, p);
      ASSERT_EQ(j.status, a.status) << k << " " << q;
      ASSERT_EQ(p.status, a.status) << k << " " << q;
      if (a.status != PlanStatus::found) continue;
      ++found;
      ASSERT_NEAR(j.cost, a.cost, 1e-9) << k << " " << q;
      ASSERT_NEAR(p.cost, a.cost, 1e-9) << k << " " << q;
      bool ok = false;
      EXPECT_NEAR(checked_cost(j, risk, &ok), a.cost, 1e-9);
      EXPECT_TRUE(ok);
      EXPECT_NEAR(checked_cost(p, risk, &ok), a.cost, 1e-9);
      EXPECT_TRUE(ok);
      EXPECT_EQ(j.path.front().tick, 2);
    }
  }
  EXPECT_GT(found, 1000);
}

// Dynamic cells in layer 0 are walls for JPS: it equals A* on the grid where
// they are static. JPS+ rebuilds its tables when the layer changes.
TEST(JpsAgreement, LayerZeroCellsAreWallsAndChangesAreSeen) {
  Rng rng(7);
  boost::random::bernoulli_distribution<double> statics(0.15), dynamic(0.1);
  boost::random::uniform_int_distribution<int> r(0, 39);
  Jps jps(false), plus(true);
  AStar astar;
  PlanResult a, j, p;
  RiskMap risk;  // one map object for all rounds: its revision must tell the changes apart
  Grid g(40, 40, Connectivity::eight);
  for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), statics(rng));
  long long found = 0;
  for (int round = 0; round < 30; ++round) {
    risk.reset(g, 1);
    Grid walls = g;
    for (int i = 0; i < g.size(); ++i)
      if (dynamic(rng)) {
        risk.block(i, 0);
        walls.set_blocked(g.cell(i), true);
      }
    RiskMap wall_risk;
    wall_risk.reset(walls, 1);
    for (int q = 0; q < 20; ++q) {
      const Cell s{r(rng), r(rng)}, t{r(rng), r(rng)};
      if (!walls.free(s) || !walls.free(t)) continue;
      astar.solve({s, t, 0}, wall_risk, {}, a);
      jps.solve({s, t, 0}, risk, {}, j);
      plus.solve({s, t, 0}, risk, {}, p);
      ASSERT_EQ(j.status, a.status);
      ASSERT_EQ(p.status, a.status);
      if (a.status != PlanStatus::found) continue;
      ++found;
      EXPECT_NEAR(j.cost, a.cost, 1e-9);
      EXPECT_NEAR(p.cost, a.cost, 1e-9);
    }
  }
  EXPECT_GT(found, 100);
}

// A start on a layer-0 cell may be left (as A* does); the layer is unchanged after.
TEST(JpsAgreement, StartOnADynamicCell) {
  Grid g(10, 10, Connectivity::eight);
  RiskMap risk;
  risk.reset(g, 1);
  risk.block(g.index({2, 2}), 0);
  for (bool pre : {false, true}) {
    Jps jps(pre);
    PlanResult r;
    jps.solve({{2, 2}, {8, 5}, 0}, risk, {}, r);
    ASSERT_EQ(r.status, PlanStatus::found);
    EXPECT_NEAR(r.cost, 3 + 3 * kSqrt2, 1e-12);
    jps.solve({{0, 2}, {4, 2}, 0}, risk, {}, r);  // the cell is a wall again
    ASSERT_EQ(r.status, PlanStatus::found);
    EXPECT_NEAR(r.cost, 2 + 2 * kSqrt2, 1e-12);
  }
}

// The goal seen from an expanded node along a free taut path (diagonally,
// then straight) is its one successor: on an open map the start sees every
// goal, so one expansion suffices, and the path is that taut path.
TEST(JpsKnownAnswers, AnOpenMapTakesOneExpansion) {
  Grid g(300, 140, Connectivity::eight);
  RiskMap risk;
  risk.reset(g, 1);
  const Cell start{150, 70};
  for (bool pre : {false, true}) {
    Jps jps(pre);
    PlanResult r;
    for (const Cell goal : {Cell{299, 70}, Cell{0, 70}, Cell{150, 0}, Cell{150, 139}, Cell{299, 139},
                            Cell{3, 1}, Cell{281, 7}, Cell{10, 133}}) {
      jps.solve({start, goal, 0}, risk, {}, r);
      ASSERT_EQ(r.status, PlanStatus::found) << pre << " " << goal.x << "," << goal.y;
      const int dx = std::abs(goal.x - start.x), dy = std::abs(goal.y - start.y);
      EXPECT_NEAR(r.cost, std::abs(dx - dy) + kSqrt2 * std::min(dx, dy), 1e-9);
      EXPECT_EQ(r.stats.expansions, 1);
      ASSERT_EQ(r.path.size(), static_cast<size_t>(std::max(dx, dy)) + 1);
      // Diagonally first: after min(dx, dy) steps the path is on the goal's row or column.
      const Cell turn = r.path[static_cast<size_t>(std::min(dx, dy))].cell;
      EXPECT_TRUE(turn.x == goal.x || turn.y == goal.y) << turn.x << "," << turn.y;
    }
  }
}

// Straight jumps read 64-bit blocks from the byte holding the start: a jump
// point (a forced neighbour) or a wall at every column across the first
// blocks' ends, from starts at every bit offset, in all four directions
// (the grid transposed), equal to A*.
TEST(JpsAgreement, JumpPointsAcrossBlockEnds) {
  AStar astar;
  Jps jps(false), plus(true);
  PlanResult a, j, p;
  long long found = 0;
  for (bool transposed : {false, true})
    for (int o = 40; o < 140; o += 3)
      for (int start = 0; start < 8; ++start) {
        // A corridor along row 2 of a 200 x 5 map (or column 2 of its
        // transpose), rows 1 and 3 blocked but for one cell at column o
        // (a forced neighbour there) and a wall at column o + 20 (o + 27).
        const int len = 200;
        Grid g(transposed ? 5 : len, transposed ? len : 5, Connectivity::eight);
        auto at = [&](int along, int across) { return transposed ? Cell{across, along} : Cell{along, across}; };
        for (int c = 0; c < len; ++c)
          for (int r : {0, 1, 3, 4}) g.set_blocked(at(c, r), true);
        g.set_blocked(at(o, 1), false);
        g.set_blocked(at(o, 0), false);
        g.set_blocked(at(o + 20 + (start % 2) * 7, 2), true);
        RiskMap risk;
        risk.reset(g, 1);
        plus.prepare(risk);
        for (const auto& [s, t] : {std::pair{at(start, 2), at(o, 0)}, std::pair{at(len - 1 - start, 2), at(o, 0)},
                                   std::pair{at(o, 0), at(start, 2)}, std::pair{at(start, 2), at(len - 1, 2)}}) {
          astar.solve({s, t, 0}, risk, {}, a);
          jps.solve({s, t, 0}, risk, {}, j);
          plus.solve({s, t, 0}, risk, {}, p);
          ASSERT_EQ(j.status, a.status) << transposed << " " << o << " " << start;
          ASSERT_EQ(p.status, a.status) << transposed << " " << o << " " << start;
          if (a.status != PlanStatus::found) continue;
          ++found;
          EXPECT_NEAR(j.cost, a.cost, 1e-9) << transposed << " " << o << " " << start;
          EXPECT_NEAR(p.cost, a.cost, 1e-9) << transposed << " " << o << " " << start;
        }
      }
  EXPECT_GT(found, 500);
}

}  // namespace
