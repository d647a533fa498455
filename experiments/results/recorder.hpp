// The results database (SQLite, WAL mode).
//
// Tables:
//   experiment(id = 1, name, file, seed, trials, digest, spec_json, version, host, started, command,
//          shard, schema_version, seeding_version)   (shard: "K/N" for `run --shard K/N`, the
//          merged shards' list after `merge`, "" for a whole run; the versions:
//          experiments/results/integrity.hpp)
//   configs(config, label, overrides_json, resolved_json)
//   methods(method, label)
//   trials(config, trial, method, seed, success, failure, ticks, path_length, plans,
//          planning_time_ms_total, planning_time_ms_median, expansions_total,
//          estimation_time_ms, risk_time_ms, tracking_rmse, min_clearance,
//          filter_faults, measurements_rejected, plan_times_ms BLOB (float32 array),
//          filter_time_ms, forecast_time_ms, collisions, fallback_ticks, risk_checks,
//          risk_check_hits, risk_check_predicted)   (experiments/rows.hpp)
//   tracking_runs(scenario, filter, run, rmse, pred1, pred5, pred10, nees,
//          nees_in_band, step_us, diverged, faults)   (tracking studies; configs are
//          the scenarios and methods the filters)
//   pedestrian_scores(scene, filter, windows, ade, fde, ade_ci95_half, fde_ci95_half,
//          faults)   (pedestrian studies; filter -1 is the constant-velocity baseline)
//   episodes(config, trial, method, format, data BLOB)   (recorded per-tick traces,
//          experiments/episode/episode.hpp)
// Each row is one INSERT, committed on its own as it finishes (its own
// transaction: after a crash a row is there whole or not at all, and SQLite
// replays the committed part of the WAL when the database is next opened).
// The schema and the experiment's description are one transaction too.
#pragma once

#include <mutex>
#include <string>
#include <vector>

#include "experiments/spec/spec.hpp"
#include "experiments/rows.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/version.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace foresight::experiments {

/// What the experiment table and the configs and methods tables hold.
struct RecordHeader {
  std::string name, file, digest;
  std::uint64_t seed = 1;
  int trials = 1;
  json source;
  struct Config {
    int index = 0;
    std::string label;
    json overrides, resolved;
  };
  std::vector<Config> configs;
  std::vector<std::string> methods;
  std::string shard;  // "K/N", or "" for the whole experiment
  /// digest = config_digest(seed, trials, every config's resolved object).
  void set_digest();
};

class Recorder {
 public:
  /// Creates `path` (which must not exist) and writes the experiment's description.
  Recorder(const std::string& path, const ExperimentSpec& spec, const std::string& command,
           const std::string& shard = "");
  Recorder(const std::string& path, const RecordHeader& header, const std::string& command);
  /// Opens an existing results database to add the rows it lacks (`run --resume`).
  struct Append {};
  Recorder(const std::string& path, Append);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Inserts and commits one row; thread-safe.
  void add(const TrialResult& r);
  void add(const TrackingRun& r);
  void add(const PedestrianScore& r);
  /// Stores one recorded episode (episode_text of experiments/episode/episode.hpp), compressed.
  void add_episode(int config, int trial, int method, const std::string& episode_text);

 private:
  void exec(const char* sql);
  void prepare_inserts();
  void finish(sqlite3_stmt* st);  // steps, resets, throws on failure
  void step_header(sqlite3_stmt* st);  // steps a statement of the description; finalises it on failure
  void release();                      // finalises the statements, closes the database
  std::string path_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_ = nullptr;
  sqlite3_stmt* insert_tracking_ = nullptr;
  sqlite3_stmt* insert_pedestrians_ = nullptr;
  // The row_hash of the row just inserted (integrity.hpp), in the same transaction.
  sqlite3_stmt* hash_trials_ = nullptr;
  sqlite3_stmt* hash_tracking_ = nullptr;
  sqlite3_stmt* hash_pedestrians_ = nullptr;
  void store(sqlite3_stmt* insert, sqlite3_stmt* hash);  // insert + hash as one transaction
  sqlite3_stmt* insert_episode_ = nullptr;
  std::mutex mutex_;
};

/// The CREATE TABLE statements of the results schema (the tables above,
/// the episodes table of results/sqlite.hpp and the plugins table): what a
/// new database and merge's output are made from, never an input's own
/// schema text.
std::string results_schema_sql();

/// What a results database says about the run that made it (for resume,
/// merge and summary): the experiment row and the keys of its trial rows.
struct RecordedRun {
  std::string name, digest, shard;
  std::uint64_t seed = 0;
  int trials = 0;
  struct Key {
    int config, trial, method;
    auto operator<=>(const Key&) const = default;
  };
  std::vector<Key> rows;  // sorted
};
/// Throws InputError naming `path` when it is not a foresight results
/// database, or a damaged one (check_integrity, results/integrity.hpp).
RecordedRun read_recorded_run(const std::string& path);

/// Reads every trial row of a results database (for tests and reports).
std::vector<TrialResult> read_trials(const std::string& path);

/// The plugin libraries a results database was made with (its `plugins`
/// table: absolute path, SHA-256, ABI tag); [] when it has none.
std::vector<LoadedLibrary> recorded_plugins(const std::string& path);

/// Adds `libs` to the database's `plugins` table (created when missing). A
/// library recorded before with another SHA-256 is refused (InputError: its
/// rows came from other code), so `--resume` cannot mix two builds of a plugin.
void record_plugins(const std::string& path, const std::vector<LoadedLibrary>& libs);

/// The experiment a results database was made from, loaded again from its
/// recorded source (its `file` names the directory that relative map paths
/// start from). Throws InputError when the database is not a planning
/// experiment's, or when the experiment no longer resolves to the recorded
/// digest (a changed default or map file).
ExperimentSpec load_recorded_experiment(const std::string& path, const Plugins& plugins);

std::string host_string();

}  // namespace foresight::experiments
