// The timed risk model, space-time A* and SIPP: known answers (head-on
// corridor, swap), agreement with A* without dynamic obstacles, and SIPP =
// space-time A* on seeded random timed instances.
#include <gtest/gtest.h>

#include <cstdio>

#include <boost/random/bernoulli_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>

#include "core/random.hpp"
#include "planners/astar.hpp"
#include "planners/risk_models.hpp"
#include "planners/sipp.hpp"
#include "planners/spacetime_astar.hpp"

using namespace foresight;
using namespace foresight::planners;

namespace {

json timed_params(int horizon, const std::string& beyond) {
  return {{"horizon", horizon}, {"gate_probability", 0.95}, {"max_radius", 10}, {"beyond", beyond}};
}

// Obstacles given by their cell at each tick 0..H, with no uncertainty: the
// gate is the mean's cell alone.
Forecast exact_forecast(const std::vector<std::vector<Cell>>& tracks, int horizon) {
  Forecast f;
  f.reset(0, static_cast<int>(tracks.size()), horizon);
  for (size_t i = 0; i < tracks.size(); ++i)
    for (int k = 0; k <= horizon; ++k) {
      const Cell c = tracks[i][static_cast<size_t>(std::min<int>(k, int(tracks[i].size()) - 1))];
      f.mean(k, int(i)) = Vec2(c.x, c.y);
      f.cov(k, int(i)).setZero();
    }
  return f;
}

// Checks a timed path against the rules of planners/risk_models.hpp.
void expect_valid_timed(const RiskMap& r, const PlanRequest& req, const PlanResult& res) {
  const Grid& g = r.grid();
  ASSERT_EQ(res.status, PlanStatus::found);
  ASSERT_FALSE(res.path.empty());
  EXPECT_EQ(res.path.front().cell, req.start);
  EXPECT_EQ(res.path.back().cell, req.goal);
  double length = 0.0;
  for (size_t k = 0; k < res.path.size(); ++k) {
    EXPECT_EQ(res.path[k].tick, req.t0 + static_cast<int>(k));
    EXPECT_TRUE(g.free(res.path[k].cell));
    if (k == 0) continue;
    const Cell a = res.path[k - 1].cell, b = res.path[k].cell;
    const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
    ASSERT_LE(std::max(dx, dy), 1);
    if (g.connectivity() == Connectivity::four) {
      ASSERT_LE(dx + dy, 1);
    }
    if (dx && dy) {
      EXPECT_TRUE(g.free({a.x, b.y}) && g.free({b.x, a.y})) << "corner cut";
    }
    EXPECT_TRUE(move_allowed(r, g.index(a), g.index(b), static_cast<int>(k) - 1))
        << "conflict moving to (" << b.x << ", " << b.y << ") at tick " << k;
    if (!(a == b)) length += move_cost(a, b);
  }
  EXPECT_NEAR(res.cost, length, 1e-9);
  // The robot can stay at the goal from its arrival on.
  const int arrival = static_cast<int>(res.path.size()) - 1;
  if (arrival > 0) {
    for (int k = arrival; k <= r.layers(); ++k) EXPECT_FALSE(r.blocked(g.index(req.goal), k));
  }
}

TEST(TimedRisk, LayerKHoldsTickK) {
  Grid g(10, 3);
  const Forecast f = exact_forecast({{{0, 1}, {1, 1}, {2, 1}, {3, 1}}}, 3);
  RiskMap r;
  TimedRisk(Params(timed_params(3, "last"))).build(g, f, r);
  ASSERT_EQ(r.layers(), 4);
  for (int k = 0; k <= 3; ++k)
    for (int x = 0; x < 10; ++x) EXPECT_EQ(r.blocked(g.index(x, 1), k), x == k) << x << " " << k;
  EXPECT_TRUE(r.blocked(g.index(3, 1), 9));  // beyond: the last layer
  TimedRisk(Params(timed_params(3, "snapshot"))).build(g, f, r);
  ASSERT_EQ(r.layers(), 5);
  EXPECT_TRUE(r.blocked(g.index(0, 1), 9));  // beyond: the current estimate
  EXPECT_FALSE(r.blocked(g.index(3, 1), 9));
  EXPECT_TRUE(r.blocked(g.index(3, 1), 3));
  // The horizon is capped by the forecast's.
  TimedRisk(Params(timed_params(8, "last"))).build(g, f, r);
  EXPECT_EQ(r.layers(), 4);
}

TEST(TimedRisk, SwapRule) {
  Grid g(3, 1);
  const Forecast f = exact_forecast({{{1, 0}, {0, 0}}}, 1);
  RiskMap r;
  TimedRisk(Params(timed_params(1, "last"))).build(g, f, r);
  EXPECT_FALSE(move_allowed(r, 0, 1, 0));  // the obstacle comes 1 -> 0: a swap
  EXPECT_FALSE(move_allowed(r, 0, 0, 0));  // waiting: it arrives on us
  EXPECT_TRUE(move_allowed(r, 1, 2, 0));
  EXPECT_FALSE(move_allowed(r, 2, 0, 0));  // a vertex conflict
}

class TimedPlanners : public ::testing::Test {
 protected:
  SpaceTimeAStar st;
  Sipp sipp;
};

// A corridor with one niche; an obstacle comes head-on. The robot has to step
// into the niche at (4, 0), wait until the obstacle has passed, and come out.
TEST_F(TimedPlanners, HeadOnInACorridorWaitsInTheNiche) {
  Grid g(11, 3);
  for (int x = 0; x < 11; ++x) {
    g.set_blocked({x, 0}, x != 4);
    g.set_blocked({x, 2}, true);
  }
  std::vector<Cell> track;
  for (int k = 0; k <= 12; ++k) track.push_back({std::max(10 - k, 0), 1});
  const Forecast f = exact_forecast({track}, 12);
  RiskMap r;
  TimedRisk(Params(timed_params(12, "last"))).build(g, f, r);
  const PlanRequest req{{0, 1}, {10, 1}, 0};
  for (Planner* p : {static_cast<Planner*>(&st), static_cast<Planner*>(&sipp)}) {
    PlanResult res;
    p->solve(req, r, {}, res);
    expect_valid_timed(r, req, res);
    // In the niche while the obstacle passes x = 4 at tick 6, out at 7, then 6 moves.
    ASSERT_EQ(res.path.size(), 14u);
    EXPECT_EQ(res.path[6].cell, (Cell{4, 0}));
    EXPECT_EQ(res.cost, 12.0);  // 10 along the corridor and 2 into and out of the niche
  }
}

// The obstacle at (1, 0) moves onto the robot's cell (0, 0): going right
// would swap with it, waiting would be hit; the robot steps down and around.
TEST_F(TimedPlanners, SwapIsAvoided) {
  Grid g(3, 2);
  const Forecast f = exact_forecast({{{1, 0}, {0, 0}}}, 4);
  RiskMap r;
  TimedRisk(Params(timed_params(4, "last"))).build(g, f, r);
  const PlanRequest req{{0, 0}, {2, 0}, 5};
  for (Planner* p : {static_cast<Planner*>(&st), static_cast<Planner*>(&sipp)}) {
    PlanResult res;
    p->solve(req, r, {}, res);
    expect_valid_timed(r, req, res);
    ASSERT_EQ(res.path.size(), 5u);  // arrival at tick 4, not 2
    EXPECT_EQ(res.path[1].cell, (Cell{0, 1}));
    EXPECT_EQ(res.path.back().tick, 9);
  }
}

// Head-on in a corridor without a niche: no way past, for either planner.
TEST_F(TimedPlanners, HeadOnWithoutRoomIsNoPath) {
  Grid g(6, 1);
  std::vector<Cell> track;
  for (int k = 0; k <= 8; ++k) track.push_back({std::max(5 - k, 1), 0});
  const Forecast f = exact_forecast({track}, 8);
  RiskMap r;
  TimedRisk(Params(timed_params(8, "last"))).build(g, f, r);
  PlanResult res;
  st.solve({{0, 0}, {5, 0}, 0}, r, {}, res);
  EXPECT_EQ(res.status, PlanStatus::no_path);
  sipp.solve({{0, 0}, {5, 0}, 0}, r, {}, res);
  EXPECT_EQ(res.status, PlanStatus::no_path);
}

// The goal is occupied until tick 6: both planners arrive exactly then.
TEST_F(TimedPlanners, GoalIsReachedOnlyWhenItStaysFree) {
  Grid g(5, 5);
  const Forecast f = exact_forecast({{{4, 4}, {4, 4}, {4, 4}, {4, 4}, {4, 4}, {4, 4}, {3, 3}}}, 8);
  RiskMap r;
  TimedRisk(Params(timed_params(8, "last"))).build(g, f, r);
  const PlanRequest req{{0, 4}, {4, 4}, 0};
  for (Planner* p : {static_cast<Planner*>(&st), static_cast<Planner*>(&sipp)}) {
    PlanResult res;
    p->solve(req, r, {}, res);
    expect_valid_timed(r, req, res);
    EXPECT_EQ(res.path.size(), 7u);
  }
}

TEST_F(TimedPlanners, WithoutDynamicObstaclesSpaceTimeEqualsAStar) {
  Rng rng(2024);
  boost::random::bernoulli_distribution<double> b(0.3);
  AStar astar;
  RiskMap r;
  int found = 0;
  for (int k = 0; k < 200; ++k) {
    Grid g(20, 14);
    for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), b(rng));
    const Cell s{0, 0}, t{19, 13};
    g.set_blocked(s, false);
    g.set_blocked(t, false);
    r.reset(g, 1 + k % 5);  // static layers only, 1 to 5 of them
    PlanResult a, c, d;
    astar.solve({s, t, 0}, r, {}, a);
    st.solve({s, t, 0}, r, {}, c);
    sipp.solve({s, t, 0}, r, {}, d);
    ASSERT_EQ(a.status, c.status) << k;
    ASSERT_EQ(a.status, d.status) << k;
    if (a.status != PlanStatus::found) continue;
    ++found;
    EXPECT_EQ(a.cost, c.cost) << k;
    EXPECT_EQ(a.cost, d.cost) << k;
    EXPECT_EQ(c.path.size(), a.path.size()) << "no waits without obstacles";
  }
  EXPECT_GT(found, 50);
}

