#include "experiments/results/recorder.hpp"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include <sqlite3.h>

#include "core/error.hpp"
#include "core/input.hpp"
#include "experiments/episode/episode.hpp"
#include "experiments/results/integrity.hpp"
#include "experiments/results/sqlite.hpp"

namespace foresight::experiments {

std::string host_string() {
  char name[256] = {0};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

namespace {
const char* kSchema = R"sql(
PRAGMA journal_mode=WAL;
PRAGMA synchronous=NORMAL;
CREATE TABLE experiment (id INTEGER PRIMARY KEY CHECK (id = 1), name TEXT, file TEXT, seed INTEGER,
  trials INTEGER, digest TEXT, spec_json TEXT, version TEXT, host TEXT, started TEXT, command TEXT,
  shard TEXT, schema_version INTEGER, seeding_version INTEGER);
CREATE TABLE configs (config INTEGER PRIMARY KEY, label TEXT, overrides_json TEXT, resolved_json TEXT);
CREATE TABLE methods (method INTEGER PRIMARY KEY, label TEXT);
CREATE TABLE trials (config INTEGER NOT NULL, trial INTEGER NOT NULL, method INTEGER NOT NULL,
  seed INTEGER, success INTEGER, failure TEXT, ticks INTEGER, path_length REAL, plans INTEGER,
  planning_time_ms_total REAL, planning_time_ms_median REAL, expansions_total INTEGER,
  estimation_time_ms REAL, risk_time_ms REAL, tracking_rmse REAL, min_clearance REAL,
  filter_faults INTEGER, measurements_rejected INTEGER, plan_times_ms BLOB,
  filter_time_ms REAL, forecast_time_ms REAL, collisions INTEGER, fallback_ticks INTEGER,
  risk_checks INTEGER, risk_check_hits INTEGER, risk_check_predicted REAL, row_hash INTEGER,
  PRIMARY KEY (config, trial, method));
CREATE TABLE tracking_runs (scenario INTEGER NOT NULL, filter INTEGER NOT NULL, run INTEGER NOT NULL,
  rmse REAL, pred1 REAL, pred5 REAL, pred10 REAL, nees REAL, nees_in_band REAL, step_us REAL,
  diverged INTEGER, faults INTEGER, row_hash INTEGER, PRIMARY KEY (scenario, filter, run));
CREATE TABLE pedestrian_scores (scene INTEGER NOT NULL, filter INTEGER NOT NULL, windows INTEGER,
  ade REAL, fde REAL, ade_ci95_half REAL, fde_ci95_half REAL, faults INTEGER, row_hash INTEGER,
  PRIMARY KEY (scene, filter));
)sql";

// The plugin libraries of a run (record_plugins): made with the schema, and
// again by record_plugins for a database made before the table existed.
const char* kPluginsTable = "CREATE TABLE IF NOT EXISTS plugins (path TEXT PRIMARY KEY, sha256 TEXT NOT NULL, abi TEXT)";

RecordHeader header_of(const ExperimentSpec& spec, const std::string& shard) {  // digest: spec.digest
  RecordHeader h;
  h.shard = shard;
  h.name = spec.name;
  h.file = spec.file;
  h.digest = spec.digest;
  h.seed = spec.seed;
  h.trials = spec.trials;
  h.source = spec.source;
  for (const auto& c : spec.configs) h.configs.push_back({c.index, c.label, c.overrides, c.resolved});
  h.methods = spec.methods;
  return h;
}

std::string now_iso() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}
}  // namespace

void Recorder::exec(const char* sql) {
  const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, nullptr);
  if (rc != SQLITE_OK) sqlite_failure(db_, rc, path_, "cannot write the results database");
}

std::string results_schema_sql() {
  return std::string(std::strstr(kSchema, "CREATE")) + sqlite::episodes_table_sql() + ";\n" + kPluginsTable + ";\n";
}

void RecordHeader::set_digest() {
  json all = json::array();
  for (const auto& c : configs) all.push_back(c.resolved);
  digest = config_digest(seed, trials, all);
}

Recorder::Recorder(const std::string& path, const ExperimentSpec& spec, const std::string& command,
                   const std::string& shard)
    : Recorder(path, header_of(spec, shard), command) {}

Recorder::Recorder(const std::string& path, Append) : path_(path) {
  (void)read_recorded_run(path);  // a foresight database, or an InputError naming it
  if (const int rc = sqlite::open_connection(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_FULLMUTEX, &db_);
      rc != SQLITE_OK) {
    sqlite3* db = db_;
    db_ = nullptr;
    try {
      sqlite_failure(db, rc, path, "cannot open the results database");
    } catch (...) {
      sqlite3_close(db);
      throw;
    }
  }
  try {
    exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
    prepare_inserts();
  } catch (...) {
    release();
    throw;
  }
}

