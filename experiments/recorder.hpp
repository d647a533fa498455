// The results database (SQLite, WAL mode).
//
// Tables:
//   experiment(id = 1, name, file, seed, trials, digest, spec_json, version, host, started, command)
//   configs(config, label, overrides_json, resolved_json)
//   methods(method, label)
//   trials(config, trial, method, seed, success, failure, ticks, path_length, plans,
//          planning_time_ms_total, planning_time_ms_median, expansions_total,
//          estimation_time_ms, risk_time_ms, tracking_rmse, min_clearance,
//          filter_faults, measurements_rejected, plan_times_ms BLOB (float32 array))
// Each trial row is committed on its own as it finishes.
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include "experiments/spec.hpp"
#include "experiments/trial.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace foresight::experiments {

class Recorder {
 public:
  /// Creates `path` (which must not exist) and writes the experiment's description.
  Recorder(const std::string& path, const ExperimentSpec& spec, const std::string& command);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Inserts and commits one row; thread-safe.
  void add(const TrialResult& r);

 private:
  void exec(const char* sql);
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  std::mutex mutex_;
};

/// Reads every trial row of a results database (for tests and reports).
std::vector<TrialResult> read_trials(const std::string& path);

/// The program version recorded with results: "0.1.0 (git describe)".
std::string version_string();
std::string host_string();

}  // namespace foresight::experiments
