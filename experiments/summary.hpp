// Summaries of a run: one group per (configuration, method).
//
// Failure rates carry Wilson score intervals (E. B. Wilson, JASA 22(158),
// 1927): with p = k/n and z = 1.96,
//   centre = (p + z^2/2n) / (1 + z^2/n),
//   half   = z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n).
// Means carry a normal-approximation 95 % interval, mean +/- 1.96 s / sqrt(n)
// (bootstrap intervals and paired tests belong to the statistics issue).
// Planning times are per planning call over all calls of the group; path
// length over successful trials. Keys follow DESIGN.md §4.
#pragma once

#include <string>
#include <vector>

#include "experiments/spec.hpp"
#include "experiments/trial.hpp"

namespace foresight::experiments {

/// Median of `v` (reorders it); NaN when empty.
double median(std::vector<float>& v);

/// Wilson score interval for k successes in n trials, 95 %.
std::pair<double, double> wilson95(long long k, long long n);

/// summary.json: experiment, seed, version, groups (DESIGN.md §4).
json summarize(const ExperimentSpec& spec, const std::vector<TrialResult>& results);

/// summary.md: one table per configuration, then the experiment's `tables`.
std::string summary_markdown(const ExperimentSpec& spec, const json& summary);

}  // namespace foresight::experiments
