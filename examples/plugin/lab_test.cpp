// The example's tests: the contracts that every foresight planner and
// estimator passes (foresight::testing), run against `greedy` and
// `alpha_beta`; a known answer for `alpha_beta`; both built through the
// registry as the program builds them.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "register.hpp"
#include "testing/estimator_contract.hpp"
#include "testing/planner_contract.hpp"
#include "testing/plugins.hpp"

namespace {

const foresight::experiments::Plugins& plugins() {
  static const auto* p = [] {
    auto* q = new foresight::experiments::Plugins;
    foresight::experiments::register_builtin(*q);
    lab::register_plugins(*q);
    return q;
  }();
  return *p;
}

using foresight::testing::PlannerContract;
INSTANTIATE_TEST_SUITE_P(Lab, PlannerContract,
                         ::testing::ValuesIn(foresight::testing::planner_cases(plugins(), {"greedy"})),
                         foresight::testing::PlannerCase::name_of);

using foresight::testing::EstimatorContract;
INSTANTIATE_TEST_SUITE_P(Lab, EstimatorContract,
                         ::testing::ValuesIn(foresight::testing::estimator_cases(plugins(), {"alpha_beta"})),
                         foresight::testing::EstimatorCase::name_of);

// A constant-velocity target measured without noise: the alpha-beta
// tracker's error on a ramp decays to zero (it is a type-2 loop), so after
// 200 ticks its 5-tick forecast is the truth.
TEST(AlphaBeta, ConvergesOnAConstantVelocityTarget) {
  auto est = foresight::testing::make_estimator(plugins(), {{"type", "alpha_beta"}});
  foresight::estimators::EstimatorSetup setup;
  setup.width = 100;
  setup.height = 100;
  setup.count = 1;
  est->reset(setup);
  const foresight::Vec2 p0(3.0, 4.0), v(0.4, -0.25);
  for (int t = 0; t <= 200; ++t) {
    const foresight::Measurement m{0, p0 + v * t};
    est->step(t, std::span<const foresight::Measurement>(&m, 1), nullptr);
  }
  foresight::Forecast f;
  est->forecast(5, f);
  ASSERT_TRUE(f.valid(0));
  EXPECT_NEAR(f.mean(5, 0).x(), p0.x() + v.x() * 205, 1e-6);
  EXPECT_NEAR(f.mean(5, 0).y(), p0.y() + v.y() * 205, 1e-6);
  EXPECT_GT(f.cov(5, 0)(0, 0), f.cov(0, 0)(0, 0));  // the spread grows with the horizon
}

}  // namespace
