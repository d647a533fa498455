// Space-time A*: A* (Hart, Nilsson & Raphael 1968) over states (cell, tick)
// with a wait action, as in cooperative pathfinding (Silver, "Cooperative
// Pathfinding", AIIDE 2005).
//
// Reads a timed RiskMap (layer k = tick t0 + k; planners/risk_models.hpp).
// From (a, k) the robot moves to a neighbour b or waits (b = a) and arrives
// at (b, k + 1); the move is allowed when it is free of vertex and swap
// conflicts (move_allowed: b not blocked in layer k + 1, and not "a blocked
// in layer k + 1 and b in layer k"); a diagonal cuts no static corner.
//
// Cost: the path's length (a move costs move_cost: 1 straight, sqrt 2
// diagonal, as in A*) plus wait_cost per tick waited, plus the RiskMap's
// risk cost risk.cost(b, k + 1) of every tick spent in a cell (moving in or
// waiting; 0 unless the model is risk_cost), so with risk_cost the search
// minimises length + lambda * risk and may wait for an obstacle to pass;
// PlanResult.cost is this cost. (The risk cost is >= 0: the heuristic
// below stays admissible and consistent.) Ties in f go to the larger g, then the smaller state id.
// Heuristic (moves::timed_bound): the octile (8) or Manhattan (4) distance
// to the goal, raised by min(wait_cost, 1) per tick still needed before the
// first tick from which the goal stays free (admissible and consistent).
// g is a double: sums of 1, sqrt 2 and wait_cost are exact enough (paths
// here are < 1e7 steps) and a fixed point would round sqrt 2.
//
// Goal: the goal cell counts as reached only at a tick from which it stays
// free in every later layer (the robot can stay there); start = goal is
// found at once with a one-step path.
//
// Termination: beyond the last layer L every lookup reads layer L, so the
// problem is static there: states (cell, k) with k >= L are merged into
// (cell, L) (the cost to go no longer depends on the tick; the path's ticks
// are recounted from the parents), and waits there are dropped.
// The state space is finite (cells x (L + 1)), each state is closed once.
//
// Memory: one node per state, stamped with a generation (no clearing
// between calls); the open list is a binary heap with the best new child
// held beside it (moves::OpenList), capacity reused.
// More than kMaxStates states (cells x layers) give limit_reached.
// Parameter: wait_cost >= 0, cost of one tick of waiting (default 1, the
// cost of a straight move; 0 makes waiting free, large values avoid it).
// Capabilities: timed, waits, needs_timed.
#pragma once

#include <cstdint>
#include <vector>

#include "planners/grid_moves.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class SpaceTimeAStar final : public Planner {
 public:
  explicit SpaceTimeAStar(double wait_cost = 1.0) : wait_cost_(wait_cost) {}
  PlannerCapabilities capabilities() const override {
    return {.timed = true, .needs_timed = true, .waits = true, .reads_within_reach = true};
  }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

  static constexpr size_t kMaxStates = size_t{1} << 26;

 private:
  struct Node {
    std::uint32_t stamp;   // generation << 1 | closed
    std::uint32_t parent;  // state id of the predecessor (the start: itself)
    double g;              // cost from the start
  };
  double wait_cost_;
  std::uint32_t generation_ = 0;
  int cells_ = 0;
  std::vector<Node> nodes_;  // state id = layer * cells + cell
  moves::OpenList open_;
};

}  // namespace foresight::planners
