// Recorded pedestrians as moving obstacles (`pedestrian_replay` world): the
// ETH/UCY tracks (data/pedestrians/) replayed on a grid, so that planning
// trials run against human motion that no model here wrote.
//
// A scene file has rows `frame id x y` (metres; tabs or spaces; the
// Social-GAN layout); the rows of one id whose frames follow each other by
// `frame_step` are one track, a larger gap starts a new track. Global step
// s of a row = round((frame - first frame of the file) / frame_step); one
// step = one tick (0.4 s in every ETH/UCY annotation).
//
// Metres to cells, at `resolution` metres per cell (typical 0.5: a walker at
// 1.3 m/s moves about one cell per tick, as fast as the robot):
//   cell = (p - o) / resolution,   o = (min x, min y) over the file - margin,
// the grid spans the file's bounding box plus `margin` on every side (x
// columns, y rows; the scene is mirrored top-down against its video, which
// changes nothing for planning).
// The map is the scene's free area: a cell is free when a recorded position
// lies within `free_radius` metres of its centre, blocked otherwise (where
// no one ever walked: buildings, benches, outside the camera's view).
// The robot crosses from `start` to `goal` (metres, in the file's frame);
// both must be free and connected.
// A trial draws its first step t0 uniformly in [0, S - duration] (S steps in
// the file) and replays every track that has a row in [t0, t0 + duration];
// at tick k an obstacle is at its row of step t0 + k, its velocity the
// difference to its next row (cells per tick; its last row keeps the
// previous one). Before its first row and after its last, a pedestrian is
// removed: not `present` (not measured, cannot be hit) and parked far
// outside the grid (kParked), where no risk model marks a cell.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "worlds/world.hpp"

namespace foresight::worlds {

/// One pedestrian's consecutive rows: positions (metres) from global step `first`.
struct PedestrianTrack {
  int first = 0;
  std::vector<Vec2> p;
  int last() const { return first + static_cast<int>(p.size()) - 1; }
};

/// A scene file read into tracks; `steps` = last global step + 1.
struct PedestrianRecording {
  std::vector<PedestrianTrack> tracks;
  int steps = 0;
  Vec2 min = Vec2::Zero(), max = Vec2::Zero();  // bounding box of every position, metres
};

/// Reads `frame id x y` rows; throws InputError at FILE:LINE for a bad row
/// or frames of one id that go backwards, and at FILE for an empty file.
PedestrianRecording read_pedestrian_recording(const std::string& file, int frame_step);

/// Where a removed pedestrian is parked (cells): far outside any grid.
inline const Vec2 kParked{-1.0e6, -1.0e6};

/// Replays selected tracks from step t0: tick k is global step t0 + k.
class ReplayMotion final : public ObstacleMotion {
 public:
  ReplayMotion(std::shared_ptr<const PedestrianRecording> rec, std::vector<int> tracks, int t0,
               Vec2 origin, double resolution)
      : rec_(std::move(rec)), tracks_(std::move(tracks)), t0_(t0), origin_(origin), res_(resolution) {}
  int count() const override { return static_cast<int>(tracks_.size()); }
  /// The obstacles at tick 0 (no draw from `rng`; start and goal are not avoided: people walk where they walk).
  void place(const Grid& grid, Cell start, Cell goal, Rng& rng,
             std::vector<Obstacle>& out) const override;
  /// Needs the tick: step() alone cannot replay and leaves the obstacles unchanged.
  void step(const Grid& grid, std::vector<Obstacle>& obstacles) const override;
  void step_to(const Grid& grid, std::vector<Obstacle>& obstacles, int tick) const override;
  /// Metres to cells (continuous).
  Vec2 to_cells(const Vec2& metres) const { return (metres - origin_) / res_; }

 private:
  void set(Obstacle& o, const PedestrianTrack& t, int step) const;
  std::shared_ptr<const PedestrianRecording> rec_;
  std::vector<int> tracks_;
  int t0_;
  Vec2 origin_;
  double res_;
};

class PedestrianReplay final : public WorldGenerator {
 public:
  /// Reads the file and builds the map; throws InputError naming the file
  /// (unreadable, start or goal blocked or outside, no path between them).
  explicit PedestrianReplay(const Params& p);
  World generate(Rng& rng) const override;

  const Grid& grid() const { return grid_; }
  Cell start() const { return start_; }
  Cell goal() const { return goal_; }
  /// Metres to cells (continuous) and the grid's origin in metres.
  Vec2 to_cells(const Vec2& metres) const { return (metres - origin_) / res_; }
  Vec2 origin() const { return origin_; }
  const PedestrianRecording& recording() const { return *rec_; }

  static ParamSpecs params();
  static void check(const json& resolved, const Location& at);

 private:
  std::shared_ptr<const PedestrianRecording> rec_;
  double res_;
  int duration_;
  Vec2 origin_;
  Grid grid_;
  Cell start_, goal_;
};

}  // namespace foresight::worlds
