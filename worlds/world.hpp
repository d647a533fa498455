// The world: the truth of one trial (docs/architecture.md, "The pipeline").
//
// A World holds the static grid, the start and goal, and the dynamic
// obstacles with their motion model. It advances one tick at a time and
// knows nothing of estimators or planners. A world is a pure function of the
// generator's parameters and its random stream.
#pragma once

#include <memory>
#include <vector>

#include "core/grid.hpp"
#include "core/measurement.hpp"
#include "core/params.hpp"
#include "core/random.hpp"
#include "core/registry.hpp"

namespace foresight::worlds {

/// A dynamic obstacle: continuous position and velocity, in cells and cells per tick.
/// An obstacle that is not `present` (a recorded pedestrian before it enters
/// or after it left the scene) is not measured and cannot be hit.
struct Obstacle {
  Vec2 p = Vec2::Zero();
  Vec2 v = Vec2::Zero();
  bool present = true;
};

/// How dynamic obstacles are placed and how they move (registry kind "motion").
class ObstacleMotion {
 public:
  virtual ~ObstacleMotion() = default;
  /// How many obstacles this model places.
  virtual int count() const = 0;
  /// Places count() obstacles on `grid`, never on `start` or `goal`.
  /// Throws InputError when they do not fit.
  virtual void place(const Grid& grid, Cell start, Cell goal, Rng& rng,
                     std::vector<Obstacle>& out) const = 0;
  /// Advances every obstacle by one tick. Deterministic.
  virtual void step(const Grid& grid, std::vector<Obstacle>& obstacles) const = 0;
  /// The same, told the tick reached (1 after the first step): for motions
  /// that depend on time (a replayed recording). Default: step(grid, obstacles).
  virtual void step_to(const Grid& grid, std::vector<Obstacle>& obstacles, int tick) const {
    (void)tick;
    step(grid, obstacles);
  }
};

/// The truth of one trial.
class World {
 public:
  World(Grid grid, Cell start, Cell goal, std::shared_ptr<const ObstacleMotion> motion,
        std::vector<Obstacle> obstacles)
      : grid_(std::move(grid)), start_(start), goal_(goal), motion_(std::move(motion)),
        obstacles_(std::move(obstacles)) {}

  const Grid& grid() const { return grid_; }
  Cell start() const { return start_; }
  Cell goal() const { return goal_; }
  int tick() const { return tick_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }

  /// Advances the obstacles one tick.
  void step() {
    ++tick_;
    if (motion_) motion_->step_to(grid_, obstacles_, tick_);
  }

  /// The next `horizon` ticks of truth, from a copy (for the oracle estimator).
  void truth_window(int horizon, TruthWindow& out) const;

 private:
  Grid grid_;
  Cell start_;
  Cell goal_;
  std::shared_ptr<const ObstacleMotion> motion_;
  std::vector<Obstacle> obstacles_;
  int tick_ = 0;
};

/// Makes worlds (registry kind "world").
class WorldGenerator {
 public:
  virtual ~WorldGenerator() = default;
  /// Builds the world of one trial from its random stream. Throws InputError
  /// for an impossible world (more obstacles than cells, start on an obstacle).
  virtual World generate(Rng& rng) const = 0;
};

/// Turns the truth into measurements (registry kind "sensor").
class Sensor {
 public:
  virtual ~Sensor() = default;
  /// Measures every obstacle at the world's current tick. The draws made do
  /// not depend on `robot`, so every method of a trial sees the same noise.
  virtual void measure(const World& world, Cell robot, Rng& rng,
                       std::vector<Measurement>& out) const = 0;
  /// Standard deviation of the position noise per axis (cells), for the filters.
  virtual double noise_std() const = 0;
  /// What the measurements are on `grid` (kind, noise, station), for the estimators.
  virtual SensorModel model(const Grid& grid) const {
    (void)grid;
    return {.kind = MeasurementKind::position, .position_std = noise_std()};
  }
};

/// The `dynamic_obstacles` parameter of every world generator: a motion
/// model (registry kind "motion") with its count, default axis_bounce.
ParamSpec dynamic_obstacles_param();

/// Builds the motion model named by a resolved world's `dynamic_obstacles`.
std::shared_ptr<const ObstacleMotion> make_motion(const Registry<ObstacleMotion>& motions,
                                                  const Params& world);

/// The world of one trial on a finished static grid: places the motion
/// model's obstacles (when there is one) from `rng`, then wraps it all.
World populate(Grid grid, Cell start, Cell goal, std::shared_ptr<const ObstacleMotion> motion,
               Rng& rng);

/// Registers this folder's plugins: worlds, obstacle motions and sensors.
void register_plugins(Registry<WorldGenerator>& worlds, Registry<ObstacleMotion>& motions,
                      Registry<Sensor>& sensors);

/// True when a 4- or 8-connected path (no corner cutting) joins start and
/// goal through free cells: a breadth-first search.
bool connected(const Grid& grid, Cell start, Cell goal);

}  // namespace foresight::worlds
