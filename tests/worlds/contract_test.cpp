// The world, motion and sensor contract suites (testing/world_contract.hpp),
// run against every plugin that worlds::register_plugins registers: with its
// defaults, or, for a world that reads a file, with a small file of the tree.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "testing/world_contract.hpp"
#include "worlds/world.hpp"

namespace {

using foresight::json;

struct WorldTables {
  foresight::Registry<foresight::worlds::WorldGenerator> worlds{"world"};
  foresight::Registry<foresight::worlds::ObstacleMotion> motions{"motion"};
  foresight::Registry<foresight::worlds::Sensor> sensors{"sensor"};
  WorldTables() { foresight::worlds::register_plugins(worlds, motions, sensors); }
  foresight::TableLookup lookup() const { return foresight::lookup_in({&worlds, &motions, &sensors}); }
};

const WorldTables& tables() {
  static const WorldTables t;
  return t;
}

std::string source(const char* path) { return std::string(FORESIGHT_SOURCE_DIR) + "/" + path; }

// The worlds whose defaults name no file get their own case here; a new world
// type that needs one fails the contract with its InputError until it has one.
std::vector<std::pair<std::string, json>> file_worlds() {
  return {
      {"movingai_map",
       {{"type", "movingai_map"}, {"map", source("data/movingai/arena.map")}, {"start", {1, 45}}, {"goal", {47, 9}},
        {"dynamic_obstacles", {{"type", "axis_bounce"}, {"count", 10}}}}},
      {"ros_map",
       {{"type", "ros_map"}, {"map", source("tests/data/maps/tiny.yaml")}, {"start", {0, 2}}, {"goal", {3, 1}},
        {"dynamic_obstacles", {{"type", "axis_bounce"}, {"count", 2}}}}},
      {"pedestrian_replay",
       {{"type", "pedestrian_replay"}, {"file", source("data/pedestrians/eth_original.txt")}, {"frame_step", 6},
        {"start_x", -5}, {"start_y", 8}, {"goal_x", 12}, {"goal_y", 5}}},
  };
}

using foresight::testing::MotionContract;
using foresight::testing::SensorContract;
using foresight::testing::WorldContract;
INSTANTIATE_TEST_SUITE_P(Registered, WorldContract,
                         ::testing::ValuesIn(foresight::testing::every_plugin(tables().worlds, tables().lookup(),
                                                                              file_worlds())),
                         foresight::testing::WorldCase::name_of);
INSTANTIATE_TEST_SUITE_P(Registered, MotionContract,
                         ::testing::ValuesIn(foresight::testing::every_plugin(tables().motions, tables().lookup())),
                         foresight::testing::MotionCase::name_of);
INSTANTIATE_TEST_SUITE_P(Registered, SensorContract,
                         ::testing::ValuesIn(foresight::testing::every_plugin(tables().sensors, tables().lookup())),
                         foresight::testing::SensorCase::name_of);

TEST(WorldContractSuite, RunsAgainstEveryBuiltInPlugin) {
  std::vector<std::string> names;
  for (const auto* t : std::vector<const foresight::PluginTable*>{&tables().worlds, &tables().motions, &tables().sensors})
    for (const auto* p : t->plugins()) names.push_back(p->name);
  for (const char* n : {"random_grid", "movingai_map", "ros_map", "pedestrian_replay", "axis_bounce",
                        "gaussian_position", "range_bearing"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

}  // namespace
