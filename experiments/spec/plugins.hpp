// Every registry of the program, filled by the folders' registration
// functions. Only experiments/ sees all folders; a test or a user program can
// add plugins to a Plugins value without touching core/ or the folders.
#pragma once

#include <string>
#include <vector>

#include "core/registry.hpp"
#include "estimators/estimator.hpp"
#include "planners/planner.hpp"
#include "planners/risk.hpp"
#include "worlds/world.hpp"

namespace foresight::experiments {

/// A plugin library loaded into a Plugins (spec/plugin_loader.hpp).
struct LoadedLibrary {
  std::string path;    // absolute
  std::string sha256;  // hex digest of the file's bytes
  std::string abi;     // its ABI tag
};

struct Plugins {
  Registry<worlds::WorldGenerator> worlds{"world"};
  Registry<worlds::ObstacleMotion> motions{"motion"};
  Registry<worlds::Sensor> sensors{"sensor"};
  Registry<estimators::Estimator> estimators{"estimator"};
  Registry<planners::RiskModel> risks{"risk"};
  Registry<planners::Planner> planners{"planner"};
  Registry<planners::ReplanPolicy> policies{"replan"};
  /// The plugin libraries whose plugins are in the tables, in load order.
  std::vector<LoadedLibrary> loaded;

  Plugins() = default;
  Plugins(const Plugins&) = delete;  // factories capture registries by reference
  Plugins& operator=(const Plugins&) = delete;

  /// The tables, in the order `foresight list` prints them.
  std::vector<const PluginTable*> tables() const {
    return {&worlds, &motions, &sensors, &estimators, &risks, &planners, &policies};
  }
  TableLookup lookup() const { return lookup_in(tables()); }
};

/// Registers the built-in plugins of every folder into `p`.
void register_builtin(Plugins& p);

}  // namespace foresight::experiments
