#include "worlds/gaussian_sensor.hpp"

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_01.hpp>

namespace foresight::worlds {

ParamSpecs GaussianSensor::params() {
  return {
      param::number("noise_std", 0.3, 0.0, 1e3, "position noise std per axis, cells (0.1-1)"),
      param::number("range", 0.0, 0.0, 1e9, "detection range around the robot, cells; 0 = unlimited"),
      param::number("detection_prob", 1.0, 0.0, 1.0, "probability that an obstacle in range is seen"),
  };
}

void GaussianSensor::measure(const World& world, Cell robot, Rng& rng,
                             std::vector<Measurement>& out) const {
  out.clear();
  boost::random::normal_distribution<double> noise(0.0, 1.0);
  boost::random::uniform_01<double> u01;
  const Vec2 r(robot.x, robot.y);
  const auto& obs = world.obstacles();
  for (size_t i = 0; i < obs.size(); ++i) {
    const double nx = noise(rng), ny = noise(rng), u = u01(rng);
    if (!obs[i].present) continue;
    if (u >= detection_ && detection_ < 1.0) continue;
    if (range_ > 0.0 && (obs[i].p - r).norm() > range_) continue;
    out.push_back({static_cast<int>(i), obs[i].p + noise_std_ * Vec2(nx, ny)});
  }
}

}  // namespace foresight::worlds
