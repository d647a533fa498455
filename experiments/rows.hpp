// The results contract: the row types that the producers (the trial runner,
// the studies) and the consumers (recorder, summaries, reports) of results
// both include. One trial of one method (experiments/episode/trial.hpp), one
// run of one filter in a tracking study (experiments/studies/tracking.hpp),
// one filter on one pedestrian scene (experiments/studies/pedestrians.hpp).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace foresight::experiments {

struct TrialResult {
  int config = 0;
  int trial = 0;
  int method = 0;
  std::uint64_t seed = 0;  // the world stream's seed
  bool success = false;
  std::string failure;  // "" on success
  int ticks = 0;
  double path_length = 0.0;
  long long plans = 0;
  double planning_time_ms_total = 0.0;
  double planning_time_ms_median = 0.0;
  long long expansions_total = 0;
  double estimation_time_ms = 0.0;  // estimator steps and forecasts, whole trial (filter + forecast)
  double risk_time_ms = 0.0;        // risk-map builds, whole trial
  double tracking_rmse = 0.0;       // position error of the current estimates vs truth, cells
  double min_clearance = 0.0;       // closest true obstacle to the robot, cells (Euclidean); NaN without obstacles
  long long filter_faults = 0;
  long long measurements_rejected = 0;
  std::vector<float> plan_times_ms;  // every planning call
  double filter_time_ms = 0.0;       // estimator steps (predict + update), whole trial
  double forecast_time_ms = 0.0;     // forecasts over the horizon, whole trial
  long long collisions = 0;          // ticks with a collision (more than 1 only with on_collision continue)
  long long fallback_ticks = 0;      // ticks the robot moved by the on_no_path fallback
  long long risk_checks = 0;         // plans checked against the true future (episode/calibration.hpp)
  long long risk_check_hits = 0;     // of those, the plans that would have collided within the horizon
  double risk_check_predicted = std::numeric_limits<double>::quiet_NaN();  // their summed predicted risk
                                     // (Boole's bound), NaN without probability layers
};

/// The median of `v` (reorders it; NaN when empty): the statistic of the
/// rows' *_median fields and of the summaries' medians.
double median(std::vector<float>& v);

struct TrackingRun {
  int scenario = 0, filter = 0, run = 0;
  double rmse = 0;                        // position RMSE after burn-in
  double pred1 = 0, pred5 = 0, pred10 = 0;  // k-step prediction RMSE
  double nees = 0;                        // mean NEES of (p, v), 4 dof
  double nees_in_band = 0;                // fraction of steps inside the 95 % band
  double step_us = 0;                     // time per predict + update, microseconds
  bool diverged = false;
  long long faults = 0;
  // Per step k = 1..steps (index k - 1): squared position error and NEES of
  // the current estimate; NaN from a divergence on. Summaries only, not stored.
  std::vector<float> err2_by_step, nees_by_step;
};

struct PedestrianScore {
  int scene = 0;
  int filter = -1;  // -1: the constant-velocity baseline
  long long windows = 0;
  double ade = 0, fde = 0, ade_half = 0, fde_half = 0;  // means and 95 % half-widths, metres
  long long faults = 0;
  int grid_point = -1;            // tuned studies: the grid point scored (-1: none)
  std::vector<float> window_ade;  // per window, for the paired tests (not stored in the database)
};

}  // namespace foresight::experiments
