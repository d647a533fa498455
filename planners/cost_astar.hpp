// A* with the risk cost (Greytak & Hover, "Motion planning with an analytic
// risk cost for holonomic vehicles", IEEE CDC 2009, add an analytic
// collision-risk cost to A*'s path length).
//
// The search AStar (planners/astar.hpp) hands over to when the RiskMap
// carries a risk cost (RiskMap::has_cost(), the risk_cost model): the same
// 2-D search over cells, a successor reached after d moves being rejected
// when layer d blocks it, but a move into cell b at depth d costs its
// length (1 or sqrt 2) plus risk.cost(b, d). Costs are >= 0, so the
// Manhattan / octile heuristic stays consistent; like A* on arrival-time
// layers it is optimal among the 2-D paths whose every prefix is the
// cheapest to its cell (closed cells are never reopened; depth is the
// depth of that cheapest prefix), which is not space-time optimality
// (space-time A* and SIPP are). Ties: larger g, then smaller index.
// PlanResult.cost = length + summed risk cost. Memory: one node per cell
// stamped with a generation, a binary heap with the best new child held
// beside it (moves::OpenList); capacity reused.
#pragma once

#include <cstdint>
#include <vector>

#include "planners/grid_moves.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class CostAStar {
 public:
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out);
  void clear();

 private:
  struct Node {
    double g;
    std::uint32_t stamp;   // generation << 1 | closed
    std::uint32_t parent;  // cell index of the predecessor
    int depth;             // moves from the start
  };
  std::uint32_t generation_ = 0;
  std::vector<Node> nodes_;
  moves::OpenList open_;
};

}  // namespace foresight::planners
