// The metrics of one trial, gathered tick by tick into its TrialResult.
//
// Path length counts executed moves (1 straight, sqrt 2 diagonal; waits
// cost nothing). Tracking RMSE is the root mean square distance between the
// current estimates (forecast layer 0) and the true positions, over every
// tracked obstacle and tick. Times are wall clock per phase of the tick
// (experiments/rows.hpp); the planner's own statistics are summed per call.
#pragma once

#include <vector>

#include "core/forecast.hpp"
#include "estimators/estimator.hpp"
#include "experiments/rows.hpp"
#include "planners/planner.hpp"
#include "worlds/world.hpp"

namespace foresight::experiments {

class TrialMetrics {
 public:
  explicit TrialMetrics(TrialResult& result) : r_(result) {}
  /// The current estimates against the true positions.
  void tracking(const Forecast& forecast, const worlds::World& world);
  /// One planning call.
  void planned(const planners::PlanResult& plan);
  /// One executed step (a wait when a == b).
  void moved(Cell a, Cell b);
  /// The trial's end: RMSE, clearance, the estimator's counters, the median call.
  void finish(double min_clearance, const estimators::EstimatorStatus& status);

 private:
  TrialResult& r_;
  double sq_err_ = 0.0;
  long long err_count_ = 0;
};

}  // namespace foresight::experiments
