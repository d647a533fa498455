// Noisy position sensor: z = p + n, n ~ N(0, noise_std^2 I) per obstacle and
// tick, with an optional range limit around the robot (Euclidean, cells; 0 =
// unlimited) and a detection probability.
//
// Every obstacle's noise and detection draw is made each tick whether or not
// it is in range, so the stream of draws is the same for every method of a
// trial (paired comparison).
#pragma once

#include "worlds/world.hpp"

namespace foresight::worlds {

class GaussianSensor final : public Sensor {
 public:
  explicit GaussianSensor(const Params& p)
      : noise_std_(p.number("noise_std")), range_(p.number("range")),
        detection_(p.number("detection_prob")) {}
  void measure(const World& world, Cell robot, Rng& rng,
               std::vector<Measurement>& out) const override;
  double noise_std() const override { return noise_std_; }
  static ParamSpecs params();

 private:
  double noise_std_, range_, detection_;
};

}  // namespace foresight::worlds
