// The `ompl` planner: success on open maps, validity of every returned step
// against the static grid and the predicted discs, reproducibility, and the
// validation of OMPL names. Work is bounded by iterations, never by time.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include <boost/random/bernoulli_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>

#include "core/error.hpp"
#include "core/random.hpp"
#include "planners/ompl_planner.hpp"
#include "tables.hpp"

using namespace foresight;
using namespace foresight::planners;

using foresight::testing::make_planner;

namespace {

std::unique_ptr<Planner> make(json j) {
  j["type"] = "ompl";
  return make_planner(j);
}

/// Radius of the disc the planner builds for N(m, C) with the default settings.
double disc_radius(const Mat2& c, double gate = 0.95, double obstacle = 0.5) {
  const double a = c(0, 0), b = c(0, 1), d = c(1, 1);
  const double lambda = 0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  return obstacle + std::sqrt(chi2_quantile(gate, 2) * lambda);
}

/// Every step: inside the grid, free, a 4- or 8-neighbour (as the grid says)
/// of the previous one without cutting a corner, one tick later; cost adds up.
void expect_executable(const Grid& g, const PlanRequest& req, const PlanResult& r) {
  ASSERT_FALSE(r.path.empty());
  EXPECT_EQ(r.path.front().cell, req.start);
  EXPECT_EQ(r.path.front().tick, req.t0);
  EXPECT_EQ(r.path.back().cell, req.goal);
  double cost = 0.0;
  for (size_t i = 1; i < r.path.size(); ++i) {
    const Cell a = r.path[i - 1].cell, b = r.path[i].cell;
    ASSERT_TRUE(g.free(b)) << "step " << i << " at (" << b.x << ", " << b.y << ")";
    EXPECT_EQ(r.path[i].tick, r.path[i - 1].tick + 1);
    const int dx = std::abs(b.x - a.x), dy = std::abs(b.y - a.y);
    ASSERT_LE(dx, 1);
    ASSERT_LE(dy, 1);
    ASSERT_EQ(dx + dy > 0, true) << "a wait at step " << i;
    if (dx + dy == 2) {
      ASSERT_EQ(g.connectivity(), Connectivity::eight);
      EXPECT_TRUE(g.free({b.x, a.y}) && g.free({a.x, b.y})) << "cuts a corner at step " << i;
    }
    cost += move_cost(a, b);
  }
  EXPECT_NEAR(r.cost, cost, 1e-9);
}

Grid open_map(Rng& rng, int w, int h, double density, Connectivity conn, Cell s, Cell t) {
  Grid g(w, h, conn);
  boost::random::bernoulli_distribution<double> b(density);
  for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), b(rng));
  g.set_blocked(s, false);
  g.set_blocked(t, false);
  return g;
}

/// Iteration budgets: RRTstar spends its whole budget optimising, and its
/// iterations (rewiring) cost far more than the others'.
long long budget(const std::string& algorithm, long long others, long long star = 600) {
  return algorithm == "RRTstar" ? star : others;
}

class OmplAlgorithms : public ::testing::TestWithParam<std::string> {};

TEST_P(OmplAlgorithms, ReachesTheGoalOnOpenMaps) {
  const long long iters = budget(GetParam(), 20000, 1500);
  auto planner = make({{"algorithm", GetParam()}, {"max_iterations", iters}});
  planner->seed(42);
  Rng rng(5);
  RiskMap risk;
  PlanResult r;
  int runs = 0, found = 0;
  for (int k = 0; k < 40; ++k) {
    const Cell s{1, 1}, t{38, 28};
    const Grid g = open_map(rng, 40, 30, 0.1, k % 2 ? Connectivity::eight : Connectivity::four, s, t);
    risk.reset(g, 1);
    const PlanRequest req{s, t, k};
    planner->solve(req, risk, {}, r);
    if (r.status == PlanStatus::no_path) continue;  // walled in by the random cells: not open
    ++runs;
    if (r.status != PlanStatus::found) {
      EXPECT_EQ(r.status, PlanStatus::limit_reached);
      EXPECT_TRUE(r.path.empty());
      continue;
    }
    ++found;
    expect_executable(g, req, r);
    EXPECT_GT(r.stats.expansions, 0);
    EXPECT_LE(r.stats.expansions, iters);
  }
  ASSERT_GE(runs, 30);
  EXPECT_GE(found, 0.95 * runs) << found << " of " << runs;
}

