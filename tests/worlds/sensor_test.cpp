// The noisy position sensor (worlds/gaussian_sensor.hpp): seeded statistics
// of its noise and detections, its range limit, and the paired-comparison
// property that the draws it makes do not depend on where the robot is.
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

json sensor_json(double noise, double range = 0.0, double detection = 1.0) {
  return {{"type", "gaussian_position"},
          {"noise_std", noise},
          {"range", range},
          {"detection_prob", detection}};
}

// A world of fixed obstacles (no motion) on an empty 50x50 grid.
World still_world(std::vector<Obstacle> obstacles) {
  return World(Grid(50, 50), {1, 1}, {48, 48}, nullptr, std::move(obstacles));
}

TEST(GaussianSensor, NoiseStatistics) {
  WorldPlugins plugins;
  const auto sensor = plugins.sensor(sensor_json(0.3));
  EXPECT_DOUBLE_EQ(sensor->noise_std(), 0.3);
  const Vec2 p(10.0, 20.0);
  const World world = still_world({{p, Vec2::Zero()}});
  Rng rng = make_rng(2024);
  std::vector<Measurement> z;
  constexpr int kN = 40000;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int inside = 0;
  for (int k = 0; k < kN; ++k) {
    sensor->measure(world, {1, 1}, rng, z);
    ASSERT_EQ(z.size(), 1u);
    ASSERT_EQ(z[0].id, 0);
    const Vec2 e = z[0].z - p;
    sx += e.x();
    sy += e.y();
    sxx += e.x() * e.x();
    syy += e.y() * e.y();
    sxy += e.x() * e.y();
    inside += std::abs(e.x()) <= 0.3;
  }
  const double mx = sx / kN, my = sy / kN;
  const double vx = sxx / kN - mx * mx, vy = syy / kN - my * my;
  // Mean: standard error 0.3 / sqrt(40000) = 0.0015; 5 standard errors = 0.0075.
  EXPECT_NEAR(mx, 0.0, 0.0075);
  EXPECT_NEAR(my, 0.0, 0.0075);
  // Std: the relative standard error of a sample std is 1 / sqrt(2N) = 0.35 %;
  // 5 of them = 1.8 % of 0.3 = 0.0053.
  EXPECT_NEAR(std::sqrt(vx), 0.3, 0.0053);
  EXPECT_NEAR(std::sqrt(vy), 0.3, 0.0053);
  // Correlation of independent axes: standard error 1 / sqrt(N) = 0.005; 5 of them.
  EXPECT_NEAR(sxy / kN / std::sqrt(vx * vy), 0.0, 0.025);
  // Gaussian shape: P(|e| <= sigma) = 0.6827, standard error
  // sqrt(0.6827 * 0.3173 / N) = 0.0023; 5 of them = 0.012.
  EXPECT_NEAR(double(inside) / kN, 0.6827, 0.012);
}

TEST(GaussianSensor, ZeroNoiseMeasuresTheTruth) {
  WorldPlugins plugins;
  const auto sensor = plugins.sensor(sensor_json(0.0));
  const World world = still_world({{Vec2(3.5, 4.25), Vec2::Zero()}, {Vec2(0, 49), Vec2::Zero()}});
  Rng rng = make_rng(1);
  std::vector<Measurement> z;
  sensor->measure(world, {1, 1}, rng, z);
  ASSERT_EQ(z.size(), 2u);
  EXPECT_EQ(z[0].id, 0);
  EXPECT_EQ(z[0].z, Vec2(3.5, 4.25));
  EXPECT_EQ(z[1].id, 1);
  EXPECT_EQ(z[1].z, Vec2(0, 49));
}

