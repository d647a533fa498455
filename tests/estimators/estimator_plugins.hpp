// Test helper: the estimator registry, filled by estimators::register_plugins,
// and a way to build an estimator from JSON through the same resolution the
// experiment files go through (defaults, ranges).
#pragma once

#include <memory>
#include <string>
#include <string_view>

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
};

}  // namespace foresight::estimators::testing
