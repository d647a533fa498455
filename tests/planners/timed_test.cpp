// The timed risk model, space-time A* and SIPP: known answers (head-on
// corridor, swap, a diagonal detour against a wait), agreement with A*
// without dynamic obstacles, and SIPP = space-time A* in cost (length +
// wait_cost per tick waited) on seeded random timed instances.
#include <gtest/gtest.h>

#include <cstdio>
#include <utility>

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

// Checks a timed path against the rules of planners/risk_models.hpp, and
// that its cost is its length plus wait_cost per tick waited.
void expect_valid_timed(const RiskMap& r, const PlanRequest& req, const PlanResult& res,
                        double wait_cost = 1.0) {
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
    length += a == b ? wait_cost : move_cost(a, b);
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
    // 10 along the corridor, 2 into and out of the niche, one tick waited there.
    EXPECT_NEAR(res.cost, 13.0, 1e-12);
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
    EXPECT_NEAR(res.cost, 6.0, 1e-12);  // 4 moves and 2 ticks waited (or moved)
  }
}

// 8-connected 3 x 2: an obstacle holds (1, 1) at ticks 0 and 1, then steps
// up to (1, 0) behind the robot. Going (0, 1) -> (2, 1) costs either a wait
// and two straight moves (2 + wait_cost) or a diagonal detour over (1, 0)
// (2 sqrt 2). Which is cheaper depends on wait_cost; the old tick cost took
// the detour (arrival 2) whatever a wait cost.
TEST(TimedPlannersWaitCost, DiagonalDetourAgainstWaiting) {
  Grid g(3, 2, Connectivity::eight);
  const Forecast f = exact_forecast({{{1, 1}, {1, 1}, {1, 0}}}, 2);
  RiskMap r;
  TimedRisk(Params(timed_params(2, "last"))).build(g, f, r);
  const PlanRequest req{{0, 1}, {2, 1}, 0};
  struct Case {
    double wait_cost, cost;
    size_t steps;
    Cell second;
  };
  const Case cases[] = {
      {1.0, 2 * kSqrt2, 3, {1, 0}},  // 3 > 2.83: the detour
      {0.5, 2.5, 4, {0, 1}},         // 2.5 < 2.83: wait, then straight
  };
  for (const Case& c : cases) {
    SpaceTimeAStar st(c.wait_cost);
    Sipp sipp(c.wait_cost);
    for (Planner* p : {static_cast<Planner*>(&st), static_cast<Planner*>(&sipp)}) {
      PlanResult res;
      p->solve(req, r, {}, res);
      expect_valid_timed(r, req, res, c.wait_cost);
      EXPECT_NEAR(res.cost, c.cost, 1e-12) << "wait_cost " << c.wait_cost;
      ASSERT_EQ(res.path.size(), c.steps) << "wait_cost " << c.wait_cost;
      EXPECT_EQ(res.path[1].cell, c.second) << "wait_cost " << c.wait_cost;
    }
  }
}

// A wait costs wait_cost: a robot held at its start for 3 ticks by an
// obstacle in the only way out pays 3 wait_cost on top of the length.
TEST(TimedPlannersWaitCost, WaitsAreCharged) {
  Grid g(4, 1);
  const Forecast f = exact_forecast({{{1, 0}, {1, 0}, {1, 0}, {1, 0}, {3, 0}}}, 4);
  RiskMap r;
  TimedRisk(Params(timed_params(4, "last"))).build(g, f, r);
  const PlanRequest req{{0, 0}, {2, 0}, 0};
  for (const double wc : {0.0, 0.25, 1.0, 7.0}) {
    SpaceTimeAStar st(wc);
    Sipp sipp(wc);
    for (Planner* p : {static_cast<Planner*>(&st), static_cast<Planner*>(&sipp)}) {
      PlanResult res;
      p->solve(req, r, {}, res);
      expect_valid_timed(r, req, res, wc);
      ASSERT_EQ(res.path.size(), 6u);  // (1, 0) is free from tick 4 on
      EXPECT_NEAR(res.cost, 2.0 + 3 * wc, 1e-12) << wc;
    }
  }
}

TEST_F(TimedPlanners, WithoutDynamicObstaclesSpaceTimeEqualsAStar) {
  Rng rng(2024);
  boost::random::bernoulli_distribution<double> b(0.3);
  AStar astar;
  RiskMap r;
  int found = 0;
  for (int k = 0; k < 200; ++k) {
    Grid g(20, 14, k % 2 ? Connectivity::eight : Connectivity::four);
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
    EXPECT_NEAR(a.cost, c.cost, 1e-9) << k;
    EXPECT_NEAR(a.cost, d.cost, 1e-9) << k;
    EXPECT_EQ(c.path.size(), a.path.size()) << "no waits without obstacles";
  }
  EXPECT_GT(found, 50);
}

