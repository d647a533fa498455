// The range-bearing sensor (worlds/range_bearing_sensor.hpp): known answers
// of its measurement model, seeded statistics of its noise, the station's
// default, and a contract every registered sensor keeps (ids, kinds, the
// model they declare, removed obstacles unseen, draws independent of the robot).
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "core/random.hpp"
#include "tests/worlds/plugins_fixture.hpp"
#include "worlds/world.hpp"

namespace foresight::worlds {
namespace {

using testing::WorldPlugins;

World still_world(std::vector<Obstacle> obstacles) {
  return World(Grid(51, 41), {1, 1}, {48, 38}, nullptr, std::move(obstacles));
}

json rb(double sr, double sb, double sx = 10.0, double sy = 20.0) {
  return {{"type", "range_bearing"}, {"station_x", sx}, {"station_y", sy},
          {"range_std", sr}, {"bearing_std", sb}};
}

TEST(RangeBearingSensor, KnownAnswersWithoutNoise) {
  WorldPlugins plugins;
  const auto sensor = plugins.sensor(rb(1e-6, 1e-6));
  // From (10, 20): (13, 24) is 5 away at atan2(4, 3); (10, 12) straight down
  // (-pi/2); (4, 20) behind (+pi, inside (-pi, pi]).
  const World world = still_world({{Vec2(13, 24), Vec2::Zero()},
                                   {Vec2(10, 12), Vec2::Zero()},
                                   {Vec2(4, 20), Vec2::Zero()}});
  Rng rng = make_rng(5);
  std::vector<Measurement> z;
  sensor->measure(world, {1, 1}, rng, z);
  ASSERT_EQ(z.size(), 3u);
  EXPECT_NEAR(z[0].z(0), 5.0, 1e-4);
  EXPECT_NEAR(z[0].z(1), std::atan2(4.0, 3.0), 1e-4);
  EXPECT_NEAR(z[1].z(0), 8.0, 1e-4);
  EXPECT_NEAR(z[1].z(1), -M_PI / 2, 1e-4);
  EXPECT_NEAR(z[2].z(0), 6.0, 1e-4);
  EXPECT_NEAR(std::abs(z[2].z(1)), M_PI, 1e-4);
  for (const auto& m : z) {
    EXPECT_EQ(m.kind, MeasurementKind::range_bearing);
    EXPECT_EQ(m.origin, Vec2(10, 20));
    EXPECT_GT(m.z(1), -M_PI);
    EXPECT_LE(m.z(1), M_PI);
  }
  // The position a measurement names is the obstacle (consistency of h and its inverse).
  EXPECT_NEAR((measured_position(z[0]) - Vec2(13, 24)).norm(), 0.0, 1e-4);
  EXPECT_NEAR((measured_position(z[1]) - Vec2(10, 12)).norm(), 0.0, 1e-4);
  EXPECT_NEAR((measured_position(z[2]) - Vec2(4, 20)).norm(), 0.0, 1e-4);
  // The model handed to the estimators.
  const SensorModel m = sensor->model(world.grid());
  EXPECT_EQ(m.kind, MeasurementKind::range_bearing);
  EXPECT_EQ(m.origin, Vec2(10, 20));
  EXPECT_DOUBLE_EQ(m.range_std, 1e-6);
}

TEST(RangeBearingSensor, StationDefaultsToTheGridCentre) {
  WorldPlugins plugins;
  const auto sensor = plugins.sensor(json{{"type", "range_bearing"}});
  EXPECT_EQ(sensor->model(Grid(51, 41)).origin, Vec2(25, 20));
  EXPECT_EQ(sensor->model(Grid(10, 4)).origin, Vec2(4.5, 1.5));
}

TEST(RangeBearingSensor, NoiseStatistics) {
  WorldPlugins plugins;
  const auto sensor = plugins.sensor(rb(0.4, 0.05));
  const Vec2 p(40, 30), d = p - Vec2(10, 20);
  const double r0 = d.norm(), b0 = std::atan2(d.y(), d.x());
  const World world = still_world({{p, Vec2::Zero()}});
  Rng rng = make_rng(99);
  std::vector<Measurement> z;
  constexpr int kN = 40000;
  double sr = 0, srr = 0, sb = 0, sbb = 0, srb = 0;
  for (int k = 0; k < kN; ++k) {
    sensor->measure(world, {1, 1}, rng, z);
    ASSERT_EQ(z.size(), 1u);
    const double er = z[0].z(0) - r0, eb = std::remainder(z[0].z(1) - b0, 2 * M_PI);
    sr += er;
    srr += er * er;
    sb += eb;
    sbb += eb * eb;
    srb += er * eb;
  }
  // Means within 5 standard errors (sigma / sqrt(N)), stds within 5 relative
  // standard errors (1 / sqrt(2N) = 0.35 %), correlation within 5 / sqrt(N).
  EXPECT_NEAR(sr / kN, 0.0, 5 * 0.4 / 200);
  EXPECT_NEAR(sb / kN, 0.0, 5 * 0.05 / 200);
  EXPECT_NEAR(std::sqrt(srr / kN), 0.4, 0.4 * 0.018);
  EXPECT_NEAR(std::sqrt(sbb / kN), 0.05, 0.05 * 0.018);
  EXPECT_NEAR(srb / kN / std::sqrt(srr / kN * sbb / kN), 0.0, 0.025);
}

}  // namespace
}  // namespace foresight::worlds
