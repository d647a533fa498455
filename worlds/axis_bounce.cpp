#include "worlds/axis_bounce.hpp"

#include <boost/random/uniform_int_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/error.hpp"

namespace foresight::worlds {

ParamSpecs AxisBounce::params() {
  return {
      param::integer("count", 20, 0, 10'000'000, "number of dynamic obstacles"),
      param::number("speed_min", 0.2, 0.0, 1.0, "lowest speed, cells per tick"),
      param::number("speed_max", 1.0, 0.0, 1.0, "highest speed, cells per tick"),
      param::boolean("bounce_on_static", false,
                     "reverse at static cells instead of passing over them"),
  };
}

void AxisBounce::place(const Grid& grid, Cell start, Cell goal, Rng& rng,
                       std::vector<Obstacle>& out) const {
  // Candidate cells: every cell but start and goal (and static cells when
  // obstacles bounce on them). Obstacles may share a cell.
  std::vector<int> cells;
  cells.reserve(static_cast<size_t>(grid.size()));
  for (int i = 0; i < grid.size(); ++i) {
    const Cell c = grid.cell(i);
    if (c == start || c == goal) continue;
    if (bounce_on_static_ && grid.blocked(i)) continue;
    cells.push_back(i);
  }
  if (count_ > 0 && cells.empty())
    throw InputError("", "no cell is left for " + std::to_string(count_) + " dynamic obstacles");
  out.clear();
  out.reserve(static_cast<size_t>(count_));
  boost::random::uniform_int_distribution<size_t> pick(0, cells.empty() ? 0 : cells.size() - 1);
  // boost requires min < max (it asserts), so equal speeds build no distribution.
  using Speed = boost::random::uniform_real_distribution<double>;
  const Speed speed = speed_max_ > speed_min_ ? Speed(speed_min_, speed_max_) : Speed();
  boost::random::uniform_int_distribution<int> coin(0, 1);
  for (int k = 0; k < count_; ++k) {
    const Cell c = grid.cell(cells[pick(rng)]);
    Obstacle o;
    o.p = Vec2(c.x, c.y);
    // boost's uniform_real_distribution(a, a) never returns (it redraws
    // until the value is below b): a constant speed is not drawn.
    const double u = speed_max_ > speed_min_ ? speed(rng) : speed_min_;
    const double s = u * (coin(rng) ? 1.0 : -1.0);
    if (coin(rng)) o.v = Vec2(s, 0.0);
    else o.v = Vec2(0.0, s);
    out.push_back(o);
  }
}

void AxisBounce::step(const Grid& grid, std::vector<Obstacle>& obstacles) const {
  const double mx = grid.width() - 1;
  const double my = grid.height() - 1;
  for (auto& o : obstacles) {
    Obstacle n = o;
    reflect_step(n.p.x(), n.v.x(), mx);
    reflect_step(n.p.y(), n.v.y(), my);
    if (bounce_on_static_ && grid.blocked(cell_of(n.p))) {
      o.v = -o.v;  // stay put, turn around
      continue;
    }
    o = n;
  }
}

}  // namespace foresight::worlds