// Seeded random timed instances: random static cells, obstacles moving along
// a row or a column (bouncing at the border), 4- and 8-connected, both
// beyond-horizon readings, wait costs 0, 0.25, 1 and 3. SIPP's cost equals
// space-time A*'s (both optimal for length + wait_cost per tick waited).
// A seeded random timed instance: a 6..14 x 6..14 grid (4- or
// 8-connected, 15 % static cells), 1..10 obstacles bouncing along an axis
// at 1..2 cells per tick, horizon 0..12, beyond "last" or "snapshot"; the
// query runs from (0, 0) to the far corner.
struct TimedInstance {
  Grid grid;
  Forecast forecast;
  json model;
  Cell start, goal;
};
TimedInstance random_timed_instance(Rng& rng) {
  boost::random::bernoulli_distribution<double> coin(0.5), static_cell(0.15);
  boost::random::uniform_int_distribution<int> size(6, 14), count(1, 10), hor(0, 12), speed(1, 2);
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
  Forecast f = exact_forecast(tracks, horizon);
  json model = timed_params(horizon, coin(rng) ? "last" : "snapshot");
  return {std::move(g), std::move(f), std::move(model), s, t};
}

TEST_F(TimedPlanners, SippEqualsSpaceTimeAStarOnRandomInstances) {
  Rng rng(77);
  boost::random::uniform_int_distribution<int> pick(0, 3);
  const double wait_costs[] = {0.0, 0.25, 1.0, 3.0};
  RiskMap r;
  int found = 0, none = 0, waited = 0;
  long long exp_st = 0, exp_sipp = 0;
  for (int k = 0; k < 400; ++k) {
    const TimedInstance in = random_timed_instance(rng);
    const Grid& g = in.grid;
    const Cell s = in.start, t = in.goal;
    TimedRisk(Params(in.model)).build(g, in.forecast, r);
    const PlanRequest req{s, t, 3};
    const double wc = wait_costs[pick(rng)];
    SpaceTimeAStar st_k(wc);
    Sipp sipp_k(wc);
    // The fixture's planners (wait_cost 1, memory reused over all 400
    // instances) must give the same cost as fresh ones.
    Planner& pa = wc == 1.0 ? static_cast<Planner&>(st) : st_k;
    Planner& pb = wc == 1.0 ? static_cast<Planner&>(sipp) : sipp_k;
    PlanResult a, b;
    pa.solve(req, r, {}, a);
    pb.solve(req, r, {}, b);
    ASSERT_EQ(a.status, b.status) << "instance " << k;
    if (a.status != PlanStatus::found) {
      EXPECT_EQ(a.status, PlanStatus::no_path);
      ++none;
      continue;
    }
    ++found;
    EXPECT_NEAR(a.cost, b.cost, 1e-9) << "instance " << k << ", wait_cost " << wc;
    expect_valid_timed(r, req, a, wc);
    expect_valid_timed(r, req, b, wc);
    for (size_t j = 1; j < a.path.size(); ++j)
      if (a.path[j].cell == a.path[j - 1].cell) {
        ++waited;
        break;
      }
    exp_st += a.stats.expansions;
    exp_sipp += b.stats.expansions;
  }
  EXPECT_GT(found, 150);
  EXPECT_GT(none, 0);
  EXPECT_GT(waited, 10);  // the instances do make the planners wait
  EXPECT_LT(exp_sipp, exp_st);
  std::printf(
      "400 instances: %d found (%d with waits), %d without a path; expansions: space-time A* "
      "%lld, SIPP %lld\n",
      found, waited, none, exp_st, exp_sipp);
}

// The held entry of moves::OpenList changes nothing but the work: pops
// come out in the order of a plain heap on (f, larger g, smaller node),
// over random pushes and pops with many ties in f and g.
TEST(OpenList, PopsInTheOrderOfAPlainHeap) {
  Rng rng(80);
  boost::random::uniform_int_distribution<int> small(0, 6), pushes(0, 3);
  moves::OpenList open;
  std::vector<moves::Entry> heap;
  std::uint32_t id = 0;
  int popped = 0, held_first = 0;
  for (int round = 0; round < 20000; ++round) {
    const int n = pushes(rng);
    for (int j = 0; j < n; ++j) {
      const double f = small(rng), g = std::min<double>(f, small(rng));
      const moves::Entry e{f, g, id++};
      open.push(e);
      heap.push_back(e);
      std::push_heap(heap.begin(), heap.end(), moves::later);
    }
    if (heap.empty()) {
      ASSERT_TRUE(open.empty());
      continue;
    }
    std::pop_heap(heap.begin(), heap.end(), moves::later);
    const moves::Entry want = heap.back();
    heap.pop_back();
    const moves::Entry got = open.pop();
    ASSERT_EQ(got.node, want.node) << "pop " << popped;
    held_first += n > 0 && got.node >= id - static_cast<std::uint32_t>(n);
    ++popped;
  }
  EXPECT_GT(popped, 10000);
  EXPECT_GT(held_first, 1000);  // the held entry was the one popped, often
  open.clear();
  EXPECT_TRUE(open.empty());
}

