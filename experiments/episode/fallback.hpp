// What the robot does on a tick without a plan (episode option `on_no_path`).
//
//   stay        it stays where it is (the paper's reading: a frozen robot);
//   least_risk  it takes the move or wait whose target cell is least likely
//               occupied at the next tick: the risk map's occupancy
//               probability of layer 1 when it has probability layers, else
//               1 for a cell blocked in layer 1 and 0 for a free one. Ties go
//               to the wait, then to the moves in direction order (right,
//               down, left, up, then the diagonals). Static cells, cells off
//               the grid and diagonals that cut a corner are never chosen;
//   retreat     it steps back along its own trail (the cells it left, most
//               recent first) to the latest one next to it that layer 1
//               predicts free (not blocked, and no likelier occupied than
//               the robot's own cell); with none, as least_risk.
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

/// The occupancy the fallback reads for cell `index` at the next tick (see the header).
double next_tick_risk(const planners::RiskMap& risk, int index);

/// The cell the robot goes to from `robot` on a tick without a plan. `trail`
/// holds the cells the robot left, oldest first; retreat pops the cells it
/// backs over (including the one it steps to).
Cell fallback_move(NoPathMove how, const planners::RiskMap& risk, Cell robot, std::vector<Cell>& trail);

}  // namespace foresight::experiments
