// A* on the grid (Hart, Nilsson & Raphael, IEEE Trans. SSC 4(2), 1968;
// doi:10.1109/TSSC.1968.300136), the paper's planner (§2.1).
//
// 4- or 8-connected as the grid says; a diagonal move never cuts a corner
// (both orthogonal neighbours must be free of static cells). Heuristic:
// Manhattan distance (4-connected) or octile distance (8-connected), both
// consistent, so the first expansion of the goal is optimal on a static
// map. Ties in f are broken towards larger g (deeper nodes first), then
// towards the smaller cell index, so the search is deterministic.
//
// Time: a successor reached after d moves is rejected when the RiskMap's
// layer d blocks it; with one layer (snapshot, swept) this is plain A* on a
// static map, with arrival-time layers it is the paper's prediction-aware
// A* (a 2-D search that checks each cell at its arrival tick; not optimal
// in space-time, which is what space-time A* is for).
//
// Memory: one flat node array indexed by cell with a generation stamp (no
// clearing between calls), a binary heap with lazy deletion; after the first
// call on a grid of a given size, solve() allocates nothing.
#pragma once

#include <cstdint>
#include <vector>

#include "planners/planner.hpp"

namespace foresight::planners {

class AStar final : public Planner {
 public:
  PlannerCapabilities capabilities() const override { return {.timed = true}; }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

 private:
  struct Node {
    double g;
    std::int32_t parent;
    std::int32_t depth;     // moves from the start
    std::uint32_t seen;     // generation in which g is valid
    std::uint32_t closed;   // generation in which the node was expanded
  };
  struct Entry {
    double f;
    double g;
    std::int32_t index;
  };
  static bool before(const Entry& a, const Entry& b) {  // a is popped first
    if (a.f != b.f) return a.f < b.f;
    if (a.g != b.g) return a.g > b.g;
    return a.index < b.index;
  }
  void push(const Entry& e);
  Entry pop();

  std::vector<Node> nodes_;
  std::vector<Entry> heap_;
  std::uint32_t generation_ = 0;
};

}  // namespace foresight::planners
