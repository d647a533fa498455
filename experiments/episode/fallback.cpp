#include "experiments/episode/fallback.hpp"

#include <algorithm>
#include <stdexcept>

#include "planners/grid_moves.hpp"

namespace foresight::experiments {

NoPathMove no_path_move(const std::string& name) {
  if (name == "stay") return NoPathMove::stay;
  if (name == "least_risk") return NoPathMove::least_risk;
  if (name == "retreat") return NoPathMove::retreat;
  throw std::invalid_argument("unknown on_no_path: " + name);
}

double move_risk(const planners::RiskMap& risk, int from, int to) {
  if (risk.has_probability()) {
    double r = risk.probability(to, 1);
    if (to != from) r += std::min(risk.probability(to, 0), risk.probability(from, 1));
    return r;
  }
  const bool hit = risk.blocked(to, 1) || (to != from && risk.blocked(from, 1) && risk.blocked(to, 0));
  return hit ? 1.0 : 0.0;
}

namespace {
bool adjacent_move(const Grid& g, Cell from, Cell to) {
  for (int m = 0; m < planners::moves::count(g); ++m)
    if (from.x + planners::moves::kDx[m] == to.x && from.y + planners::moves::kDy[m] == to.y)
      return planners::moves::geometric(g, from.x, from.y, m) && !g.blocked(to);
  return false;
}

Cell least_risk(const planners::RiskMap& risk, Cell robot) {
  const Grid& g = risk.grid();
  Cell best = robot;
  const int from = g.index(robot);
  double lowest = move_risk(risk, from, from);
  for (int m = 0; m < planners::moves::count(g); ++m) {
    if (!planners::moves::geometric(g, robot.x, robot.y, m)) continue;
    const Cell c{robot.x + planners::moves::kDx[m], robot.y + planners::moves::kDy[m]};
    if (g.blocked(c)) continue;
    const double r = move_risk(risk, from, g.index(c));
    if (r < lowest) {
      lowest = r;
      best = c;
    }
  }
  return best;
}
}  // namespace

Cell fallback_move(NoPathMove how, const planners::RiskMap& risk, Cell robot, std::vector<Cell>& trail) {
  if (how == NoPathMove::stay) return robot;
  if (how == NoPathMove::retreat) {
    const Grid& g = risk.grid();
    const int from = g.index(robot);
    const double here = move_risk(risk, from, from);
    for (size_t i = trail.size(); i-- > 0;) {
      const Cell c = trail[i];
      if (!adjacent_move(g, robot, c) || risk.blocked(g.index(c), 1) || move_risk(risk, from, g.index(c)) > here)
        continue;
      trail.resize(i);
      return c;
    }
  }
  return least_risk(risk, robot);
}

}  // namespace foresight::experiments
