// SIPP: Safe Interval Path Planning (Phillips & Likhachev, "SIPP: Safe
// Interval Path Planning for Dynamic Environments", ICRA 2011;
// doi:10.1109/ICRA.2011.5980306).
//
// A safe interval of a cell is a maximal run of consecutive ticks at which
// the timed RiskMap leaves it free (layer k = tick t0 + k; beyond the last
// layer L every tick reads layer L, so the last interval of a cell free in
// layer L is unbounded). A state is (cell, safe interval) and its g the
// earliest arrival tick in that interval: arriving earlier dominates, since
// the robot can wait inside the interval. The safe intervals of a cell are
// computed when the search first reaches it.
//
// Successors of (a, [lo_a, hi_a]) reached at tick t: for each neighbour b
// and each safe interval [lo_b, hi_b] of b, the earliest arrival
// t' = max(t + 1, lo_b), departing a at t' - 1, with t' - 1 <= hi_a and
// t' <= hi_b; the swap rule of planners/risk_models.hpp (a blocked at t' and
// b at t' - 1) can only bite when the robot leaves at the last tick of its
// interval (t' = hi_a + 1), where no later departure exists. Vertex and swap
// conflicts are thus exactly those of space-time A*, and the arrival tick
// equals space-time A*'s (tests/planners/spacetime_test.cpp).
//
// Cost and ties as in space-time A* (1 per tick; f = arrival + fewest moves
// to the goal; ties to the larger g); the goal is reached only in its
// unbounded safe interval.
// Layer 0 is never checked at the start cell. The reported cost is the
// path's length; the path lists every tick, waits included.
//
// Memory: per-cell interval lists in one pool, stamped per call; the open
// list is a binary heap whose capacity is reused.
// Capabilities: timed, waits, needs_timed.
#pragma once

#include <cstdint>
#include <vector>

#include "planners/grid_moves.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class Sipp final : public Planner {
 public:
  PlannerCapabilities capabilities() const override {
    return {.timed = true, .needs_timed = true, .waits = true};
  }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

 private:
  static constexpr int kForever = 1 << 29;
  struct State {  // one safe interval of one cell, and the search's node for it
    int cell;
    int lo, hi;  // ticks - t0, hi = kForever when unbounded
    int g;       // earliest arrival found, -1 when not reached
    int parent;  // state id of the predecessor
    bool closed;
  };
  /// The first state id and count of `cell`'s intervals, computing them once per call.
  std::pair<int, int> intervals(int cell, int start);

  std::uint32_t generation_ = 0;
  std::vector<std::uint32_t> stamp_;  // per cell: intervals computed in this generation
  std::vector<int> first_, count_;    // per cell: its states in pool_
  std::vector<State> pool_;
  std::vector<const std::uint8_t*> layers_;  // the RiskMap's layers, for this call
  std::vector<moves::Entry> open_;
};

}  // namespace foresight::planners
