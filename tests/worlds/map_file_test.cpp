// Map readers (worlds/map_file.hpp) on small hand-written files with known
// answers, and the map worlds built through the registry.
#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "tests/worlds/plugins_fixture.hpp"
#include "worlds/map_file.hpp"
#include "worlds/map_world.hpp"

namespace foresight::worlds {
namespace {

using ::testing::HasSubstr;
using testing::WorldPlugins;

std::string data(const std::string& rel) { return std::string(FORESIGHT_SOURCE_DIR) + "/" + rel; }

// Throws InputError whose message contains `part`.
template <class F>
void expect_input_error(F&& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected: " << part;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

std::vector<Cell> blocked_cells(const Grid& g) {
  std::vector<Cell> out;
  for (int i = 0; i < g.size(); ++i)
    if (g.blocked(i)) out.push_back(g.cell(i));
  return out;
}

// tests/data/maps/tiny.map, rows from the top:
//   ..@..
//   .T.G.
//   S.O.W
//   .....
TEST(MovingAiMap, SizeBlockedCellsAndRowsFromTheTop) {
  const Grid g = read_movingai_map(data("tests/data/maps/tiny.map"));
  EXPECT_EQ(g.width(), 5);
  EXPECT_EQ(g.height(), 4);
  EXPECT_EQ(g.connectivity(), Connectivity::eight);
  const std::vector<Cell> expected = {{2, 0}, {1, 1}, {2, 2}, {4, 2}};  // @ T O W
  EXPECT_EQ(blocked_cells(g), expected);
  EXPECT_FALSE(g.blocked(Cell{3, 1}));  // G
  EXPECT_FALSE(g.blocked(Cell{0, 2}));  // S
}

TEST(MovingAiMap, CrlfReadsTheSameGrid) {
  const Grid lf = read_movingai_map(data("tests/data/maps/tiny.map"));
  const Grid crlf = read_movingai_map(data("tests/data/maps/tiny_crlf.map"), Connectivity::four);
  EXPECT_EQ(crlf.connectivity(), Connectivity::four);
  EXPECT_EQ(lf.data(), crlf.data());
}

TEST(MovingAiMap, HeaderInEitherOrder) {
  const Grid g = parse_movingai_map("type octile\nwidth 2\nheight 1\nmap\n.@\n", "m");
  EXPECT_EQ(g.width(), 2);
  EXPECT_EQ(g.height(), 1);
  EXPECT_TRUE(g.blocked(Cell{1, 0}));
}

TEST(MovingAiMap, MalformedFilesNameTheLine) {
  const std::string h = "type octile\nheight 2\nwidth 3\nmap\n";
  expect_input_error([&] { parse_movingai_map(h + "...\n...\n...\n", "m.map"); },
                     "m.map:7: more rows than the header's height 2");
  expect_input_error([&] { parse_movingai_map(h + "...\n", "m.map"); },
                     "m.map:6: truncated: the header says height 2, found 1 rows");
  expect_input_error([&] { parse_movingai_map(h + "...\n....\n", "m.map"); },
                     "m.map:6: row 1 has 4 characters, the header says width 3");
  expect_input_error([&] { parse_movingai_map(h + "...\n.?.\n", "m.map"); },
                     "m.map:6:2: unknown map character '?'");
  expect_input_error([&] { parse_movingai_map("type octile\nwidth 3\nmap\n...\n", "m.map"); },
                     "m.map:3: missing header line 'height H'");
  expect_input_error([&] { parse_movingai_map("height 1\nwidth 3\nmap\n...\n", "m.map"); },
                     "m.map:3: missing header line 'type octile'");
  expect_input_error([&] { parse_movingai_map("type octile\nheight x\n", "m.map"); },
                     "m.map:2: expected height in [1, 65536]");
  expect_input_error([&] { parse_movingai_map("type octile\nheight 2\n", "m.map"); },
                     "m.map:3: truncated header");
  expect_input_error([&] { read_movingai_map(data("tests/data/maps/none.map")); },
                     "none.map: cannot read");
}

TEST(Scenario, OldFormatWithSpacesAndTwoDecimals) {
  const Scenario s = read_scenario(data("tests/data/maps/tiny.map.scen"));
  EXPECT_EQ(s.version, "1.0");
  ASSERT_EQ(s.queries.size(), 3u);
  const ScenarioQuery& q = s.queries[2];
  EXPECT_EQ(q.line, 4);
  EXPECT_EQ(q.bucket, 1);
  EXPECT_EQ(q.map, "maps/x/tiny.map");
  EXPECT_EQ(q.width, 5);
  EXPECT_EQ(q.height, 4);
  EXPECT_EQ(q.start, (Cell{1, 0}));
  EXPECT_EQ(q.goal, (Cell{3, 0}));
  EXPECT_DOUBLE_EQ(q.optimal, 9.41);
  EXPECT_NEAR(q.tolerance, 0.005, 1e-7);  // two decimals printed
  // The map field is a path that does not exist here: the map next to the file is used.
  EXPECT_EQ(find_scenario_map(data("tests/data/maps/tiny.map.scen"), q.map),
            data("tests/data/maps/tiny.map"));
}

TEST(Scenario, ToleranceFollowsThePrintedPrecision) {
  // %g (six significant digits, trailing zeros dropped): one unit of the sixth digit.
  const Scenario g = parse_scenario(
      "version 1\n0\tm.map\t9\t9\t0\t0\t1\t1\t1\n0\tm.map\t9\t9\t0\t0\t3\t2\t3.41421\n"
      "0\tm.map\t9\t9\t0\t0\t8\t8\t294.764\n",
      "g.scen");
  ASSERT_EQ(g.queries.size(), 3u);
  EXPECT_NEAR(g.queries[0].tolerance, 1e-5, 1e-8);
  EXPECT_NEAR(g.queries[1].tolerance, 1e-5, 1e-8);
  EXPECT_NEAR(g.queries[2].tolerance, 1e-3, 1e-6);
  // Fixed eight decimals: half a unit of the eighth.
  const Scenario f = parse_scenario(
      "version 1\n0\tm.map\t9\t9\t0\t0\t1\t0\t1.00000000\n0\tm.map\t9\t9\t0\t0\t1\t1\t1.41421356\n",
      "f.scen");
  EXPECT_NEAR(f.queries[0].tolerance, 5e-9, 2e-9);
  EXPECT_LT(f.queries[1].tolerance, 1e-8);
}

TEST(Scenario, MalformedLinesNameTheLine) {
  expect_input_error([] { parse_scenario("version 1\n0\tm.map\t9\t9\t0\t0\t1\n", "s.scen"); },
                     "s.scen:2: expected 9 fields");
  expect_input_error([] { parse_scenario("version 1\n0 m.map 9 9 0 0 1 1 x\n", "s.scen"); },
                     "s.scen:2: expected a non-negative optimal length");
  expect_input_error([] { parse_scenario("version 1\n0 m.map 9 9 0 0 9 1 8\n", "s.scen"); },
                     "s.scen:2: start or goal outside the 9x9 map");
  expect_input_error([] { parse_scenario("version 1\n", "s.scen"); }, "s.scen: no queries");
}

// tests/data/maps/tiny.pgm, 4x3, rows from the top of the image:
//   0 254 254 205
//   254 0 254 254
//   254 254 254 0
// p = (255 - v) / 255: 0 is occupied, 254 free, 205 (p = 0.196...) uncertain.
const std::vector<Cell> kRosBlocked = {{0, 0}, {3, 0}, {1, 1}, {3, 2}};

TEST(RosMap, TrinaryPgmImageRowZeroIsTheTop) {
  const RosMap m = read_ros_map(data("tests/data/maps/tiny.yaml"));
  EXPECT_EQ(m.grid.width(), 4);
  EXPECT_EQ(m.grid.height(), 3);
  EXPECT_EQ(blocked_cells(m.grid), kRosBlocked);
  EXPECT_EQ(m.uncertain_cells, 1);
  EXPECT_DOUBLE_EQ(m.resolution, 0.5);
  EXPECT_EQ(m.mode, "trinary");
  EXPECT_THAT(m.image, HasSubstr("tests/data/maps/tiny.pgm"));
}

TEST(RosMap, AsciiPgmAndPngReadAlike) {
  EXPECT_EQ(read_ros_map(data("tests/data/maps/tiny_ascii.yaml")).grid.data(),
            read_ros_map(data("tests/data/maps/tiny.yaml")).grid.data());
  // The PNG is the same picture in RGB, with pixel (2, 1) pure red: mean 85, p = 0.667 > 0.65.
  std::vector<Cell> expected = kRosBlocked;
  expected.insert(expected.begin() + 3, Cell{2, 1});
  EXPECT_EQ(blocked_cells(read_ros_map(data("tests/data/maps/tiny_png.yaml")).grid), expected);
}

TEST(RosMap, NegateAndUncertainFree) {
  // negate: c = 255 - v, so only the three black pixels are free.
  const RosMap neg = read_ros_map(data("tests/data/maps/tiny_negate.yaml"));
  EXPECT_EQ(neg.grid.count_blocked(), 9);
  EXPECT_FALSE(neg.grid.blocked(Cell{0, 0}));
  EXPECT_FALSE(neg.grid.blocked(Cell{3, 2}));
  const RosMap free = read_ros_map(data("tests/data/maps/tiny.yaml"), Uncertain::free);
  EXPECT_FALSE(free.grid.blocked(Cell{3, 0}));
  EXPECT_EQ(free.grid.count_blocked(), 3);
}

TEST(RosMap, OriginIsTheLowerLeftPixel) {
  // origin [-1, 2, 0], resolution 0.5: the bottom-left cell (0, H-1) = (0, 2)
  // has its centre at (-1 + 0.25, 2 + 0.25); the top-right (3, 0) at (0.75, 3.25).
  const RosMap m = read_ros_map(data("tests/data/maps/tiny.yaml"));
  const Vec2 bl = m.world_of(Vec2(0, 2)), tr = m.world_of(Vec2(3, 0));
  EXPECT_NEAR(bl.x(), -0.75, 1e-12);
  EXPECT_NEAR(bl.y(), 2.25, 1e-12);
  EXPECT_NEAR(tr.x(), 0.75, 1e-12);
  EXPECT_NEAR(tr.y(), 3.25, 1e-12);
  EXPECT_EQ(m.cell_of_world(Vec2(-0.99, 2.01)), (Cell{0, 2}));
  EXPECT_EQ(m.cell_of_world(Vec2(0.99, 3.49)), (Cell{3, 0}));
  for (int i = 0; i < m.grid.size(); ++i) {
    const Cell c = m.grid.cell(i);
    EXPECT_EQ(m.cell_of_world(m.world_of(Vec2(c.x, c.y))), c);
  }
  // With a yaw the conversion still round-trips.
  RosMap r = m;
  r.origin_yaw = 0.7;
  for (int i = 0; i < r.grid.size(); ++i) {
    const Cell c = r.grid.cell(i);
    EXPECT_EQ(r.cell_of_world(r.world_of(Vec2(c.x, c.y))), c);
  }
}

TEST(RosMap, MalformedFilesNameTheFileAndLine) {
  const std::string b = data("tests/bad_inputs/");
  expect_input_error([&] { read_ros_map(b + "bad_key.yaml"); },
                     "bad_key.yaml:4:1: unknown key 'negte' (did you mean 'negate'?)");
  expect_input_error([&] { read_ros_map(b + "missing_image.yaml"); },
                     "missing_image.yaml:1:8: image '");
  expect_input_error([&] { read_ros_map(b + "truncated_image.yaml"); },
                     "truncated.pgm:4: truncated: the pixel data has 7 bytes");
  expect_input_error([&] { read_ros_map(b + "malformed.yaml"); }, "malformed.yaml:3:");
}

json map_world(const std::string& file, Cell start, Cell goal, int count) {
  return {{"type", "movingai_map"},
          {"map", file},
          {"start", {start.x, start.y}},
          {"goal", {goal.x, goal.y}},
          {"dynamic_obstacles", {{"type", "axis_bounce"}, {"count", count}}}};
}

TEST(MapWorld, MovingAiMapWithMovingObstacles) {
  WorldPlugins plugins;
  const auto gen = plugins.world(map_world(data("tests/data/maps/tiny.map"), {0, 0}, {4, 3}, 6));
  Rng rng = make_rng(5);
  const World w = gen->generate(rng);
  EXPECT_EQ(w.grid().data(), read_movingai_map(data("tests/data/maps/tiny.map")).data());
  EXPECT_EQ(w.grid().connectivity(), Connectivity::eight);
  EXPECT_EQ(w.start(), (Cell{0, 0}));
  EXPECT_EQ(w.goal(), (Cell{4, 3}));
  ASSERT_EQ(w.obstacles().size(), 6u);
  for (const auto& o : w.obstacles()) {
    EXPECT_FALSE(cell_of(o.p) == w.start());
    EXPECT_FALSE(cell_of(o.p) == w.goal());
  }
  // The same stream gives the same world (obstacles placed as random_grid places them).
  Rng again = make_rng(5);
  const World w2 = gen->generate(again);
  for (size_t i = 0; i < w.obstacles().size(); ++i)
    EXPECT_EQ(w.obstacles()[i].p, w2.obstacles()[i].p);
}

TEST(MapWorld, RosMapWorld) {
  WorldPlugins plugins;
  json j = map_world(data("tests/data/maps/tiny.yaml"), {1, 2}, {2, 0}, 0);
  j["type"] = "ros_map";
  const auto gen = plugins.world(j);
  Rng rng = make_rng(1);
  EXPECT_EQ(gen->generate(rng).grid().count_blocked(), 4);
}

TEST(MapWorld, RelativeMapPathIsRelativeToTheExperimentFile) {
  WorldPlugins plugins;
  const json r = resolve_plugin("world", map_world("maps/tiny.map", {0, 0}, {4, 3}, 0),
                                Location{data("tests/data/exp.json"), ""}, plugins.lookup());
  EXPECT_EQ(r["map"], data("tests/data/maps/tiny.map"));
  Rng rng = make_rng(1);
  EXPECT_EQ(plugins.worlds.make(r)->generate(rng).grid().width(), 5);
}

TEST(MapWorld, BadStartGoalOrMissingFields) {
  WorldPlugins plugins;
  const std::string tiny = data("tests/data/maps/tiny.map");
  expect_input_error(
      [&] {
        plugins.world(map_world(tiny, {2, 0}, {4, 3}, 0));
      },
      "start [2, 0] is a blocked cell");
  expect_input_error(
      [&] {
        plugins.world(map_world(tiny, {0, 0}, {5, 3}, 0));
      },
      "goal [5, 3] is outside the 5x4 map");
  // In the PNG map, (1, 0) and (2, 0) are walled in.
  json walled = map_world(data("tests/data/maps/tiny_png.yaml"), {1, 0}, {0, 2}, 0);
  walled["type"] = "ros_map";
  expect_input_error([&] { plugins.world(walled); }, "no path joins start and goal");
  json j = map_world(tiny, {0, 0}, {4, 3}, 0);
  j.erase("goal");
  expect_input_error([&] { plugins.world(j); }, "test.json: /goal: a map world needs a goal cell");
  j = map_world("", {0, 0}, {4, 3}, 0);
  expect_input_error([&] { plugins.world(j); }, "test.json: /map: a map file is required");
}

}  // namespace
}  // namespace foresight::worlds
