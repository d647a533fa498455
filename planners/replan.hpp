// Replanning policies.
//
// every_tick  : plan at every tick (the paper's setting, as we read it).
// on_conflict : plan when there is no plan, or when one of the next
//               `lookahead` cells of the current plan is blocked in the
//               risk map at the tick the robot would reach it.
#pragma once

#include "planners/planner.hpp"

namespace foresight::planners {

class EveryTick final : public ReplanPolicy {
 public:
  bool should_replan(const std::vector<PathStep>&, size_t, const RiskMap&) const override {
    return true;
  }
};

class OnConflict final : public ReplanPolicy {
 public:
  explicit OnConflict(int lookahead) : lookahead_(lookahead) {}
  bool should_replan(const std::vector<PathStep>& plan, size_t from,
                     const RiskMap& risk) const override {
    if (plan.empty() || from + 1 >= plan.size()) return true;
    const Grid& g = risk.grid();
    for (size_t j = 1; j <= static_cast<size_t>(lookahead_) && from + j < plan.size(); ++j)
      if (risk.blocked(g.index(plan[from + j].cell), static_cast<int>(j))) return true;
    return false;
  }

 private:
  int lookahead_;
};

}  // namespace foresight::planners