void Recorder::prepare_inserts() {
  sqlite3_prepare_v2(db_,
                     "INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
                     "NULL)",
                     -1, &insert_, nullptr);
  sqlite3_prepare_v2(db_, "INSERT INTO tracking_runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, NULL)", -1,
                     &insert_tracking_, nullptr);
  sqlite3_prepare_v2(db_, "INSERT INTO pedestrian_scores VALUES (?, ?, ?, ?, ?, ?, ?, ?, NULL)", -1,
                     &insert_pedestrians_, nullptr);
  register_row_hash(db_);
  const std::pair<const char*, sqlite3_stmt**> hashes[] = {
      {"trials", &hash_trials_}, {"tracking_runs", &hash_tracking_}, {"pedestrian_scores", &hash_pedestrians_}};
  for (const auto& [table, st] : hashes) {
    const std::string hash = row_hash_sql(db_, table);
    if (hash.empty()) continue;  // (a database of an older schema: --resume refuses it before this)
    const std::string sql = std::string("UPDATE ") + table + " SET row_hash = " + hash + " WHERE rowid = last_insert_rowid()";
    if (const int rc = sqlite3_prepare_v2(db_, sql.c_str(), -1, st, nullptr); rc != SQLITE_OK)
      sqlite_failure(db_, rc, path_, "cannot prepare the row hash");
  }
  // A database resumed from before episodes were recorded lacks their table.
  exec(sqlite::episodes_table_sql());
  sqlite3_prepare_v2(db_, "INSERT OR REPLACE INTO episodes VALUES (?, ?, ?, ?, ?)", -1, &insert_episode_,
                     nullptr);
}

