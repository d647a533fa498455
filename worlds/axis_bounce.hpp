// The paper's obstacle motion (§2.4): constant velocity along x or y,
// reflected at the map border.
//
// Each obstacle starts at the centre of a random cell (not start, not goal),
// with a velocity along x or y (each with probability 1/2), sign +/- with
// probability 1/2 and speed uniform in [speed_min, speed_max] cells per
// tick. One tick: p' = p + v; on an axis where p' leaves [0, M] (M = W-1 or
// H-1) the position is mirrored (p' = -p' or 2M - p') and that velocity
// component flips sign. Obstacles pass over static cells unless
// bounce_on_static is set; then a move whose new cell is static is replaced
// by staying put with the velocity reversed.
#pragma once

#include "worlds/world.hpp"

namespace foresight::worlds {

/// One tick of bounded constant-velocity motion on one axis, bounds [0, max].
/// Valid for |v| <= max (a single reflection).
inline void reflect_step(double& p, double& v, double max) {
  p += v;
  if (p < 0.0) {
    p = -p;
    v = -v;
  } else if (p > max) {
    p = 2.0 * max - p;
    v = -v;
  }
}

class AxisBounce final : public ObstacleMotion {
 public:
  AxisBounce(int count, double speed_min, double speed_max, bool bounce_on_static)
      : count_(count), speed_min_(speed_min), speed_max_(speed_max),
        bounce_on_static_(bounce_on_static) {}
  int count() const override { return count_; }
  void place(const Grid& grid, Cell start, Cell goal, Rng& rng,
             std::vector<Obstacle>& out) const override;
  void step(const Grid& grid, std::vector<Obstacle>& obstacles) const override;

  static ParamSpecs params();

 private:
  int count_;
  double speed_min_;
  double speed_max_;
  bool bounce_on_static_;
};

}  // namespace foresight::worlds
