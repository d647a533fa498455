// Tidy exports of a results database (docs/analysis.md): one observation
// per row, one variable per column, typed values, for pandas, R or a
// spreadsheet. CSV as RFC 4180 (comma-separated, CRLF line ends, a field
// with a comma, quote, CR or LF quoted with quotes doubled); NULL, NaN and
// "not applicable" are empty fields.
//
// Planning experiments, export --csv: one row per (configuration, trial,
// method) in that order: config, config_label, variant (when the file has
// variants), one column per sweep and zip axis named by the pointer's last
// token (more tokens, joined by "_", where two axes share one; numbers stay
// numbers), trial, method (its label), estimator, risk, planner (the
// plugins' types), seed (the world stream's seed: unsigned decimal, a
// string to pandas' int64 but exact), the trial's metrics (path_length empty
// for failed trials), plan_calls (calls made).
// export --csv-calls: one row per planning call: config, config_label,
// trial, method, call (0-based), time_ms.
// Tracking studies, export --csv: one row per (scenario, filter, run):
// scenario, filter, run and the run's metrics. Pedestrian studies: one row
// per (scene, filter) with the scores ("constant velocity" is the baseline).
// A study has no planning calls and no OMPL runs: --csv-calls and --ompl
// refuse them (InputError).
#pragma once

#include <string>

namespace foresight::experiments {

/// What a results database holds: "planning", "tracking" or "pedestrians".
std::string results_kind(const std::string& db);

/// export --csv of any kind of results database.
void export_tidy_csv(const std::string& db, const std::string& file, bool force = false);

/// export --csv-calls: the long table of per-call planning times.
void export_calls_csv(const std::string& db, const std::string& file, bool force = false);

/// The CSV column name of a sweep pointer's axis: its last token, or its last
/// `tokens` tokens joined by "_" ("/world/dynamic_obstacles/count", 2 ->
/// "dynamic_obstacles_count").
std::string axis_column(const std::string& pointer, int tokens);

}  // namespace foresight::experiments
