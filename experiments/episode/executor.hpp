// The executor: one tick of the robot's motion against the true world.
//
// The robot moves a -> b while every obstacle moves c_i -> d_i (the world's
// own step, all in the same tick). A collision is b == d_i (same cell) or
// a == d_i && b == c_i (the robot and an obstacle swap cells), with cells
// cell_of() of the continuous positions (docs/architecture.md). The executor also
// keeps the clearance: the smallest Euclidean distance, in cells, between
// the robot's cell centre after a move and any true obstacle.
#pragma once

#include <limits>
#include <vector>

#include "core/grid.hpp"
#include "worlds/world.hpp"

namespace foresight::experiments {

class Executor {
 public:
  explicit Executor(worlds::World& world);
  /// Steps the world one tick while the robot moves from `from` to `to`
  /// (`to` == `from` is a wait); returns the number of obstacles it hit.
  int step(Cell from, Cell to);
  /// The closest any true obstacle came to the robot after a move, cells; NaN
  /// when nothing was ever measured (no obstacles or no move).
  double min_clearance() const;

 private:
  worlds::World& world_;
  std::vector<Cell> before_;  // the obstacles' cells before the step (reused)
  double clearance_ = std::numeric_limits<double>::infinity();
};

}  // namespace foresight::experiments
