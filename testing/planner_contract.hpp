// The planner contract (GoogleTest): what every planner plugin promises,
// whatever its algorithm. Paths start at the request's cell and tick, end at
// the goal, step between neighbours through free cells, and never go back
// in time; a failure is a status (no_path, invalid_start, invalid_goal,
// limit_reached) with an empty path, never a crash; the expansion limit
// holds; clear() and a second solve give the same answer; start = goal is a
// one-cell path of cost 0.
//
// Run it in one test source of a program linked with foresight::testing
// (planners in-tree: tests/planners/contract_test.cpp; a plugin library:
// testing/plugins.hpp builds the cases from a Plugins):
//
//   using foresight::testing::PlannerContract;  // (the macro takes a plain name)
//   INSTANTIATE_TEST_SUITE_P(Mine, PlannerContract, ::testing::ValuesIn(cases),
//                            foresight::testing::PlannerCase::name_of);
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include <boost/random/bernoulli_distribution.hpp>

#include "core/random.hpp"
#include "planners/planner.hpp"
#include "testing/plugin_case.hpp"

namespace foresight::testing {

/// One planner under test (testing/plugin_case.hpp): its name and a maker of
/// fresh instances with its defaults.
using PlannerCase = PluginCase<planners::Planner>;

class PlannerContract : public ::testing::TestWithParam<PlannerCase> {
 protected:
  std::unique_ptr<planners::Planner> make() { return GetParam().make(); }
};

using planners::PlanResult;
using planners::PlanStatus;
using planners::RiskMap;

TEST_P(PlannerContract, FindsValidPathsOrSaysWhyNot) {
  auto planner = make();
  Rng rng(11);
  boost::random::bernoulli_distribution<double> b(0.3);
  RiskMap risk;
  PlanResult r;
  int found = 0;
  for (int k = 0; k < 40; ++k) {
    Grid g(25, 15, k % 2 ? Connectivity::eight : Connectivity::four);
    for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), b(rng));
    const Cell s{0, 0}, t{24, 14};
    g.set_blocked(s, false);
    g.set_blocked(t, false);
    risk.reset(g, 1);
    planner->solve({s, t, 7}, risk, {}, r);
    ASSERT_TRUE(r.status == PlanStatus::found || r.status == PlanStatus::no_path);
    EXPECT_GE(r.stats.time_ms, 0.0);
    if (r.status != PlanStatus::found) {
      EXPECT_TRUE(r.path.empty());
      continue;
    }
    ++found;
    ASSERT_FALSE(r.path.empty());
    EXPECT_EQ(r.path.front().cell, s);
    EXPECT_EQ(r.path.front().tick, 7);
    EXPECT_EQ(r.path.back().cell, t);
    for (size_t i = 1; i < r.path.size(); ++i) {
      EXPECT_TRUE(g.free(r.path[i].cell));
      EXPECT_GT(r.path[i].tick, r.path[i - 1].tick - (planner->capabilities().waits ? 1 : 0));
      EXPECT_LE(std::abs(r.path[i].cell.x - r.path[i - 1].cell.x), 1);
      EXPECT_LE(std::abs(r.path[i].cell.y - r.path[i - 1].cell.y), 1);
    }
    EXPECT_GT(r.stats.expansions, 0);
  }
  EXPECT_GT(found, 10);
}

TEST_P(PlannerContract, InvalidRequests) {
  auto planner = make();
  Grid g(5, 5);
  g.set_blocked({2, 2}, true);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  planner->solve({{2, 2}, {4, 4}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_start);
  planner->solve({{0, 0}, {2, 2}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_goal);
  planner->solve({{0, 0}, {9, 9}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_goal);
}

TEST_P(PlannerContract, EnclosedGoalIsNoPath) {
  auto planner = make();
  Grid g(5, 5);
  for (Cell c : {Cell{3, 4}, Cell{4, 3}, Cell{3, 3}}) g.set_blocked(c, true);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  planner->solve({{0, 0}, {4, 4}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::no_path);
}

TEST_P(PlannerContract, ExpansionLimitIsRespected) {
  auto planner = make();
  Grid g(50, 50);
  RiskMap risk;
  risk.reset(g, 1);
  // A wall forces a detour, so the search needs more than 5 expansions.
  for (int y = 0; y < 49; ++y) g.set_blocked({25, y}, true);
  risk.reset(g, 1);
  PlanResult r;
  planner->solve({{0, 0}, {49, 0}, 0}, risk, {.max_expansions = 5}, r);
  EXPECT_EQ(r.status, PlanStatus::limit_reached);
  EXPECT_LE(r.stats.expansions, 5);
}

TEST_P(PlannerContract, ClearKeepsWorking) {
  auto planner = make();
  Grid g(8, 8);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult a, b;
  planner->solve({{0, 0}, {7, 7}, 0}, risk, {}, a);
  planner->clear();
  planner->solve({{0, 0}, {7, 7}, 0}, risk, {}, b);
  ASSERT_EQ(a.status, PlanStatus::found);
  EXPECT_EQ(a.cost, b.cost);
}

TEST_P(PlannerContract, SolvingTwiceGivesTheSameAnswer) {
  auto planner = make();
  Rng rng(5);
  boost::random::bernoulli_distribution<double> b(0.25);
  for (auto conn : {Connectivity::four, Connectivity::eight}) {
    Grid g(20, 20, conn);
    for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), b(rng));
    g.set_blocked({0, 0}, false);
    g.set_blocked({19, 19}, false);
    RiskMap risk;
    risk.reset(g, 1);
    PlanResult a, c;
    planner->solve({{0, 0}, {19, 19}, 3}, risk, {}, a);
    planner->solve({{0, 0}, {19, 19}, 3}, risk, {}, c);
    ASSERT_EQ(a.status, c.status);
    EXPECT_EQ(a.cost, c.cost);
    ASSERT_EQ(a.path.size(), c.path.size());
    for (size_t i = 0; i < a.path.size(); ++i) {
      EXPECT_EQ(a.path[i].cell, c.path[i].cell);
      EXPECT_EQ(a.path[i].tick, c.path[i].tick);
    }
  }
}

TEST_P(PlannerContract, StartEqualsGoal) {
  auto planner = make();
  Grid g(6, 6);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  planner->solve({{2, 3}, {2, 3}, 4}, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  ASSERT_EQ(r.path.size(), 1u);
  EXPECT_EQ(r.path[0].cell, (Cell{2, 3}));
  EXPECT_EQ(r.path[0].tick, 4);
  EXPECT_EQ(r.cost, 0.0);
}

TEST_P(PlannerContract, StartOrGoalOutsideTheGrid) {
  auto planner = make();
  Grid g(5, 5);
  RiskMap risk;
  risk.reset(g, 1);
  PlanResult r;
  planner->solve({{-1, 0}, {4, 4}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_start);
  EXPECT_TRUE(r.path.empty());
  planner->solve({{0, 0}, {4, 5}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_goal);
  EXPECT_TRUE(r.path.empty());
}

// A program may run only some of the contracts of the headers it includes.
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PlannerContract);

}  // namespace foresight::testing
