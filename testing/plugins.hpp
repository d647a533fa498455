// Building plugins for tests the way the program does: through a Plugins'
// registries with every parameter resolved and checked (core/params.hpp).
// For a plugin library's own tests (foresight::testing) and the in-tree ones.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "experiments/spec/plugins.hpp"
#include "testing/estimator_contract.hpp"
#include "testing/planner_contract.hpp"
#include "testing/plugin_case.hpp"
#include "testing/risk_model_contract.hpp"
#include "testing/world_contract.hpp"

namespace foresight::testing {

/// An estimator from its JSON ("name" or {"type": ..., params}).
inline std::unique_ptr<estimators::Estimator> make_estimator(const experiments::Plugins& p, const nlohmann::json& j) {
  return p.estimators.make(resolve_plugin("estimator", j, {"test", ""}, p.lookup()));
}

/// A planner from its JSON ("name" or {"type": ..., params}).
inline std::unique_ptr<planners::Planner> make_planner(const experiments::Plugins& p, const nlohmann::json& j) {
  return p.planners.make(resolve_plugin("planner", j, {"test", ""}, p.lookup()));
}

/// The planner contract's cases for `names` (each built with its defaults);
/// `p` must outlive the tests.
inline std::vector<PlannerCase> planner_cases(const experiments::Plugins& p, const std::vector<std::string>& names) {
  std::vector<PlannerCase> out;
  for (const auto& n : names) out.push_back({n, [&p, n] { return make_planner(p, nlohmann::json(n)); }});
  return out;
}

/// The estimator contract's cases for `names` (each built with its
/// defaults); `p` must outlive the tests.
inline std::vector<EstimatorCase> estimator_cases(const experiments::Plugins& p, const std::vector<std::string>& names) {
  std::vector<EstimatorCase> out;
  for (const auto& n : names) out.push_back({n, [&p, n] { return make_estimator(p, nlohmann::json(n)); }});
  return out;
}

/// The cases of the other contracts (RiskModelContract, ReplanPolicyContract,
/// WorldContract, MotionContract, SensorContract) for `names` of one of
/// `p`'s registries, e.g. plugin_cases(p.risks, p, {"my_risk"}); `p` must
/// outlive the tests.
template <class T>
std::vector<PluginCase<T>> plugin_cases(const Registry<T>& registry, const experiments::Plugins& p,
                                        const std::vector<std::string>& names) {
  std::vector<std::pair<std::string, nlohmann::json>> cases;
  for (const auto& n : names) cases.emplace_back(n, nlohmann::json(n));
  return registry_cases(registry, p.lookup(), cases);
}

}  // namespace foresight::testing
