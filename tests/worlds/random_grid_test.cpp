// The paper's random world (worlds/random_grid.hpp), built through the
// registry as an experiment file would build it.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "tests/worlds/plugins_fixture.hpp"
#include "worlds/world.hpp"

namespace foresight::worlds {
namespace {

using testing::WorldPlugins;
using ::testing::HasSubstr;

json grid_json(int w, int h, long long statics, int dynamics, bool require_path = true) {
  return {{"type", "random_grid"},
          {"width", w},
          {"height", h},
          {"static_obstacles", statics},
          {"require_path", require_path},
          {"dynamic_obstacles", {{"type", "axis_bounce"}, {"count", dynamics}}}};
}

TEST(RandomGrid, CountsAreThoseRequested) {
  WorldPlugins plugins;
  const auto gen = plugins.world(grid_json(20, 15, 60, 25));
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    Rng rng = make_rng(seed);
    const World w = gen->generate(rng);
    EXPECT_EQ(w.grid().width(), 20);
    EXPECT_EQ(w.grid().height(), 15);
    EXPECT_EQ(w.grid().count_blocked(), 60) << "seed " << seed;
    EXPECT_EQ(w.obstacles().size(), 25u) << "seed " << seed;
  }
}

TEST(RandomGrid, ZeroObstacles) {
  WorldPlugins plugins;
  Rng rng = make_rng(3);
  const World w = plugins.world(grid_json(6, 5, 0, 0))->generate(rng);
  EXPECT_EQ(w.grid().count_blocked(), 0);
  EXPECT_TRUE(w.obstacles().empty());
}

TEST(RandomGrid, DefaultStartAndGoal) {
  WorldPlugins plugins;
  Rng rng = make_rng(5);
  const World w = plugins.world(grid_json(17, 11, 10, 3))->generate(rng);
  EXPECT_EQ(w.start(), (Cell{1, 1}));
  EXPECT_EQ(w.goal(), (Cell{15, 9}));  // (W-2, H-2)
}

TEST(RandomGrid, GivenStartAndGoal) {
  WorldPlugins plugins;
  json j = grid_json(9, 7, 5, 3);
  j["start"] = {0, 6};
  j["goal"] = {8, 0};
  Rng rng = make_rng(5);
  const World w = plugins.world(j)->generate(rng);
  EXPECT_EQ(w.start(), (Cell{0, 6}));
  EXPECT_EQ(w.goal(), (Cell{8, 0}));
}

// A dense map (every cell but start and goal static on a 5x5 grid, no path
// required) and many obstacles on a small free map: a placement that
// ignored start or goal would hit them with near certainty (each of 400
// obstacles has a 2/23 chance per cell pick).
TEST(RandomGrid, NothingOnStartOrGoal) {
  WorldPlugins plugins;
  for (const Cell start : {Cell{1, 1}, Cell{0, 0}, Cell{2, 3}}) {
    json full = grid_json(5, 5, 23, 400, false);
    full["start"] = {start.x, start.y};
    full["goal"] = {4, 4};
    json sparse = grid_json(5, 5, 12, 400, false);
    sparse["start"] = {start.x, start.y};
    sparse["goal"] = {4, 4};
    for (const json& j : {full, sparse}) {
      const auto gen = plugins.world(j);
      for (std::uint64_t seed = 1; seed <= 10; ++seed) {
        Rng rng = make_rng(seed);
        const World w = gen->generate(rng);
        EXPECT_FALSE(w.grid().blocked(w.start()));
        EXPECT_FALSE(w.grid().blocked(w.goal()));
        EXPECT_EQ(w.grid().count_blocked(), j.at("static_obstacles").get<int>());
        for (const Obstacle& o : w.obstacles()) {
          EXPECT_NE(cell_of(o.p), w.start());
          EXPECT_NE(cell_of(o.p), w.goal());
        }
      }
    }
  }
}

TEST(RandomGrid, ObstaclesStartAtCellCentresInsideTheGrid) {
  WorldPlugins plugins;
  Rng rng = make_rng(11);
  const World w = plugins.world(grid_json(13, 8, 20, 200))->generate(rng);
  for (const Obstacle& o : w.obstacles()) {
    EXPECT_EQ(o.p.x(), std::round(o.p.x()));
    EXPECT_EQ(o.p.y(), std::round(o.p.y()));
    EXPECT_TRUE(w.grid().in_bounds(cell_of(o.p)));
  }
}

TEST(RandomGrid, BounceOnStaticObstaclesAreNotPlacedOnStaticCells) {
  WorldPlugins plugins;
  json j = grid_json(8, 8, 40, 300);
  j["dynamic_obstacles"]["bounce_on_static"] = true;
  const auto gen = plugins.world(j);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Rng rng = make_rng(seed);
    const World w = gen->generate(rng);
    for (const Obstacle& o : w.obstacles()) EXPECT_FALSE(w.grid().blocked(cell_of(o.p)));
  }
}

