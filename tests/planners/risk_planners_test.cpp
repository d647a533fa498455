// Planners over probability layers: the risk-bounded search against brute
// force, SIPP against space-time A* under the risk cost, the chance
// constraint's guarantee, waits for a passing obstacle, A* with the risk
// cost, and the planner contract over the chance and risk_cost models.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <queue>

#include <boost/random/bernoulli_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/random.hpp"
#include "planners/grid_moves.hpp"
#include "planners/risk_bounded.hpp"
#include "planners/risk_models.hpp"
#include "planners/sipp.hpp"
#include "planners/spacetime_astar.hpp"
#include "tables.hpp"

using namespace foresight;
using namespace foresight::planners;
using foresight::testing::make_planner;

namespace {

std::unique_ptr<RiskModel> risk_model(const json& j) {
  const auto& t = foresight::testing::planner_tables();
  return t.risks.make(resolve_plugin("risk", j, {"t", ""}, t.lookup()));
}

// A random map with probability layers 0..L-1 and a free final layer L:
// p drawn from {0 (half the cells), 0.01 .. 0.4}, kept over runs of ticks,
// and a few dynamic blocked cells in layers 1..L-1.
void random_layers(Rng& rng, const Grid& g, int last, double block_share, RiskMap& m) {
  boost::random::uniform_real_distribution<double> u(0.0, 1.0);
  m.reset(g, last + 1);
  m.enable_probability();
  for (int i = 0; i < g.size(); ++i) {
    double p = 0.0;
    for (int k = 0; k < last; ++k) {
      if (k == 0 || u(rng) < 0.5) p = u(rng) < 0.5 ? 0.0 : 0.01 + 0.39 * u(rng);
      m.free_probability(k)[i] = static_cast<float>(1.0 - p);
      if (k >= 1 && u(rng) < block_share) m.block(i, k);
    }
  }
}

// Every path, enumerated: the least cost of a path from `s` to `t` whose
// summed step risk (p, or -log(1 - p)) stays <= budget, with the moves,
// conflicts and goal rule of space-time A*; beyond layer L (static, p = 0,
// cost 0) the rest is the static shortest path. +inf when there is none.
double brute_force(const RiskMap& m, Cell s, Cell t, double wait_cost, double budget, bool product) {
  const Grid& g = m.grid();
  const int last = m.layers() - 1, goal = g.index(t), n = g.size(), w = g.width();
  // Static distances to the goal (Dijkstra on the final layer).
  std::vector<double> dist(static_cast<size_t>(n), INFINITY);
  using Q = std::pair<double, int>;
  std::priority_queue<Q, std::vector<Q>, std::greater<>> q;
  dist[static_cast<size_t>(goal)] = 0.0;
  q.push({0.0, goal});
  while (!q.empty()) {
    const auto [d, a] = q.top();
    q.pop();
    if (d > dist[static_cast<size_t>(a)]) continue;
    for (int mv = 0; mv < moves::count(g); ++mv) {
      if (!moves::geometric(g, a % w, a / w, mv)) continue;
      const int b = a + moves::kDy[mv] * w + moves::kDx[mv];
      if (m.blocked(b, last)) continue;
      const double nd = d + moves::length(mv);
      if (nd < dist[static_cast<size_t>(b)]) dist[static_cast<size_t>(b)] = nd, q.push({nd, b});
    }
  }
  int goal_from = last + 1;
  if (!m.blocked(goal, std::max(last, 1))) {
    goal_from = std::max(last, 1);
    while (goal_from > 1 && !m.blocked(goal, goal_from - 1)) --goal_from;
  }
  double best = INFINITY;
  std::function<void(int, int, double, double)> dfs = [&](int a, int k, double c, double r) {
    if (a == goal && (k >= goal_from || k >= last)) return void(best = std::min(best, c));
    if (k >= last) return void(best = std::min(best, c + dist[static_cast<size_t>(a)]));
    auto go = [&](int b, double len) {
      if (!move_allowed(m, a, b, k)) return;
      const double p = m.probability(b, k + 1);
      const double nr = r + (product ? (p >= 1.0 ? INFINITY : -std::log1p(-p)) : p);
      if (nr > budget + 1e-12) return;
      dfs(b, k + 1, c + len + m.cost(b, k + 1), nr);
    };
    for (int mv = 0; mv < moves::count(g); ++mv)
      if (moves::geometric(g, a % w, a / w, mv) && !g.blocked(a + moves::kDy[mv] * w + moves::kDx[mv]))
        go(a + moves::kDy[mv] * w + moves::kDx[mv], moves::length(mv));
    go(a, wait_cost);
  };
  dfs(g.index(s), 0, 0.0, 0.0);
  return best;
}

TEST(RiskBounded, EqualsBruteForceOnSmallInstances) {
  Rng rng(2026);
  boost::random::uniform_real_distribution<double> u(0.0, 1.0);
  int found = 0, bounded_away = 0;
  for (int inst = 0; inst < 120; ++inst) {
    Grid g(4, 3, inst % 2 ? Connectivity::eight : Connectivity::four);
    for (int i = 0; i < g.size(); ++i)
      if (u(rng) < 0.15) g.set_blocked(g.cell(i), true);
    const Cell s{0, 0}, t{3, 2};
    g.set_blocked(s, false);
    g.set_blocked(t, false);
    RiskMap m;
    random_layers(rng, g, 5, 0.1, m);
    if (inst % 3 == 0) m.set_cost(RiskMap::CostForm::log, 2.0);  // the lambda term as well
    const bool product = inst % 4 == 1;
    const double bound = (inst % 5) * 0.1 + 0.02;
    const double wait = inst % 7 == 0 ? 0.5 : 1.0;
    RiskBounded planner(bound, product ? RiskBounded::Form::product : RiskBounded::Form::boole, wait);
    PlanResult r;
    planner.solve({s, t, 0}, m, {}, r);
    const double budget = product ? -std::log1p(-bound) : bound;
    const double want = brute_force(m, s, t, wait, budget, product);
    if (std::isinf(want)) {
      EXPECT_EQ(r.status, PlanStatus::no_path) << inst;
      continue;
    }
    ASSERT_EQ(r.status, PlanStatus::found) << inst;
    EXPECT_NEAR(r.cost, want, 1e-9) << inst;
    EXPECT_LE(r.risk, bound + 1e-9) << inst;
    ++found;
    // Without the bound the answer may be cheaper.
    const double free_cost = brute_force(m, s, t, wait, INFINITY, false);
    bounded_away += free_cost < want - 1e-9;
  }
  EXPECT_GT(found, 60);
  EXPECT_GT(bounded_away, 5);  // the bound did bind on some instances
}

TEST(RiskBounded, UnboundedEqualsSpaceTimeAStar) {
  Rng rng(77);
  for (int inst = 0; inst < 60; ++inst) {
    Grid g(12, 9, inst % 2 ? Connectivity::eight : Connectivity::four);
    RiskMap m;
    random_layers(rng, g, 7, 0.15, m);
    m.set_cost(RiskMap::CostForm::linear, 3.0);
    RiskBounded rb(1.0, RiskBounded::Form::boole);
    SpaceTimeAStar st;
    PlanResult a, b;
    rb.solve({{0, 0}, {11, 8}, 0}, m, {}, a);
    st.solve({{0, 0}, {11, 8}, 0}, m, {}, b);
    ASSERT_EQ(a.status, b.status) << inst;
    if (a.status == PlanStatus::found) {
      EXPECT_NEAR(a.cost, b.cost, 1e-9) << inst;
    }
  }
}

TEST(RiskCost, SippEqualsSpaceTimeAStar) {
  Rng rng(4242);
  int found = 0, waited = 0;
  for (int inst = 0; inst < 300; ++inst) {
    Grid g(14, 10, inst % 2 ? Connectivity::eight : Connectivity::four);
    boost::random::bernoulli_distribution<double> b(0.15);
    for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), b(rng));
    const Cell s{0, 0}, t{13, 9};
    g.set_blocked(s, false);
    g.set_blocked(t, false);
    RiskMap m;
    random_layers(rng, g, 2 + inst % 9, 0.1, m);
    m.set_cost(inst % 3 ? RiskMap::CostForm::log : RiskMap::CostForm::linear, 1.0 + (inst % 5) * 4.0);
    const double wait = (inst % 4) * 0.5;
    SpaceTimeAStar st(wait);
    Sipp sipp(wait);
    PlanResult a, c;
    st.solve({s, t, 3}, m, {}, a);
    sipp.solve({s, t, 3}, m, {}, c);
    ASSERT_EQ(a.status, c.status) << inst;
    if (a.status != PlanStatus::found) continue;
    ++found;
    EXPECT_NEAR(a.cost, c.cost, 1e-6) << inst;
    // SIPP's path is valid and its cost is what it says.
    double cost = 0.0;
    for (size_t k = 1; k < c.path.size(); ++k) {
      const int pa = g.index(c.path[k - 1].cell), pb = g.index(c.path[k].cell);
      ASSERT_TRUE(move_allowed(m, pa, pb, static_cast<int>(k) - 1)) << inst << " step " << k;
      cost += (pa == pb ? wait : move_cost(c.path[k - 1].cell, c.path[k].cell)) + m.cost(pb, static_cast<int>(k));
      waited += pa == pb;
    }
    EXPECT_NEAR(cost, c.cost, 1e-6) << inst;
  }
  EXPECT_GT(found, 150);
  EXPECT_GT(waited, 10);
}

