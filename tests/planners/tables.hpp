// The planners folder's registries, filled by its registration function.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/registry.hpp"
#include "planners/planner.hpp"

namespace foresight::testing {

struct PlannerTables {
  Registry<planners::Planner> planners{"planner"};
  Registry<planners::RiskModel> risks{"risk"};
  Registry<planners::ReplanPolicy> policies{"replan"};
  PlannerTables() { planners::register_plugins(planners, risks, policies); }
  TableLookup lookup() const { return lookup_in({&planners, &risks, &policies}); }
};

/// One registry for a test program.
inline const PlannerTables& planner_tables() {
  static const PlannerTables t;
  return t;
}

/// Every registered planner's name (for parameterised suites).
inline std::vector<std::string> planner_names() {
  std::vector<std::string> out;
  for (const auto* p : planner_tables().planners.plugins()) out.push_back(p->name);
  return out;
}

/// A planner from its JSON (a name or {"type": ...}), resolved with every default.
inline std::unique_ptr<planners::Planner> make_planner(const nlohmann::json& j) {
  return planner_tables().planners.make(resolve_plugin("planner", j, {"t", ""}, planner_tables().lookup()));
}

}  // namespace foresight::testing
