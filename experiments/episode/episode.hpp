// Recorded episodes: the per-tick trace of one trial of one method
// (docs/report.md, "The episode format").
//
// run_trial fills an EpisodeTrace when given one (nothing is allocated or
// copied when it is not). A trace is stored in the results database's
// `episodes(config, trial, method, format, data)` table as format
// "json-zlib-1": the JSON of episode_json(), zlib-compressed (RFC 1950)
// (experiments/results/episode_store.hpp).
// Coordinates are cells (x the column, y the row), rounded to
// 1/100 cell; covariances to 1/1000 cell².
#pragma once

#include <string>
#include <vector>

#include "core/grid.hpp"
#include "core/params.hpp"

namespace foresight::experiments {

struct TrialResult;

/// One tick of an episode, as the robot saw it before moving.
struct TraceTick {
  int tick = 0;
  Cell robot;
  std::vector<float> truth;        // x0, y0, x1, y1, ...: every obstacle's true position
  std::vector<float> measured;     // id, x, y per measurement of the tick
  std::vector<float> estimate;     // per obstacle x, y, cxx, cxy, cyy (NaN when not tracked)
  std::vector<int> blocked;        // cell index, first forecast layer blocking it (dynamic cells only)
  bool replanned = false;
  std::string status;              // the planner's status when replanned
  std::vector<Cell> plan;          // the plan followed from here (its first cell is the robot's)
};

struct EpisodeTrace {
  int width = 0, height = 0;
  Cell start, goal;
  std::vector<int> statics;  // indices y * width + x of static obstacle cells
  int horizon = 0;           // forecast layers - 1
  std::vector<TraceTick> ticks;
  TraceTick last;            // after the last move: robot and true obstacle positions only
};

inline constexpr const char* kEpisodeFormat = "json-zlib-1";

/// The episode as compact JSON text (the stored form, before compression), with its trial's result.
std::string episode_text(const EpisodeTrace& e, const TrialResult& r);
/// The same, parsed.
json episode_json(const EpisodeTrace& e, const TrialResult& r);

/// zlib compression of `text` (level 1: recording speed over size) and back. inflate throws std::runtime_error on corrupt data.
std::string deflate_text(const std::string& text);
/// Episodes decompress to at most this many bytes (the largest recorded here: a few MB).
inline constexpr size_t kMaxEpisodeBytes = size_t{64} << 20;
/// Throws std::length_error beyond `max_bytes` (a zlib bomb), std::runtime_error when corrupt.
std::string inflate_text(const std::string& data, size_t max_bytes = kMaxEpisodeBytes);

}  // namespace foresight::experiments
