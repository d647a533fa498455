// The risk model and replanning policy contracts (GoogleTest): what every
// RiskModel and ReplanPolicy plugin promises (planners/risk.hpp,
// planners/planner.hpp), whatever its model.
//
// A risk model's map covers the grid with at least one layer; static cells
// are blocked in every layer (and at every lookup past the last); a forecast
// with no valid obstacle adds nothing; an obstacle that is not valid is
// ignored; an obstacle known to the last digit at a cell centre is seen in
// layer 0 (blocked, or an occupancy probability >= 0.99); probabilities lie
// in [0, 1] and costs are >= 0; a build into a used map equals a build into
// a fresh one (no state leaks between ticks). A replanning policy replans
// when there is no plan, at the plan's end, and when the plan's next cell is
// blocked at the tick it would be entered.
//
//   using foresight::testing::RiskModelContract;
//   INSTANTIATE_TEST_SUITE_P(Mine, RiskModelContract, ::testing::ValuesIn(cases),
//                            foresight::testing::RiskModelCase::name_of);
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include <boost/random/bernoulli_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/forecast.hpp"
#include "core/grid.hpp"
#include "core/random.hpp"
#include "planners/planner.hpp"
#include "planners/risk.hpp"
#include "testing/plugin_case.hpp"

namespace foresight::testing {

using RiskModelCase = PluginCase<planners::RiskModel>;
using ReplanPolicyCase = PluginCase<planners::ReplanPolicy>;

class RiskModelContract : public ::testing::TestWithParam<RiskModelCase> {
 protected:
  static constexpr int kW = 24, kH = 16;

  void SetUp() override {
    model_ = GetParam().make();
    ASSERT_GE(model_->horizon(), 0);
    Rng rng(21);
    boost::random::bernoulli_distribution<double> b(0.15);
    for (int i = 0; i < grid_.size(); ++i) grid_.set_blocked(grid_.cell(i), b(rng));
  }

  // `count` obstacles moving in straight lines with covariances that grow
  // with the horizon, some of them correlated.
  Forecast forecast(int count, unsigned seed) const {
    Rng rng(seed);
    boost::random::uniform_real_distribution<double> x(1.0, kW - 2.0), y(1.0, kH - 2.0), v(-0.8, 0.8),
        rho(-0.6, 0.6);
    Forecast f;
    const int h = model_->horizon();
    f.reset(3, count, h);
    for (int i = 0; i < count; ++i) {
      // One draw per statement: a constructor's arguments are evaluated in
      // an unspecified order, so Vec2(x(rng), y(rng)) differs between compilers.
      const double px = x(rng), py = y(rng), vx = v(rng), vy = v(rng);
      const Vec2 p(px, py), vel(vx, vy);
      const double r = rho(rng);
      for (int k = 0; k <= h; ++k) {
        const double s = 0.09 + 0.05 * k;
        f.mean(k, i) = p + k * vel;
        f.cov(k, i) << s, r * s, r * s, s;
      }
      f.set_valid(i, true);
    }
    return f;
  }

  // Every lookup of `a` and `b` agrees, for the layers of either and two past them.
  static void expect_same(const planners::RiskMap& a, const planners::RiskMap& b) {
    ASSERT_EQ(a.layers(), b.layers());
    ASSERT_EQ(a.has_probability(), b.has_probability());
    ASSERT_EQ(a.has_cost(), b.has_cost());
    for (int k = 0; k < a.layers() + 2; ++k)
      for (int i = 0; i < a.grid().size(); ++i) {
        ASSERT_EQ(a.blocked(i, k), b.blocked(i, k)) << "cell " << i << " layer " << k;
        if (a.has_probability()) {
          ASSERT_EQ(a.probability(i, k), b.probability(i, k)) << "cell " << i;
        }
        if (a.has_cost()) {
          ASSERT_EQ(a.cost(i, k), b.cost(i, k)) << "cell " << i;
        }
      }
  }

