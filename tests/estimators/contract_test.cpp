// The estimator contract suite (testing/estimator_contract.hpp), run against
// every estimator that estimators::register_plugins registers: a new
// estimator is covered as soon as it is registered. Each is built with its
// default parameters through the registry.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "estimators/estimator.hpp"
#include "testing/estimator_contract.hpp"
#include "tests/estimators/estimator_plugins.hpp"
#include "worlds/axis_bounce.hpp"
#include "worlds/world.hpp"

namespace foresight::estimators {
namespace {

std::vector<std::string> registered_names() {
  testing::EstimatorPlugins plugins;
  std::vector<std::string> names;
  for (const PluginInfo* p : plugins.estimators.plugins()) names.push_back(p->name);
  return names;
}

TEST(EstimatorRegistry, RegistersTheKnownEstimators) {
  const auto names = registered_names();
  for (const char* n : {"kf", "ekf", "ukf", "aukf", "pf", "imm", "last_observation", "oracle"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

std::vector<foresight::testing::EstimatorCase> registered_cases() {
  static const testing::EstimatorPlugins plugins;
  std::vector<foresight::testing::EstimatorCase> out;
  for (const std::string& n : registered_names())
    out.push_back({n, [n] { return plugins.make(json{{"type", n}}); }});
  return out;
}

using foresight::testing::EstimatorContract;
INSTANTIATE_TEST_SUITE_P(Registered, EstimatorContract, ::testing::ValuesIn(registered_cases()),
                         foresight::testing::EstimatorCase::name_of);

// ---- known answers of the two reference estimators ---------------------

TEST(LastObservation, ForecastsTheLastMeasurementStill) {
  testing::EstimatorPlugins plugins;
  const auto e = plugins.make("last_observation");
  e->reset({10, 10, 2, 1.0, 0.5});
  e->step(0, std::vector<Measurement>{{0, Vec2(1.0, 2.0)}}, nullptr);
  e->step(1, std::vector<Measurement>{{0, Vec2(1.5, 2.5)}}, nullptr);
  e->step(2, {}, nullptr);
  Forecast f;
  e->forecast(4, f);
  ASSERT_TRUE(f.valid(0));
  EXPECT_FALSE(f.valid(1));
  for (int k = 0; k <= 4; ++k) {
    EXPECT_EQ(f.mean(k, 0), Vec2(1.5, 2.5));
    EXPECT_EQ(f.cov(k, 0), 0.25 * Mat2::Identity());  // r^2 I, r = 0.5
  }
}

TEST(Oracle, ForecastsTheTruthWindow) {
  testing::EstimatorPlugins plugins;
  const auto e = plugins.make(json{{"type", "oracle"}, {"std", 0.1}});
  ASSERT_TRUE(e->capabilities().needs_truth);
  const Grid grid(12, 9);
  auto motion = std::make_shared<worlds::AxisBounce>(2, 0.2, 1.0, false);
  worlds::World world(grid, {1, 1}, {10, 7}, motion,
                      {{Vec2(10.0, 3.0), Vec2(0.7, 0.0)}, {Vec2(2.0, 0.5), Vec2(0.0, -0.4)}});
  world.step();
  TruthWindow tw;
  world.truth_window(3, tw);
  e->reset({12, 9, 2, 1.0, 0.3});
  e->step(1, {}, &tw);
  Forecast f;
  e->forecast(3, f);
  // Hand-worked from tick 1: obstacle 0 x = 10.7, 10.6 (mirrored at 11, v = -0.7), 9.9, 9.2;
  // obstacle 1 y = 0.1, 0.3 (mirrored at 0), 0.7, 1.1.
  const double x0[4] = {10.7, 10.6, 9.9, 9.2}, y1[4] = {0.1, 0.3, 0.7, 1.1};
  for (int k = 0; k <= 3; ++k) {
    ASSERT_TRUE(f.valid(0) && f.valid(1));
    EXPECT_NEAR(f.mean(k, 0).x(), x0[k], 1e-12);
    EXPECT_NEAR(f.mean(k, 1).y(), y1[k], 1e-12);
    EXPECT_EQ(f.cov(k, 0), Mat2::Identity() * (0.1 * 0.1));  // std^2 I
  }
  // A horizon beyond the window: the oracle knows nothing rather than guessing.
  e->forecast(4, f);
  EXPECT_FALSE(f.valid(0));
  EXPECT_FALSE(f.valid(1));
}

}  // namespace
}  // namespace foresight::estimators
