// Risk-bounded space-time search: the cheapest path whose collision risk,
// bounded over its steps, stays within a budget Delta.
//
// The chance-constrained path of Blackmore, Ono & Williams ("Chance-
// constrained optimal path planning with obstacles", IEEE T-RO 27(6), 2011,
// doi:10.1109/TRO.2011.2161160): P(collision anywhere on the path) <= Delta,
// bounded by Boole's inequality as sum_k p(x_k, t0 + k) <= Delta (their risk
// allocation: the budget is spent where it buys the most), with p the
// occupancy probability of the RiskMap (planners/risk.hpp) of the cell the
// robot occupies at tick t0 + k, for every step k >= 1, waits included
// (bound "boole"); or, assuming the steps' events independent, 1 - prod_k (1
// - p_k) <= Delta, i.e. sum_k -log(1 - p_k) <= -log(1 - Delta) ("product",
// the tighter reading of the same layers). The robot's own cell at t0 is
// not counted, nor swaps (the blocked layers still forbid them, as in
// space-time A*).
//
// Search: states (cell, layer) with waits as in space-time A*
// (planners/spacetime_astar.hpp: same moves, conflicts, goal rule and
// heuristic; states beyond the last layer L merge into layer L, waits there
// dropped). The cost of a path is its length + wait_cost per wait + the
// RiskMap's risk cost (risk_cost's lambda term; 0 for chance), so over a
// risk_cost map this minimises length + lambda * risk subject to the bound.
// Each state keeps a list of labels (cost g, risk r), none dominated by
// another (g1 <= g2 and r1 <= r2); a label whose r exceeds the budget is
// dropped; labels are popped by f = g + h (ties: larger g, then smaller
// risk, then the older label): label-setting search with dominance for the
// resource-constrained shortest path (Martins, EJOR 16(2), 1984; guided by
// a heuristic as in multiobjective A*, Stewart & White, J. ACM 38(4), 1991). The first goal label
// popped is the cheapest path within the budget: a path whose prefix label
// was dropped as dominated is matched, at no more cost and risk, by the
// dominating prefix. Memory: labels and per-state heads stamped per call,
// capacity reused; more than kMaxLabels labels gives limit_reached.
//
// Parameters: bound Delta (typ. 0.01-0.1), form "boole" | "product",
// wait_cost (as in space-time A*). With bound = 1 every path is allowed and
// it returns space-time A*'s cost. PlanResult.risk holds the path's bound:
// sum p (boole) or 1 - prod (1 - p) (product).
// Capabilities: timed, waits, needs_timed.
#pragma once

#include <cstdint>
#include <vector>

#include "planners/grid_moves.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class RiskBounded final : public Planner {
 public:
  enum class Form { boole, product };
  RiskBounded(double bound, Form form, double wait_cost = 1.0)
      : bound_(bound), form_(form), wait_cost_(wait_cost) {}
  PlannerCapabilities capabilities() const override {
    return {.timed = true, .needs_timed = true, .waits = true, .reads_within_reach = true};
  }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

  static constexpr size_t kMaxStates = size_t{1} << 26;
  static constexpr size_t kMaxLabels = size_t{1} << 25;

 private:
  struct Label {
    std::uint32_t state;
    int parent;  // label of the predecessor, -1 at the start
    int next;    // next label of the same state, -1 at the end
    bool closed, dead;
    double g, r;
  };
  struct Head {
    std::uint32_t stamp;
    int first;
  };
  struct Entry {
    double f, g, r;
    int label;
  };
  double bound_;
  Form form_;
  double wait_cost_;
  std::uint32_t generation_ = 0;
  std::vector<Head> heads_;  // per state id = layer * cells + cell
  std::vector<Label> labels_;
  std::vector<Entry> open_;
};

}  // namespace foresight::planners
