// D* Lite equals A* from scratch after every change: 1000 seeded random
// changes per connectivity (cells blocked and unblocked, half of them on or
// next to the current path, and robot moves along the path).
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>

#include <boost/random/bernoulli_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>

#include "core/random.hpp"
#include "planners/astar.hpp"
#include "planners/dstar_lite.hpp"

using namespace foresight;
using namespace foresight::planners;

namespace {

// Layer 0 = the static grid plus the cells of `dynamic`.
void build(const Grid& g, const std::vector<std::uint8_t>& dynamic, RiskMap& r) {
  r.reset(g, 1);
  for (int i = 0; i < g.size(); ++i)
    if (dynamic[static_cast<size_t>(i)]) r.block(i, 0);
}

void check_path(const RiskMap& r, const PlanRequest& req, const PlanResult& res) {
  const Grid& g = r.grid();
  ASSERT_EQ(res.path.front().cell, req.start);
  ASSERT_EQ(res.path.back().cell, req.goal);
  double length = 0.0;
  for (size_t k = 1; k < res.path.size(); ++k) {
    const Cell a = res.path[k - 1].cell, b = res.path[k].cell;
    ASSERT_LE(std::max(std::abs(a.x - b.x), std::abs(a.y - b.y)), 1);
    ASSERT_FALSE(a == b);
    ASSERT_FALSE(r.blocked(g.index(b), 0)) << "enters a blocked cell";
    if (a.x != b.x && a.y != b.y) {
      ASSERT_TRUE(g.free({a.x, b.y}) && g.free({b.x, a.y}));
    }
    EXPECT_EQ(res.path[k].tick, req.t0 + static_cast<int>(k));
    length += move_cost(a, b);
  }
  EXPECT_NEAR(res.cost, length, 1e-9);
}

class DStarLiteAgainstAStar : public ::testing::TestWithParam<Connectivity> {};

TEST_P(DStarLiteAgainstAStar, EqualsAStarAfterEachOf1000Changes) {
  Rng rng(GetParam() == Connectivity::four ? 4 : 8);
  boost::random::bernoulli_distribution<double> static_cell(0.2), coin(0.5), move(0.06);
  boost::random::uniform_int_distribution<int> any(0, 40 * 30 - 1), near(-1, 1);
  Grid g(40, 30, GetParam());
  for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), static_cell(rng));
  const Cell goal{39, 29};
  Cell start{0, 0};
  g.set_blocked(start, false);
  g.set_blocked(goal, false);
  std::vector<std::uint8_t> dynamic(static_cast<size_t>(g.size()), 0);
  std::vector<int> blocked;  // the dynamic cells
  RiskMap r;
  build(g, dynamic, r);
  DStarLite dstar;
  AStar astar;
  PlanResult d, a;
  int found = 0, moves = 0;
  long long dstar_exp = 0, astar_exp = 0;
  for (int change = 0; change <= 1000; ++change) {
    const PlanRequest req{start, goal, change};
    dstar.solve(req, r, {}, d);
    astar.solve(req, r, {}, a);
    ASSERT_EQ(d.status, a.status) << "after change " << change;
    if (change > 0) {
      dstar_exp += d.stats.expansions;
      astar_exp += a.stats.expansions;
    }
    if (a.status == PlanStatus::found) {
      ++found;
      ASSERT_NEAR(d.cost, a.cost, 1e-9)
          << "after change " << change << " restarts " << dstar.restarts();
      check_path(r, req, d);
    }
    // The next change: a robot move along the plan, or a cell toggled.
    if (d.status == PlanStatus::found && d.path.size() > 2 && move(rng)) {
      start = d.path[1].cell;
      ++moves;
      continue;
    }
    if (!blocked.empty() && coin(rng)) {  // unblock one of the dynamic cells
      boost::random::uniform_int_distribution<size_t> pick(0, blocked.size() - 1);
      const size_t j = pick(rng);
      dynamic[static_cast<size_t>(blocked[j])] = 0;
      blocked[j] = blocked.back();
      blocked.pop_back();
    } else {  // block a cell, half of the time on or next to the path
      int cell = any(rng);
      if (d.status == PlanStatus::found && coin(rng)) {
        boost::random::uniform_int_distribution<size_t> along(0, d.path.size() - 1);
        const Cell c = d.path[along(rng)].cell;
        const Cell n{std::clamp(c.x + near(rng), 0, g.width() - 1),
                     std::clamp(c.y + near(rng), 0, g.height() - 1)};
        cell = g.index(n);
      }
      if (cell == g.index(goal) || dynamic[static_cast<size_t>(cell)]) continue;
      dynamic[static_cast<size_t>(cell)] = 1;
      blocked.push_back(cell);
    }
    build(g, dynamic, r);
  }
  EXPECT_GT(found, 500);
  EXPECT_GT(moves, 30);
  EXPECT_EQ(dstar.restarts(), 1) << "every change was repaired, none restarted";
  EXPECT_LT(dstar_exp, astar_exp) << "repairs expand fewer cells than searches from scratch";
  std::printf("1000 changes (%d robot moves): expansions D* Lite %lld, A* from scratch %lld\n",
              moves, dstar_exp, astar_exp);
}