// Seeded random timed instances: random static cells, obstacles moving along
// a row or a column (bouncing at the border), 4- and 8-connected, both
// beyond-horizon readings. SIPP's arrival tick equals space-time A*'s.
TEST_F(TimedPlanners, SippEqualsSpaceTimeAStarOnRandomInstances) {
  Rng rng(77);
  boost::random::bernoulli_distribution<double> coin(0.5), static_cell(0.15);
  boost::random::uniform_int_distribution<int> size(6, 14), count(1, 10), hor(0, 12), speed(1, 2);
  RiskMap r;
  int found = 0, none = 0;
  long long exp_st = 0, exp_sipp = 0;
  for (int k = 0; k < 400; ++k) {
    const int w = size(rng), h = size(rng);
    Grid g(w, h, coin(rng) ? Connectivity::eight : Connectivity::four);
    for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), static_cell(rng));
    const Cell s{0, 0}, t{w - 1, h - 1};
    g.set_blocked(s, false);
    g.set_blocked(t, false);
    const int horizon = hor(rng);
    std::vector<std::vector<Cell>> tracks(static_cast<size_t>(count(rng)));
    for (auto& tr : tracks) {
      boost::random::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1);
      int x = ux(rng), y = uy(rng), v = speed(rng) * (coin(rng) ? 1 : -1);
      const bool along_x = coin(rng);
      for (int j = 0; j <= horizon; ++j) {
        tr.push_back({x, y});
        int& p = along_x ? x : y;
        const int lim = (along_x ? w : h) - 1;
        p += v;
        if (p < 0 || p > lim) {
          v = -v;
          p = std::clamp(p, 0, lim);
        }
      }
    }
    const Forecast f = exact_forecast(tracks, horizon);
    TimedRisk(Params(timed_params(horizon, coin(rng) ? "last" : "snapshot"))).build(g, f, r);
    const PlanRequest req{s, t, 3};
    PlanResult a, b;
    st.solve(req, r, {}, a);
    sipp.solve(req, r, {}, b);
    ASSERT_EQ(a.status, b.status) << "instance " << k;
    if (a.status != PlanStatus::found) {
      EXPECT_EQ(a.status, PlanStatus::no_path);
      ++none;
      continue;
    }
    ++found;
    ASSERT_EQ(a.path.size(), b.path.size()) << "instance " << k;
    expect_valid_timed(r, req, a);
    expect_valid_timed(r, req, b);
    exp_st += a.stats.expansions;
    exp_sipp += b.stats.expansions;
  }
  EXPECT_GT(found, 150);
  EXPECT_GT(none, 0);
  EXPECT_LT(exp_sipp, exp_st);
  std::printf(
      "400 instances: %d found, %d without a path; expansions: space-time A* %lld, SIPP %lld\n",
      found, none, exp_st, exp_sipp);
}

}  // namespace
