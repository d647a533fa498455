// What a sensor hands to the estimators, and the true motion for oracles.
#pragma once

#include <cmath>
#include <vector>

#include "core/grid.hpp"

namespace foresight {

/// What a measurement's z holds.
enum class MeasurementKind {
  position,       // z = (x, y), cells
  range_bearing,  // z = (range in cells, bearing in rad from +x, atan2(dy, dx)) seen from `origin`
};

/// One measurement of one obstacle at one tick.
struct Measurement {
  int id = 0;
  Vec2 z = Vec2::Zero();
  MeasurementKind kind = MeasurementKind::position;
  Vec2 origin = Vec2::Zero();  // range_bearing: where the sensor stands (cells)
};

/// The position a measurement names: z itself, or origin + range (cos b, sin b).
inline Vec2 measured_position(const Measurement& m) {
  if (m.kind == MeasurementKind::position) return m.z;
  return m.origin + m.z(0) * Vec2(std::cos(m.z(1)), std::sin(m.z(1)));
}

/// What a trial's sensor measures, as the estimators need to know it.
struct SensorModel {
  MeasurementKind kind = MeasurementKind::position;
  double position_std = 0.3;   // position: noise std per axis, cells
  Vec2 origin = Vec2::Zero();  // range_bearing: the station, cells
  double range_std = 0.0;      // range_bearing: range noise std, cells
  double bearing_std = 0.0;    // range_bearing: bearing noise std, rad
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
