// Tracking studies: filters against simulated truth (`"kind": "tracking"`),
// the paper's filter-selection claim (§2.3 ①) made an experiment
// (docs/filter-selection.md).
//
// A tracking file has `scenarios` (a truth motion, a measurement model and
// the filter models to use) and `filters` (label + estimator). Every run of
// a scenario draws one target's truth and measurements from seeds derived
// from (experiment seed, scenario, run), the same for every filter (paired).
// Truth motions:
//   cv      constant velocity with white-noise acceleration q (the kf's own
//           model: the kf is optimal), velocity ~ N(0, v0^2) per axis
//   bounce  the paper's obstacles (§2.4): axis-aligned constant speed in
//           [speed_min, speed_max], mirrored at the walls of a width x height
//           grid (worlds::reflect_step), no process noise
//   ct      a coordinated turn: speed speed_max, turn rate uniform in
//           [turn_min, turn_max] rad per step with a random sign, heading uniform
// Measurements: position (std r) or range_bearing from (sensor_x, sensor_y).
// Per run, after `burn_in` steps: position RMSE; k-step prediction RMSE for
// k = 1, 5, 10 (predictions every `predict_every` steps); NEES of (p, v) and
// the fraction of steps inside its two-sided 95 % chi-square band (4 dof;
// 2 dof, of p alone, for an estimator whose tracks report positions only);
// Any registered estimator runs, one track per run (estimators::make_track);
// the scenario's model keys go to those estimators that declare them.
// time per predict + update (a separate, identical pass with nothing else
// timed); divergence (a non-finite estimate, or a mean position error over
// the last 10 steps above divergence_error); filter faults.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/params.hpp"
#include "experiments/plugins.hpp"
#include "experiments/run.hpp"
#include "experiments/study_rows.hpp"

namespace foresight::experiments {

struct TrackingScenario {
  std::string label;
  json truth;      // resolved scenario parameters (without label and filter)
  json filter;     // model keys given to every filter
  std::vector<json> estimators;  // per filter: resolved estimator, or null when not applicable
  std::vector<std::string> not_applicable;  // per filter: the reason, or ""
};

struct TrackingSpec {
  std::string file, name, description;
  std::uint64_t seed = 1;
  int trials = 1;
  int steps = 100;
  int burn_in = 10;
  int predict_every = 5;
  std::vector<TrackingScenario> scenarios;
  std::vector<std::string> filters;  // labels
  json source;
  const Registry<estimators::Estimator>* registry = nullptr;  // builds the estimators of a run
};

/// Checks a study's "filters" list ({"label", "estimator"} objects; each
/// estimator, any registered one that does not need the truth, must resolve
/// on its own), appends the labels, and returns the estimator objects as
/// given. Throws InputError.
std::vector<json> filter_list(const json& filters, const Location& at, const Plugins& plugins,
                              std::vector<std::string>& labels);

/// True when `doc` is a tracking study.
bool is_tracking(const json& doc);

/// Parses and resolves a tracking study (trials overridable). Throws InputError.
TrackingSpec load_tracking(const std::string& file, const json& doc, int trials,
                           const Plugins& plugins);

/// Runs one filter on one run of one scenario.
TrackingRun run_tracking(const TrackingSpec& spec, int scenario, int filter, int run);

/// Every (scenario, filter, run) on `jobs` threads, ordered. Rows go to
/// `db` (a results database, created) as they finish when it is non-empty.
std::vector<TrackingRun> run_tracking_study(const TrackingSpec& spec, int jobs,
                                            const std::string& db, const std::string& command,
                                            const ProgressFn& progress);

/// summary.json for a study: experiment, kind, seed, version, groups.
json summarize_tracking(const TrackingSpec& spec, const std::vector<TrackingRun>& runs);
/// summary.md: one table per scenario, and RMSE and NEES across scenarios.
std::string tracking_markdown(const TrackingSpec& spec, const json& summary);

}  // namespace foresight::experiments
