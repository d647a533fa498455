#include "worlds/world.hpp"

#include <deque>

#include "worlds/axis_bounce.hpp"
#include "worlds/gaussian_sensor.hpp"
#include "worlds/map_file.hpp"
#include "worlds/map_world.hpp"
#include "worlds/random_grid.hpp"
#include "worlds/range_bearing_sensor.hpp"
#include "worlds/replay.hpp"

namespace foresight::worlds {

void World::truth_window(int horizon, TruthWindow& out) const {
  out.t0 = tick_;
  out.count = static_cast<int>(obstacles_.size());
  out.horizon = horizon;
  out.positions.resize(static_cast<size_t>(out.count) * static_cast<size_t>(horizon + 1));
  std::vector<Obstacle> o = obstacles_;
  for (int k = 0; k <= horizon; ++k) {
    if (k > 0 && motion_) motion_->step_to(grid_, o, tick_ + k);
    for (int i = 0; i < out.count; ++i) out.positions[static_cast<size_t>(k * out.count + i)] = o[static_cast<size_t>(i)].p;
  }
}

ParamSpec dynamic_obstacles_param() {
  return param::plugin("dynamic_obstacles", "motion", "axis_bounce",
                       "the moving obstacles: a motion model with its count");
}

std::shared_ptr<const ObstacleMotion> make_motion(const Registry<ObstacleMotion>& motions,
                                                  const Params& world) {
  return motions.make(world.at("dynamic_obstacles"));
}

World populate(Grid grid, Cell start, Cell goal, std::shared_ptr<const ObstacleMotion> motion,
               Rng& rng) {
  std::vector<Obstacle> obstacles;
  if (motion) motion->place(grid, start, goal, rng, obstacles);
  return World(std::move(grid), start, goal, std::move(motion), std::move(obstacles));
}

bool connected(const Grid& grid, Cell start, Cell goal) {
  if (!grid.free(start) || !grid.free(goal)) return false;
  std::vector<unsigned char> seen(static_cast<size_t>(grid.size()), 0);
  std::vector<int> queue;
  queue.reserve(static_cast<size_t>(grid.size()));
  queue.push_back(grid.index(start));
  seen[static_cast<size_t>(grid.index(start))] = 1;
  const bool diag = grid.connectivity() == Connectivity::eight;
  for (size_t head = 0; head < queue.size(); ++head) {
    const Cell c = grid.cell(queue[head]);
    if (c == goal) return true;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        if (dx != 0 && dy != 0) {
          if (!diag || !grid.free({c.x + dx, c.y}) || !grid.free({c.x, c.y + dy})) continue;
        }
        const Cell n{c.x + dx, c.y + dy};
        if (!grid.free(n)) continue;
        const int ni = grid.index(n);
        if (seen[static_cast<size_t>(ni)]) continue;
        seen[static_cast<size_t>(ni)] = 1;
        queue.push_back(ni);
      }
  }
  return false;
}

void register_plugins(Registry<WorldGenerator>& worlds, Registry<ObstacleMotion>& motions,
                      Registry<Sensor>& sensors) {
  motions.add("axis_bounce", "constant velocity along x or y, reflected at the border (paper 2.4)",
              AxisBounce::params(),
              [](const Params& p) {
                return std::make_unique<AxisBounce>(int(p.integer("count")), p.number("speed_min"),
                                                    p.number("speed_max"),
                                                    p.boolean("bounce_on_static"));
              },
              [](const json& r, const Location& at) {
                if (r.at("speed_min").get<double>() > r.at("speed_max").get<double>())
                  input_error(at.child("speed_min"), "speed_min is larger than speed_max");
              });
  worlds.add("random_grid", "W x H grid, uniformly random static cells (paper 2.4)",
             RandomGrid::params(),
             [&motions](const Params& p) {
               return std::make_unique<RandomGrid>(p, make_motion(motions, p));
             },
             RandomGrid::check);
  worlds.add("movingai_map", "a MovingAI .map file (docs/maps.md), with dynamic obstacles",
             MapWorld::params("MovingAI .map file"),
             [&motions](const Params& p) {
               const std::string file = p.string("map");
               Grid grid = read_movingai_map(file, MapWorld::connectivity(p));
               return std::make_unique<MapWorld>(std::move(grid), file, p, make_motion(motions, p));
             },
             MapWorld::check);
  ParamSpecs ros = MapWorld::params("ROS map_server YAML file (image next to it)");
  ros.push_back(param::choice("uncertain", "blocked", {"blocked", "free"},
                              "cells between free_thresh and occupied_thresh (or unknown)"));
  worlds.add("ros_map", "a ROS map_server YAML + PGM/PNG map (docs/maps.md), with dynamic obstacles",
             ros,
             [&motions](const Params& p) {
               const std::string file = p.string("map");
               const Uncertain u = p.string("uncertain") == "free" ? Uncertain::free : Uncertain::blocked;
               Grid grid = read_ros_map(file, u, MapWorld::connectivity(p)).grid;
               return std::make_unique<MapWorld>(std::move(grid), file, p, make_motion(motions, p));
             },
             MapWorld::check);
  worlds.add("pedestrian_replay",
             "recorded pedestrians (ETH/UCY, data/pedestrians) replayed on the scene's free area",
             PedestrianReplay::params(),
             [](const Params& p) { return std::make_unique<PedestrianReplay>(p); },
             PedestrianReplay::check);
  sensors.add("gaussian_position", "obstacle positions with Gaussian noise, range limit, detection",
              GaussianSensor::params(),
              [](const Params& p) { return std::make_unique<GaussianSensor>(p); });
  sensors.add("range_bearing", "range and bearing of every obstacle from a fixed station, Gaussian noise",
              RangeBearingSensor::params(),
              [](const Params& p) { return std::make_unique<RangeBearingSensor>(p); });
}

}  // namespace foresight::worlds