INSTANTIATE_TEST_SUITE_P(Connectivity, DStarLiteAgainstAStar,
                         ::testing::Values(Connectivity::four, Connectivity::eight),
                         [](const auto& info) {
                           return info.param == Connectivity::four ? std::string("four")
                                                                   : std::string("eight");
                         });

TEST(DStarLite, RestartsOnANewGridOrGoal) {
  Grid g(10, 10), h(10, 10);
  h.set_blocked({5, 5}, true);
  RiskMap r;
  r.reset(g, 1);
  DStarLite dstar;
  PlanResult res;
  dstar.solve({{0, 0}, {9, 9}, 0}, r, {}, res);
  dstar.solve({{0, 0}, {9, 9}, 0}, r, {}, res);
  EXPECT_EQ(dstar.restarts(), 1);
  dstar.solve({{0, 0}, {9, 8}, 0}, r, {}, res);
  EXPECT_EQ(dstar.restarts(), 2);
  r.reset(h, 1);
  dstar.solve({{0, 0}, {9, 8}, 0}, r, {}, res);
  EXPECT_EQ(dstar.restarts(), 3);
  EXPECT_EQ(res.cost, 17.0);
}

TEST(DStarLite, ResumesAfterALimit) {
  Grid g(30, 30);
  for (int y = 0; y < 29; ++y) g.set_blocked({15, y}, true);
  RiskMap r;
  r.reset(g, 1);
  DStarLite dstar;
  AStar astar;
  PlanResult res, ref;
  astar.solve({{0, 0}, {29, 0}, 0}, r, {}, ref);
  dstar.solve({{0, 0}, {29, 0}, 0}, r, {.max_expansions = 10}, res);
  EXPECT_EQ(res.status, PlanStatus::limit_reached);
  int calls = 1;
  while (res.status == PlanStatus::limit_reached && calls < 1000) {
    dstar.solve({{0, 0}, {29, 0}, 0}, r, {.max_expansions = 10}, res);
    ++calls;
  }
  ASSERT_EQ(res.status, PlanStatus::found);
  EXPECT_GT(calls, 5);
  EXPECT_EQ(res.cost, ref.cost);
  EXPECT_EQ(dstar.restarts(), 1);
}

// D* Lite (restart_fraction `fraction`) against A* from scratch on a 50 x 40
// map with 20 % static cells, over `calls` calls: `change` sets the dynamic
// cells before each call, and the robot steps along the plan when
// `step(call)`. Equal status and cost after every call, D* Lite's path valid.
struct Agreement {
  int found = 0;
  long long restarts = 0;
};
Agreement against_astar(Connectivity conn, double fraction, std::uint64_t seed, int calls,
                        const std::function<void(int call, int goal, std::vector<std::uint8_t>&, Rng&)>& change,
                        const std::function<bool(int call)>& step) {
  Rng rng(seed);
  boost::random::bernoulli_distribution<double> static_cell(0.2);
  Grid g(50, 40, conn);
  for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), static_cell(rng));
  const Cell goal{49, 39};
  Cell start{0, 0};
  g.set_blocked(start, false);
  g.set_blocked(goal, false);
  std::vector<std::uint8_t> dynamic(static_cast<size_t>(g.size()), 0);
  RiskMap r;
  DStarLite dstar(fraction);
  AStar astar;
  PlanResult d, a;
  Agreement out;
  for (int call = 0; call < calls && !::testing::Test::HasFailure(); ++call) {
    change(call, g.index(goal), dynamic, rng);
    build(g, dynamic, r);
    const PlanRequest req{start, goal, call};
    dstar.solve(req, r, {}, d);
    astar.solve(req, r, {}, a);
    EXPECT_EQ(d.status, a.status) << "call " << call << " fraction " << fraction;
    if (a.status != PlanStatus::found || d.status != a.status) continue;
    ++out.found;
    EXPECT_NEAR(d.cost, a.cost, 1e-9) << "call " << call << " restarts " << dstar.restarts();
    check_path(r, req, d);
    if (d.path.size() > 2 && step(call)) start = d.path[1].cell;
  }
  out.restarts = dstar.restarts();
  return out;
}

// Many cells change per call (as when 200 obstacles move; here the dynamic
// cells are drawn afresh, 3 % of them, at every call): with
// restart_fraction 0 every call with a change searches afresh (the bucket
// search of a 4-connected restart, then repairs from its queue), with 1 every
// change is repaired; both equal A* after each change, and the restart
// count follows the fraction.
TEST(DStarLite, EqualsAStarWhetherItRestartsOrRepairs) {
  for (auto conn : {Connectivity::four, Connectivity::eight})
    for (double fraction : {0.0, 0.02, 1.0}) {
      boost::random::bernoulli_distribution<double> dyn(0.03);
      const Agreement r = against_astar(
          conn, fraction, 31, 60,
          [&](int, int goal, std::vector<std::uint8_t>& dynamic, Rng& rng) {
            for (int i = 0; i < static_cast<int>(dynamic.size()); ++i)  // about 6 % change per call
              dynamic[static_cast<size_t>(i)] = i != goal && dyn(rng);
          },
          [](int) { return true; });
      EXPECT_GT(r.found, 20);
      if (fraction == 0.0) {
        EXPECT_GT(r.restarts, 50);
      }
      if (fraction == 1.0) {
        EXPECT_EQ(r.restarts, 1);
      }
    }
}

