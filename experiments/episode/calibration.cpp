#include "experiments/episode/calibration.hpp"

#include <algorithm>
#include <algorithm>
#include <cmath>

namespace foresight::experiments {

Cell cell_at(const std::vector<planners::PathStep>& path, int t) {
  Cell c = path.front().cell;
  for (const auto& s : path) {
    if (s.tick > t) break;
    c = s.cell;
  }
  return c;
}

bool plan_collides(const std::vector<planners::PathStep>& path, const TruthWindow& truth) {
  if (path.empty()) return false;
  const int t0 = truth.t0;
  const int last = std::min(truth.horizon, path.back().tick - t0);  // the trial ends on the goal
  Cell a = cell_at(path, t0);
  for (int k = 1; k <= last; ++k) {
    const Cell b = cell_at(path, t0 + k);
    for (int i = 0; i < truth.count; ++i) {
      const Cell d = cell_of(truth.at(k, i));
      if (d == b || (d == a && cell_of(truth.at(k - 1, i)) == b)) return true;
    }
    a = b;
  }
  return false;
}

double plan_risk(const std::vector<planners::PathStep>& path, const planners::RiskMap& risk, int t0,
                 int horizon) {
  if (path.empty() || !risk.has_probability()) return std::nan("");
  const Grid& g = risk.grid();
  double sum = 0.0;
  const int last = std::min(horizon, path.back().tick - t0);
  for (int k = 1; k <= last; ++k) sum += risk.probability(g.index(cell_at(path, t0 + k)), k);
  return sum;
}

}  // namespace foresight::experiments
