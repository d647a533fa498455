// Known answers of two things the filter-selection study relies on:
//
// 1. Why the UKF with alpha = 0.1 fails on the bouncing obstacles
//    (docs/filters.md, "The alpha = 0.1 wall pathology"). Merwe's weights
//    for n = 4, kappa = 0: lambda = alpha^2 n - n, Wm0 = lambda / (n + lambda),
//    Wi = 1 / (2 (n + lambda)), spread sqrt(n + lambda) sigma. At alpha = 0.1:
//    Wm0 = -99, Wi = 12.5, spread 0.2 sigma. A track started at x = max - 0.1
//    with velocity std 1 has the velocity sigma points vx = +-0.2: the +0.2
//    point crosses the wall in one step and comes back with vx = -0.2, so the
//    predicted mean velocity is 12.5 (-0.2) + 12.5 (-0.2) = -5 cells per step
//    (the central point, weight -99, has vx = 0). The kink of the reflection
//    is inside the points' spread, and the large weights amplify it; the
//    estimate projection (CvBounceModel::project) clamps the position, not
//    the velocity, so the wrong velocity stays. At alpha = 1 (Wm0 = 0,
//    Wi = 1/8, spread 2 sigma) the same step gives -0.5; at alpha = 1e-3 the
//    points (spread 0.002 sigma) stay on one side of the wall, the step is
//    the linear one and the velocity stays 0, as the EKF's.
// 2. Range-bearing sensing in trials: a filter bank told the sensor's
//    station (EstimatorSetup::sensor) uses it, not its own sensor_x/sensor_y.
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "estimators/estimator.hpp"
#include "tests/estimators/estimator_plugins.hpp"

namespace foresight::estimators {
namespace {

std::unique_ptr<Track> ukf_at_wall(double alpha) {
  testing::EstimatorPlugins plugins;
  TrackSetup c;
  c.max_x = c.max_y = 49.0;
  auto f = make_track(plugins.make(json{{"type", "ukf"}, {"motion", "cv_bounce"}, {"alpha", alpha},
                                        {"q", 0.0}, {"r", 0.05}, {"v0", 1.0}}),
                      c);
  EXPECT_EQ(f->start(Vec2(49.0 - 0.1, 25.0)), Outcome::ok);
  return f;
}

TEST(WallPathology, NegativeWeightsAmplifyTheReflectionKink) {
  auto a01 = ukf_at_wall(0.1);
  (void)a01->predict(1.0);
  EXPECT_NEAR(a01->estimate().x(2), -5.0, 1e-9);  // 12.5 x (-0.2) x 2
  EXPECT_NEAR(a01->estimate().x(3), 0.0, 1e-12);  // no wall on y
  auto a1 = ukf_at_wall(1.0);
  (void)a1->predict(1.0);
  EXPECT_NEAR(a1->estimate().x(2), -0.5, 1e-9);  // (1/8) x (-2) x 2
  // The +2 point comes back to 49 - 1.9, the -2 point goes to 49 - 2.1, the
  // other six stay at 49 - 0.1 (weight 1/8 each, the centre's is 0).
  EXPECT_NEAR(a1->estimate().x(0), (2 * 49.0 - 4.0 + 6 * (49.0 - 0.1)) / 8, 1e-9);
  auto a3 = ukf_at_wall(1e-3);
  (void)a3->predict(1.0);
  EXPECT_NEAR(a3->estimate().x(2), 0.0, 1e-12);  // one side of the wall: the linear step
  EXPECT_NEAR(a3->estimate().x(0), 49.0 - 0.1, 1e-12);
}

TEST(RangeBearingInTrials, TheBankUsesTheSensorsStation) {
  testing::EstimatorPlugins plugins;
  // Every registered filter that takes range and bearing (ekf, ukf, aukf, pf, imm, ...).
  const auto types = plugins.filters_accepting(json{{"measurement", "range_bearing"}});
  EXPECT_GE(types.size(), 5u);
  for (const std::string& type : types) {
    SCOPED_TRACE(type);
    auto e = plugins.make(plugins.declared(type, json{{"motion", "cv"}, {"measurement", "range_bearing"}}));
    EXPECT_TRUE(e->capabilities().range_bearing_measurements);
    EXPECT_FALSE(e->capabilities().position_measurements);
    EstimatorSetup s;
    s.width = 50;
    s.height = 50;
    s.count = 1;
    s.sensor = {.kind = MeasurementKind::range_bearing, .position_std = 0.1,
                .origin = Vec2(10, 20), .range_std = 0.1, .bearing_std = 0.01};
    e->reset(s);
    // Obstacle 0 at (13, 24): 5 cells from the station at atan2(4, 3).
    const Measurement m{0, Vec2(5.0, std::atan2(4.0, 3.0)), MeasurementKind::range_bearing, Vec2(10, 20)};
    e->step(0, std::span<const Measurement>(&m, 1), nullptr);
    Forecast f;
    e->forecast(0, f);
    ASSERT_TRUE(f.valid(0));
    EXPECT_NEAR((f.mean(0, 0) - Vec2(13, 24)).norm(), 0.0, 0.05);  // pf: its particles' mean
  }
  // last_observation reads range and bearing as the position they name.
  auto lo = plugins.make(json{{"type", "last_observation"}});
  EXPECT_TRUE(lo->capabilities().range_bearing_measurements);
  EstimatorSetup s;
  s.count = 1;
  s.sensor = {.kind = MeasurementKind::range_bearing, .position_std = 0.1, .origin = Vec2(10, 20),
              .range_std = 0.1, .bearing_std = 0.01};
  lo->reset(s);
  const Measurement m{0, Vec2(5.0, std::atan2(4.0, 3.0)), MeasurementKind::range_bearing, Vec2(10, 20)};
  lo->step(0, std::span<const Measurement>(&m, 1), nullptr);
  Forecast f;
  lo->forecast(2, f);
  EXPECT_NEAR((f.mean(2, 0) - Vec2(13, 24)).norm(), 0.0, 1e-12);
  // Its covariance: 0.1^2 along the line of sight, (5 x 0.01)^2 across it.
  const Vec2 u(0.6, 0.8), t(-0.8, 0.6);
  EXPECT_NEAR(u.dot(f.cov(2, 0) * u), 0.01, 1e-9);
  EXPECT_NEAR(t.dot(f.cov(2, 0) * t), 0.0025, 1e-9);
}

}  // namespace
}  // namespace foresight::estimators