Recorder::Recorder(const std::string& path, const RecordHeader& spec, const std::string& command) : path_(path) {
  if (const int rc = sqlite::open_connection(
          path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, &db_);
      rc != SQLITE_OK) {
    sqlite3* db = db_;
    db_ = nullptr;
    try {
      sqlite_failure(db, rc, path, "cannot create the results database");
    } catch (...) {
      sqlite3_close(db);
      throw;
    }
  }
  try {
    // The PRAGMAs first (they cannot run inside a transaction), then the tables
    // and the description in one transaction: a crash leaves all or nothing.
    const char* tables = std::strstr(kSchema, "CREATE");
    exec(std::string(kSchema, tables).c_str());
    exec("BEGIN");
    exec(results_schema_sql().c_str());
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db_,
                       "INSERT INTO experiment VALUES (1, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", -1, &st,
                       nullptr);
    const std::string spec_json = spec.source.dump();
    const std::string version = version_string(), host = host_string(), started = now_iso();
    sqlite3_bind_text(st, 1, spec.name.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 2, spec.file.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int64(st, 3, static_cast<sqlite3_int64>(spec.seed));
    sqlite3_bind_int(st, 4, spec.trials);
    sqlite3_bind_text(st, 5, spec.digest.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 6, spec_json.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 7, version.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 8, host.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 9, started.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 10, command.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(st, 11, spec.shard.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int(st, 12, kSchemaVersion);
    sqlite3_bind_int(st, 13, kSeedingVersion);
    step_header(st);
    sqlite3_finalize(st);
    sqlite3_prepare_v2(db_, "INSERT INTO configs VALUES (?, ?, ?, ?)", -1, &st, nullptr);
    for (const auto& c : spec.configs) {
      const std::string o = c.overrides.dump(), r = c.resolved.dump();
      sqlite3_bind_int(st, 1, c.index);
      sqlite3_bind_text(st, 2, c.label.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(st, 3, o.c_str(), -1, SQLITE_TRANSIENT);
      sqlite3_bind_text(st, 4, r.c_str(), -1, SQLITE_TRANSIENT);
      step_header(st);
      sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    sqlite3_prepare_v2(db_, "INSERT INTO methods VALUES (?, ?)", -1, &st, nullptr);
    for (size_t m = 0; m < spec.methods.size(); ++m) {
      sqlite3_bind_int(st, 1, static_cast<int>(m));
      sqlite3_bind_text(st, 2, spec.methods[m].c_str(), -1, SQLITE_TRANSIENT);
      step_header(st);
      sqlite3_reset(st);
    }
    sqlite3_finalize(st);
    exec("COMMIT");
    prepare_inserts();
  } catch (...) {
    release();
    throw;
  }
}

void Recorder::add_episode(int config, int trial, int method, const std::string& episode_text) {
  const std::string blob = deflate_text(episode_text);  // outside the lock
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite3_stmt* st = insert_episode_;
  sqlite3_bind_int(st, 1, config);
  sqlite3_bind_int(st, 2, trial);
  sqlite3_bind_int(st, 3, method);
  sqlite3_bind_text(st, 4, kEpisodeFormat, -1, SQLITE_STATIC);
  sqlite3_bind_blob(st, 5, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
  finish(st);
}

Recorder::~Recorder() { release(); }

void Recorder::release() {
  for (sqlite3_stmt** st : {&insert_, &insert_tracking_, &insert_pedestrians_, &insert_episode_, &hash_trials_,
                            &hash_tracking_, &hash_pedestrians_}) {
    sqlite3_finalize(*st);
    *st = nullptr;
  }
  if (db_) sqlite3_close(db_);
  db_ = nullptr;
}

void Recorder::add(const TrialResult& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite3_stmt* st = insert_;
  int k = 1;
  auto real = [&](double v) {
    if (std::isfinite(v)) sqlite3_bind_double(st, k++, v);
    else sqlite3_bind_null(st, k++);
  };
  sqlite3_bind_int(st, k++, r.config);
  sqlite3_bind_int(st, k++, r.trial);
  sqlite3_bind_int(st, k++, r.method);
  sqlite3_bind_int64(st, k++, static_cast<sqlite3_int64>(r.seed));
  sqlite3_bind_int(st, k++, r.success ? 1 : 0);
  if (r.success) sqlite3_bind_null(st, k++);
  else sqlite3_bind_text(st, k++, r.failure.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(st, k++, r.ticks);
  real(r.path_length);
  sqlite3_bind_int64(st, k++, r.plans);
  real(r.planning_time_ms_total);
  real(r.planning_time_ms_median);
  sqlite3_bind_int64(st, k++, r.expansions_total);
  real(r.estimation_time_ms);
  real(r.risk_time_ms);
  real(r.tracking_rmse);
  real(r.min_clearance);
  sqlite3_bind_int64(st, k++, r.filter_faults);
  sqlite3_bind_int64(st, k++, r.measurements_rejected);
  sqlite3_bind_blob(st, k++, r.plan_times_ms.data(),
                    static_cast<int>(r.plan_times_ms.size() * sizeof(float)), SQLITE_TRANSIENT);
  real(r.filter_time_ms);
  real(r.forecast_time_ms);
  sqlite3_bind_int64(st, k++, r.collisions);
  sqlite3_bind_int64(st, k++, r.fallback_ticks);
  sqlite3_bind_int64(st, k++, r.risk_checks);
  sqlite3_bind_int64(st, k++, r.risk_check_hits);
  real(r.risk_check_predicted);
  store(st, hash_trials_);
}

void Recorder::add(const PedestrianScore& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite3_stmt* st = insert_pedestrians_;
  int k = 1;
  sqlite3_bind_int(st, k++, r.scene);
  sqlite3_bind_int(st, k++, r.filter);
  sqlite3_bind_int64(st, k++, r.windows);
  for (double v : {r.ade, r.fde, r.ade_half, r.fde_half}) {
    if (std::isfinite(v)) sqlite3_bind_double(st, k++, v);
    else sqlite3_bind_null(st, k++);
  }
  sqlite3_bind_int64(st, k++, r.faults);
  store(st, hash_pedestrians_);
}

void Recorder::store(sqlite3_stmt* insert, sqlite3_stmt* hash) {
  exec("BEGIN");
  try {
    finish(insert);
    if (hash) finish(hash);
    exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

void Recorder::finish(sqlite3_stmt* st) {
  const int rc = sqlite3_step(st);
  if (rc != SQLITE_DONE) {
    // The message first: reset() would replace it.
    try {
      sqlite_failure(db_, rc, path_, "cannot store a row");
    } catch (...) {
      sqlite3_reset(st);
      sqlite3_clear_bindings(st);
      throw;
    }
  }
  sqlite3_reset(st);
  sqlite3_clear_bindings(st);
}

void Recorder::step_header(sqlite3_stmt* st) {
  const int rc = sqlite3_step(st);
  if (rc != SQLITE_DONE) {
    try {
      sqlite_failure(db_, rc, path_, "cannot write the experiment's description");
    } catch (...) {
      sqlite3_finalize(st);
      throw;
    }
  }
}

void Recorder::add(const TrackingRun& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite3_stmt* st = insert_tracking_;
  int k = 1;
  auto real = [&](double v) {
    if (std::isfinite(v)) sqlite3_bind_double(st, k++, v);
    else sqlite3_bind_null(st, k++);
  };
  sqlite3_bind_int(st, k++, r.scenario);
  sqlite3_bind_int(st, k++, r.filter);
  sqlite3_bind_int(st, k++, r.run);
  for (double v : {r.rmse, r.pred1, r.pred5, r.pred10, r.nees, r.nees_in_band, r.step_us}) real(v);
  sqlite3_bind_int(st, k++, r.diverged ? 1 : 0);
  sqlite3_bind_int64(st, k++, r.faults);
  store(st, hash_tracking_);
}

RecordedRun read_recorded_run(const std::string& path) {
  check_integrity(path);  // a damaged page, a key twice, a row outside the plan: exit 2, never a summary
  sqlite3* db = nullptr;
  if (sqlite::open_connection(path, SQLITE_OPEN_READONLY, &db) != SQLITE_OK) {
    sqlite3_close(db);
    throw InputError(path, "cannot open the results database");
  }
  RecordedRun run;
  sqlite3_stmt* st = nullptr;
  bool found = false;
  // Databases written before the shard column read as whole runs.
  if ((sqlite3_prepare_v2(db, "SELECT name, digest, shard, seed, trials FROM experiment WHERE id = 1", -1,
                          &st, nullptr) == SQLITE_OK ||
       sqlite3_prepare_v2(db, "SELECT name, digest, '', seed, trials FROM experiment WHERE id = 1", -1, &st,
                          nullptr) == SQLITE_OK) &&
      sqlite3_step(st) == SQLITE_ROW) {
    auto text = [&](int c) {
      const unsigned char* t = sqlite3_column_text(st, c);
      return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
    };
    run.name = text(0);
    run.digest = text(1);
    run.shard = text(2);
    run.seed = static_cast<std::uint64_t>(sqlite3_column_int64(st, 3));
    run.trials = sqlite3_column_int(st, 4);
    found = true;
  }
  std::string msg = sqlite3_errmsg(db);
  sqlite3_finalize(st);
  st = nullptr;
  if (found && sqlite3_prepare_v2(db, "SELECT config, trial, method FROM trials ORDER BY 1, 2, 3", -1, &st,
                                  nullptr) == SQLITE_OK) {
    while (sqlite3_step(st) == SQLITE_ROW)
      run.rows.push_back({sqlite3_column_int(st, 0), sqlite3_column_int(st, 1), sqlite3_column_int(st, 2)});
  } else {
    found = false;
    msg = sqlite3_errmsg(db);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  if (!found) throw InputError(path, "not a foresight results database (" + msg + ")");
  return run;
}

std::vector<TrialResult> read_trials(const std::string& path) {
  sqlite3* db = nullptr;
  if (sqlite::open_connection(path, SQLITE_OPEN_READONLY, &db) != SQLITE_OK) {
    sqlite3_close(db);
    throw InputError(path, "cannot open the results database");
  }
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, "SELECT * FROM trials ORDER BY config, trial, method", -1, &st,
                         nullptr) != SQLITE_OK) {
    std::string msg = sqlite3_errmsg(db);
    sqlite3_close(db);
    throw InputError(path, "not a foresight results database: " + msg);
  }
  std::vector<TrialResult> out;
  while (sqlite3_step(st) == SQLITE_ROW) {
    TrialResult r;
    int k = 0;
    auto real = [&]() {
      const int c = k++;
      return sqlite3_column_type(st, c) == SQLITE_NULL ? std::nan("") : sqlite3_column_double(st, c);
    };
    r.config = sqlite3_column_int(st, k++);
    r.trial = sqlite3_column_int(st, k++);
    r.method = sqlite3_column_int(st, k++);
    r.seed = static_cast<std::uint64_t>(sqlite3_column_int64(st, k++));
    r.success = sqlite3_column_int(st, k++) != 0;
    const unsigned char* f = sqlite3_column_text(st, k++);
    r.failure = f ? reinterpret_cast<const char*>(f) : "";
    r.ticks = sqlite3_column_int(st, k++);
    r.path_length = real();
    r.plans = sqlite3_column_int64(st, k++);
    r.planning_time_ms_total = real();
    r.planning_time_ms_median = real();
    r.expansions_total = sqlite3_column_int64(st, k++);
    r.estimation_time_ms = real();
    r.risk_time_ms = real();
    r.tracking_rmse = real();
    r.min_clearance = real();
    r.filter_faults = sqlite3_column_int64(st, k++);
    r.measurements_rejected = sqlite3_column_int64(st, k++);
    const void* blob = sqlite3_column_blob(st, k);
    const int bytes = sqlite3_column_bytes(st, k++);
    r.plan_times_ms.resize(static_cast<size_t>(bytes) / sizeof(float));
    if (!r.plan_times_ms.empty() && blob) std::memcpy(r.plan_times_ms.data(), blob, r.plan_times_ms.size() * sizeof(float));
    // Columns added later (absent from older databases: filter time = the estimation time).
    if (sqlite3_column_count(st) > k + 6) {
      r.filter_time_ms = real();
      r.forecast_time_ms = real();
      r.collisions = sqlite3_column_int64(st, k++);
      r.fallback_ticks = sqlite3_column_int64(st, k++);
      r.risk_checks = sqlite3_column_int64(st, k++);
      r.risk_check_hits = sqlite3_column_int64(st, k++);
      r.risk_check_predicted = real();
    } else {
      r.filter_time_ms = r.estimation_time_ms;
      r.collisions = r.failure == "collision" ? 1 : 0;
    }
    out.push_back(std::move(r));
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

ExperimentSpec load_recorded_experiment(const std::string& path, const Plugins& plugins) {
  sqlite3* db = nullptr;
  if (sqlite::open_connection(path, SQLITE_OPEN_READONLY, &db) != SQLITE_OK) {
    sqlite3_close(db);
    throw InputError(path, "cannot open the results database");
  }
  sqlite3_stmt* st = nullptr;
  std::string file, source, digest;
  bool found = false;
  if (sqlite3_prepare_v2(db, "SELECT file, spec_json, digest FROM experiment WHERE id = 1", -1, &st,
                         nullptr) == SQLITE_OK &&
      sqlite3_step(st) == SQLITE_ROW) {
    auto text = [&](int c) {
      const unsigned char* t = sqlite3_column_text(st, c);
      return t ? std::string(reinterpret_cast<const char*>(t)) : std::string();
    };
    file = text(0);
    source = text(1);
    digest = text(2);
    found = true;
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  if (!found) throw InputError(path, "not a foresight results database (no experiment row)");
  json doc = json::parse(source, nullptr, false);
  if (doc.is_discarded() || !doc.is_object())
    throw InputError(path, "the recorded experiment is not a JSON object");
  if (doc.contains("kind"))
    throw InputError(path, "a " + doc["kind"].dump() + " study, not a planning experiment");
  ExperimentSpec spec = load_experiment(file, std::move(doc), Overrides{}, plugins);
  if (spec.digest != digest)
    throw InputError(path, "the recorded experiment no longer resolves to what was run (digest " +
                               spec.digest + ", recorded " + digest +
                               "): a plugin default or a file it reads has changed");
  return spec;
}

std::vector<LoadedLibrary> recorded_plugins(const std::string& path) {
  sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open the results database");
  std::vector<LoadedLibrary> out;
  try {
    {
      sqlite::Statement has(db.get(), "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'plugins'");
      if (!has.row()) return out;
    }
    sqlite::Statement st(db.get(), "SELECT path, sha256, IFNULL(abi, '') FROM plugins ORDER BY rowid");
    while (st.row()) out.push_back({st.text(0), st.text(1), st.text(2)});
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {  // a database made elsewhere: its damage is an input error
    throw InputError(path, std::string("damaged: its plugins table cannot be read (") + excerpt(e.what(), 120) + ")");
  }
  return out;
}

void record_plugins(const std::string& path, const std::vector<LoadedLibrary>& libs) {
  if (libs.empty()) return;
  for (const auto& was : recorded_plugins(path))
    for (const auto& l : libs)
      if (l.path == was.path && l.sha256 != was.sha256)
        throw InputError(path, "was made with another build of the plugin library " + l.path + " (sha256 " +
                                   was.sha256.substr(0, 16) + "..., now " + l.sha256.substr(0, 16) +
                                   "...); --force starts over");
  sqlite::Database db(path, sqlite::Database::Mode::read_write, "cannot write the results database");
  db.exec(kPluginsTable, path, "cannot write the plugins table");
  sqlite::Statement ins(db.get(), "INSERT OR IGNORE INTO plugins (path, sha256, abi) VALUES (?, ?, ?)");
  for (const auto& l : libs) {
    ins.bind_text(1, l.path);
    ins.bind_text(2, l.sha256);
    ins.bind_text(3, l.abi);
    ins.run("cannot write the plugins table");
  }
}

}  // namespace foresight::experiments
