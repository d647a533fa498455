// Test helper: the worlds registries, filled by worlds::register_plugins, and
// a one-call way to build a plugin from JSON through the same resolution the
// experiment files go through (defaults, ranges, cross-field checks).
#pragma once

#include <memory>
#include <string_view>

#include "core/params.hpp"
#include "core/registry.hpp"
#include "worlds/world.hpp"

namespace foresight::worlds::testing {

struct WorldPlugins {
  Registry<WorldGenerator> worlds{"world"};
  Registry<ObstacleMotion> motions{"motion"};
  Registry<Sensor> sensors{"sensor"};

  WorldPlugins() { register_plugins(worlds, motions, sensors); }
  // The world factory keeps a reference to `motions`: not copyable or movable.
  WorldPlugins(const WorldPlugins&) = delete;
  WorldPlugins& operator=(const WorldPlugins&) = delete;

  TableLookup lookup() const { return lookup_in({&worlds, &motions, &sensors}); }

  /// Resolves `given` as a plugin of `kind` at the root of "test.json".
  json resolve(std::string_view kind, const json& given) const {
    return resolve_plugin(kind, given, Location{"test.json", ""}, lookup());
  }
  std::unique_ptr<WorldGenerator> world(const json& given) const {
    return worlds.make(resolve("world", given));
  }
  std::unique_ptr<Sensor> sensor(const json& given) const {
    return sensors.make(resolve("sensor", given));
  }
  std::unique_ptr<ObstacleMotion> motion(const json& given) const {
    return motions.make(resolve("motion", given));
  }
};

}  // namespace foresight::worlds::testing
