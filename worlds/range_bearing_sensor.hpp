// Range-bearing sensor at a fixed station s (a beacon or a mast beside the
// robot's workspace): per obstacle and tick
//   z = (|p - s| + n_r, atan2(p_y - s_y, p_x - s_x) + n_b),
//   n_r ~ N(0, range_std^2) cells, n_b ~ N(0, bearing_std^2) rad, the bearing wrapped to (-pi, pi],
// with the range limit and detection probability of gaussian_position
// (Bar-Shalom, Li & Kirubarajan, Estimation with Applications to Tracking
// and Navigation, 2001, §1.5: the polar measurement of a 2-D target).
// Each measurement carries kind = range_bearing and origin = s, and the
// sensor's model() hands s and the noise to the estimators, whose
// range_bearing filters use them (trials override an estimator's sensor_x,
// sensor_y, range_std and bearing_std with the sensor's).
//
// Parameters: station_x, station_y (cells; < 0: the grid's centre on that
// axis), range_std (cells, 0.05-1), bearing_std (rad, 0.005-0.2), range
// (cells around the robot, 0 = unlimited), detection_prob.
// Every obstacle's three draws (range noise, bearing noise, detection) are
// made each tick whether or not it is seen (paired comparison).
#pragma once

#include "worlds/world.hpp"

namespace foresight::worlds {

class RangeBearingSensor final : public Sensor {
 public:
  explicit RangeBearingSensor(const Params& p)
      : station_(p.number("station_x"), p.number("station_y")), range_std_(p.number("range_std")),
        bearing_std_(p.number("bearing_std")), range_(p.number("range")),
        detection_(p.number("detection_prob")) {}
  void measure(const World& world, Cell robot, Rng& rng,
               std::vector<Measurement>& out) const override;
  /// The range noise: what a position filter would be told (not used by range-bearing filters).
  double noise_std() const override { return range_std_; }
  SensorModel model(const Grid& grid) const override;
  /// The station on `grid` (a negative coordinate is the centre on that axis).
  Vec2 station(const Grid& grid) const;
  static ParamSpecs params();

 private:
  Vec2 station_;
  double range_std_, bearing_std_, range_, detection_;
};

}  // namespace foresight::worlds
