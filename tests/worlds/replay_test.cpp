// The pedestrian_replay world (worlds/replay.hpp): known answers on a tiny
// scene file (tests/data/pedestrians/tiny_scene.txt): the metres-to-cells
// conversion, the map of the free area, tracks cut at gaps, pedestrians
// present only while recorded (removed before they enter and after they
// leave), the truth window, and bad input.
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "tests/worlds/plugins_fixture.hpp"
#include "worlds/replay.hpp"

namespace foresight::worlds {
namespace {

using testing::WorldPlugins;

const std::string kScene = std::string(FORESIGHT_SOURCE_DIR) + "/tests/data/pedestrians/tiny_scene.txt";

// Two pedestrians: id 1 walks (0,0) -> (2,0) in steps 0..4; id 2 walks
// (4,2) -> (4,0) in steps 2..6, is missing at step 7 and stands at (4,0) at
// step 8 (a gap: a second track). Bounding box [0,4] x [0,2] m.
json scene(double res = 0.5, double margin = 1.0) {
  return {{"type", "pedestrian_replay"}, {"file", kScene},  {"resolution", res},
          {"margin", margin},           {"free_radius", 1.0}, {"start_x", 0.0},
          {"start_y", 0.0},             {"goal_x", 4.0},    {"goal_y", 0.0},
          {"duration", 100}};
}

TEST(PedestrianReplay, ReadsTracksAndCutsThemAtGaps) {
  const auto rec = read_pedestrian_recording(kScene, 10);
  ASSERT_EQ(rec.tracks.size(), 3u);
  EXPECT_EQ(rec.steps, 9);
  EXPECT_EQ(rec.tracks[0].first, 0);
  EXPECT_EQ(rec.tracks[0].p.size(), 5u);
  EXPECT_EQ(rec.tracks[1].first, 2);
  EXPECT_EQ(rec.tracks[1].last(), 6);
  EXPECT_EQ(rec.tracks[2].first, 8);
  EXPECT_EQ(rec.min, Vec2(0, 0));
  EXPECT_EQ(rec.max, Vec2(4, 2));
}

TEST(PedestrianReplay, MetresToCells) {
  WorldPlugins plugins;
  const auto gen = plugins.world(scene(0.5, 1.0));
  const auto& w = dynamic_cast<const PedestrianReplay&>(*gen);
  // Origin (-1, -1) m; (4 + 2) / 0.5 + 1 = 13 columns, (2 + 2) / 0.5 + 1 = 9 rows.
  EXPECT_EQ(w.origin(), Vec2(-1, -1));
  EXPECT_EQ(w.grid().width(), 13);
  EXPECT_EQ(w.grid().height(), 9);
  EXPECT_EQ(w.to_cells(Vec2(0, 0)), Vec2(2, 2));
  EXPECT_EQ(w.to_cells(Vec2(4, 2)), Vec2(10, 6));
  EXPECT_EQ(w.to_cells(Vec2(1.25, 0.5)), Vec2(4.5, 3));
  EXPECT_EQ(w.start(), (Cell{2, 2}));
  EXPECT_EQ(w.goal(), (Cell{10, 2}));
  // At 0.25 m per cell the same scene has 2 x 12 + 1 = 25 columns.
  const auto fine = plugins.world(scene(0.25, 1.0));
  EXPECT_EQ(dynamic_cast<const PedestrianReplay&>(*fine).grid().width(), 25);
}

TEST(PedestrianReplay, FreeAreaIsWherePeopleWalked) {
  WorldPlugins plugins;
  const auto gen = plugins.world(scene());
  const Grid& g = dynamic_cast<const PedestrianReplay&>(*gen).grid();
  // Free within 1 m (two cells) of a recorded position: along y = 0 m (row
  // 2) from x = 0 to 4 m (columns 2..10: id 1 ends at column 6, id 2 walks
  // down column 10, and column 8 is two cells from both), and along x = 4 m.
  for (int x = 2; x <= 10; ++x) EXPECT_FALSE(g.blocked(Cell{x, 2})) << x;
  for (int y = 2; y <= 6; ++y) EXPECT_FALSE(g.blocked(Cell{10, y})) << y;
  EXPECT_FALSE(g.blocked(Cell{2, 0}));  // 1 m from (0, 0): on the radius
  EXPECT_TRUE(g.blocked(Cell{0, 0}));   // the margin's corner, 1.41 m from (0, 0)
  EXPECT_TRUE(g.blocked(Cell{5, 6}));   // 2 m from the nearest position
  EXPECT_TRUE(g.blocked(Cell{12, 8}));  // 1.41 m from (4, 2)
}

TEST(PedestrianReplay, PedestriansArePresentOnlyWhileRecorded) {
  WorldPlugins plugins;
  const auto gen = plugins.world(scene());
  Rng rng = make_rng(1);
  World world = gen->generate(rng);  // duration 100 > 9 steps: t0 = 0, every track
  ASSERT_EQ(world.obstacles().size(), 3u);
  auto at = [&](size_t i) { return world.obstacles()[i]; };
  // Tick 0: id 1 at (0, 0) m = cell (2, 2), moving 0.5 m = 1 cell per tick along +x.
  EXPECT_TRUE(at(0).present);
  EXPECT_EQ(at(0).p, Vec2(2, 2));
  EXPECT_EQ(at(0).v, Vec2(1, 0));
  EXPECT_FALSE(at(1).present);  // id 2 has not entered yet
  EXPECT_EQ(at(1).p, kParked);
  world.step();
  world.step();  // tick 2
  EXPECT_EQ(at(0).p, Vec2(4, 2));
  EXPECT_TRUE(at(1).present);
  EXPECT_EQ(at(1).p, Vec2(10, 6));
  EXPECT_EQ(at(1).v, Vec2(0, -1));
  // The truth window sees the same future: id 1 leaves after tick 4.
  TruthWindow tw;
  world.truth_window(4, tw);
  EXPECT_EQ(tw.at(2, 0), Vec2(6, 2));
  EXPECT_EQ(tw.at(3, 0), kParked);
  world.step();
  world.step();  // tick 4: id 1's last row, keeps its last velocity
  EXPECT_EQ(at(0).p, Vec2(6, 2));
  EXPECT_EQ(at(0).v, Vec2(1, 0));
  world.step();  // tick 5: id 1 left the scene
  EXPECT_FALSE(at(0).present);
  EXPECT_EQ(at(0).p, kParked);
  EXPECT_TRUE(at(1).present);
  world.step();
  world.step();  // tick 7: the gap in id 2's rows: removed, then back as a new track
  EXPECT_FALSE(at(1).present);
  EXPECT_FALSE(at(2).present);
  world.step();
  EXPECT_TRUE(at(2).present);
  EXPECT_EQ(at(2).p, Vec2(10, 2));
  EXPECT_EQ(at(2).v, Vec2(0, 0));  // a one-row track stands still
  // The sensor does not see removed pedestrians.
  std::vector<Measurement> z;
  Rng srng = make_rng(2);
  plugins.sensor(json{{"type", "gaussian_position"}})->measure(world, world.start(), srng, z);
  ASSERT_EQ(z.size(), 1u);
  EXPECT_EQ(z[0].id, 2);
}

TEST(PedestrianReplay, TrialWindowsStartInsideTheRecording) {
  WorldPlugins plugins;
  json j = scene();
  j["duration"] = 4;
  const auto gen = plugins.world(j);
  std::set<size_t> sizes;
  for (int s = 0; s < 50; ++s) {
    Rng rng = make_rng(static_cast<std::uint64_t>(s));
    const World w = gen->generate(rng);
    // t0 in [0, 9 - 4]; the tracks recorded in [t0, t0 + 4]: two of the
    // three for t0 <= 3 or t0 = 5, all three for t0 = 4.
    sizes.insert(w.obstacles().size());
  }
  EXPECT_EQ(sizes, (std::set<size_t>{2, 3}));
}

TEST(PedestrianReplay, BadInput) {
  WorldPlugins plugins;
  json j = scene();
  j["start_y"] = 2.0;  // (0, 2) m: 2 m from anyone, not in the free area
  try {
    (void)plugins.world(j);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("start (cell [2, 6]) is not in the scene's free area"),
              std::string::npos)
        << e.what();
  }
  j = scene();
  j["file"] = kScene + ".missing";
  EXPECT_THROW((void)plugins.world(j), InputError);
}

}  // namespace
}  // namespace foresight::worlds
