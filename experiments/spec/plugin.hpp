// The contract of a plugin library: a shared object (.so) that adds worlds,
// motions, sensors, estimators, risk models, planners or replan policies to
// the registries of a foresight program that loads it (an experiment file's
// "plugins" list, or --plugin; docs/plugins.md, "Out of the tree").
//
// A plugin library defines its registration function and names it once:
//
//   void register_mine(foresight::experiments::Plugins& p) {
//     p.estimators.add("my_filter", "what it is", {...params...}, make_my_filter);
//   }
//   FORESIGHT_PLUGIN(register_mine)
//
// The macro exports two C symbols: foresight_plugin_abi_v1(), the ABI tag the
// library was compiled with, and foresight_plugin_register_v1(Plugins&). The
// loader (plugin_loader.hpp) compares the tag with its own before it
// registers anything: a library built against another foresight version, or
// with another C++ ABI (libstdc++'s string ABI, Eigen's static alignment),
// would otherwise crash inside a virtual call. The tag is text, e.g.
// "foresight-plugin 2; foresight 0.1.0; cxx11-abi 1; eigen-align 16".
#pragma once

#include <Eigen/Core>

#include "experiments/spec/plugin_version.hpp"  // FORESIGHT_VERSION_TEXT (generated at configure time)
#include "experiments/spec/plugins.hpp"

/// The plugin interface's own version: bumped when Plugins or a plugin base
/// class (Estimator, Planner, RiskModel, ...) changes incompatibly.
/// 3: PlannerCapabilities gained reads_within_reach, and RiskMap its reach
/// and change boxes (a plugin built against 2 would return a shorter struct).
#define FORESIGHT_PLUGIN_INTERFACE 3

#define FORESIGHT_PLUGIN_STR2(x) #x
#define FORESIGHT_PLUGIN_STR(x) FORESIGHT_PLUGIN_STR2(x)

/// The ABI tag of this compilation (a string literal).
#define FORESIGHT_PLUGIN_ABI                                                                          \
  "foresight-plugin " FORESIGHT_PLUGIN_STR(FORESIGHT_PLUGIN_INTERFACE) "; foresight " FORESIGHT_VERSION_TEXT \
  "; cxx11-abi " FORESIGHT_PLUGIN_STR(_GLIBCXX_USE_CXX11_ABI) "; eigen-align " FORESIGHT_PLUGIN_STR(     \
      EIGEN_MAX_STATIC_ALIGN_BYTES)

/// Exports `fn` (void fn(foresight::experiments::Plugins&)) as the library's
/// registration function, with the ABI tag. Use it once per library.
#define FORESIGHT_PLUGIN(fn)                                                                              \
  extern "C" __attribute__((visibility("default"))) const char* foresight_plugin_abi_v1() {              \
    return FORESIGHT_PLUGIN_ABI;                                                                          \
  }                                                                                                       \
  extern "C" __attribute__((visibility("default"))) void foresight_plugin_register_v1(                   \
      ::foresight::experiments::Plugins& plugins) {                                                       \
    fn(plugins);                                                                                          \
  }
