#include "experiments/episode/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace foresight::experiments {

void TrialMetrics::tracking(const Forecast& forecast, const worlds::World& world) {
  const int n = static_cast<int>(world.obstacles().size());
  for (int i = 0; i < n && i < forecast.count(); ++i) {
    // A recorded pedestrian not in the scene (worlds/replay.hpp) has no error.
    if (!forecast.valid(i) || !world.obstacles()[static_cast<size_t>(i)].present) continue;
    sq_err_ += (forecast.mean(0, i) - world.obstacles()[static_cast<size_t>(i)].p).squaredNorm();
    ++err_count_;
  }
}

void TrialMetrics::planned(const planners::PlanResult& plan) {
  ++r_.plans;
  r_.planning_time_ms_total += plan.stats.time_ms;
  r_.plan_times_ms.push_back(static_cast<float>(plan.stats.time_ms));
  r_.expansions_total += plan.stats.expansions;
}

void TrialMetrics::moved(Cell a, Cell b) {
  if (!(a == b)) r_.path_length += move_cost(a, b);
}

void TrialMetrics::finish(double min_clearance, const estimators::EstimatorStatus& status) {
  r_.estimation_time_ms = r_.filter_time_ms + r_.forecast_time_ms;
  r_.tracking_rmse = err_count_ ? std::sqrt(sq_err_ / static_cast<double>(err_count_)) : 0.0;
  r_.min_clearance = min_clearance;
  r_.filter_faults = status.faults;
  r_.measurements_rejected = status.rejected;
  std::vector<float> times = r_.plan_times_ms;
  r_.planning_time_ms_median = median(times);
}

}  // namespace foresight::experiments