TEST_P(OmplAlgorithms, NeverEntersAPredictedDisc) {
  auto planner = make({{"algorithm", GetParam()}, {"max_iterations", budget(GetParam(), 20000)}});
  planner->seed(3);
  Rng rng(17);
  boost::random::uniform_int_distribution<int> ux(3, 36), uy(0, 29);
  RiskMap risk;
  Forecast f;
  PlanResult r;
  int found = 0;
  for (int k = 0; k < 20; ++k) {
    const Cell s{0, 15}, t{39, 15};
    const Grid g = open_map(rng, 40, 30, 0.05, k % 2 ? Connectivity::eight : Connectivity::four, s, t);
    // 12 obstacles, each predicted over 3 ticks with a growing covariance.
    f.reset(0, 12, 2);
    for (int i = 0; i < 12; ++i) {
      const Vec2 p(ux(rng), uy(rng));
      for (int j = 0; j <= 2; ++j) {
        f.mean(j, i) = p + Vec2(0.7 * j, 0.0);
        f.cov(j, i) = Mat2::Identity() * (0.05 + 0.1 * j);
      }
    }
    f.set_valid(11, false);  // untracked: blocks nothing
    risk.reset(g, 1, &f);
    const PlanRequest req{s, t, 0};
    planner->solve(req, risk, {}, r);
    if (r.status != PlanStatus::found) continue;
    ++found;
    expect_executable(g, req, r);
    for (size_t n = 1; n < r.path.size(); ++n) {
      const Vec2 c(r.path[n].cell.x, r.path[n].cell.y);
      for (int i = 0; i < 11; ++i)
        for (int j = 0; j <= 2; ++j)
          ASSERT_GT((c - f.mean(j, i)).norm(), disc_radius(f.cov(j, i)))
              << "step " << n << " inside disc of obstacle " << i << " tick " << j;
    }
  }
  EXPECT_GE(found, 15);
}

INSTANTIATE_TEST_SUITE_P(All, OmplAlgorithms,
                         ::testing::Values("RRT", "RRTstar", "RRTConnect", "PRM"));

