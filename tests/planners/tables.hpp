// The planners folder's registries, filled by its registration function.
#pragma once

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

}  // namespace foresight::testing
