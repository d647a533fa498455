// The paper's obstacle motion (worlds/axis_bounce.hpp) against positions
// worked out by hand.
//
// Tolerance: every expected value below is a sum of at most ten decimal
// steps such as 0.7 or 0.4, none of which is exact in binary; each addition
// or mirror (2M - p) rounds by at most one ulp of numbers below 10 (~2e-15),
// so 1e-12 is far above rounding and far below any one-step mistake (>= 0.1).
#include <vector>

#include <gtest/gtest.h>

#include "core/grid.hpp"
#include "worlds/axis_bounce.hpp"

namespace foresight::worlds {
namespace {

constexpr double kTol = 1e-12;

struct Tick {
  double p, v;
};

// Runs reflect_step from (p, v) and compares every tick with `expected`.
void expect_trajectory(double p, double v, double max, const std::vector<Tick>& expected) {
  for (size_t k = 0; k < expected.size(); ++k) {
    reflect_step(p, v, max);
    EXPECT_NEAR(p, expected[k].p, kTol) << "position after tick " << k + 1;
    EXPECT_NEAR(v, expected[k].v, kTol) << "velocity after tick " << k + 1;
  }
}

TEST(ReflectStep, UpperWallWithSpeed07OnFiveCells) {
  // W = 5: positions in [0, 4]. From 3.0 at +0.7:
  //   3.7; 4.4 > 4 -> 2*4 - 4.4 = 3.6 and v = -0.7; 2.9; 2.2; 1.5; 0.8; 0.1;
  //   -0.6 < 0 -> 0.6 and v = +0.7; 1.3.
  expect_trajectory(3.0, 0.7, 4.0,
                    {{3.7, 0.7}, {3.6, -0.7}, {2.9, -0.7}, {2.2, -0.7}, {1.5, -0.7},
                     {0.8, -0.7}, {0.1, -0.7}, {0.6, 0.7}, {1.3, 0.7}});
}

TEST(ReflectStep, LowerWallWithSpeedMinus04) {
  // From 0.5 at -0.4: 0.1; -0.3 < 0 -> 0.3 and v = +0.4; 0.7; 1.1.
  expect_trajectory(0.5, -0.4, 4.0, {{0.1, -0.4}, {0.3, 0.4}, {0.7, 0.4}, {1.1, 0.4}});
}

TEST(ReflectStep, UnitSpeedTouchesTheWallWithoutTurning) {
  // From 3 at +1 on [0, 4]: 4 is on the wall, not beyond it, so v stays +1;
  // then 5 > 4 -> 3 and v = -1; 2; 1; 0 (on the wall, v stays -1);
  // -1 < 0 -> 1 and v = +1; 2.
  expect_trajectory(3.0, 1.0, 4.0,
                    {{4.0, 1.0}, {3.0, -1.0}, {2.0, -1.0}, {1.0, -1.0}, {0.0, -1.0},
                     {1.0, 1.0}, {2.0, 1.0}});
}

TEST(ReflectStep, AtRestStaysPut) {
  expect_trajectory(4.0, 0.0, 4.0, {{4.0, 0.0}, {4.0, 0.0}});
  expect_trajectory(0.0, 0.0, 4.0, {{0.0, 0.0}});
}

TEST(AxisBounce, StepsBothAxesNearAllFourWalls) {
  // W = 5, H = 4: x in [0, 4], y in [0, 3]; no static cells.
  const Grid grid(5, 4);
  const AxisBounce motion(4, 0.2, 1.0, false);
  std::vector<Obstacle> o(4);
  o[0] = {Vec2(3.0, 2.0), Vec2(0.7, 0.0)};   // towards the right wall
  o[1] = {Vec2(1.0, 0.5), Vec2(0.0, -0.4)};  // towards the top wall (y = 0)
  o[2] = {Vec2(2.0, 2.0), Vec2(0.0, 1.0)};   // towards the bottom wall (y = 3)
  o[3] = {Vec2(0.3, 1.0), Vec2(-0.7, 0.0)};  // towards the left wall

  // Expected (p, v) of each obstacle after ticks 1, 2, 3, 4, worked by hand:
  //  o0 x: 3.7 (+.7); 4.4 -> 3.6 (-.7); 2.9; 2.2              y stays 2
  //  o1 y: 0.1 (-.4); -0.3 -> 0.3 (+.4); 0.7; 1.1             x stays 1
  //  o2 y: 3.0 (+1, on the wall); 4 -> 2 (-1); 1.0; 0.0 (-1)  x stays 2
  //  o3 x: -0.4 -> 0.4 (+.7); 1.1; 1.8; 2.5                   y stays 1
  const double ex[4][4][2] = {{{3.7, 0.7}, {3.6, -0.7}, {2.9, -0.7}, {2.2, -0.7}},
                              {{0.1, -0.4}, {0.3, 0.4}, {0.7, 0.4}, {1.1, 0.4}},
                              {{3.0, 1.0}, {2.0, -1.0}, {1.0, -1.0}, {0.0, -1.0}},
                              {{0.4, 0.7}, {1.1, 0.7}, {1.8, 0.7}, {2.5, 0.7}}};
  const bool along_x[4] = {true, false, false, true};
  const Vec2 fixed[4] = {Vec2(0, 2.0), Vec2(1.0, 0), Vec2(2.0, 0), Vec2(0, 1.0)};

  for (int k = 0; k < 4; ++k) {
    motion.step(grid, o);
    for (int i = 0; i < 4; ++i) {
      const int a = along_x[i] ? 0 : 1, b = 1 - a;
      EXPECT_NEAR(o[i].p(a), ex[i][k][0], kTol) << "obstacle " << i << " tick " << k + 1;
      EXPECT_NEAR(o[i].v(a), ex[i][k][1], kTol) << "obstacle " << i << " tick " << k + 1;
      EXPECT_EQ(o[i].p(b), fixed[i](b)) << "obstacle " << i << " left its axis";
      EXPECT_EQ(o[i].v(b), 0.0) << "obstacle " << i << " gained a cross velocity";
    }
  }
}

TEST(AxisBounce, PassesOverStaticCellsByDefault) {
  Grid grid(5, 5);
  grid.set_blocked({3, 2}, true);
  const AxisBounce motion(1, 0.2, 1.0, false);
  std::vector<Obstacle> o{{Vec2(2.0, 2.0), Vec2(0.7, 0.0)}};
  motion.step(grid, o);  // 2.7 is in cell 3 (blocked): passes over it
  EXPECT_NEAR(o[0].p.x(), 2.7, kTol);
  EXPECT_NEAR(o[0].v.x(), 0.7, kTol);
}

TEST(AxisBounce, BounceOnStaticStaysPutAndReverses) {
  Grid grid(5, 5);
  grid.set_blocked({3, 2}, true);
  const AxisBounce motion(2, 0.2, 1.0, true);
  std::vector<Obstacle> o{{Vec2(2.0, 2.0), Vec2(0.7, 0.0)},  // next cell is static at once
                          {Vec2(2.0, 2.0), Vec2(0.4, 0.0)}};  // one free step first
  // o0: 2.0 + 0.7 = 2.7 lies in cell 3 (static): stays at 2.0, v = -0.7;
  //     then 1.3 (cell 1, free); 0.6.
  // o1: 2.4 (cell 2, free); 2.8 would be cell 3: stays at 2.4, v = -0.4; 2.0.
  const double ex[2][3][2] = {{{2.0, -0.7}, {1.3, -0.7}, {0.6, -0.7}},
                              {{2.4, 0.4}, {2.4, -0.4}, {2.0, -0.4}}};
  for (int k = 0; k < 3; ++k) {
    motion.step(grid, o);
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(o[i].p.x(), ex[i][k][0], kTol) << "obstacle " << i << " tick " << k + 1;
      EXPECT_NEAR(o[i].v.x(), ex[i][k][1], kTol) << "obstacle " << i << " tick " << k + 1;
      EXPECT_EQ(o[i].p.y(), 2.0);
    }
  }
}

TEST(AxisBounce, BounceOnStaticAlongY) {
  Grid grid(4, 6);
  grid.set_blocked({1, 1}, true);
  const AxisBounce motion(1, 0.2, 1.0, true);
  // From y = 2.5 at -0.5: 2.0 (cell 2, free); 1.5 rounds half up to cell 2,
  // free; 1.0 is cell 1, static: stays at 1.5, v = +0.5; 2.0.
  std::vector<Obstacle> o{{Vec2(1.0, 2.5), Vec2(0.0, -0.5)}};
  const double ex[4][2] = {{2.0, -0.5}, {1.5, -0.5}, {1.5, 0.5}, {2.0, 0.5}};
  for (int k = 0; k < 4; ++k) {
    motion.step(grid, o);
    EXPECT_NEAR(o[0].p.y(), ex[k][0], kTol) << "tick " << k + 1;
    EXPECT_NEAR(o[0].v.y(), ex[k][1], kTol) << "tick " << k + 1;
  }
}

}  // namespace
}  // namespace foresight::worlds
