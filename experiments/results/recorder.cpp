#include "experiments/results/recorder.hpp"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "core/error.hpp"
#include "experiments/episode/episode.hpp"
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
  shard TEXT);
CREATE TABLE configs (config INTEGER PRIMARY KEY, label TEXT, overrides_json TEXT, resolved_json TEXT);
CREATE TABLE methods (method INTEGER PRIMARY KEY, label TEXT);
CREATE TABLE trials (config INTEGER NOT NULL, trial INTEGER NOT NULL, method INTEGER NOT NULL,
  seed INTEGER, success INTEGER, failure TEXT, ticks INTEGER, path_length REAL, plans INTEGER,
  planning_time_ms_total REAL, planning_time_ms_median REAL, expansions_total INTEGER,
  estimation_time_ms REAL, risk_time_ms REAL, tracking_rmse REAL, min_clearance REAL,
  filter_faults INTEGER, measurements_rejected INTEGER, plan_times_ms BLOB,
  PRIMARY KEY (config, trial, method));
CREATE TABLE tracking_runs (scenario INTEGER NOT NULL, filter INTEGER NOT NULL, run INTEGER NOT NULL,
  rmse REAL, pred1 REAL, pred5 REAL, pred10 REAL, nees REAL, nees_in_band REAL, step_us REAL,
  diverged INTEGER, faults INTEGER, PRIMARY KEY (scenario, filter, run));
CREATE TABLE pedestrian_scores (scene INTEGER NOT NULL, filter INTEGER NOT NULL, windows INTEGER,
  ade REAL, fde REAL, ade_ci95_half REAL, fde_ci95_half REAL, faults INTEGER,
  PRIMARY KEY (scene, filter));
)sql";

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

void RecordHeader::set_digest() {
  json all = json::array();
  for (const auto& c : configs) all.push_back(c.resolved);
  digest = config_digest(seed, trials, all);
}

Recorder::Recorder(const std::string& path, const ExperimentSpec& spec, const std::string& command,
                   const std::string& shard)
    : Recorder(path, header_of(spec, shard), command) {}

Recorder::Recorder(const std::string& path, Append) {
  (void)read_recorded_run(path);  // a foresight database, or an InputError naming it
  db_ = std::make_unique<sqlite::Database>(path, sqlite::Database::Mode::read_write,
                                           "cannot open the results database");
  db_->exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
  prepare_inserts();
}

