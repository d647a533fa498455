// Summaries of a run: one group per (configuration, method).
//
// Failure rates carry Wilson score intervals (E. B. Wilson, JASA 22(158),
// 1927): with p = k/n and z = 1.96,
//   centre = (p + z^2/2n) / (1 + z^2/n),
//   half   = z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n).
// Means carry a seeded percentile-bootstrap 95 % interval (`M_ci95`, trials
// resampled, B = 2000, seed derived from (experiment seed, configuration,
// method)), and path length also its normal-approximation half-width
// 1.96 s / sqrt(n) (`path_length_ci95_half`). Every pair of methods of a
// configuration is compared on the same trials (`comparisons`: McNemar for
// failure, Wilcoxon signed-rank for planning time per call and path length,
// Holm-adjusted per metric across the experiment); experiments/analysis/statistics.hpp
// has the formulas. Planning times are per planning call over all calls of
// the group; path length over successful trials. Keys are listed in docs/experiments.md
// and docs/experiments.md, "Statistics".
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "experiments/spec/spec.hpp"
#include "experiments/analysis/statistics.hpp"
#include "experiments/episode/trial.hpp"

namespace foresight::experiments {

/// The normal quantile of a two-sided 95 % interval.
constexpr double kZ95 = 1.959963984540054;

/// Running mean and standard deviation; non-finite values are skipped.
struct Moments {
  double sum = 0, sq = 0;
  long long n = 0;
  void add(double v) {
    if (!std::isfinite(v)) return;
    sum += v;
    sq += v * v;
    ++n;
  }
  double mean() const { return n ? sum / static_cast<double>(n) : std::nan(""); }
  double std() const {
    if (n < 2) return n == 1 ? 0.0 : std::nan("");
    const double m = mean();
    return std::sqrt(std::max(0.0, (sq - static_cast<double>(n) * m * m) / static_cast<double>(n - 1)));
  }
  /// Half-width of the normal-approximation 95 % interval of the mean.
  double half95() const { return n >= 2 ? kZ95 * std() / std::sqrt(static_cast<double>(n)) : std::nan(""); }
};

/// `v` with `digits` decimals, or an en dash when it is not finite.
std::string fixed(double v, int digits);

/// A finite number, or JSON null.
json number_or_null(double v);

/// Bootstrap replicates per interval.
constexpr int kBootstrapReplicates = 2000;

/// The mean metrics that carry a bootstrap interval `M_ci95` in each group.
const std::vector<std::string>& bootstrap_metrics();

/// The path-level risk bound a method asks its planner for (its planner's or
/// risk model's `bound` or `risk_bound`, e.g. risk_bounded's Delta), or NaN
/// when it asks for none.
double requested_risk_bound(const MethodSpec& method);

/// summary.json: experiment, seed, version, groups (docs/experiments.md).
json summarize(const ExperimentSpec& spec, const std::vector<TrialResult>& results);

/// summary.md: one table per configuration, then the experiment's `tables`.
std::string summary_markdown(const ExperimentSpec& spec, const json& summary);

}  // namespace foresight::experiments