// A cell whose rhs only a repair made finite (the corridor cell next to a
// goal-side cell that was blocked when the search settled it, then
// unblocked) must be reset by the next restart too: with a stale rhs (its
// distance to the old goal) the fresh search towards a new goal would not
// relax it, and the only corridor would look cut.
TEST(DStarLite, ARestartResetsWhatARepairTouched) {
  Grid g(100, 10, Connectivity::four);  // row 0 a corridor, the rest walls: 1000 cells
  for (int y = 1; y < 10; ++y)
    for (int x = 0; x < 100; ++x) g.set_blocked({x, y}, true);
  std::vector<std::uint8_t> dynamic(static_cast<size_t>(g.size()), 0);
  RiskMap r;
  DStarLite dstar(0.02);
  AStar astar;
  PlanResult d, a;
  dynamic[static_cast<size_t>(g.index({8, 0}))] = 1;  // call 1: the cell before the goal blocked
  build(g, dynamic, r);
  dstar.solve({{0, 0}, {9, 0}, 0}, r, {}, d);
  EXPECT_EQ(d.status, PlanStatus::no_path);
  dynamic[static_cast<size_t>(g.index({8, 0}))] = 0;  // call 2: one change, repaired
  build(g, dynamic, r);
  dstar.solve({{0, 0}, {9, 0}, 1}, r, {}, d);
  ASSERT_EQ(d.status, PlanStatus::found);
  EXPECT_EQ(d.cost, 9.0);
  EXPECT_EQ(dstar.restarts(), 1);
  dstar.solve({{0, 0}, {50, 0}, 2}, r, {}, d);  // call 3: a new goal, a restart
  astar.solve({{0, 0}, {50, 0}, 2}, r, {}, a);
  EXPECT_EQ(dstar.restarts(), 2);
  ASSERT_EQ(d.status, a.status);
  EXPECT_EQ(d.cost, 50.0);
}

// Repairs and restarts in turn (four calls with a few toggled cells, then
// one with the dynamic cells drawn afresh): a restart resets only the cells
// the search touched since the last one (touched_), so what the repairs
// wrote must not leak into the next fresh search. Equal to A* after each call.
TEST(DStarLite, RestartsAfterRepairsStartClean) {
  for (auto conn : {Connectivity::four, Connectivity::eight}) {
    boost::random::bernoulli_distribution<double> dyn(0.03);
    boost::random::uniform_int_distribution<int> any(0, 50 * 40 - 1);
    const Agreement r = against_astar(
        conn, 0.02, 47, 100,
        [&](int call, int goal, std::vector<std::uint8_t>& dynamic, Rng& rng) {
          if (call % 5 == 4) {
            for (int i = 0; i < static_cast<int>(dynamic.size()); ++i)
              dynamic[static_cast<size_t>(i)] = i != goal && dyn(rng);
            return;
          }
          for (int k = 0; k < 3; ++k) {
            const int i = any(rng);
            if (i != goal) dynamic[static_cast<size_t>(i)] ^= 1;
          }
        },
        [](int call) { return call % 7 == 0; });
    EXPECT_GT(r.found, 50);
    EXPECT_GE(r.restarts, 20);  // every fifth call
    EXPECT_LT(r.restarts, 60);  // the others repaired
  }
}

// The cells a fresh 4-connected search leaves open stay in its lists until
// the next call repairs (DStarLite::hand_over); a repair that lacked them
// would find a wrong or no value for the start and fall back to a restart.
// Here every call after the first repairs a few toggled cells (fraction 1),
// and the fresh search of the first call is the only one; over 20 maps.
TEST(DStarLite, RepairsAfterAFreshSearchNeedNoRestart) {
  boost::random::uniform_int_distribution<int> any(0, 50 * 40 - 1);
  long long found = 0, restarts = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const Agreement r = against_astar(
        Connectivity::four, 1.0, seed, 40,
        [&](int, int goal, std::vector<std::uint8_t>& dynamic, Rng& rng) {
          for (int k = 0; k < 3; ++k) {
            const int i = any(rng);
            if (i != goal) dynamic[static_cast<size_t>(i)] ^= 1;
          }
        },
        [](int) { return true; });
    found += r.found;
    restarts += r.restarts;
  }
  EXPECT_GT(found, 400);    // of 800 calls (some maps have no path)
  EXPECT_EQ(restarts, 20);  // one per map: its first call
}

}  // namespace
