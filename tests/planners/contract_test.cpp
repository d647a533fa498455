// The planner, risk model and replanning policy contract suites
// (testing/planner_contract.hpp, testing/risk_model_contract.hpp), run
// against every registered plugin of the planners folder with its defaults.
#include <algorithm>

#include "tables.hpp"
#include "testing/planner_contract.hpp"
#include "testing/risk_model_contract.hpp"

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

using foresight::testing::ReplanPolicyContract;
using foresight::testing::RiskModelContract;
INSTANTIATE_TEST_SUITE_P(Registered, RiskModelContract,
                         ::testing::ValuesIn(foresight::testing::every_plugin(
                             foresight::testing::planner_tables().risks, foresight::testing::planner_tables().lookup())),
                         foresight::testing::RiskModelCase::name_of);
INSTANTIATE_TEST_SUITE_P(Registered, ReplanPolicyContract,
                         ::testing::ValuesIn(foresight::testing::every_plugin(
                             foresight::testing::planner_tables().policies, foresight::testing::planner_tables().lookup())),
                         foresight::testing::ReplanPolicyCase::name_of);

}  // namespace
