// Risk models and replanning policies: known answers.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/LU>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/random.hpp"
#include "core/registry.hpp"
#include "planners/planner.hpp"
#include "planners/replan.hpp"
#include "planners/risk_models.hpp"
#include "tables.hpp"

using namespace foresight;
using namespace foresight::planners;

namespace {

struct Tables : foresight::testing::PlannerTables {
  std::unique_ptr<RiskModel> risk(const json& j) const {
    return risks.make(resolve_plugin("risk", j, {"t", ""}, lookup()));
  }
};

int blocked_in(const RiskMap& m, int layer) { return m.dynamic_blocked(layer); }

TEST(RiskMap, GateCoversCellsInsideTheEllipse) {
  Grid g(21, 21);
  RiskMap m;
  m.reset(g, 1);
  // Isotropic, std 1 cell: gamma = 5.99 -> radius 2.45: cells with dx^2+dy^2 <= 5.99
  // around (10, 10): 21 cells (|d|<=2 square minus the 4 corners (8 > 5.99)).
  m.block_gate(Vec2(10, 10), Mat2::Identity(), chi2_quantile(0.95, 2), 10, 0);
  EXPECT_EQ(blocked_in(m, 0), 21);
  EXPECT_TRUE(m.blocked(g.index(12, 10), 0));
  EXPECT_FALSE(m.blocked(g.index(12, 12), 0));
  // A tiny covariance still covers the cell of the mean.
  RiskMap t;
  t.reset(g, 1);
  t.block_gate(Vec2(3.4, 4.6), Mat2::Identity() * 1e-8, chi2_quantile(0.95, 2), 10, 0);
  EXPECT_EQ(blocked_in(t, 0), 1);
  EXPECT_TRUE(t.blocked(g.index(3, 5), 0));
  // Elongated along x (var 4 vs 0.01): a horizontal bar.
  RiskMap e;
  e.reset(g, 1);
  Mat2 c;
  c << 4.0, 0.0, 0.0, 0.01;
  e.block_gate(Vec2(10, 10), c, chi2_quantile(0.95, 2), 10, 0);
  EXPECT_TRUE(e.blocked(g.index(14, 10), 0));  // 16/4 = 4 <= 5.99
  EXPECT_FALSE(e.blocked(g.index(10, 11), 0));
  // The radius cap.
  RiskMap r;
  r.reset(g, 1);
  r.block_gate(Vec2(10, 10), Mat2::Identity() * 100.0, chi2_quantile(0.95, 2), 1, 0);
  EXPECT_EQ(blocked_in(r, 0), 9);
}

// static_only(): true after reset(), false once any layer holds a cell
// beyond the static ones (or a copy of such a layer), true again after reset().
TEST(RiskMap, StaticOnlyUntilALayerChanges) {
  Grid g(10, 10);
  g.set_blocked({2, 2}, true);
  RiskMap m;
  m.reset(g, 3);
  EXPECT_TRUE(m.static_only());
  m.block(g.index(5, 5), 2);
  EXPECT_FALSE(m.static_only());
  m.reset(g, 3);
  EXPECT_TRUE(m.static_only());
  EXPECT_FALSE(m.blocked(g.index(5, 5), 2));
  m.block_gate(Vec2(4, 4), Mat2::Identity(), chi2_quantile(0.95, 2), 3, 0, 1);
  EXPECT_FALSE(m.static_only());
  m.reset(g, 3);
  m.block(g.index(6, 6), 1);
  m.copy_layer(1, 0);
  EXPECT_FALSE(m.dynamic_box(0).empty());
  EXPECT_FALSE(m.static_only());
}

TEST(RiskMap, RowRunsEqualTheCellByCellTest) {
  // The row-run fill against the definition, on seeded random gates.
  Grid g(40, 30);
  RiskMap m;
  Rng rng(99);
  boost::random::uniform_real_distribution<double> pos(-3.0, 43.0), sd(0.05, 4.0), rho(-0.95, 0.95);
  int covered = 0;
  for (int k = 0; k < 300; ++k) {
    const Vec2 mean(pos(rng), pos(rng) * 0.75);
    const double sx = sd(rng), sy = sd(rng), r = rho(rng);
    Mat2 c;
    c << sx * sx, r * sx * sy, r * sx * sy, sy * sy;
    const double gamma = chi2_quantile(0.9, 2);
    m.reset(g, 2);
    m.block_gate(mean, c, gamma, 6, 0, 2);
    const Mat2 inv = c.inverse();
    const Cell mc = cell_of(mean);
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) {
        const Vec2 d = Vec2(x, y) - mean;
        const double q = d.dot(inv * d);
        const bool in_box = std::abs(d.x()) <= std::min(std::sqrt(gamma * c(0, 0)), 6.0) &&
                            std::abs(d.y()) <= std::min(std::sqrt(gamma * c(1, 1)), 6.0);
        const bool want = (q <= gamma && in_box) || (Cell{x, y} == mc);
        const bool got = m.blocked(g.index(x, y), 0);
        if (std::abs(q - gamma) > 1e-9) {  // exactly on the boundary, rounding decides
          EXPECT_EQ(got, want) << k << " at " << x << "," << y;
        }
        EXPECT_EQ(got, m.blocked(g.index(x, y), 1));
        covered += got;
      }
  }
  EXPECT_GT(covered, 1000);
}

