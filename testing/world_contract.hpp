// The world, motion and sensor contracts (GoogleTest): what every
// WorldGenerator, ObstacleMotion and Sensor plugin promises
// (worlds/world.hpp), whatever its model.
//
// A world generator is a pure function of its random stream (the same seed,
// the same world), puts start and goal on free cells inside the grid and its
// obstacles off them. A motion places count() obstacles inside the grid,
// never in the start or goal cell, keeps them finite and inside the grid as
// they move, steps deterministically, and refuses with an InputError a grid
// with no cell left for them. A sensor measures only present obstacles, at most once
// each, with valid ids and finite values of the kind its model() names; its
// draws do not depend on where the robot is (every method of a trial sees
// the same noise), and the same stream gives the same measurements.
//
//   using foresight::testing::MotionContract;
//   INSTANTIATE_TEST_SUITE_P(Mine, MotionContract, ::testing::ValuesIn(cases),
//                            foresight::testing::MotionCase::name_of);
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <vector>

#include <boost/random/uniform_01.hpp>

#include "core/error.hpp"
#include "core/grid.hpp"
#include "core/measurement.hpp"
#include "core/random.hpp"
#include "testing/plugin_case.hpp"
#include "worlds/world.hpp"

namespace foresight::testing {

using WorldCase = PluginCase<worlds::WorldGenerator>;
using MotionCase = PluginCase<worlds::ObstacleMotion>;
using SensorCase = PluginCase<worlds::Sensor>;

/// Inside the grid's area: cell centres are integers, so [-0.5, W - 0.5].
inline bool inside(const Grid& g, const Vec2& p) {
  return p.allFinite() && p.x() >= -0.5 && p.y() >= -0.5 && p.x() <= g.width() - 0.5 &&
         p.y() <= g.height() - 0.5;
}

class WorldContract : public ::testing::TestWithParam<WorldCase> {};

TEST_P(WorldContract, TheSameStreamMakesTheSameWorld) {
  const auto gen = GetParam().make();
  Rng r1(17), r2(17);
  const worlds::World a = gen->generate(r1), b = gen->generate(r2);
  EXPECT_EQ(a.grid().data(), b.grid().data());
  EXPECT_EQ(a.start(), b.start());
  EXPECT_EQ(a.goal(), b.goal());
  ASSERT_EQ(a.obstacles().size(), b.obstacles().size());
  for (size_t i = 0; i < a.obstacles().size(); ++i) {
    EXPECT_EQ(a.obstacles()[i].p, b.obstacles()[i].p) << "obstacle " << i;
    EXPECT_EQ(a.obstacles()[i].v, b.obstacles()[i].v) << "obstacle " << i;
  }
}

TEST_P(WorldContract, StartAndGoalAreFreeAndTheObstaclesOffThem) {
  const auto gen = GetParam().make();
  for (unsigned seed : {1u, 2u, 3u}) {
    Rng rng(seed);
    worlds::World w = gen->generate(rng);
    EXPECT_TRUE(w.grid().free(w.start())) << "seed " << seed;
    EXPECT_TRUE(w.grid().free(w.goal())) << "seed " << seed;
    EXPECT_EQ(w.tick(), 0);
    for (const auto& o : w.obstacles()) {
      if (!o.present) continue;
      EXPECT_TRUE(inside(w.grid(), o.p)) << o.p.transpose();
      EXPECT_NE(cell_of(o.p), w.start()) << "seed " << seed;
    }
    for (int t = 0; t < 20; ++t) w.step();
    EXPECT_EQ(w.tick(), 20);
    for (const auto& o : w.obstacles())
      if (o.present) {
        EXPECT_TRUE(inside(w.grid(), o.p)) << o.p.transpose();
      }
  }
}

class MotionContract : public ::testing::TestWithParam<MotionCase> {
 protected:
  void SetUp() override {
    motion_ = GetParam().make();
    Rng rng(4);
    boost::random::uniform_01<double> u;
    for (int i = 0; i < grid_.size(); ++i) grid_.set_blocked(grid_.cell(i), u(rng) < 0.1);
    grid_.set_blocked(start_, false);
    grid_.set_blocked(goal_, false);
  }
  Grid grid_{40, 30};
  Cell start_{1, 1}, goal_{38, 28};
  std::unique_ptr<worlds::ObstacleMotion> motion_;
};

TEST_P(MotionContract, PlacesCountObstaclesOffStartAndGoal) {
  ASSERT_GE(motion_->count(), 0);
  for (unsigned seed : {1u, 2u, 3u}) {
    Rng rng(seed);
    std::vector<worlds::Obstacle> obs;
    motion_->place(grid_, start_, goal_, rng, obs);
    ASSERT_EQ(static_cast<int>(obs.size()), motion_->count());
    for (const auto& o : obs) {
      EXPECT_TRUE(inside(grid_, o.p)) << o.p.transpose();
      EXPECT_TRUE(o.v.allFinite());
      EXPECT_NE(cell_of(o.p), start_);
      EXPECT_NE(cell_of(o.p), goal_);
    }
  }
}

TEST_P(MotionContract, StepsStayInsideAndRepeat) {
  Rng rng(5);
  std::vector<worlds::Obstacle> a;
  motion_->place(grid_, start_, goal_, rng, a);
  std::vector<worlds::Obstacle> b = a;
  for (int t = 1; t <= 200; ++t) {
    motion_->step_to(grid_, a, t);
    motion_->step_to(grid_, b, t);
    for (size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(a[i].p, b[i].p) << "obstacle " << i << " tick " << t;
      ASSERT_EQ(a[i].v, b[i].v) << "obstacle " << i << " tick " << t;
      if (a[i].present) {
        ASSERT_TRUE(inside(grid_, a[i].p)) << "obstacle " << i << " tick " << t;
      }
    }
  }
}

TEST_P(MotionContract, RefusesAGridTheyDoNotFit) {
  if (motion_->count() == 0) GTEST_SKIP() << "a model of no obstacles fits any grid";
  Grid tiny(2, 1);  // start and goal take both cells
  Rng rng(6);
  std::vector<worlds::Obstacle> obs;
  EXPECT_THROW(motion_->place(tiny, {0, 0}, {1, 0}, rng, obs), InputError);
}

class SensorContract : public ::testing::TestWithParam<SensorCase> {
 protected:
  void SetUp() override {
    sensor_ = GetParam().make();
    Rng rng(8);
    std::vector<worlds::Obstacle> obs;
    boost::random::uniform_01<double> u;
    for (int i = 0; i < 12; ++i) {
      const double x = 1 + 28 * u(rng);  // x before y, whatever the compiler
      const double y = 1 + 18 * u(rng);
      obs.push_back({Vec2(x, y), Vec2::Zero(), i != 3});
    }
    world_ = std::make_unique<worlds::World>(Grid(30, 20), Cell{0, 0}, Cell{29, 19}, nullptr, obs);
  }
  std::unique_ptr<worlds::Sensor> sensor_;
  std::unique_ptr<worlds::World> world_;
};

TEST_P(SensorContract, MeasuresPresentObstaclesOnceWithFiniteValues) {
  EXPECT_GE(sensor_->noise_std(), 0.0);
  const SensorModel model = sensor_->model(world_->grid());
  Rng rng(9);
  int seen_total = 0;
  for (int t = 0; t < 20; ++t) {
    std::vector<Measurement> z;
    sensor_->measure(*world_, {0, 0}, rng, z);
    std::set<int> seen;
    for (const auto& m : z) {
      ASSERT_GE(m.id, 0);
      ASSERT_LT(m.id, 12);
      EXPECT_NE(m.id, 3) << "an obstacle that is not present was measured";
      EXPECT_TRUE(seen.insert(m.id).second) << "obstacle " << m.id << " measured twice";
      EXPECT_TRUE(m.z.allFinite() && m.origin.allFinite());
      EXPECT_EQ(m.kind, model.kind);
      // Within 10 noise stds of the truth, whatever the kind (a bearing's
      // error moves the point by up to its range, here under 40 cells).
      const double tol = 10 * std::max(model.position_std, model.range_std) + 10 * model.bearing_std * 40.0 + 1e-9;
      EXPECT_LT((measured_position(m) - world_->obstacles()[static_cast<size_t>(m.id)].p).norm(), tol)
          << "obstacle " << m.id;
      ++seen_total;
    }
  }
  EXPECT_GT(seen_total, 0) << "nothing was measured in 20 ticks";
}

TEST_P(SensorContract, DrawsDoNotDependOnTheRobotAndRepeat) {
  Rng a(10), b(10), c(10);
  std::vector<Measurement> za, zb, zc;
  sensor_->measure(*world_, {0, 0}, a, za);
  sensor_->measure(*world_, {29, 19}, b, zb);
  sensor_->measure(*world_, {0, 0}, c, zc);
  EXPECT_EQ(a(), b()) << "the robot's cell changed how many numbers were drawn";
  ASSERT_EQ(za.size(), zc.size());
  for (size_t i = 0; i < za.size(); ++i) {
    EXPECT_EQ(za[i].id, zc[i].id);
    EXPECT_EQ(za[i].z, zc[i].z);
  }
}

// A program may run only some of the contracts of the headers it includes.
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(WorldContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(MotionContract);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SensorContract);

}  // namespace foresight::testing