// moves::RowOf (A* and D* Lite take rows from it) equals the division for
// every index of every grid up to 64 x 64 and of a 4096 x 4096 grid, and at
// the first and last indices of every row of grids up to the int limit.
TEST(RowOf, EqualsTheDivision) {
  for (int w = 1; w <= 64; ++w)
    for (int h = 1; h <= 64; ++h) {
      const moves::RowOf row = moves::RowOf::of(w, w * h);
      for (int i = 0; i < w * h; ++i) ASSERT_EQ(row(i), i / w) << w << " x " << h << ", index " << i;
    }
  const moves::RowOf big = moves::RowOf::of(4096, 4096 * 4096);
  for (int i = 0; i < 4096 * 4096; ++i) ASSERT_EQ(big(i), i / 4096) << i;
  for (const auto& [w, h] : {std::pair{46340, 46340}, std::pair{3, 715827882}, std::pair{715827882, 3},
                            std::pair{65537, 32767}, std::pair{1, 2147483647}}) {
    const moves::RowOf row = moves::RowOf::of(w, w * h);
    for (long long yy = 0; yy < h; yy += 1 + h / 1000) {
      const int y = static_cast<int>(yy);
      ASSERT_EQ(row(y * w), y) << w << " x " << h;
      ASSERT_EQ(row(y * w + w - 1), y) << w << " x " << h;
    }
    ASSERT_EQ(row(w * h - 1), h - 1) << w << " x " << h;
  }
}

// A map built within the reach of the query's start (RiskMap::set_reach,
// as a trial builds it for these planners) leaves out obstacles the robot
// cannot meet, so both planners find what they find on the whole map, at
// the same cost. SIPP reads a layer only inside its dynamic box, which the
// reach shrinks (tests/bench/grid_planners_bench.cpp, BM_SippReach).
TEST(TimedPlannersWithinReach, CostsEqualThoseOnTheWholeMap) {
  Rng rng(78);
  RiskMap whole, near;
  int found = 0, smaller = 0;
  for (int k = 0; k < 300; ++k) {
    const TimedInstance in = random_timed_instance(rng);
    const TimedRisk model{Params(in.model)};
    model.build(in.grid, in.forecast, whole);
    near.set_reach(in.start);
    model.build(in.grid, in.forecast, near);
    int area_whole = 0, area_near = 0;
    for (int l = 0; l < whole.layers(); ++l) {
      const RiskMap::Box bw = whole.dynamic_box(l), bn = near.dynamic_box(l);
      if (!bw.empty()) area_whole += (bw.x1 - bw.x0 + 1) * (bw.y1 - bw.y0 + 1);
      if (!bn.empty()) area_near += (bn.x1 - bn.x0 + 1) * (bn.y1 - bn.y0 + 1);
    }
    smaller += area_near < area_whole;
    const PlanRequest req{in.start, in.goal, 0};
    SpaceTimeAStar st;
    Sipp sipp;
    PlanResult a, b, c, d;
    st.solve(req, whole, {}, a);
    sipp.solve(req, near, {}, b);
    sipp.solve(req, whole, {}, c);
    st.solve(req, near, {}, d);
    ASSERT_EQ(a.status, b.status) << "instance " << k;
    ASSERT_EQ(a.status, c.status) << "instance " << k;
    ASSERT_EQ(a.status, d.status) << "instance " << k;
    if (a.status != PlanStatus::found) continue;
    ++found;
    EXPECT_NEAR(a.cost, b.cost, 1e-9) << "instance " << k;
    EXPECT_NEAR(a.cost, c.cost, 1e-9) << "instance " << k;
    EXPECT_NEAR(a.cost, d.cost, 1e-9) << "instance " << k;
    expect_valid_timed(whole, req, b);  // the plans made within reach are valid on the whole map
    expect_valid_timed(whole, req, d);
  }
  EXPECT_GT(found, 100);
  EXPECT_GT(smaller, 100);  // the reach does shrink the boxes SIPP reads
}

// Outside its dynamic box a layer equals the static grid (what SIPP relies
// on to skip it): after gates, after single blocks, and after a rebuild
// over the same grid, which restores only the boxes.
TEST(RiskMapDynamicBox, OutsideItEveryLayerIsStatic) {
  Rng rng(79);
  RiskMap r;
  auto check = [&](const Grid& g, int k) {
    for (int l = 0; l < r.layers(); ++l) {
      const RiskMap::Box b = r.dynamic_box(l);
      for (int i = 0; i < g.size(); ++i) {
        const Cell c = g.cell(i);
        if (!b.contains(c.x, c.y)) {
          ASSERT_EQ(r.blocked(i, l), g.blocked(i)) << "instance " << k << ", layer " << l;
        }
      }
    }
  };
  int nonempty = 0;
  for (int k = 0; k < 200; ++k) {
    const TimedInstance in = random_timed_instance(rng);
    const TimedRisk model{Params(in.model)};
    model.build(in.grid, in.forecast, r);
    check(in.grid, k);
    boost::random::uniform_int_distribution<int> cell(0, in.grid.size() - 1), layer(0, r.layers() - 1);
    for (int j = 0; j < 3; ++j) r.block(cell(rng), layer(rng));
    check(in.grid, k);
    model.build(in.grid, in.forecast, r);  // the same grid: only the boxes are restored
    check(in.grid, k);
    nonempty += !r.dynamic_box(0).empty();
  }
  EXPECT_GT(nonempty, 100);
}

}  // namespace