TEST(RiskMap, StaticCellsAreBlockedInEveryLayerAndLookupsClamp) {
  Grid g(3, 1);
  g.set_blocked({0, 0}, true);
  RiskMap m;
  m.reset(g, 3);
  m.block(1, 2);
  EXPECT_TRUE(m.blocked(0, 0) && m.blocked(0, 1) && m.blocked(0, 2) && m.blocked(0, 99));
  EXPECT_FALSE(m.blocked(1, 1));
  EXPECT_TRUE(m.blocked(1, 2));
  EXPECT_TRUE(m.blocked(1, 50));  // clamped to the last layer
}

Forecast moving_right(int horizon) {
  // One obstacle at (2, 2) moving +1 cell per tick along x, tiny covariance.
  Forecast f;
  f.reset(0, 1, horizon);
  for (int k = 0; k <= horizon; ++k) {
    f.mean(k, 0) = Vec2(2 + k, 2);
    f.cov(k, 0) = Mat2::Identity() * 1e-6;
  }
  return f;
}

TEST(RiskModels, SnapshotBlocksTheCurrentCellOnly) {
  Tables t;
  Grid g(10, 5);
  RiskMap m;
  auto r = t.risk("snapshot");
  EXPECT_EQ(r->horizon(), 0);
  r->build(g, moving_right(0), m);
  EXPECT_EQ(m.layers(), 1);
  EXPECT_EQ(blocked_in(m, 0), 1);
  EXPECT_TRUE(m.blocked(g.index(2, 2), 7));
}

TEST(RiskModels, SweptBlocksTheUnionOverTheHorizon) {
  Tables t;
  Grid g(10, 5);
  RiskMap m;
  auto r = t.risk(json{{"type", "swept"}, {"horizon", 3}});
  r->build(g, moving_right(3), m);
  EXPECT_EQ(blocked_in(m, 0), 4);  // (2..5, 2)
  EXPECT_TRUE(m.blocked(g.index(5, 2), 0));
}

TEST(RiskModels, ArrivalTimeLayers) {
  Tables t;
  Grid g(10, 5);
  RiskMap m;
  auto r = t.risk(json{{"type", "arrival_time"}, {"horizon", 3}, {"swap_guard", false}});
  r->build(g, moving_right(3), m);
  for (int k = 0; k <= 3; ++k) {
    EXPECT_EQ(blocked_in(m, k), 1) << k;
    EXPECT_TRUE(m.blocked(g.index(2 + k, 2), k)) << k;
  }
  EXPECT_FALSE(m.blocked(g.index(5, 2), 4));  // beyond the horizon: free
  EXPECT_FALSE(m.blocked(g.index(5, 2), 40));

  auto last = t.risk(json{{"type", "arrival_time"}, {"horizon", 3}, {"swap_guard", false}, {"beyond", "last"}});
  last->build(g, moving_right(3), m);
  EXPECT_TRUE(m.blocked(g.index(5, 2), 40));

  auto guard = t.risk(json{{"type", "arrival_time"}, {"horizon", 3}});
  guard->build(g, moving_right(3), m);
  EXPECT_EQ(blocked_in(m, 0), 1);
  for (int k = 1; k <= 3; ++k) {
    EXPECT_EQ(blocked_in(m, k), 2) << k;  // the cells of ticks k-1 and k
    EXPECT_TRUE(m.blocked(g.index(1 + k, 2), k));
  }
}

TEST(RiskModels, InvalidTracksBlockNothing) {
  Tables t;
  Grid g(10, 5);
  RiskMap m;
  Forecast f = moving_right(2);
  f.set_valid(0, false);
  for (const char* name : {"snapshot", "swept", "arrival_time"}) {
    t.risk(name)->build(g, f, m);
    for (int k = 0; k < m.layers(); ++k) EXPECT_EQ(blocked_in(m, k), 0) << name;
  }
}

TEST(Replan, Policies) {
  Grid g(6, 1);
  RiskMap m;
  m.reset(g, 4);
  std::vector<PathStep> plan;
  for (int x = 0; x < 6; ++x) plan.push_back({{x, 0}, x});
  EveryTick every;
  OnConflict conflict(2);
  EXPECT_TRUE(every.should_replan(plan, 0, m));
  EXPECT_FALSE(conflict.should_replan(plan, 0, m));
  EXPECT_TRUE(conflict.should_replan({}, 0, m));
  EXPECT_TRUE(conflict.should_replan(plan, 5, m));  // at the end of the plan
  m.block(3, 3);
  EXPECT_FALSE(conflict.should_replan(plan, 0, m));  // cell 3 is 3 moves ahead: beyond lookahead
  EXPECT_FALSE(conflict.should_replan(plan, 1, m));  // from 1, cell 3 is reached at depth 2, layer 2 is free
  m.block(3, 2);
  EXPECT_TRUE(conflict.should_replan(plan, 1, m));
}

}  // namespace
