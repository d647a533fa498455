#include <gtest/gtest.h>

#include "core/forecast.hpp"
#include "core/grid.hpp"

using namespace foresight;

TEST(Grid, IndexAndCellAreInverse) {
  Grid g(7, 5);
  for (int i = 0; i < g.size(); ++i) EXPECT_EQ(g.index(g.cell(i)), i);
  EXPECT_EQ(g.index(3, 2), 2 * 7 + 3);
}

TEST(Grid, CellOfRoundsToCentres) {
  EXPECT_EQ(cell_of(Vec2(0.49, 1.5)), (Cell{0, 2}));
  EXPECT_EQ(cell_of(Vec2(2.5, -0.49)), (Cell{3, 0}));
  EXPECT_EQ(cell_of(Vec2(-0.51, 0.0)), (Cell{-1, 0}));
}

TEST(Grid, MoveCosts) {
  EXPECT_DOUBLE_EQ(move_cost({0, 0}, {1, 0}), 1.0);
  EXPECT_DOUBLE_EQ(move_cost({0, 0}, {1, 1}), kSqrt2);
}

TEST(Grid, BlockedCellsAndBounds) {
  Grid g(4, 3);
  g.set_blocked({1, 2}, true);
  EXPECT_TRUE(g.blocked(Cell{1, 2}));
  EXPECT_FALSE(g.free({1, 2}));
  EXPECT_FALSE(g.free({4, 0}));
  EXPECT_TRUE(g.free({3, 2}));
  EXPECT_EQ(g.count_blocked(), 1);
}

TEST(Forecast, ResetSizesAndValidity) {
  Forecast f;
  f.reset(5, 3, 4);
  EXPECT_EQ(f.count(), 3);
  EXPECT_EQ(f.horizon(), 4);
  f.mean(4, 2) = Vec2(1, 2);
  EXPECT_EQ(f.mean(4, 2), Vec2(1, 2));
  EXPECT_TRUE(f.valid(1));
  f.set_valid(1, false);
  EXPECT_FALSE(f.valid(1));
  f.reset(0, 3, 4);
  EXPECT_TRUE(f.valid(1));
}

TEST(Forecast, SingleGaussianIsItsOwnComponent) {
  Forecast f;
  f.reset(3, 2, 4);
  f.mean(1, 0) = Vec2(2.0, 3.0);
  f.cov(1, 0) = Mat2::Identity() * 0.5;
  EXPECT_EQ(f.max_components(), 1);
  EXPECT_EQ(f.components(1, 0), 1);
  EXPECT_DOUBLE_EQ(f.weight(1, 0, 0), 1.0);
  EXPECT_EQ(f.mean(1, 0, 0), Vec2(2.0, 3.0));
  EXPECT_EQ(f.cov(1, 0, 0), Mat2::Identity() * 0.5);
}

TEST(Forecast, MixtureMomentsAreMatched) {
  // Two equal terms at x = 1 and x = 3 with unit covariance: mean 2, var_x = 1 + 1.
  Forecast f;
  f.reset(0, 1, 2, 3);
  f.set_components(2, 0, 2);
  f.set_component(2, 0, 0, 1.0, Vec2(1.0, 5.0), Mat2::Identity());
  f.set_component(2, 0, 1, 1.0, Vec2(3.0, 5.0), Mat2::Identity());
  f.finish_mixture(2, 0);
  EXPECT_EQ(f.components(2, 0), 2);
  EXPECT_DOUBLE_EQ(f.weight(2, 0, 0), 0.5);
  EXPECT_DOUBLE_EQ(f.mean(2, 0).x(), 2.0);
  EXPECT_DOUBLE_EQ(f.mean(2, 0).y(), 5.0);
  EXPECT_DOUBLE_EQ(f.cov(2, 0)(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(f.cov(2, 0)(1, 1), 1.0);
  EXPECT_DOUBLE_EQ(f.cov(2, 0)(0, 1), 0.0);
  // Other ticks keep one Gaussian.
  EXPECT_EQ(f.components(1, 0), 1);
  // A reset forgets the mixture.
  f.reset(0, 1, 2, 3);
  EXPECT_EQ(f.components(2, 0), 1);
}
