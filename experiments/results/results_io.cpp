#include "experiments/results/results_io.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <sqlite3.h>

#include "core/error.hpp"
#include "experiments/results/sqlite.hpp"

namespace foresight::experiments {

namespace fs = std::filesystem;

namespace {

std::string quote_id(const std::string& name) {
  std::string q = "\"";
  for (char c : name) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string quote_text(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

// Tables of schema `schema` ("main" or an attached name): name -> CREATE statement.
std::map<std::string, std::string> tables_of(sqlite::Database& db, const std::string& schema) {
  std::map<std::string, std::string> out;
  sqlite::Statement st = db.prepare("SELECT name, sql FROM " + schema +
                  ".sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'");
  while (st.row()) out[st.text(0)] = st.text(1);
  return out;
}

// Columns of a table: (name, declared type), in order.
std::vector<std::pair<std::string, std::string>> columns_of(sqlite::Database& db, const std::string& schema,
                                                            const std::string& table) {
  std::vector<std::pair<std::string, std::string>> out;
  sqlite::Statement st = db.prepare("PRAGMA " + schema + ".table_info(" + quote_id(table) + ")");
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

bool is_header_table(const std::string& t) { return t == "experiment" || t == "configs" || t == "methods"; }

}  // namespace

void write_text_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out) throw InputError(tmp, "cannot write");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw InputError(path, "cannot write: " + ec.message());
}

void merge_databases(const std::string& out, const std::vector<std::string>& inputs, bool force) {
  if (inputs.empty()) throw InputError("merge", "expected at least one input database");
  std::error_code ec;
  if (fs::exists(out, ec) && !force)
    throw InputError(out, "already exists; pass --force to overwrite it");
  // Check every input before writing anything.
  std::vector<RecordedRun> runs;
  std::map<RecordedRun::Key, size_t> owner;
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (!fs::is_regular_file(inputs[i], ec)) throw InputError(inputs[i], "no such database file");
    if (fs::equivalent(inputs[i], out, ec)) throw InputError(inputs[i], "is also the output");
    RecordedRun r = read_recorded_run(inputs[i]);
    if (i > 0 && r.digest != runs[0].digest)
      throw InputError(inputs[i], "another experiment's results (digest " + r.digest + ", " + inputs[0] +
                                      " has " + runs[0].digest + ")");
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
  const std::string tmp = out + ".tmp-" + std::to_string(::getpid());
  fs::remove(tmp, ec);
  try {
    {
      sqlite::Database db(tmp, sqlite::Database::Mode::create, "cannot open");  // inputs attach read-only (URIs)
      db.exec("PRAGMA journal_mode=OFF; PRAGMA synchronous=OFF;", tmp, "cannot write");
      std::string shards;
      for (size_t i = 0; i < inputs.size(); ++i) {
        const std::string& in = inputs[i];
        db.exec("ATTACH DATABASE " + quote_text(read_only_uri(in)) + " AS src", in, "cannot read");
        db.exec("BEGIN", tmp, "cannot write");
        const auto have = tables_of(db, "main");
        for (const auto& [table, sql] : tables_of(db, "src")) {
          if (i > 0 && is_header_table(table)) continue;
          if (!have.count(table)) {
            db.exec(sql, in, "cannot copy the schema of table " + table);
          } else {
            // A column only this input has is added to the output's table.
            const auto mine = columns_of(db, "main", table);
            for (const auto& column : columns_of(db, "src", table)) {
              const std::string& name = column.first;  // not a structured binding: clang 14 cannot capture one
              if (std::none_of(mine.begin(), mine.end(), [&](const auto& c) { return c.first == name; }))
                db.exec("ALTER TABLE main." + quote_id(table) + " ADD COLUMN " + quote_id(name) + " " + column.second,
                        in, "cannot add column " + name + " of table " + table);
            }
          }
          std::string cols;
          for (const auto& c : columns_of(db, "src", table))
            cols += (cols.empty() ? "" : ", ") + quote_id(c.first);
          db.exec("INSERT INTO main." + quote_id(table) + " (" + cols + ") SELECT " + cols + " FROM src." +
                      quote_id(table),
                  in, "rows of table " + table + " clash with another input's");
        }
        db.exec("COMMIT", tmp, "cannot write");
        db.exec("DETACH DATABASE src", in, "cannot close");
        shards += (shards.empty() ? "" : " + ") + (runs[i].shard.empty() ? std::string("all") : runs[i].shard);
      }
      // Indexes of the first input.
      db.exec("ATTACH DATABASE " + quote_text(read_only_uri(inputs[0])) + " AS src", inputs[0], "cannot read");
      {
        std::vector<std::string> idx;
        sqlite::Statement st = db.prepare("SELECT sql FROM src.sqlite_master WHERE type = 'index' AND sql IS NOT NULL");
        while (st.row()) idx.push_back(st.text(0));
        for (const auto& sql : idx) db.exec(sql, inputs[0], "cannot copy an index");
      }
      db.exec("DETACH DATABASE src", inputs[0], "cannot close");
      const auto cols = columns_of(db, "main", "experiment");
      if (std::none_of(cols.begin(), cols.end(), [](const auto& c) { return c.first == "shard"; }))
        db.exec("ALTER TABLE experiment ADD COLUMN shard TEXT", tmp, "cannot write");
      db.exec("UPDATE experiment SET shard = " + quote_text("merged: " + shards), tmp, "cannot write");
      db.exec("PRAGMA journal_mode=WAL", tmp, "cannot write");
    }
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(out + suffix, ec);
    fs::rename(tmp, out);
  } catch (...) {
    for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(tmp + suffix, ec);
    throw;
  }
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

// One CSV field, RFC 4180 quoting.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string real_text(double v) {
  if (!std::isfinite(v)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string column_text(sqlite3_stmt* st, int c) {
  switch (sqlite3_column_type(st, c)) {
    case SQLITE_NULL: return "";
    case SQLITE_INTEGER: return std::to_string(sqlite3_column_int64(st, c));
    case SQLITE_FLOAT: return real_text(sqlite3_column_double(st, c));
    case SQLITE_BLOB: {
      const auto* p = static_cast<const unsigned char*>(sqlite3_column_blob(st, c));
      const int n = sqlite3_column_bytes(st, c);
      std::string out;
      if (std::strcmp(sqlite3_column_name(st, c), "plan_times_ms") == 0) {
        for (int i = 0; i + 4 <= n; i += 4) {
          float f;
          std::memcpy(&f, p + i, sizeof f);
          char b[32];
          std::snprintf(b, sizeof b, "%.9g", static_cast<double>(f));
          out += (out.empty() ? "" : " ") + std::string(b);
        }
        return out;
      }
      static const char* hex = "0123456789abcdef";
      for (int i = 0; i < n; ++i) out += {hex[p[i] >> 4], hex[p[i] & 15]};
      return out;
    }
    default: {
      const unsigned char* t = sqlite3_column_text(st, c);
      return t ? reinterpret_cast<const char*>(t) : "";
    }
  }
}

}  // namespace

void export_csv(const std::string& path, const std::string& file) {
  (void)read_recorded_run(path);
  sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open");
  sqlite::Statement st = db.prepare(
          "SELECT t.*, c.label AS config_label, m.label AS method_label FROM trials t "
          "LEFT JOIN configs c ON c.config = t.config LEFT JOIN methods m ON m.method = t.method "
          "ORDER BY t.config, t.trial, t.method");
  const int n = st.columns();
  std::string text;
  for (int c = 0; c < n; ++c) text += (c ? "," : "") + csv_field(st.column_name(c));
  text += "\r\n";
  while (st.row()) {
    for (int c = 0; c < n; ++c) text += (c ? "," : "") + csv_field(column_text(st.get(), c));
    text += "\r\n";
  }
  write_text_atomic(file, text);
}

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
  sqlite::Database db(path, sqlite::Database::Mode::read_only, "cannot open");
  std::string version, host, started;
  {
    sqlite::Statement st = db.prepare("SELECT version, host, started FROM experiment WHERE id = 1");
    if (st.row()) version = st.text(0), host = st.text(1), started = st.text(2);
  }
  struct Config {
    int index;
    std::string label;
    json resolved;
  };
  std::vector<Config> configs;
  {
    sqlite::Statement st = db.prepare("SELECT config, label, resolved_json FROM configs ORDER BY config");
    while (st.row())
      configs.push_back({st.integer(0), st.text(1), json::parse(st.text(2), nullptr, false)});
  }
  std::vector<std::string> methods;
  {
    sqlite::Statement st = db.prepare("SELECT label FROM methods ORDER BY method");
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
