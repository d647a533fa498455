#include "experiments/results/results_io.hpp"
#include "experiments/results/sqlite.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>

#include <sqlite3.h>

#include "core/cleanup.hpp"
#include "core/error.hpp"
#include "core/escape.hpp"
#include "core/input.hpp"
#include "core/lock.hpp"
#include "experiments/results/integrity.hpp"

namespace foresight::experiments {

namespace fs = std::filesystem;

namespace {

// A database connection that closes itself.
struct Db {
  sqlite3* db = nullptr;
  std::string path;
  Db(const std::string& p, int flags) : path(p) {
    if (sqlite::open_connection(p, flags, &db) != SQLITE_OK) {
      const std::string msg = db ? sqlite3_errmsg(db) : "cannot open";
      sqlite3_close(db);
      db = nullptr;
      throw InputError(p, "cannot open: " + msg);
    }
  }
  ~Db() { sqlite3_close(db); }
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  // Runs `sql`; a failure is an InputError naming `blame`.
  void exec(const std::string& sql, const std::string& blame, const std::string& what) {
    char* err = nullptr;
    if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      const std::string msg = err ? err : "unknown error";
      sqlite3_free(err);
      throw InputError(blame, what + ": " + msg);
    }
  }
};

// A prepared statement that finalises itself.
struct Stmt {
  sqlite3_stmt* st = nullptr;
  Stmt(sqlite3* db, const std::string& sql) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK)
      throw std::runtime_error("sqlite: " + std::string(sqlite3_errmsg(db)) + " in " + sql);
  }
  ~Stmt() { sqlite3_finalize(st); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  bool row() { return sqlite3_step(st) == SQLITE_ROW; }
  std::string text(int c) const {
    const unsigned char* t = sqlite3_column_text(st, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
};

using sqlite::quote_id;

std::string quote_text(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

// Tables of schema `schema` ("main" or an attached name): name -> CREATE statement.
std::map<std::string, std::string> tables_of(sqlite3* db, const std::string& schema) {
  std::map<std::string, std::string> out;
  Stmt st(db, "SELECT name, sql FROM " + schema +
                  ".sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'");
  while (st.row()) out[st.text(0)] = st.text(1);
  return out;
}

// Columns of a table: (name, declared type), in order.
std::vector<std::pair<std::string, std::string>> columns_of(sqlite3* db, const std::string& schema,
                                                            const std::string& table) {
  std::vector<std::pair<std::string, std::string>> out;
  Stmt st(db, "PRAGMA " + schema + ".table_info(" + quote_id(table) + ")");
  while (st.row()) out.emplace_back(st.text(1), st.text(2));
  return out;
}

// A read-only URI of a file (RFC 3986 escapes for the characters a URI path cannot hold).
std::string read_only_uri(const std::string& path) {
  std::string uri = "file:";
  for (unsigned char c : fs::absolute(path).string()) {
    if (c == '%' || c == '?' || c == '#' || c < 0x20 || c >= 0x7f) {
      char b[4];
      std::snprintf(b, sizeof b, "%%%02X", c);
      uri += b;
    } else {
      uri += static_cast<char>(c);
    }
  }
  return uri + "?mode=ro";
}

bool is_header_table(const std::string& t) {
  return t == "experiment" || t == "configs" || t == "methods" || t == "plugins";
}

}  // namespace

void write_text_atomic(const std::string& path, const std::string& text) { write_output_file(path, text); }

namespace {

// The tables of the results schema, in the order merge fills them.
const std::vector<std::string> kTables = {"experiment",    "configs",           "methods",  "trials",
                                          "tracking_runs", "pedestrian_scores", "episodes", "plugins"};

// Rows a shard "K/N" (or "" for the whole run) of a database should hold.
std::optional<long long> rows_expected(const RecordedRun& r, long long configs, long long methods) {
  long long k = 1, n = 1;
  if (!r.shard.empty()) {
    char extra = 0;
    if (std::sscanf(r.shard.c_str(), "%lld/%lld%c", &k, &n, &extra) != 2 || n < 1 || k < 1 || k > n)
      return std::nullopt;  // a merged database: its shards were checked when it was merged
  }
  const long long units = configs * r.trials;
  const long long owned = units / n + (units % n >= k ? 1 : 0);
  return owned * methods;
}

long long table_rows(sqlite3* db, const std::string& schema, const std::string& table) {
  Stmt st(db, "SELECT COUNT(*) FROM " + schema + "." + quote_id(table));
  return st.row() ? sqlite3_column_int64(st.st, 0) : 0;
}

}  // namespace

void merge_databases(const std::string& out, const std::vector<std::string>& inputs, const MergeOptions& o) {
  if (inputs.empty()) throw InputError("merge", "expected at least one input database");
  std::error_code ec;
  if (out.empty()) throw InputError("''", "an empty path given for the merged database");
  if (fs::exists(out, ec) && !o.force)
    throw InputError(out, "already exists; pass --force to overwrite it");
  // Check every input before writing anything: no writer at work, intact,
  // made under this schema and seeding scheme, the same experiment, complete
  // (unless --partial), no row in two inputs.
  std::vector<RecordedRun> runs;
  std::map<RecordedRun::Key, size_t> owner;
  std::vector<std::string> first_plugins;  // sorted SHA-256 of the first input's plugin libraries
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (!fs::is_regular_file(inputs[i], ec)) throw InputError(inputs[i], "no such database file");
    if (fs::equivalent(inputs[i], out, ec)) throw InputError(inputs[i], "is also the output");
    if (const auto pid = WriterLock::holder(inputs[i]))
      throw InputError(inputs[i], "is being written by another foresight process (pid " + std::to_string(*pid) +
                                      ", lock " + WriterLock::lock_path(inputs[i]) + "); merge it once that run ends");
    RecordedRun r = read_recorded_run(inputs[i]);  // check_integrity first
    check_versions(inputs[i]);
    if (i > 0 && r.digest != runs[0].digest)
      throw InputError(inputs[i], "another experiment's results (digest " + r.digest + ", " + inputs[0] +
                                      " has " + runs[0].digest + ")");
    // Shards of one result ran the same plugin code (paths may differ between hosts, bytes may not).
    std::vector<std::string> shas;
    for (const auto& l : recorded_plugins(inputs[i])) shas.push_back(l.sha256);
    std::sort(shas.begin(), shas.end());
    if (i == 0) first_plugins = shas;
    else if (shas != first_plugins)
      throw InputError(inputs[i], "was made with other plugin libraries than " + inputs[0] +
                                      " (their SHA-256 differ; foresight summary lists them)");
    {
      Db in(inputs[i], SQLITE_OPEN_READONLY);
      if (!o.partial) {
        const auto expected = rows_expected(r, table_rows(in.db, "main", "configs"), table_rows(in.db, "main", "methods"));
        if (expected && static_cast<long long>(r.rows.size()) < *expected)
          throw InputError(inputs[i], "incomplete: " + std::to_string(r.rows.size()) + " of " +
                                          std::to_string(*expected) + " rows of " +
                                          (r.shard.empty() ? std::string("the experiment") : "shard " + r.shard) +
                                          "; finish it with run --resume, or pass --partial to merge it anyway");
      }
    }
    for (const auto& k : r.rows) {
      const auto [it, fresh] = owner.emplace(k, i);
      if (!fresh)
        throw InputError(inputs[i], "overlaps " + inputs[it->second] + ": both hold config " +
                                        std::to_string(k.config) + ", trial " + std::to_string(k.trial) +
                                        ", method " + std::to_string(k.method));
    }
    runs.push_back(std::move(r));
  }

  // The output's directory is made when missing (merge OUT/results.db, then summary OUT).
  const fs::path parent = fs::path(out).parent_path();
  if (!parent.empty() && !fs::exists(parent, ec)) {
    fs::create_directories(parent, ec);
    if (ec) throw InputError(parent.string(), "cannot create the output's directory: " + ec.message());
  }
  const WriterLock lock(out);
  // Removed on every error and on SIGTERM/SIGINT (core/cleanup.hpp).
  TempPath tmp(out + ".tmp-" + std::to_string(::getpid()), true);
  fs::remove(tmp.path(), ec);
  {
    Db db(tmp.path(), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_URI);  // inputs attach read-only
    db.exec("PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF;", tmp.path(), "cannot write");
    // The tables from foresight's own schema, never from an input's sqlite_master text.
    db.exec(std::string("BEGIN; ") + results_schema_sql() + " COMMIT;", out, "cannot write");
    std::string shards;
    for (size_t i = 0; i < inputs.size(); ++i) {
      const std::string& in = inputs[i];
      db.exec("ATTACH DATABASE " + quote_text(read_only_uri(in)) + " AS src", in, "cannot read");
      db.exec("BEGIN", out, "cannot write");
      // The input's tables and columns are read as names (data), never as SQL.
      std::vector<std::string> order = kTables;
      for (const auto& t : tables_of(db.db, "src"))
        if (std::find(kTables.begin(), kTables.end(), t.first) == kTables.end()) order.push_back(t.first);
      const auto have = tables_of(db.db, "src");
      for (const std::string& table : order) {
        if (!have.count(table) || (i > 0 && is_header_table(table))) continue;
        const auto theirs = columns_of(db.db, "src", table);
        if (theirs.empty()) continue;
        // A table or column foresight's schema lacks (one a newer foresight adds) is
        // made from its name alone: quoted identifiers, no type, no constraint.
        if (columns_of(db.db, "main", table).empty()) {
          std::string cols;
          for (const auto& c : theirs) cols += (cols.empty() ? "" : ", ") + quote_id(c.first);
          db.exec("CREATE TABLE main." + quote_id(table) + " (" + cols + ")", in, "cannot copy table " + excerpt(table, 60));
        }
        const auto mine = columns_of(db.db, "main", table);
        for (const auto& c : theirs)
          if (std::none_of(mine.begin(), mine.end(), [&](const auto& m) { return m.first == c.first; }))
            db.exec("ALTER TABLE main." + quote_id(table) + " ADD COLUMN " + quote_id(c.first), in,
                    "cannot add column " + excerpt(c.first, 60) + " of table " + excerpt(table, 60));
        std::string cols;
        for (const auto& c : theirs) cols += (cols.empty() ? "" : ", ") + quote_id(c.first);
        db.exec("INSERT INTO main." + quote_id(table) + " (" + cols + ") SELECT " + cols + " FROM src." +
                    quote_id(table),
                in, "rows of table " + excerpt(table, 60) + " clash with another input's");
      }
      db.exec("COMMIT", out, "cannot write");
      db.exec("DETACH DATABASE src", in, "cannot close");
      shards += (shards.empty() ? "" : " + ") + (runs[i].shard.empty() ? std::string("all") : runs[i].shard);
    }
    Stmt up(db.db, "UPDATE experiment SET shard = ?, schema_version = ?, seeding_version = ?");
    const std::string merged = "merged: " + shards;
    sqlite3_bind_text(up.st, 1, merged.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int(up.st, 2, kSchemaVersion);
    sqlite3_bind_int(up.st, 3, kSeedingVersion);
    if (sqlite3_step(up.st) != SQLITE_DONE) throw InputError(out, std::string("cannot write: ") + sqlite3_errmsg(db.db));
    db.exec("PRAGMA journal_mode=WAL", out, "cannot write");
  }
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(out + suffix, ec);
  if (::rename(tmp.path().c_str(), out.c_str()) != 0) {
    const int err = errno;
    throw InputError(out, std::string("cannot write: ") + std::strerror(err));
  }
  tmp.keep();
}

json completeness(const ExperimentSpec& spec, const RecordedRun& run) {
  const long long expected =
      static_cast<long long>(spec.configs.size()) * spec.trials * static_cast<long long>(spec.methods.size());
  json missing = json::array();
  long long missing_trials = 0;
  const int methods = static_cast<int>(spec.methods.size());
  for (int c = 0; c < static_cast<int>(spec.configs.size()); ++c)
    for (int t = 0; t < spec.trials; ++t) {
      int have = 0;
      for (int m = 0; m < methods; ++m)
        have += std::binary_search(run.rows.begin(), run.rows.end(), RecordedRun::Key{c, t, m}) ? 1 : 0;
      if (have == methods) continue;
      ++missing_trials;
      if (missing.size() < 20) missing.push_back("config " + std::to_string(c) + " trial " + std::to_string(t));
    }
  return {{"rows_expected", expected},
          {"rows_present", static_cast<long long>(run.rows.size())},
          {"complete", static_cast<long long>(run.rows.size()) == expected},
          {"trials_missing", missing_trials},
          {"first_missing", missing},
          {"shard", run.shard}};
}

namespace {

std::string real_text(double v) {
  if (!std::isfinite(v)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

namespace {

// A token of the OMPL log grammar has no whitespace.
std::string token(std::string s) {
  for (char& c : s)
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') c = '_';
  return s.empty() ? "-" : s;
}

const std::vector<std::string> kOutcomes = {"success", "collision", "no_path", "timeout", "invalid_world"};

}  // namespace

std::vector<std::string> export_ompl(const std::string& path, const std::string& dir) {
  const RecordedRun run = read_recorded_run(path);
  Db db(path, SQLITE_OPEN_READONLY);
  std::string version, host, started;
  {
    Stmt st(db.db, "SELECT version, host, started FROM experiment WHERE id = 1");
    if (st.row()) version = st.text(0), host = st.text(1), started = st.text(2);
  }
  struct Config {
    int index;
    std::string label;
    json resolved;
  };
  std::vector<Config> configs;
  {
    Stmt st(db.db, "SELECT config, label, resolved_json FROM configs ORDER BY config");
    while (st.row())
      configs.push_back({sqlite3_column_int(st.st, 0), st.text(1), json::parse(st.text(2), nullptr, false)});
  }
  std::vector<std::string> methods;
  {
    Stmt st(db.db, "SELECT label FROM methods ORDER BY method");
    while (st.row()) methods.push_back(st.text(0));
  }
  const std::vector<TrialResult> rows = read_trials(path);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create the directory: " + ec.message());
  std::vector<std::string> files;
  for (const auto& cfg : configs) {
    std::vector<std::vector<const TrialResult*>> per(methods.size());
    double total_s = 0;
    for (const auto& r : rows) {
      if (r.config != cfg.index || r.method < 0 || r.method >= static_cast<int>(methods.size())) continue;
      per[static_cast<size_t>(r.method)].push_back(&r);
      for (double v : {r.planning_time_ms_total, r.estimation_time_ms, r.risk_time_ms})
        if (std::isfinite(v)) total_s += v / 1000.0;
    }
    const json ep = cfg.resolved.is_object() ? cfg.resolved.value("episode", json::object()) : json::object();
    std::string log;
    log += "foresight version " + token(version) + "\n";
    log += "Experiment " + token(run.name + "/" + cfg.label) + "\n";
    log += "1 experiment properties\n";
    log += "config INTEGER = " + std::to_string(cfg.index) + "\n";
    log += "Running on " + token(host) + "\n";
    log += "Starting at " + started + "\n";
    log += "<<<|\n" + (cfg.resolved.is_object() ? cfg.resolved.dump(2) : std::string("{}")) + "\n|>>>\n";
    log += std::to_string(run.seed) + " is the random seed\n";
    log += real_text(ep.value("time_limit_ms", 0.0) / 1000.0) + " seconds per run\n";
    log += "0 MB per run\n";
    log += std::to_string(run.trials) + " runs per planner\n";
    log += real_text(total_s) + " seconds spent to collect the data\n";
    log += "1 enum type\n";
    log += "outcome";
    for (const auto& o : kOutcomes) log += "|" + o;
    log += "\n";
    log += std::to_string(methods.size()) + " planners\n";
    const json rmethods = cfg.resolved.is_object() ? cfg.resolved.value("methods", json::array()) : json::array();
    for (size_t m = 0; m < methods.size(); ++m) {
      log += token(methods[m]) + "\n";
      const json rm = m < rmethods.size() ? rmethods[m] : json::object();
      std::vector<std::string> common;
      for (const char* part : {"estimator", "risk", "planner", "replan"})
        if (rm.contains(part)) common.push_back(std::string(part) + " = " + token(rm[part].dump()));
      log += std::to_string(common.size()) + " common properties\n";
      for (const auto& c : common) log += c + "\n";
      static const char* kProps[] = {
          "trial INTEGER",          "time REAL",           "solved BOOLEAN",
          "outcome ENUM",           "solution length REAL", "ticks INTEGER",
          "plans INTEGER",          "expansions INTEGER",  "planning time median REAL",
          "estimation time REAL",   "risk time REAL",      "tracking rmse REAL",
          "min clearance REAL",     "filter faults INTEGER", "measurements rejected INTEGER"};
      log += std::to_string(std::size(kProps)) + " properties for each run\n";
      for (const char* p : kProps) log += std::string(p) + "\n";
      log += std::to_string(per[m].size()) + " runs\n";
      for (const TrialResult* r : per[m]) {
        const auto o = std::find(kOutcomes.begin(), kOutcomes.end(), r->success ? "success" : r->failure);
        const std::vector<std::string> values = {
            std::to_string(r->trial),
            real_text(r->planning_time_ms_total / 1000.0),
            r->success ? "1" : "0",
            o == kOutcomes.end() ? "" : std::to_string(o - kOutcomes.begin()),
            r->success ? real_text(r->path_length) : "",
            std::to_string(r->ticks),
            std::to_string(r->plans),
            std::to_string(r->expansions_total),
            real_text(r->planning_time_ms_median / 1000.0),
            real_text(r->estimation_time_ms / 1000.0),
            real_text(r->risk_time_ms / 1000.0),
            real_text(r->tracking_rmse),
            real_text(r->min_clearance),
            std::to_string(r->filter_faults),
            std::to_string(r->measurements_rejected)};
        for (const auto& v : values) log += v + "; ";
        log += "\n";
      }
      // Progress: one sample per planning call, the planning time so far and the call's own (seconds).
      log += "2 progress properties for each run\ntime REAL\ncall time REAL\n";
      log += std::to_string(per[m].size()) + " runs\n";
      for (const TrialResult* r : per[m]) {
        double so_far = 0;
        for (float t : r->plan_times_ms) {
          so_far += static_cast<double>(t) / 1000.0;
          log += real_text(so_far) + "," + real_text(static_cast<double>(t) / 1000.0) + ",;";
        }
        log += "\n";
      }
      log += ".\n";
    }
    char name[32];
    std::snprintf(name, sizeof name, "config-%d.log", cfg.index);
    const std::string file = (fs::path(dir) / name).string();
    write_text_atomic(file, log);
    files.push_back(file);
  }
  return files;
}

}  // namespace foresight::experiments