void Recorder::prepare_inserts() {
  auto prepare = [&](const char* sql) { return std::make_unique<sqlite::Statement>(db_->get(), sql); };
  insert_ = prepare("INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  insert_tracking_ = prepare("INSERT INTO tracking_runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  insert_pedestrians_ = prepare("INSERT INTO pedestrian_scores VALUES (?, ?, ?, ?, ?, ?, ?, ?)");
  // A database resumed from before episodes were recorded lacks their table.
  sqlite::create_episodes_table(*db_);
  insert_episode_ = prepare("INSERT OR REPLACE INTO episodes VALUES (?, ?, ?, ?, ?)");
}

Recorder::Recorder(const std::string& path, const RecordHeader& spec, const std::string& command) {
  db_ = std::make_unique<sqlite::Database>(path, sqlite::Database::Mode::create,
                                           "cannot create the results database");
  // The PRAGMAs first (they cannot run inside a transaction), then the tables
  // and the description in one transaction: a crash leaves all or nothing.
  const char* tables = std::strstr(kSchema, "CREATE");
  db_->exec(std::string(kSchema, tables));
  db_->exec("BEGIN");
  db_->exec(tables);
  sqlite::create_episodes_table(*db_);
  {
    sqlite::Statement st = db_->prepare("INSERT INTO experiment VALUES (1, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
    st.bind_text(1, spec.name);
    st.bind_text(2, spec.file);
    st.bind(3, spec.seed);
    st.bind(4, spec.trials);
    st.bind_text(5, spec.digest);
    st.bind_text(6, spec.source.dump());
    st.bind_text(7, version_string());
    st.bind_text(8, host_string());
    st.bind_text(9, now_iso());
    st.bind_text(10, command);
    st.bind_text(11, spec.shard);
    st.run();
  }
  {
    sqlite::Statement st = db_->prepare("INSERT INTO configs VALUES (?, ?, ?, ?)");
    for (const auto& c : spec.configs) {
      st.bind(1, c.index);
      st.bind_text(2, c.label);
      st.bind_text(3, c.overrides.dump());
      st.bind_text(4, c.resolved.dump());
      st.run();
    }
  }
  {
    sqlite::Statement st = db_->prepare("INSERT INTO methods VALUES (?, ?)");
    for (size_t m = 0; m < spec.methods.size(); ++m) {
      st.bind(1, static_cast<int>(m));
      st.bind_text(2, spec.methods[m]);
      st.run();
    }
  }
  db_->exec("COMMIT");
  prepare_inserts();
}

void Recorder::add_episode(int config, int trial, int method, const std::string& episode_text) {
  const std::string blob = deflate_text(episode_text);  // outside the lock
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite::Statement& st = *insert_episode_;
  st.bind(1, config);
  st.bind(2, trial);
  st.bind(3, method);
  st.bind_static_text(4, kEpisodeFormat);
  st.bind_blob(5, blob.data(), blob.size());
  st.run();
}

Recorder::~Recorder() = default;

void Recorder::add(const TrialResult& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite::Statement& st = *insert_;
  int k = 1;
  st.bind(k++, r.config);
  st.bind(k++, r.trial);
  st.bind(k++, r.method);
  st.bind(k++, r.seed);
  st.bind(k++, r.success ? 1 : 0);
  if (r.success) st.bind_null(k++);
  else st.bind_text(k++, r.failure);
  st.bind(k++, r.ticks);
  st.bind_real(k++, r.path_length);
  st.bind(k++, r.plans);
  st.bind_real(k++, r.planning_time_ms_total);
  st.bind_real(k++, r.planning_time_ms_median);
  st.bind(k++, r.expansions_total);
  st.bind_real(k++, r.estimation_time_ms);
  st.bind_real(k++, r.risk_time_ms);
  st.bind_real(k++, r.tracking_rmse);
  st.bind_real(k++, r.min_clearance);
  st.bind(k++, r.filter_faults);
  st.bind(k++, r.measurements_rejected);
  st.bind_blob(k++, r.plan_times_ms.data(), r.plan_times_ms.size() * sizeof(float));
  st.run();
}

void Recorder::add(const PedestrianScore& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite::Statement& st = *insert_pedestrians_;
  int k = 1;
  st.bind(k++, r.scene);
  st.bind(k++, r.filter);
  st.bind(k++, r.windows);
  for (double v : {r.ade, r.fde, r.ade_half, r.fde_half}) st.bind_real(k++, v);
  st.bind(k++, r.faults);
  st.run();
}

void Recorder::add(const TrackingRun& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  sqlite::Statement& st = *insert_tracking_;
  int k = 1;
  st.bind(k++, r.scenario);
  st.bind(k++, r.filter);
  st.bind(k++, r.run);
  for (double v : {r.rmse, r.pred1, r.pred5, r.pred10, r.nees, r.nees_in_band, r.step_us}) st.bind_real(k++, v);
  st.bind(k++, r.diverged ? 1 : 0);
  st.bind(k++, r.faults);
  st.run();
}

RecordedRun read_recorded_run(const std::string& path) {
  sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open the results database", false);
  RecordedRun run;
  bool found = false;
  // Databases written before the shard column read as whole runs.
  auto st = db.try_prepare("SELECT name, digest, shard, seed, trials FROM experiment WHERE id = 1");
  if (!st) st = db.try_prepare("SELECT name, digest, '', seed, trials FROM experiment WHERE id = 1");
  if (st && st->row()) {
    run.name = st->text(0);
    run.digest = st->text(1);
    run.shard = st->text(2);
    run.seed = static_cast<std::uint64_t>(st->int64(3));
    run.trials = st->integer(4);
    found = true;
  }
  std::string msg = db.error();
  st.reset();
  if (found && (st = db.try_prepare("SELECT config, trial, method FROM trials ORDER BY 1, 2, 3"))) {
    while (st->row()) run.rows.push_back({st->integer(0), st->integer(1), st->integer(2)});
  } else {
    found = false;
    msg = db.error();
  }
  if (!found) throw InputError(path, "not a foresight results database (" + msg + ")");
  return run;
}

std::vector<TrialResult> read_trials(const std::string& path) {
  sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open the results database", false);
  auto st = db.try_prepare("SELECT * FROM trials ORDER BY config, trial, method");
  if (!st) throw InputError(path, "not a foresight results database: " + db.error());
  std::vector<TrialResult> out;
  while (st->row()) {
    TrialResult r;
    int k = 0;
    r.config = st->integer(k++);
    r.trial = st->integer(k++);
    r.method = st->integer(k++);
    r.seed = static_cast<std::uint64_t>(st->int64(k++));
    r.success = st->integer(k++) != 0;
    r.failure = st->text(k++);
    r.ticks = st->integer(k++);
    r.path_length = st->real(k++);
    r.plans = st->int64(k++);
    r.planning_time_ms_total = st->real(k++);
    r.planning_time_ms_median = st->real(k++);
    r.expansions_total = st->int64(k++);
    r.estimation_time_ms = st->real(k++);
    r.risk_time_ms = st->real(k++);
    r.tracking_rmse = st->real(k++);
    r.min_clearance = st->real(k++);
    r.filter_faults = st->int64(k++);
    r.measurements_rejected = st->int64(k++);
    const std::string blob = st->blob(k++);
    r.plan_times_ms.resize(blob.size() / sizeof(float));
    if (!blob.empty()) std::memcpy(r.plan_times_ms.data(), blob.data(), r.plan_times_ms.size() * sizeof(float));
    out.push_back(std::move(r));
  }
  return out;
}

ExperimentSpec load_recorded_experiment(const std::string& path, const Plugins& plugins) {
  std::string file, source, digest;
  bool found = false;
  {
    sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open the results database", false);
    auto st = db.try_prepare("SELECT file, spec_json, digest FROM experiment WHERE id = 1");
    if (st && st->row()) {
      file = st->text(0);
      source = st->text(1);
      digest = st->text(2);
      found = true;
    }
  }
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

}  // namespace foresight::experiments
