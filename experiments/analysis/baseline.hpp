// Baselines: the deterministic metrics of committed runs, and the check that a
// new run stays inside their confidence intervals (`foresight baseline`).
//
// A baseline file is one JSON object:
//   {"format": "foresight-baseline 1",
//    "experiments": [{"experiment": NAME, "file", "digest", "seed", "trials",
//                     "groups": [{"config": LABEL, "method": LABEL,
//                                 "metrics": {METRIC: {"value": v, "ci95": [lo, hi]}}}]}]}
// METRIC is one of baseline_metrics(): the failure rate with its Wilson 95 %
// interval, and path length, plans, expansions per call, tracking RMSE and
// ticks, each mean with its bootstrap 95 % interval (summary.json's
// `M_ci95`). These depend only on the seed; wall-clock timings never enter.
//
// The check: a new value outside [lo, hi] of its baseline (with 1e-9 relative
// slack for printing round-off) fails, as does a value that became or stopped
// being null, and a group or experiment that the baseline lacks or that the
// run lacks. The interval is the baseline run's own 95 % interval: a change
// that moves a mean by less than its sampling uncertainty passes, one that
// moves it further does not; an unchanged program reproduces every value
// exactly (the runs are seeded).
#pragma once

#include <string>
#include <vector>

#include "core/params.hpp"

namespace foresight::experiments {

/// The metrics a baseline holds, in order.
const std::vector<std::string>& baseline_metrics();

/// DIR/summary.json of a planning experiment; InputError when missing or not one.
json read_run_summary(const std::string& dir);

/// The baseline entry of one run's summary.
json baseline_entry(const json& summary);

/// Reads and checks a baseline file's structure. Throws InputError (file and JSON pointer).
json read_baseline(const std::string& file);

/// One message per metric, group or experiment that left the baseline; `where`
/// names the summary in messages. `checked` counts the metrics compared.
std::vector<std::string> check_against_baseline(const json& baseline, const json& summary,
                                                const std::string& where, long long& checked);

/// The baseline with the entries of `summaries` put in (replacing those of the
/// same experiment name); entries sorted by name.
json update_baseline(json baseline, const std::vector<json>& summaries);

}  // namespace foresight::experiments
