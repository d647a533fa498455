// Greedy best-first search: a planner plugin written outside the tree.
//
// Expands the open cell nearest the goal by the octile (8-connected) or
// Manhattan (4-connected) distance, never revisiting a cell (Doran & Michie
// 1966; Pearl 1984, "Heuristics", ch. 2). It is fast and not optimal: its
// paths can be much longer than A*'s. It reads the risk map by arrival tick
// (a cell reached after d steps is checked in layer d), so it works with the
// timed risk models too, but it never waits.
//
// No parameters. Search memory (per-cell parent and visit stamp, the open
// heap) is kept between calls and sized to the grid.
#pragma once

#include <cstdint>
#include <vector>

#include "planners/planner.hpp"

namespace lab {

class Greedy final : public foresight::planners::Planner {
 public:
  foresight::planners::PlannerCapabilities capabilities() const override {
    foresight::planners::PlannerCapabilities c;
    c.timed = true;
    return c;
  }
  void solve(const foresight::planners::PlanRequest& request, const foresight::planners::RiskMap& risk,
             const foresight::planners::Termination& limit, foresight::planners::PlanResult& out) override;
  void clear() override;

 private:
  struct Open {
    double h;
    std::uint64_t order;  // ties: first pushed first
    int cell;
    bool operator<(const Open& o) const { return h != o.h ? h > o.h : order > o.order; }
  };
  std::vector<int> parent_, depth_;
  std::vector<std::uint32_t> seen_;  // == stamp_: visited in this search
  std::uint32_t stamp_ = 0;
  std::vector<Open> open_;
};

}  // namespace lab
