#include "worlds/map_world.hpp"

#include "core/error.hpp"

namespace foresight::worlds {

ParamSpecs MapWorld::params(std::string map_doc) {
  return {
      param::path("map", "", std::move(map_doc)),
      param::cell("start", "robot start cell [x, y] (x column, y row from the top); required"),
      param::cell("goal", "goal cell [x, y]; required"),
      param::integer("connectivity", 8, 4, 8,
                     "4 or 8: moves allowed (diagonals never cut corners)"),
      param::boolean("require_path", true, "start and goal must be joined through free cells"),
      dynamic_obstacles_param(),
  };
}

void MapWorld::check(const json& r, const Location& at) {
  if (r.at("map").get<std::string>().empty())
    input_error(at.child("map"), "a map file is required");
  for (const char* k : {"start", "goal"})
    if (r.at(k).is_null())
      input_error(at.child(k), std::string("a map world needs a ") + k + " cell [x, y]");
  const long long conn = r.at("connectivity");
  if (conn != 4 && conn != 8) input_error(at.child("connectivity"), "connectivity must be 4 or 8");
}

Connectivity MapWorld::connectivity(const Params& p) {
  return p.integer("connectivity") == 8 ? Connectivity::eight : Connectivity::four;
}

MapWorld::MapWorld(Grid grid, const std::string& file, const Params& p,
                   std::shared_ptr<const ObstacleMotion> motion)
    : grid_(std::move(grid)),
      start_(p.cell("start")),
      goal_(p.cell("goal")),
      motion_(std::move(motion)) {
  const std::string size = std::to_string(grid_.width()) + "x" + std::to_string(grid_.height());
  for (const auto& [name, c] : {std::pair{"start", start_}, std::pair{"goal", goal_}}) {
    const std::string cell = "[" + std::to_string(c.x) + ", " + std::to_string(c.y) + "]";
    if (!grid_.in_bounds(c))
      throw InputError(file, std::string(name) + " " + cell + " is outside the " + size + " map");
    if (grid_.blocked(c))
      throw InputError(file, std::string(name) + " " + cell + " is a blocked cell");
  }
  if (p.boolean("require_path") && !connected(grid_, start_, goal_))
    throw InputError(file, "no path joins start and goal on this map");
}

World MapWorld::generate(Rng& rng) const { return populate(grid_, start_, goal_, motion_, rng); }

}  // namespace foresight::worlds
