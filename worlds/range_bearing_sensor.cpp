#include "worlds/range_bearing_sensor.hpp"

#include <cmath>

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_01.hpp>

namespace foresight::worlds {

ParamSpecs RangeBearingSensor::params() {
  return {
      param::number("station_x", -1.0, -1.0, 1e6, "station x, cells; < 0: the grid's centre column"),
      param::number("station_y", -1.0, -1.0, 1e6, "station y, cells; < 0: the grid's centre row"),
      param::number("range_std", 0.3, 1e-6, 1e3, "range noise std, cells (0.05-1)"),
      param::number("bearing_std", 0.02, 1e-6, 3.0, "bearing noise std, rad (0.005-0.2)"),
      param::number("range", 0.0, 0.0, 1e9, "detection range around the robot, cells; 0 = unlimited"),
      param::number("detection_prob", 1.0, 0.0, 1.0, "probability that an obstacle in range is seen"),
  };
}

Vec2 RangeBearingSensor::station(const Grid& grid) const {
  return {station_.x() < 0.0 ? 0.5 * (grid.width() - 1) : station_.x(),
          station_.y() < 0.0 ? 0.5 * (grid.height() - 1) : station_.y()};
}

SensorModel RangeBearingSensor::model(const Grid& grid) const {
  return {.kind = MeasurementKind::range_bearing, .position_std = range_std_, .origin = station(grid),
          .range_std = range_std_, .bearing_std = bearing_std_};
}

void RangeBearingSensor::measure(const World& world, Cell robot, Rng& rng,
                                 std::vector<Measurement>& out) const {
  out.clear();
  boost::random::normal_distribution<double> noise(0.0, 1.0);
  boost::random::uniform_01<double> u01;
  const Vec2 r(robot.x, robot.y), s = station(world.grid());
  const auto& obs = world.obstacles();
  for (size_t i = 0; i < obs.size(); ++i) {
    const double nr = noise(rng), nb = noise(rng), u = u01(rng);
    if (!obs[i].present) continue;
    if (u >= detection_ && detection_ < 1.0) continue;
    if (range_ > 0.0 && (obs[i].p - r).norm() > range_) continue;
    const Vec2 d = obs[i].p - s;
    double b = std::atan2(d.y(), d.x()) + bearing_std_ * nb;
    b = std::remainder(b, 2.0 * M_PI);  // [-pi, pi]
    if (b <= -M_PI) b += 2.0 * M_PI;     // (-pi, pi]
    out.push_back({static_cast<int>(i), Vec2(d.norm() + range_std_ * nr, b),
                   MeasurementKind::range_bearing, s});
  }
}

}  // namespace foresight::worlds
