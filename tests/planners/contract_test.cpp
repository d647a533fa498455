// The planner contract suite (testing/planner_contract.hpp), run against every registered planner.
#include <algorithm>

#include "tables.hpp"
#include "testing/planner_contract.hpp"

namespace {

using foresight::testing::PlannerCase;
using foresight::testing::PlannerContract;

std::vector<PlannerCase> registered_planners() {
  std::vector<PlannerCase> out;
  for (const auto& n : foresight::testing::planner_names())
    out.push_back({n, [n] { return foresight::testing::make_planner(foresight::json(n)); }});
  return out;
}

INSTANTIATE_TEST_SUITE_P(Registered, PlannerContract, ::testing::ValuesIn(registered_planners()), PlannerCase::name_of);

TEST(PlannerContractSuite, RunsAgainstEveryPlanner) {
  const auto names = foresight::testing::planner_names();
  for (const char* n : {"astar", "spacetime_astar", "sipp", "dstar_lite", "risk_bounded"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

}  // namespace