// 45 % static cells on 20x20: a map drawn without the check is often cut
// (the second half of the test shows it is, so the first half has teeth).
TEST(RandomGrid, RequirePathGivesConnectedMaps) {
  WorldPlugins plugins;
  const auto with = plugins.world(grid_json(20, 20, 180, 0, true));
  const auto without = plugins.world(grid_json(20, 20, 180, 0, false));
  int cut = 0;
  for (std::uint64_t seed = 1; seed <= 30; ++seed) {
    Rng a = make_rng(seed), b = make_rng(seed);
    const World w = with->generate(a);
    EXPECT_TRUE(connected(w.grid(), w.start(), w.goal())) << "seed " << seed;
    EXPECT_EQ(w.grid().count_blocked(), 180);
    if (!connected(without->generate(b).grid(), w.start(), w.goal())) ++cut;
  }
  EXPECT_GT(cut, 0) << "the density is too low for this test to mean anything";
}

TEST(RandomGrid, EightConnectivity) {
  WorldPlugins plugins;
  json j = grid_json(20, 20, 160, 0, true);
  j["connectivity"] = 8;
  const auto gen = plugins.world(j);
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Rng rng = make_rng(seed);
    const World w = gen->generate(rng);
    EXPECT_EQ(w.grid().connectivity(), Connectivity::eight);
    EXPECT_TRUE(connected(w.grid(), w.start(), w.goal())) << "seed " << seed;
  }
}

TEST(RandomGrid, RunsOutOfRedrawsAsAnInputError) {
  // 5x5 with every cell but start (1,1) and goal (3,3) static: never connected.
  WorldPlugins plugins;
  json j = grid_json(5, 5, 23, 0, true);
  j["max_redraws"] = 4;
  const auto gen = plugins.world(j);
  Rng rng = make_rng(1);
  try {
    gen->generate(rng);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("4 draws"));
  }
}

bool same_world(const World& a, const World& b) {
  if (a.grid().data() != b.grid().data() || a.obstacles().size() != b.obstacles().size())
    return false;
  for (size_t i = 0; i < a.obstacles().size(); ++i)
    if (a.obstacles()[i].p != b.obstacles()[i].p || a.obstacles()[i].v != b.obstacles()[i].v)
      return false;
  return true;
}

TEST(RandomGrid, PureFunctionOfTheSeed) {
  WorldPlugins plugins;
  const json j = grid_json(30, 20, 150, 40);
  const auto gen1 = plugins.world(j);
  const auto gen2 = plugins.world(j);  // a second generator: no hidden state either
  for (const std::uint64_t seed : {std::uint64_t{1}, std::uint64_t{2}, std::uint64_t{12345},
                                   derive_seed(7, 0, 3, "world")}) {
    Rng a = make_rng(seed), b = make_rng(seed), c = make_rng(seed);
    const World wa = gen1->generate(a);
    const World wb = gen2->generate(b);
    const World wc = gen1->generate(c);
    EXPECT_TRUE(same_world(wa, wb)) << "seed " << seed;
    EXPECT_TRUE(same_world(wa, wc)) << "seed " << seed;
    EXPECT_EQ(a(), b()) << "the generators consumed different numbers of draws";
  }
  Rng s1 = make_rng(1), s2 = make_rng(2);
  const World w1 = gen1->generate(s1), w2 = gen1->generate(s2);
  EXPECT_NE(w1.grid().data(), w2.grid().data());
  EXPECT_FALSE(same_world(w1, w2));
}

