// The figures of a results directory (docs/report.md, "Figures"): the same
// list feeds the report page (inline SVG) and `foresight plot DIR --figure
// NAME --out F.pdf|svg|png` (one figure alone, at any size and DPI).
//
// Planning experiments (summary.json, results.db's per-call times):
//   failure-rate, planning-time, path-length   per configuration and method:
//       the group's value with its 95 % interval (Wilson; bootstrap means)
//   planning-time-box, planning-time-ecdf       every planning call's time
//       (plan_times_ms), per configuration (box) and pooled per method (ECDF)
//   clearance-box                               min_clearance per trial
//   failure-reasons                             failures by reason per method,
//       % of the method's trials over every configuration
//   success-budget                              % of trials that reached the
//       goal with every planning call within a time budget, against the budget
//   against-<axis>[-<k>]-<metric>               a metric against each numeric
//       sweep axis, the other overrides held at their k-th combination
// Tracking studies (summary.json):
//   tracking-rmse-<scenario>     RMSE against the prediction horizon
//   tracking-error-<scenario>    position error against time step (mean over runs)
//   tracking-nees-<scenario>     NEES against time step, with the 95 % band of
//                                the mean of the runs' NEES (chi-square, 4 runs dof)
//   tracking-nees, tracking-step-time   per scenario and filter
#pragma once

#include <string>
#include <vector>

#include "core/params.hpp"
#include "experiments/report/figure.hpp"

namespace foresight::experiments {

struct Figure {
  std::string name;     // what `foresight plot --figure` takes
  std::string section;  // the report's heading it goes under
  std::string caption;  // one sentence: what is drawn
  FigureSize size;      // the default size, CSS pixels
  DrawFn draw;
};

/// Every figure of results directory `dir` (summary.json must exist; results.db
/// is read for the per-trial and per-call data when present). Throws InputError.
std::vector<Figure> report_figures(const std::string& dir);

/// A sweep pointer as an axis name: "/world/dynamic_obstacles/count" ->
/// "dynamic obstacles count", "/methods/1/risk/horizon" -> "UKF-A* risk
/// horizon" (method labels from `methods`), "/sensor/noise_std" -> "sensor noise std".
std::string axis_name(const std::string& pointer, const std::vector<std::string>& methods);

/// A name made of [a-z0-9-] from `text` ("Bounce, r=0.5" -> "bounce-r-0-5").
std::string slug(const std::string& text);

}  // namespace foresight::experiments
