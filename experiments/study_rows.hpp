// The rows of the studies: one run of one filter in a tracking study
// (experiments/tracking.hpp), one filter on one pedestrian scene
// (experiments/pedestrians.hpp).
#pragma once

#include <vector>

namespace foresight::experiments {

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
};

}  // namespace foresight::experiments
