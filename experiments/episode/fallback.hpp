// What the robot does on a tick without a plan (episode option `on_no_path`).
//
//   stay        it stays where it is (the paper's reading: a frozen robot);
//   least_risk  it takes the move or wait of least risk over the next tick,
//               by the executor's rule (a collision is the robot's new cell
//               taken at the next tick, or a swap: an obstacle in the target
//               now moving into the robot's cell). With probability layers
//               the risk of a move a -> b is p(b, 1) + min(p(b, 0), p(a, 1))
//               (the swap needs the same obstacle in b now and in a next, so
//               its probability is at most either marginal: Frechet's bound),
//               of the wait p(a, 1); without them it is 1 for a move the
//               planners' conflict rule refuses (b blocked in layer 1, or a
//               blocked in layer 1 and b in layer 0) and 0 otherwise. Ties go
//               to the wait, then to the moves in direction order (right,
//               down, left, up, then the diagonals). Static cells, cells off
//               the grid and diagonals that cut a corner are never chosen;
//   retreat     it steps back along its own trail (the cells it left, most
//               recent first) to the latest one next to it that layer 1
//               predicts free (not blocked, and a move no riskier than the
//               wait); with none, as least_risk.
// Until 2026-12-17 the fallback read only p(b, 1), and fled into the cell
// an obstacle was leaving towards the robot: 4 of the 8 collisions in 40
// recorded trials of UKF chance SIPP on 200x200/8000/2000 were such swaps
// (docs/risk.md).
// The fallback never resets the no-path count: a trial still fails by
// no_path after max_no_path_ticks ticks in a row without a plan.
#pragma once

#include <string>
#include <vector>

#include "core/grid.hpp"
#include "planners/risk.hpp"

namespace foresight::experiments {

enum class NoPathMove { stay, least_risk, retreat };

/// "stay", "least_risk" or "retreat" (as the episode option is spelt); throws std::invalid_argument otherwise.
NoPathMove no_path_move(const std::string& name);

/// The risk the fallback gives the move from cell `from` to `to` (a wait when
/// equal) over the next tick (see the header).
double move_risk(const planners::RiskMap& risk, int from, int to);

/// The cell the robot goes to from `robot` on a tick without a plan. `trail`
/// holds the cells the robot left, oldest first; retreat pops the cells it
/// backs over (including the one it steps to).
Cell fallback_move(NoPathMove how, const planners::RiskMap& risk, Cell robot, std::vector<Cell>& trail);

}  // namespace foresight::experiments
