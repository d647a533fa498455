#include "experiments/episode/executor.hpp"

#include <algorithm>
#include <cmath>

namespace foresight::experiments {

Executor::Executor(worlds::World& world) : world_(world), before_(world.obstacles().size()) {}

int Executor::step(Cell from, Cell to) {
  const auto& obstacles = world_.obstacles();
  const size_t n = obstacles.size();
  before_.resize(n);
  for (size_t i = 0; i < n; ++i) before_[i] = cell_of(obstacles[i].p);
  world_.step();
  int hits = 0;
  const Vec2 rp(to.x, to.y);
  for (size_t i = 0; i < n; ++i) {
    const auto& o = world_.obstacles()[i];
    if (!o.present) continue;  // a recorded pedestrian not in the scene (worlds/replay.hpp)
    const Vec2& p = o.p;
    const Cell d = cell_of(p);
    if (d == to || (d == from && before_[i] == to)) ++hits;
    clearance_ = std::min(clearance_, (p - rp).norm());
  }
  return hits;
}

double Executor::min_clearance() const {
  return std::isfinite(clearance_) ? clearance_ : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace foresight::experiments
