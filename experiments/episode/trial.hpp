// The episode runner: one trial of one method (docs/architecture.md, "The pipeline").
//
// Tick k, robot in cell a, obstacles at their true positions c_i:
//   1. the sensor measures every obstacle (noise drawn for all, always);
//   2. the estimator bank steps to tick k and forecasts H ticks
//      (H = the risk model's horizon);
//   3. the risk model turns the forecast into blocked-cell layers;
//   4. the replanning policy decides whether to call the planner, which
//      plans from (a, k) to the goal;
//   5. the robot takes the next step of its plan to b (when it has none, the
//      episode's on_no_path fallback chooses b: experiments/episode/fallback.hpp),
//      while every obstacle moves c_i -> d_i (experiments/episode/executor.hpp);
//   6. collision when b == d_i (same cell) or a == d_i && b == c_i (swap).
// During the first warmup_ticks ticks the robot only observes (steps 1-3,
// then the fallback's move). The trial succeeds when the robot stands on the
// goal; it fails with `collision` (unless on_collision is "continue": then
// collisions are counted and the trial goes on), `no_path` (no path for more
// than max_no_path_ticks ticks in a row), `timeout` (more than max_ticks
// ticks) or `invalid_world`. Metrics: experiments/episode/metrics.hpp; the
// calibration check of plans against the truth: experiments/episode/calibration.hpp.
//
// Every method of a trial builds the same world and sensor streams from
// seeds derived from (experiment seed, configuration, trial), so
// comparisons are paired.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "experiments/rows.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/spec/spec.hpp"

namespace foresight::experiments {

struct EpisodeTrace;  // experiments/episode/episode.hpp

/// Runs one trial of method `method` of configuration `config`. With `trace`,
/// also records every tick into it (nothing is recorded, copied or allocated
/// for it when `trace` is null); the result is the same either way.
TrialResult run_trial(const Plugins& plugins, const ExperimentSpec& spec, int config, int trial,
                      int method, EpisodeTrace* trace = nullptr);

}  // namespace foresight::experiments
