// Test helper: the estimator registry, filled by estimators::register_plugins,
// and a way to build an estimator from JSON through the same resolution the
// experiment files go through (defaults, ranges).
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/error.hpp"
#include "core/params.hpp"
#include "core/registry.hpp"
#include "estimators/estimator.hpp"

namespace foresight::estimators::testing {

struct EstimatorPlugins {
  Registry<Estimator> estimators{"estimator"};

  EstimatorPlugins() { register_plugins(estimators); }
  EstimatorPlugins(const EstimatorPlugins&) = delete;
  EstimatorPlugins& operator=(const EstimatorPlugins&) = delete;

  TableLookup lookup() const { return lookup_in({&estimators}); }
  /// Resolves `given` ({"type": NAME, ...} or "NAME"): every default filled in.
  json resolve(const json& given) const {
    return resolve_plugin("estimator", given, Location{"test.json", ""}, lookup());
  }
  /// Resolves `given` and builds the estimator.
  std::unique_ptr<Estimator> make(const json& given) const { return estimators.make(resolve(given)); }
  /// Resolves `given` and builds it as one track (make_track, estimator.hpp).
  std::unique_ptr<Track> track(const json& given, const TrackSetup& setup = {}) const {
    return make_track(make(given), setup);
  }
  /// {"type": type} with those of `keys` that the estimator declares (a
  /// test's model settings, given to every filter that has them).
  json declared(const std::string& type, const json& keys) const {
    json out = {{"type", type}};
    const PluginInfo* info = estimators.find(type);
    for (const auto& [k, v] : keys.items())
      for (const auto& spec : info->params)
        if (spec.name == k) out[k] = v;
    return out;
  }
  /// The registered estimators whose tracks report the whole state (the
  /// filters: kf, ekf, ukf, ..., and any filter registered after them).
  std::vector<std::string> filters() const {
    std::vector<std::string> out;
    for (const PluginInfo* p : estimators.plugins())
      if (make(json{{"type", p->name}})->capabilities().full_state) out.push_back(p->name);
    return out;
  }
  /// The filters that declare every key of `keys` and accept their values:
  /// e.g. those that take range-bearing measurements.
  std::vector<std::string> filters_accepting(const json& keys) const {
    std::vector<std::string> out;
    for (const std::string& name : filters()) {
      if (declared(name, keys).size() != keys.size() + 1) continue;
      try {
        (void)resolve(declared(name, keys));
        out.push_back(name);
      } catch (const InputError&) {
      }
    }
    return out;
  }
};

/// The filters of the built-in registry (for INSTANTIATE_TEST_SUITE_P).
inline std::vector<std::string> registered_filters() { return EstimatorPlugins().filters(); }

}  // namespace foresight::estimators::testing
