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
//   switch  a manoeuvring target (what an IMM is for): straight (cv with q),
//           turning (as ct) or stopped; it starts straight and leaves its
//           mode with probability switch_p per step for one of the other two,
//           uniformly; a turn draws its rate anew, leaving a stop resumes
//           the velocity it had when it stopped (speed_max when q = 0)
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
#include "estimators/models.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/run/run.hpp"
#include "experiments/rows.hpp"

namespace foresight::experiments {

struct TrackingScenario {
  std::string label;
  json truth;      // resolved scenario parameters (without label and filter)
  json filter;     // model keys given to every filter
  std::vector<json> estimators;  // per filter: resolved estimator, or null when not applicable
  std::vector<std::string> not_applicable;  // per filter: the reason, or ""
  bool tune = false;          // every filter's q chosen on held-apart runs (tune_q, tune_runs)
  std::vector<json> tuning;   // per filter after tune_tracking: {"q", "grid": [{"q", "nees_median"}]}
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
  std::vector<double> tune_q;        // the q grid of tuned scenarios
  int tune_runs = 20;                // held-apart runs per q
  std::string metric = "pred_rmse_10";  // the paired tests' metric: pred_rmse_10 or rmse
  std::vector<std::string> references;  // labels every ukf is compared with (paired tests)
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

/// One run's truth (the motions above): the state (p, v) at steps 0 .. steps
/// and its measurements, from the streams salted "truth" and "measurement"
/// ("tune truth", "tune measurement" when tuning).
struct TrackingTruth {
  std::vector<estimators::Vec4> x;
  std::vector<Vec2> z;
};
TrackingTruth simulate_truth(const TrackingSpec& spec, int scenario, int run, bool tuning = false);

/// Runs one filter on one run of one scenario.
TrackingRun run_tracking(const TrackingSpec& spec, int scenario, int filter, int run);

/// The tuning rule of scenarios with "tune": for every filter, the q of
/// `tune_q` whose median NEES of (p, v) over `tune_runs` held-apart runs
/// (truth, measurement and filter streams salted "tune", never the test
/// runs') is closest to the dimension 4 in |log(NEES / 4)| (a broken run's
/// NEES counts as infinite; ties go to the smaller q). Writes the chosen q
/// into the scenario's estimators and the grid into `tuning`.
void tune_tracking(TrackingSpec& spec, int jobs);

/// Every (scenario, filter, run) on `jobs` threads, ordered. Rows go to
/// `db` (a results database, created) as they finish when it is non-empty.
std::vector<TrackingRun> run_tracking_study(const TrackingSpec& spec, int jobs,
                                            const std::string& db, const std::string& command,
                                            const ProgressFn& progress);

/// summary.json for a study: experiment, kind, seed, version, groups (per
/// scenario and filter: means over every run whose error is finite, medians
/// over every run (a broken run, whose estimate went non-finite, counts as
/// +inf), and the means of the diverged and the other runs apart), and
/// comparisons: per scenario, the filter with the lowest median `metric` and
/// paired Wilcoxon signed-rank tests of it against every other filter, and of
/// every ukf against each of `references` (Holm-adjusted over the study's tests).
json summarize_tracking(const TrackingSpec& spec, const std::vector<TrackingRun>& runs);
/// summary.md: one table per scenario, and RMSE and NEES across scenarios.
std::string tracking_markdown(const TrackingSpec& spec, const json& summary);

}  // namespace foresight::experiments
