// What a sensor hands to the estimators, and the true motion for oracles.
#pragma once

#include <vector>

#include "core/grid.hpp"

namespace foresight {

/// One position measurement of one obstacle at one tick (cell units).
struct Measurement {
  int id = 0;
  Vec2 z = Vec2::Zero();
};

/// True future positions of every obstacle: positions[k * count + i] is
/// obstacle i at tick t0 + k, k = 0..horizon. Given only to estimators that
/// declare they need the truth (the `oracle` upper bound).
struct TruthWindow {
  int t0 = 0;
  int count = 0;
  int horizon = 0;
  std::vector<Vec2> positions;
  const Vec2& at(int k, int i) const { return positions[static_cast<size_t>(k * count + i)]; }
};

}  // namespace foresight