  Grid grid_{kW, kH};
  std::unique_ptr<planners::RiskModel> model_;
};

TEST_P(RiskModelContract, CoversTheGridAndBlocksStaticCellsInEveryLayer) {
  planners::RiskMap m;
  const Forecast f = forecast(8, 1);
  model_->build(grid_, f, m);
  ASSERT_GE(m.layers(), 1);
  EXPECT_EQ(m.grid().width(), kW);
  EXPECT_EQ(m.grid().height(), kH);
  for (int k = 0; k < m.layers() + 3; ++k)
    for (int i = 0; i < grid_.size(); ++i)
      if (grid_.blocked(i)) {
        EXPECT_TRUE(m.blocked(i, k)) << "static cell " << i << " layer " << k;
      }
}

TEST_P(RiskModelContract, NoValidObstacleAddsNothing) {
  for (int count : {0, 5}) {
    Forecast f = forecast(count, 2);
    for (int i = 0; i < count; ++i) f.set_valid(i, false);
    planners::RiskMap m;
    model_->build(grid_, f, m);
    for (int k = 0; k < m.layers() + 2; ++k)
      for (int i = 0; i < grid_.size(); ++i) {
        EXPECT_EQ(m.blocked(i, k), grid_.blocked(i)) << "cell " << i << " layer " << k;
        if (m.has_probability() && !grid_.blocked(i)) {
          EXPECT_EQ(m.probability(i, k), 0.0) << "cell " << i;
        }
        if (m.has_cost() && !grid_.blocked(i)) {
          EXPECT_EQ(m.cost(i, k), 0.0) << "cell " << i;
        }
      }
  }
}

TEST_P(RiskModelContract, AnInvalidObstacleIsIgnored) {
  const Forecast f = forecast(6, 3);
  Forecast g = f;  // the same, with one more obstacle that is not valid
  g.reset(f.t0(), 7, f.horizon());
  for (int i = 0; i < 6; ++i) {
    for (int k = 0; k <= f.horizon(); ++k) {
      g.mean(k, i) = f.mean(k, i);
      g.cov(k, i) = f.cov(k, i);
    }
    g.set_valid(i, true);
  }
  for (int k = 0; k <= f.horizon(); ++k) {
    g.mean(k, 6) = Vec2(kW / 2.0, kH / 2.0);
    g.cov(k, 6) = Mat2::Identity() * 0.01;
  }
  g.set_valid(6, false);
  planners::RiskMap a, b;
  model_->build(grid_, f, a);
  model_->build(grid_, g, b);
  expect_same(a, b);
}

TEST_P(RiskModelContract, SeesACertainObstacleAtItsCell) {
  Grid open(kW, kH);
  Forecast f;
  f.reset(0, 1, model_->horizon());
  for (int k = 0; k <= model_->horizon(); ++k) {
    f.mean(k, 0) = Vec2(7.0, 5.0);
    f.cov(k, 0) = Mat2::Identity() * 1e-6;
  }
  f.set_valid(0, true);
  planners::RiskMap m;
  model_->build(open, f, m);
  const int c = open.index({7, 5});
  EXPECT_TRUE(m.blocked(c, 0) || (m.has_probability() && m.probability(c, 0) >= 0.99))
      << "an obstacle at (7, 5) with std 0.001 is neither blocked nor likely in layer 0";
}

TEST_P(RiskModelContract, ProbabilitiesAndCostsAreInRange) {
  planners::RiskMap m;
  model_->build(grid_, forecast(10, 4), m);
  for (int k = 0; k < m.layers(); ++k)
    for (int i = 0; i < grid_.size(); ++i) {
      if (m.has_probability()) {
        const double p = m.probability(i, k);
        EXPECT_TRUE(p >= 0.0 && p <= 1.0) << "cell " << i << " layer " << k << ": p " << p;
      }
      if (m.has_cost()) {
        EXPECT_GE(m.cost(i, k), 0.0) << "cell " << i << " layer " << k;
      }
    }
}

TEST_P(RiskModelContract, ABuildIntoAUsedMapEqualsAFreshOne) {
  planners::RiskMap used, fresh;
  model_->build(grid_, forecast(12, 5), used);
  Grid other(kW / 2, kH / 2);
  model_->build(other, forecast(3, 6), used);  // another size in between
  const Forecast f = forecast(7, 7);
  model_->build(grid_, f, used);
  model_->build(grid_, f, fresh);
  expect_same(used, fresh);
}

class ReplanPolicyContract : public ::testing::TestWithParam<ReplanPolicyCase> {};

TEST_P(ReplanPolicyContract, ReplansWithoutAPlanAtItsEndAndBeforeABlockedCell) {
  const auto policy = GetParam().make();
  Grid g(10, 3);
  planners::RiskMap risk;
  risk.reset(g, 4);
  std::vector<planners::PathStep> plan;
  EXPECT_TRUE(policy->should_replan(plan, 0, risk)) << "no plan";
  for (int x = 0; x < 6; ++x) plan.push_back({{x, 1}, x});
  EXPECT_TRUE(policy->should_replan(plan, plan.size() - 1, risk)) << "at the plan's end";
  // The next cell of the plan (robot at step 2, next (3, 1)) blocked one tick ahead.
  risk.block(g.index({3, 1}), 1);
  EXPECT_TRUE(policy->should_replan(plan, 2, risk)) << "next cell blocked at its tick";
  // Asking does not change the answer.
  EXPECT_EQ(policy->should_replan(plan, 2, risk), policy->should_replan(plan, 2, risk));
}

// A program may run only some of the contracts of the headers it includes.
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(RiskModelContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ReplanPolicyContract);

}  // namespace foresight::testing