// An obstacle crosses a corridor: with the risk cost the timed planners wait
// for it instead of walking into it; A* (no waits) pays the risk.
TEST(RiskCost, TimedPlannersWaitForAPassingObstacle) {
  Grid g(9, 3);
  for (int x = 0; x < 9; ++x)
    if (x != 4) g.set_blocked({x, 0}, true), g.set_blocked({x, 2}, true);
  // Obstacle moving down through column 4: rows 0, 1, 2 at ticks 3, 4, 5.
  Forecast f;
  f.reset(0, 1, 8);
  for (int k = 0; k <= 8; ++k) {
    f.mean(k, 0) = Vec2(4, -3 + k);
    f.cov(k, 0) = Mat2::Identity() * 0.04;
  }
  RiskMap m;
  risk_model(json{{"type", "risk_cost"}, {"horizon", 8}, {"lambda", 50.0}})->build(g, f, m);
  ASSERT_GT(m.probability(g.index(4, 1), 4), 0.9);
  for (const char* name : {"spacetime_astar", "sipp", "risk_bounded"}) {
    auto p = make_planner(json{{"type", name}});
    PlanResult r;
    p->solve({{0, 1}, {8, 1}, 0}, m, {}, r);
    ASSERT_EQ(r.status, PlanStatus::found) << name;
    EXPECT_GT(r.path.size(), 9u) << name;  // 8 moves and at least one wait
    EXPECT_LT(r.cost, 8 + 3 + 1.0) << name;
    for (size_t k = 0; k < r.path.size(); ++k)
      EXPECT_LT(m.probability(g.index(r.path[k].cell), static_cast<int>(k)), 0.02) << name << " " << k;
  }
  auto astar = make_planner("astar");
  PlanResult r;
  astar->solve({{0, 1}, {8, 1}, 0}, m, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  EXPECT_EQ(r.path.size(), 9u);
  EXPECT_GT(r.cost, 8.0 + 10.0);  // walks through (4, 1) at tick 4
}

TEST(RiskCost, AStarDetoursAroundARiskyCell) {
  // Two routes from (0,1) to (4,1): straight through (2,1), whose p = 0.5
  // at every tick, or around over row 0 / row 2 (2 moves longer).
  Grid g(5, 3);
  g.set_blocked({1, 2}, true);
  g.set_blocked({2, 2}, true);
  g.set_blocked({3, 2}, true);
  Forecast f;
  f.reset(0, 1, 3);
  for (int k = 0; k <= 3; ++k) {
    f.mean(k, 0) = Vec2(2, 1);
    f.cov(k, 0) = Mat2::Identity() * 0.1;  // mass in (2,1) ~ 0.88
  }
  RiskMap m;
  for (double lambda : {0.1, 10.0}) {
    risk_model(json{{"type", "risk_cost"}, {"horizon", 3}, {"lambda", lambda}})->build(g, f, m);
    auto astar = make_planner("astar");
    PlanResult r;
    astar->solve({{0, 1}, {4, 1}, 0}, m, {}, r);
    ASSERT_EQ(r.status, PlanStatus::found);
    bool through = false;
    for (const auto& s : r.path) through |= s.cell == Cell{2, 1};
    EXPECT_EQ(through, lambda < 1.0) << lambda;
    double cost = 0.0;
    for (size_t k = 1; k < r.path.size(); ++k)
      cost += 1.0 + m.cost(g.index(r.path[k].cell), static_cast<int>(k));
    EXPECT_NEAR(cost, r.cost, 1e-9);
  }
}

// Random worlds with moving Gaussian obstacles.
Forecast random_forecast(Rng& rng, const Grid& g, int count, int horizon) {
  boost::random::uniform_real_distribution<double> u(0.0, 1.0);
  Forecast f;
  f.reset(0, count, horizon);
  for (int i = 0; i < count; ++i) {
    const Vec2 p(u(rng) * (g.width() - 1), u(rng) * (g.height() - 1));
    const Vec2 v(u(rng) * 2 - 1, u(rng) * 2 - 1);
    const double s0 = 0.1 + 0.3 * u(rng), rho = u(rng) < 0.5 ? 0.0 : 0.8 * u(rng) - 0.4;
    for (int k = 0; k <= horizon; ++k) {
      const double s = s0 + 0.15 * k;
      f.mean(k, i) = p + k * v;
      f.cov(k, i) << s * s, rho * s * s, rho * s * s, s * s;
    }
  }
  return f;
}

TEST(ChanceConstraint, NoPlanEntersACellAboveEpsilon) {
  Rng rng(31);
  const double eps = 0.05;
  auto model = risk_model(json{{"type", "chance"}, {"horizon", 6}, {"epsilon", eps}});
  int checked = 0;
  for (int inst = 0; inst < 40; ++inst) {
    Grid g(20, 15, inst % 2 ? Connectivity::eight : Connectivity::four);
    const Forecast f = random_forecast(rng, g, 12, 6);
    RiskMap m;
    model->build(g, f, m);
    for (const char* name : {"astar", "spacetime_astar", "sipp", "risk_bounded"}) {
      auto p = make_planner(json{{"type", name}});
      PlanResult r;
      const Cell s{0, 0}, t{19, 14};
      if (m.probability(g.index(s), 0) > 0 || m.blocked(g.index(t), 100)) continue;
      p->solve({s, t, 0}, m, {}, r);
      if (r.status != PlanStatus::found) continue;
      for (size_t k = 1; k < r.path.size(); ++k) {
        EXPECT_LE(m.probability(g.index(r.path[k].cell), static_cast<int>(k)), eps + 1e-6)
            << name << " instance " << inst << " step " << k;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

// The planner contract (tests/planners/contract_test.cpp) over maps of the
// new models: every registered planner answers with a valid status, and a
// found path is connected, starts and ends where asked, and for a timed
// planner never enters a cell blocked at its tick.
class PlannersOverProbabilityModels : public ::testing::TestWithParam<std::string> {};

TEST_P(PlannersOverProbabilityModels, FindValidPathsOrSayWhyNot) {
  Rng rng(9);
  for (const json& model : {json{{"type", "chance"}, {"horizon", 5}, {"epsilon", 0.1}},
                            json{{"type", "risk_cost"}, {"horizon", 5}, {"lambda", 20.0}},
                            json{{"type", "chance"}, {"horizon", 3}, {"beyond", "decay"}, {"beyond_ticks", 3}},
                            json{{"type", "risk_cost"}, {"horizon", 3}, {"beyond", "last"}, {"form", "linear"}}}) {
    auto rm = risk_model(model);
    // risk_bounded with a loose budget (its default 0.05 rarely fits these crowded maps).
    auto planner = make_planner(GetParam() == "risk_bounded" ? json{{"type", GetParam()}, {"bound", 0.9}}
                                                              : json{{"type", GetParam()}});
    int found = 0;
    for (int inst = 0; inst < 12; ++inst) {
      Grid g(16, 12, inst % 2 ? Connectivity::eight : Connectivity::four);
      const Forecast f = random_forecast(rng, g, 6, rm->horizon());
      RiskMap m;
      rm->build(g, f, m);
      PlanResult r;
      planner->solve({{0, 0}, {15, 11}, 0}, m, {.max_expansions = 200000}, r);
      ASSERT_TRUE(r.status == PlanStatus::found || r.status == PlanStatus::no_path ||
                  r.status == PlanStatus::invalid_start || r.status == PlanStatus::limit_reached)
          << status_name(r.status);
      if (r.status != PlanStatus::found) {
        EXPECT_TRUE(r.path.empty());
        continue;
      }
      ++found;
      EXPECT_EQ(r.path.front().cell, (Cell{0, 0}));
      EXPECT_EQ(r.path.back().cell, (Cell{15, 11}));
      EXPECT_GE(r.cost, 0.0);
      for (size_t k = 1; k < r.path.size(); ++k) {
        EXPECT_LE(std::abs(r.path[k].cell.x - r.path[k - 1].cell.x), 1);
        EXPECT_LE(std::abs(r.path[k].cell.y - r.path[k - 1].cell.y), 1);
        EXPECT_TRUE(g.free(r.path[k].cell));
        if (planner->capabilities().timed && GetParam() != "ompl") {
          EXPECT_FALSE(m.blocked(g.index(r.path[k].cell), r.path[k].tick)) << GetParam() << " step " << k;
        }
      }
    }
    if (GetParam() != "ompl") {
      EXPECT_GT(found, 0) << GetParam() << " " << model.dump();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Registered, PlannersOverProbabilityModels,
                         ::testing::ValuesIn(foresight::testing::planner_names()),
                         [](const auto& info) { return info.param; });

}  // namespace