TEST(Ompl, AGoalInsideADiscIsNoPath) {
  auto planner = make({});
  Grid g(20, 20);
  Forecast f;
  f.reset(0, 1, 0);
  f.mean(0, 0) = Vec2(15.2, 15.0);
  f.cov(0, 0) = Mat2::Identity() * 0.1;
  RiskMap risk;
  risk.reset(g, 1, &f);
  PlanResult r;
  planner->solve({{0, 0}, {15, 15}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::no_path);
  EXPECT_TRUE(r.path.empty());
}

// The discs take the risk model's gate unless the planner sets its own: an
// obstacle N((15, 13), I) two cells from the goal (15, 15) covers it with a
// 95 % gate (radius 0.5 + 2.45) and leaves it free with a 50 % one (0.5 + 1.18).
TEST(Ompl, TheDiscsTakeTheRiskModelsGate) {
  Grid g(20, 20);
  Forecast f;
  f.reset(0, 1, 0);
  f.mean(0, 0) = Vec2(15.0, 13.0);
  f.cov(0, 0) = Mat2::Identity();
  f.set_valid(0, true);
  ASSERT_GT(disc_radius(f.cov(0, 0), 0.95), 2.0);
  ASSERT_LT(disc_radius(f.cov(0, 0), 0.5), 2.0);
  auto swept = [&](double p) {
    return foresight::testing::planner_tables().risks.make(resolve_plugin(
        "risk", json{{"type", "swept"}, {"horizon", 0}, {"gate_probability", p}}, {"t", ""},
        foresight::testing::planner_tables().lookup()));
  };
  const auto solve = [&](const json& planner, double risk_gate) {
    RiskMap risk;
    swept(risk_gate)->build(g, f, risk);
    PlanResult r;
    make(planner)->solve({{0, 0}, {15, 15}, 0}, risk, {}, r);
    return r.status;
  };
  EXPECT_EQ(solve(json::object(), 0.95), PlanStatus::no_path);
  EXPECT_EQ(solve(json::object(), 0.5), PlanStatus::found);
  EXPECT_EQ(solve({{"gate_probability", 0.5}}, 0.95), PlanStatus::found);  // its own gate first
  EXPECT_EQ(solve({{"gate_probability", 0.95}}, 0.5), PlanStatus::no_path);
  // A map without a gate (snapshot, or none): 95 %.
  RiskMap plain;
  plain.reset(g, 1, &f);
  EXPECT_EQ(plain.gate(), 0.0);
  PlanResult r;
  make(json::object())->solve({{0, 0}, {15, 15}, 0}, plain, {}, r);
  EXPECT_EQ(r.status, PlanStatus::no_path);
}

TEST(Ompl, DiagonalSqueezeIsNoPath) {
  // Two blocked cells touching at a corner close the way, for 4 and 8 neighbours.
  auto planner = make({});
  for (auto conn : {Connectivity::four, Connectivity::eight}) {
    Grid g(2, 2, conn);
    g.set_blocked({1, 0}, true);
    g.set_blocked({0, 1}, true);
    RiskMap risk;
    risk.reset(g, 1);
    PlanResult r;
    planner->solve({{0, 0}, {1, 1}, 0}, risk, {}, r);
    EXPECT_EQ(r.status, PlanStatus::no_path);
  }
}

TEST(Ompl, EightConnectedPathsUseDiagonals) {
  auto planner = make({{"algorithm", "RRTConnect"}});
  planner->seed(1);
  Grid g(30, 30, Connectivity::eight);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  const PlanRequest req{{0, 0}, {29, 29}, 0};
  planner->solve(req, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  expect_executable(g, req, r);
  // The simplified continuous path on an empty map is the straight diagonal.
  EXPECT_NEAR(r.cost, 29 * kSqrt2, 1e-9);
}

struct Problem {
  Grid grid;
  PlanRequest req;
};

std::vector<Problem> problems() {
  std::vector<Problem> out;
  Rng rng(99);
  for (int k = 0; k < 8; ++k)
    out.push_back({open_map(rng, 40, 30, 0.15, Connectivity::four, {0, 0}, {39, 29}), {{0, 0}, {39, 29}, k}});
  return out;
}

std::vector<std::vector<Cell>> solve_all(const std::string& algorithm, std::uint64_t seed) {
  auto planner =
      make({{"algorithm", algorithm}, {"max_iterations", budget(algorithm, 3000)}, {"simplify", false}});
  planner->seed(seed);
  std::vector<std::vector<Cell>> paths;
  RiskMap risk;
  PlanResult r;
  for (const auto& p : problems()) {
    risk.reset(p.grid, 1);
    planner->solve(p.req, risk, {}, r);
    std::vector<Cell> cells;
    for (const auto& s : r.path) cells.push_back(s.cell);
    cells.push_back({static_cast<int>(r.status), -1});
    paths.push_back(cells);
  }
  return paths;
}

class OmplSeeded : public ::testing::TestWithParam<std::string> {};

TEST_P(OmplSeeded, SameSeedSamePathsAcrossInstancesAndThreads) {
  const auto a = solve_all(GetParam(), 7);
  EXPECT_EQ(a, solve_all(GetParam(), 7));
  // Two planners solving at once in two threads answer as one alone.
  std::vector<std::vector<Cell>> b, c;
  std::thread t1([&] { b = solve_all(GetParam(), 7); });
  std::thread t2([&] { c = solve_all(GetParam(), 8); });
  t1.join();
  t2.join();
  EXPECT_EQ(a, b);
  EXPECT_EQ(c, solve_all(GetParam(), 8));
  EXPECT_NE(a, c) << "another seed should give other paths";
}

TEST_P(OmplSeeded, ARepeatedCallRepeatsItsAnswer) {
  auto planner =
      make({{"algorithm", GetParam()}, {"max_iterations", budget(GetParam(), 3000, 1500)}, {"simplify", false}});
  planner->seed(5);
  const auto p = problems()[2];
  RiskMap risk;
  risk.reset(p.grid, 1);
  PlanResult r1, r2;
  planner->solve(p.req, risk, {}, r1);
  planner->solve(p.req, risk, {}, r2);
  ASSERT_EQ(r1.status, PlanStatus::found);
  ASSERT_EQ(r1.path.size(), r2.path.size());
  for (size_t i = 0; i < r1.path.size(); ++i) EXPECT_EQ(r1.path[i].cell, r2.path[i].cell);
  EXPECT_EQ(r1.stats.expansions, r2.stats.expansions);
}

// PRM is not reproducible (timed roadmap phases, a solution thread): not listed.
INSTANTIATE_TEST_SUITE_P(Reproducible, OmplSeeded, ::testing::Values("RRT", "RRTstar", "RRTConnect"));

TEST(Ompl, IterationLimitsAreRespected) {
  auto planner = make({{"algorithm", "RRT"}, {"max_iterations", 50}});
  Grid g(60, 60);
  for (int y = 0; y < 59; ++y) g.set_blocked({30, y}, true);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  planner->solve({{0, 0}, {59, 0}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::limit_reached);
  EXPECT_LE(r.stats.expansions, 50);
  planner->solve({{0, 0}, {59, 0}, 0}, risk, {.max_expansions = 10}, r);  // the smaller bound wins
  EXPECT_EQ(r.status, PlanStatus::limit_reached);
  EXPECT_LE(r.stats.expansions, 10);
}

TEST(Ompl, CapabilitiesSayContinuous) {
  EXPECT_TRUE(make({})->capabilities().continuous);
  EXPECT_FALSE(make({})->capabilities().timed);
  EXPECT_TRUE(make({{"algorithm", "RRTstar"}})->capabilities().anytime);
}

std::string validation_error(const json& j) {
  try {
    (void)resolve_plugin("planner", j, {"exp.json", "/methods/0/planner"}, foresight::testing::planner_tables().lookup());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(OmplValidation, NamesTheParameterAndThePointer) {
  EXPECT_EQ(validation_error({{"type", "ompl"}, {"algorithm", "RRTConnect"}, {"params", "range=3"}}), "");
  EXPECT_EQ(validation_error({{"type", "ompl"}, {"algorithm", "RRTstar"},
                              {"params", " range = 4 , goal_bias=0.1,rewire_factor=1.2"}}),
            "");
  EXPECT_EQ(validation_error({{"type", "ompl"}, {"algorithm", "PRM"}, {"params", "max_nearest_neighbors=8"}}), "");
  const std::string unknown =
      validation_error({{"type", "ompl"}, {"algorithm", "RRTConnect"}, {"params", "goal_bias=0.1"}});
  EXPECT_NE(unknown.find("exp.json: /methods/0/planner/params: unknown OMPL parameter 'goal_bias' of RRTConnect"),
            std::string::npos)
      << unknown;
  EXPECT_NE(validation_error({{"type", "ompl"}, {"params", "range"}}).find("is not name=value"), std::string::npos);
  EXPECT_NE(validation_error({{"type", "ompl"}, {"params", "range=1,,goal_bias=1"}}).find("empty entry"),
            std::string::npos);
  EXPECT_NE(validation_error({{"type", "ompl"}, {"algorithm", "RRT"}, {"params", "goal_bias=lots"}})
                .find("OMPL refuses goal_bias = \"lots\" for RRT"),
            std::string::npos);
  EXPECT_NE(validation_error({{"type", "ompl"}, {"algorithm", "BIT"}}).find("/methods/0/planner/algorithm"),
            std::string::npos);
}

TEST(OmplValidation, ParsesNameValueLists) {
  const auto l = parse_ompl_params(" range=5 ,goal_bias = 0.05,", {});
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0], (std::pair<std::string, std::string>{"range", "5"}));
  EXPECT_EQ(l[1], (std::pair<std::string, std::string>{"goal_bias", "0.05"}));
  EXPECT_TRUE(parse_ompl_params("", {}).empty());
}

}  // namespace

namespace {

// --- The time-aware variant ("timed": true) ---------------------------------------

// RRT with a strong goal bias: in (x, y, t) RRTConnect rarely joins its two
// trees (the nearest node of the other tree is often earlier in time), so
// it is the weaker choice here (measured: 32 of 40 on the moving-obstacle
// maps below against 37 of 40 for this setting, both at 20000 iterations).
const json kTimedRrt = {{"timed", true}, {"algorithm", "RRT"}, {"params", "goal_bias=0.3"}};

/// Every step of a timed plan: one tick apart, a wait or a 4-neighbour move,
/// free, outside every disc of its tick (the last tick beyond the horizon),
/// and not swapping with a predicted obstacle (outside the discs of the tick before).
void expect_timed_clear(const Grid& g, const Forecast& f, const PlanRequest& req, const PlanResult& r) {
  ASSERT_FALSE(r.path.empty());
  EXPECT_EQ(r.path.front().cell, req.start);
  EXPECT_EQ(r.path.back().cell, req.goal);
  double cost = 0.0;
  auto inside = [&](Cell c, int k) {
    k = std::min(k, f.horizon());
    for (int i = 0; i < f.count(); ++i)
      if (f.valid(i) && (Vec2(c.x, c.y) - f.mean(k, i)).norm() <= disc_radius(f.cov(k, i))) return true;
    return false;
  };
  for (size_t j = 1; j < r.path.size(); ++j) {
    const Cell a = r.path[j - 1].cell, b = r.path[j].cell;
    ASSERT_EQ(r.path[j].tick, r.path[j - 1].tick + 1);
    ASSERT_LE(std::abs(b.x - a.x) + std::abs(b.y - a.y), 1) << "step " << j;
    ASSERT_TRUE(g.free(b));
    const int k = r.path[j].tick - req.t0;
    EXPECT_FALSE(inside(b, k)) << "step " << j << " (" << b.x << ", " << b.y << ") tick " << k;
    if (!(a == b)) {
      EXPECT_FALSE(inside(b, k - 1)) << "swap at step " << j;
      cost += 1.0;
    }
  }
  EXPECT_NEAR(r.cost, cost, 1e-9);
}

TEST(OmplTimed, AvoidsAnObstacleCrossingItsWay) {
  // The robot goes from (0, 5) to (24, 5); an obstacle comes down column 12
  // and stands on the row the robot needs at ticks 12-13. The untimed planner
  // sees the whole sweep as a wall across the map; the timed one goes round
  // the obstacle in time (waits, or passes before or after it).
  Grid g(25, 11);
  Forecast f;
  f.reset(0, 1, 30);
  for (int k = 0; k <= 30; ++k) {
    f.mean(k, 0) = Vec2(12.0, -1.0 + 0.5 * k);
    f.cov(k, 0) = Mat2::Identity() * 0.02;
  }
  RiskMap risk;
  risk.reset(g, 1, &f);
  const PlanRequest req{{0, 5}, {24, 5}, 3};
  int found = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    auto planner = make(kTimedRrt);
    planner->seed(seed);
    PlanResult r;
    planner->solve(req, risk, {}, r);
    if (r.status != PlanStatus::found) continue;
    ++found;
    expect_timed_clear(g, f, req, r);
  }
  EXPECT_GE(found, 9);
}

TEST(OmplTimed, ReachesTheGoalAmongMovingObstacles) {
  Rng rng(23);
  boost::random::uniform_int_distribution<int> ux(4, 25), uy(0, 19), dir(0, 3);
  RiskMap risk;
  Forecast f;
  PlanResult r;
  auto planner = make(kTimedRrt);
  planner->seed(9);
  int found = 0;
  const int runs = 40;
  for (int n = 0; n < runs; ++n) {
    Grid g(30, 20);
    f.reset(0, 6, 20);
    // Obstacles whose discs never cover the start or the goal (the last
    // forecast holds beyond the horizon: a goal covered then is unreachable).
    for (int i = 0; i < 6;) {
      const Vec2 p(ux(rng), uy(rng));
      const int d = dir(rng);
      const Vec2 v = d == 0 ? Vec2(0.5, 0) : d == 1 ? Vec2(-0.5, 0) : d == 2 ? Vec2(0, 0.5) : Vec2(0, -0.5);
      bool clear = true;
      for (int k = 0; k <= 20; ++k) {
        f.mean(k, i) = p + k * v;
        f.cov(k, i) = Mat2::Identity() * (0.02 + 0.01 * k);
        for (const Vec2& end : {Vec2(0, 10), Vec2(29, 10)})
          clear = clear && (end - f.mean(k, i)).norm() > disc_radius(f.cov(k, i)) + 1.5;
      }
      i += clear;
    }
    risk.reset(g, 1, &f);
    const PlanRequest req{{0, 10}, {29, 10}, n};
    planner->solve(req, risk, {}, r);
    if (r.status != PlanStatus::found) {
      EXPECT_EQ(r.status, PlanStatus::limit_reached);
      continue;
    }
    ++found;
    expect_timed_clear(g, f, req, r);
  }
  // Measured: 37 of 40 (at 100000 iterations 38: the others may be infeasible).
  EXPECT_GE(found, 0.85 * runs) << found << " of " << runs;
}

TEST(OmplTimed, CapabilitiesAndValidation) {
  auto planner = make({{"timed", true}});
  EXPECT_TRUE(planner->capabilities().timed);
  EXPECT_TRUE(planner->capabilities().waits);
  EXPECT_TRUE(planner->capabilities().continuous);
  EXPECT_NE(validation_error({{"type", "ompl"}, {"timed", true}, {"algorithm", "PRM"}})
                .find("exp.json: /methods/0/planner/algorithm: PRM cannot plan with \"timed\""),
            std::string::npos);
}

}  // namespace
