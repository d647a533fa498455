// Results databases after the run: merging shards, summaries of what a
// database holds, and exports for other tools.
//
// merge: the inputs must be foresight results databases of the same
// experiment (the same digest, spec.hpp) with no (configuration, trial,
// method) row in two of them, none still held by its writer (core/lock.hpp),
// each intact and made under this schema and seeding scheme
// (results/integrity.hpp), each shard complete unless `partial`. The output's
// tables are made from foresight's own schema (results_schema_sql), never
// from an input's schema text; an input's rows are copied column by column,
// by name; a table or column foresight's schema lacks (one a newer version
// adds) is created from its quoted name alone, without type or constraint.
// experiment, configs and methods come from the first input, and the
// experiment row's shard lists the merged shards. The output is written to
// a temporary file and renamed at the end: on error, SIGTERM or SIGINT
// nothing is left.
//
// CSV (RFC 4180: comma-separated, CRLF line ends, a field with a comma,
// quote, CR or LF in double quotes with quotes doubled): a header line, then
// one row per trial and method in (config, trial, method) order: every column
// of the trials table, then config_label and method_label. NULL is an empty
// field; plan_times_ms (a float32 blob) is the calls' times separated by
// spaces.
//
// OMPL benchmark logs (the grammar of "The benchmark logfile format",
// ompl.kavrakilab.org/benchmark.html, read by ompl_benchmark_statistics.py):
// one file per configuration, config-<index>.log, with one planner block per
// method and one run per trial; see docs/distributed.md for the properties.
// Each run's progress (the script's <planner>_planner_progress table) has one
// sample per planning call: `time`, the run's planning time up to the end of
// the call, and `call_time`, the call's own, both in seconds.
#pragma once

#include <string>
#include <vector>

#include "experiments/results/recorder.hpp"
#include "experiments/spec/spec.hpp"

namespace foresight::experiments {

struct MergeOptions {
  bool force = false;    // overwrite `out`
  bool partial = false;  // merge an incomplete shard too
};
/// Merges `inputs` into `out`. Throws InputError naming the offending file.
void merge_databases(const std::string& out, const std::vector<std::string>& inputs, const MergeOptions& options);

/// How complete a database is: {"rows_expected", "rows_present", "complete",
/// "trials_missing" (how many trials lack a row),
/// "first_missing" (up to 20 of them, "config C trial T"), "shard"}.
json completeness(const ExperimentSpec& spec, const RecordedRun& run);


/// Writes the OMPL benchmark logs of database `db` into directory `dir`;
/// returns the files written.
std::vector<std::string> export_ompl(const std::string& db, const std::string& dir);

/// Writes `text` to `path` through a temporary file renamed at the end.
void write_text_atomic(const std::string& path, const std::string& text);

}  // namespace foresight::experiments