TEST(RandomGrid, SpeedsInRangeAlongExactlyOneAxis) {
  WorldPlugins plugins;
  json j = grid_json(40, 30, 100, 2000);
  j["dynamic_obstacles"]["speed_min"] = 0.3;
  j["dynamic_obstacles"]["speed_max"] = 0.8;
  Rng rng = make_rng(9);
  const World w = plugins.world(j)->generate(rng);
  int xpos = 0, xneg = 0, ypos = 0, yneg = 0;
  double lo = 1.0, hi = 0.0;
  for (const Obstacle& o : w.obstacles()) {
    const bool on_x = o.v.x() != 0.0, on_y = o.v.y() != 0.0;
    EXPECT_NE(on_x, on_y) << "velocity (" << o.v.x() << ", " << o.v.y() << ")";
    const double s = o.v.norm();
    EXPECT_GE(s, 0.3);
    EXPECT_LE(s, 0.8);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
    xpos += o.v.x() > 0;
    xneg += o.v.x() < 0;
    ypos += o.v.y() > 0;
    yneg += o.v.y() < 0;
  }
  // Each of the four directions has probability 1/4: with 2000 obstacles the
  // count is 500 +/- 19 (one sigma); 400 is more than 5 sigma below.
  EXPECT_GT(xpos, 400);
  EXPECT_GT(xneg, 400);
  EXPECT_GT(ypos, 400);
  EXPECT_GT(yneg, 400);
  // Uniform speeds fill the range: the extremes of 2000 draws lie within
  // 0.01 of the bounds except with probability 2 * (1 - 0.01/0.5)^2000 ~ 1e-17.
  EXPECT_LT(lo, 0.31);
  EXPECT_GT(hi, 0.79);
}

// speed_min == speed_max is allowed by the check (only speed_min > speed_max
// is an error), e.g. the constant speed of a sweep point. boost's
// uniform_real_distribution(a, a) never returns (it redraws until the value
// is below max), so this test hung before the fix in axis_bounce.cpp.
TEST(RandomGrid, EqualSpeedBounds) {
  WorldPlugins plugins;
  json j = grid_json(10, 10, 0, 50);
  j["dynamic_obstacles"]["speed_min"] = 0.5;
  j["dynamic_obstacles"]["speed_max"] = 0.5;
  Rng rng = make_rng(2);
  const World w = plugins.world(j)->generate(rng);
  ASSERT_EQ(w.obstacles().size(), 50u);
  for (const Obstacle& o : w.obstacles()) EXPECT_DOUBLE_EQ(o.v.norm(), 0.5);
}

// ---- impossible worlds: InputErrors naming the JSON pointer -------------

