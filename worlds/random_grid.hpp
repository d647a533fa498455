// The paper's world (§2.4): a W x H grid with static obstacles placed
// uniformly at random, and dynamic obstacles from a motion model.
//
// Static cells are a uniform sample without replacement of all cells but
// start and goal (partial Fisher-Yates). With `require_path` the map is
// drawn again (from the same stream) until start and goal are joined
// through free cells, so that failures measure the dynamic obstacles and
// not an unsolvable map; the number of redraws is bounded by `max_redraws`.
#pragma once

#include <memory>

#include "worlds/world.hpp"

namespace foresight::worlds {

class RandomGrid final : public WorldGenerator {
 public:
  RandomGrid(const Params& p, std::shared_ptr<const ObstacleMotion> motion);
  World generate(Rng& rng) const override;

  static ParamSpecs params();
  /// Cross-field checks: start/goal inside, counts that fit.
  static void check(const json& resolved, const Location& at);

 private:
  int width_, height_, static_count_, max_redraws_;
  Cell start_, goal_;
  Connectivity conn_;
  bool require_path_;
  std::shared_ptr<const ObstacleMotion> motion_;
};

}  // namespace foresight::worlds