TEST(GaussianSensor, DetectionProbability) {
  WorldPlugins plugins;
  std::vector<Obstacle> obs(10, Obstacle{Vec2(5, 5), Vec2::Zero()});
  const World world = still_world(obs);
  std::vector<Measurement> z;
  for (double pd : {0.0, 0.3, 0.7, 1.0}) {
    const auto sensor = plugins.sensor(sensor_json(0.3, 0.0, pd));
    Rng rng = make_rng(77);
    constexpr int kTicks = 2000;  // 20000 obstacle-ticks
    long long seen = 0;
    for (int k = 0; k < kTicks; ++k) {
      sensor->measure(world, {1, 1}, rng, z);
      seen += static_cast<long long>(z.size());
      for (const auto& m : z) ASSERT_TRUE(m.id >= 0 && m.id < 10);
    }
    const double rate = double(seen) / (kTicks * 10.0);
    if (pd == 0.0 || pd == 1.0) {
      EXPECT_EQ(rate, pd);  // exactly never / always
    } else {
      // Binomial standard error sqrt(pd (1-pd) / 20000) <= 0.0035; 5 of them.
      EXPECT_NEAR(rate, pd, 0.0175) << "detection_prob " << pd;
    }
  }
}

TEST(GaussianSensor, RangeLimitIsEuclideanAroundTheRobot) {
  WorldPlugins plugins;
  const auto sensor = plugins.sensor(sensor_json(0.0, 5.0));
  // Distances from the robot at (10, 10): 3, 5 (on the limit: seen), 5.02,
  // 7.07 (diagonal (5,5)), 4.95 (diagonal (3.5,3.5)).
  const World world = still_world({{Vec2(13, 10), Vec2::Zero()},
                                   {Vec2(13, 14), Vec2::Zero()},
                                   {Vec2(10, 4.98), Vec2::Zero()},
                                   {Vec2(15, 15), Vec2::Zero()},
                                   {Vec2(6.5, 6.5), Vec2::Zero()}});
  Rng rng = make_rng(1);
  std::vector<Measurement> z;
  sensor->measure(world, {10, 10}, rng, z);
  std::vector<int> ids;
  for (const auto& m : z) ids.push_back(m.id);
  EXPECT_EQ(ids, (std::vector<int>{0, 1, 4}));
  // From the far corner nothing is in range; range 0 means unlimited.
  sensor->measure(world, {49, 0}, rng, z);
  EXPECT_TRUE(z.empty());
  plugins.sensor(sensor_json(0.0, 0.0))->measure(world, {49, 0}, rng, z);
  EXPECT_EQ(z.size(), 5u);
}

// Every method of a trial sees the same noise: the draws do not depend on
// the robot's cell, whatever is in range or detected.
TEST(GaussianSensor, DrawsDoNotDependOnTheRobot) {
  WorldPlugins plugins;
  std::vector<Obstacle> obs;
  for (int i = 0; i < 12; ++i) obs.push_back({Vec2(4 * i, 3 * i), Vec2::Zero()});
  const World world = still_world(obs);
  // Obstacle i is 5i cells from (0, 0) and 5|i - 2| from (8, 6).
  for (const json& j : {sensor_json(0.3, 8.0, 1.0), sensor_json(0.5, 8.0, 0.6)}) {
    const auto sa = plugins.sensor(j), sb = plugins.sensor(j);  // two sensors, one seed
    Rng a = make_rng(31), b = make_rng(31);
    std::vector<Measurement> za, zb;
    int only_a = 0, shared = 0;
    for (int tick = 0; tick < 50; ++tick) {
      sa->measure(world, {0, 0}, a, za);
      sb->measure(world, {8, 6}, b, zb);
      // An obstacle seen from both cells gets the same noise.
      for (const auto& ma : za) {
        bool in_b = false;
        for (const auto& mb : zb)
          if (ma.id == mb.id) {
            in_b = true;
            ++shared;
            EXPECT_EQ(ma.z, mb.z) << "obstacle " << ma.id << " tick " << tick;
          }
        only_a += !in_b;
      }
    }
    EXPECT_EQ(a(), b()) << "the streams diverged: draws depend on the robot";
    // The comparison has teeth: the two cells saw different sets, and some in common.
    EXPECT_GT(only_a, 0);
    EXPECT_GT(shared, 0);
  }
}

}  // namespace
}  // namespace foresight::worlds