std::string error_of(const WorldPlugins& plugins, const json& j) {
  try {
    plugins.world(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(RandomGridErrors, TooManyStaticObstacles) {
  WorldPlugins plugins;
  // 5x4 = 20 cells, 18 not start or goal.
  const std::string e = error_of(plugins, grid_json(5, 4, 19, 0, false));
  EXPECT_THAT(e, HasSubstr("test.json: /static_obstacles"));
  EXPECT_THAT(e, HasSubstr("19 static obstacles do not fit"));
  EXPECT_THAT(e, HasSubstr("18 cells"));
  // Exactly 18 fits.
  EXPECT_NO_THROW(plugins.world(grid_json(5, 4, 18, 0, false)));
}

TEST(RandomGridErrors, StartOutsideTheGrid) {
  WorldPlugins plugins;
  json j = grid_json(6, 5, 0, 0);
  j["start"] = {6, 0};
  const std::string e = error_of(plugins, j);
  EXPECT_THAT(e, HasSubstr("test.json: /start"));
  EXPECT_THAT(e, HasSubstr("outside the 6x5 grid"));
  j["start"] = {0, -1};
  EXPECT_THAT(error_of(plugins, j), HasSubstr("/start"));
}

TEST(RandomGridErrors, GoalOutsideTheGrid) {
  WorldPlugins plugins;
  json j = grid_json(6, 5, 0, 0);
  j["goal"] = {2, 5};
  const std::string e = error_of(plugins, j);
  EXPECT_THAT(e, HasSubstr("test.json: /goal"));
  EXPECT_THAT(e, HasSubstr("goal [2, 5] is outside the 6x5 grid"));
}

TEST(RandomGridErrors, TinyGridWhereStartIsGoal) {
  // On 3x3 the default goal (W-2, H-2) = (1, 1) is the default start: fine.
  WorldPlugins plugins;
  Rng rng = make_rng(1);
  const World w = plugins.world(grid_json(3, 3, 8, 0, false))->generate(rng);
  EXPECT_EQ(w.start(), w.goal());
  EXPECT_EQ(w.grid().count_blocked(), 8);
  EXPECT_THAT(error_of(plugins, grid_json(3, 3, 9, 0, false)), HasSubstr("/static_obstacles"));
}

TEST(RandomGridErrors, ConnectivityFive) {
  WorldPlugins plugins;
  json j = grid_json(6, 5, 0, 0);
  j["connectivity"] = 5;
  const std::string e = error_of(plugins, j);
  EXPECT_THAT(e, HasSubstr("test.json: /connectivity"));
  EXPECT_THAT(e, HasSubstr("4 or 8"));
}

TEST(RandomGridErrors, SpeedMinAboveSpeedMax) {
  WorldPlugins plugins;
  json j = grid_json(6, 5, 0, 3);
  j["dynamic_obstacles"]["speed_min"] = 0.9;
  j["dynamic_obstacles"]["speed_max"] = 0.4;
  const std::string e = error_of(plugins, j);
  EXPECT_THAT(e, HasSubstr("test.json: /dynamic_obstacles/speed_min"));
  EXPECT_THAT(e, HasSubstr("speed_min is larger than speed_max"));
}

TEST(RandomGridErrors, NoRoomForBouncingObstacles) {
  WorldPlugins plugins;
  json j = grid_json(4, 4, 14, 1, false);  // every cell but start and goal is static
  j["dynamic_obstacles"]["bounce_on_static"] = true;
  EXPECT_THAT(error_of(plugins, j), HasSubstr("/dynamic_obstacles/count"));
  j["dynamic_obstacles"]["bounce_on_static"] = false;  // passing over static cells: fine
  EXPECT_NO_THROW(plugins.world(j));
}

// ---- worlds::connected on hand-drawn maps -------------------------------

Grid parse(const std::vector<std::string>& rows, Connectivity c) {
  Grid g(static_cast<int>(rows[0].size()), static_cast<int>(rows.size()), c);
  for (int y = 0; y < g.height(); ++y)
    for (int x = 0; x < g.width(); ++x)
      if (rows[static_cast<size_t>(y)][static_cast<size_t>(x)] == '@') g.set_blocked({x, y}, true);
  return g;
}

TEST(Connected, WallCutsTheMap) {
  const std::vector<std::string> rows = {"..@..", "..@..", "..@..", "....."};
  EXPECT_TRUE(connected(parse(rows, Connectivity::four), {0, 0}, {4, 0}));  // around the bottom
  const std::vector<std::string> cut = {"..@..", "..@..", "..@..", "..@.."};
  EXPECT_FALSE(connected(parse(cut, Connectivity::four), {0, 0}, {4, 0}));
  EXPECT_FALSE(connected(parse(cut, Connectivity::eight), {0, 0}, {4, 0}));
}

TEST(Connected, DiagonalsNeverCutCorners) {
  // Only a diagonal joins the two halves, and it cuts the corner of two
  // static cells: not a path in 8-connectivity either.
  const std::vector<std::string> rows = {".@", "@."};
  EXPECT_FALSE(connected(parse(rows, Connectivity::four), {0, 0}, {1, 1}));
  EXPECT_FALSE(connected(parse(rows, Connectivity::eight), {0, 0}, {1, 1}));
  // With both sides free the diagonal is allowed (and a straight path exists too).
  const std::vector<std::string> open = {"..", ".."};
  EXPECT_TRUE(connected(parse(open, Connectivity::eight), {0, 0}, {1, 1}));
}

TEST(Connected, BlockedEndpoints) {
  const std::vector<std::string> rows = {"@..", "...", "..@"};
  EXPECT_FALSE(connected(parse(rows, Connectivity::four), {0, 0}, {1, 1}));
  EXPECT_FALSE(connected(parse(rows, Connectivity::four), {1, 1}, {2, 2}));
  EXPECT_TRUE(connected(parse(rows, Connectivity::four), {1, 0}, {1, 2}));
}

}  // namespace
}  // namespace foresight::worlds
