// A world on a static map read from a file (MovingAI `.map`, ROS map_server
// YAML + image; worlds/map_file.hpp, docs/maps.md), with dynamic obstacles
// from a motion model placed exactly as random_grid places them
// (populate()).
//
// Parameters (shared by the movingai_map and ros_map worlds):
//   map            the file; a relative path is relative to the experiment file
//   start, goal    cells [x, y] (x column, y row from the top), required
//   connectivity   4 or 8 (default 8, the MovingAI rule: no corner cutting)
//   require_path   start and goal must be joined through free cells
//   dynamic_obstacles  motion model and count (default axis_bounce, 20)
// The map is read once per generator; every trial copies its grid.
#pragma once

#include <memory>
#include <string>

#include "worlds/world.hpp"

namespace foresight::worlds {

class MapWorld final : public WorldGenerator {
 public:
  /// Checks start and goal against `grid` (inside, free, connected when
  /// required); throws InputError naming `file`.
  MapWorld(Grid grid, const std::string& file, const Params& p,
           std::shared_ptr<const ObstacleMotion> motion);
  World generate(Rng& rng) const override;

  const Grid& grid() const { return grid_; }

  /// The shared declarations; `map_doc` documents the `map` parameter.
  static ParamSpecs params(std::string map_doc);
  /// Cross-field checks that need no file: map given, start and goal given.
  static void check(const json& resolved, const Location& at);
  static Connectivity connectivity(const Params& p);

 private:
  Grid grid_;
  Cell start_, goal_;
  std::shared_ptr<const ObstacleMotion> motion_;
};

}  // namespace foresight::worlds
