#include "experiments/results/tidy.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "core/error.hpp"
#include "core/input.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/results/results_io.hpp"
#include "experiments/results/sqlite.hpp"

namespace foresight::experiments {

namespace {

// A read-only connection and its statements.
class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {
    if (sqlite::open_connection(path, SQLITE_OPEN_READONLY, &db_) != SQLITE_OK) {
      sqlite3_close(db_);
      throw InputError(path, "cannot open the results database");
    }
  }
  ~Reader() { sqlite3_close(db_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  // Rows of `sql`, each column as text (NULL: ""), numbers as SQLite prints them.
  template <class F>
  void each(const std::string& sql, F&& f) const {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
      const std::string msg = sqlite3_errmsg(db_);
      sqlite3_finalize(st);
      throw InputError(path_, "not a foresight results database: " + msg);
    }
    while (sqlite3_step(st) == SQLITE_ROW) f(st);
    sqlite3_finalize(st);
  }
  long long count(const std::string& table) const {
    long long n = 0;
    bool exists = false;
    each("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = '" + table + "'",
         [&](sqlite3_stmt* st) { exists = sqlite3_column_int(st, 0) > 0; });
    if (exists) each("SELECT count(*) FROM " + table, [&](sqlite3_stmt* st) { n = sqlite3_column_int64(st, 0); });
    return n;
  }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

std::string text(sqlite3_stmt* st, int c) {
  const unsigned char* t = sqlite3_column_text(st, c);
  return t ? reinterpret_cast<const char*>(t) : "";
}

std::string field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string real(double v) {
  if (!std::isfinite(v)) return "";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// A column of a sqlite row as a CSV value: numbers as numbers, NULL and NaN empty.
std::string cell(sqlite3_stmt* st, int c) {
  switch (sqlite3_column_type(st, c)) {
    case SQLITE_NULL: return "";
    case SQLITE_INTEGER: return std::to_string(sqlite3_column_int64(st, c));
    case SQLITE_FLOAT: return real(sqlite3_column_double(st, c));
    default: return field(text(st, c));
  }
}

// A JSON value as a typed CSV field: numbers and booleans bare, strings quoted as needed.
std::string json_cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return v.dump();
  if (v.is_number()) return real(v.get<double>());
  if (v.is_string()) return field(v.get<std::string>());
  return field(v.dump());
}

void add_row(std::string& out, const std::vector<std::string>& cells) {
  for (size_t i = 0; i < cells.size(); ++i) out += (i ? "," : "") + cells[i];
  out += "\r\n";
}

struct Labels {
  std::vector<std::string> configs, methods;
  std::vector<json> overrides, resolved;
  json source;
};

Labels read_labels(const Reader& r) {
  Labels l;
  r.each("SELECT label, overrides_json, resolved_json FROM configs ORDER BY config", [&](sqlite3_stmt* st) {
    l.configs.push_back(text(st, 0));
    l.overrides.push_back(json::parse(text(st, 1), nullptr, false));
    l.resolved.push_back(json::parse(text(st, 2), nullptr, false));
  });
  r.each("SELECT label FROM methods ORDER BY method", [&](sqlite3_stmt* st) { l.methods.push_back(text(st, 0)); });
  r.each("SELECT spec_json FROM experiment WHERE id = 1",
         [&](sqlite3_stmt* st) { l.source = json::parse(text(st, 0), nullptr, false); });
  return l;
}

std::string label_at(const std::vector<std::string>& v, int i) {
  return i >= 0 && static_cast<size_t>(i) < v.size() ? v[static_cast<size_t>(i)] : std::to_string(i);
}

std::vector<std::string> tokens_of(const std::string& pointer) {
  std::vector<std::string> t;
  size_t at = 1;
  while (at <= pointer.size()) {
    const size_t next = pointer.find('/', at);
    t.push_back(pointer.substr(at, next == std::string::npos ? std::string::npos : next - at));
    if (next == std::string::npos) break;
    at = next + 1;
  }
  return t;
}

void export_planning(const Reader& r, const std::string& db, const std::string& file, bool force) {
  const Labels l = read_labels(r);
  // Axes: the sweep's and zip's pointers, in the file's order.
  std::vector<std::string> axes;
  for (const char* part : {"zip", "sweep"})
    if (l.source.is_object() && l.source.contains(part) && l.source[part].is_object())
      for (auto it = l.source[part].begin(); it != l.source[part].end(); ++it)
        if (it.key() != "label" && std::find(axes.begin(), axes.end(), it.key()) == axes.end()) axes.push_back(it.key());
  // Column names: the last token, more where two axes would share one.
  std::vector<std::string> names(axes.size());
  for (size_t i = 0; i < axes.size(); ++i) {
    for (int n = 1;; ++n) {
      names[i] = axis_column(axes[i], n);
      bool clash = names[i] == "config" || names[i] == "trial" || names[i] == "method" || names[i] == "variant";
      for (size_t j = 0; j < axes.size(); ++j)
        if (j != i && axis_column(axes[j], n) == names[i]) clash = true;
      if (!clash || n > 20) break;
    }
  }
  // Variants: a configuration's variant is the longest variant label its label starts with.
  std::vector<std::string> variants;
  if (l.source.is_object() && l.source.contains("variants") && l.source["variants"].is_array())
    for (const auto& v : l.source["variants"])
      if (v.is_object() && v.contains("label") && v["label"].is_string()) variants.push_back(v["label"].get<std::string>());
  auto variant_of = [&](const std::string& label) {
    std::string best;
    for (const auto& v : variants)
      if ((label == v || label.rfind(v + ", ", 0) == 0) && v.size() > best.size()) best = v;
    return best;
  };

  std::vector<std::string> header = {"config", "config_label"};
  if (!variants.empty()) header.push_back("variant");
  header.insert(header.end(), names.begin(), names.end());
  for (const char* h : {"trial", "method", "estimator", "risk", "planner", "seed", "success", "failure", "ticks",
                        "path_length", "plans", "planning_time_ms_total", "planning_time_ms_median",
                        "expansions_total", "estimation_time_ms", "risk_time_ms", "tracking_rmse", "min_clearance",
                        "filter_faults", "measurements_rejected", "plan_calls"})
    header.push_back(h);
  std::string out;
  std::vector<std::string> quoted;
  for (const auto& h : header) quoted.push_back(field(h));
  add_row(out, quoted);
  for (const TrialResult& t : read_trials(db)) {
    const size_t c = static_cast<size_t>(t.config);
    const bool known = t.config >= 0 && c < l.configs.size();
    std::vector<std::string> row = {std::to_string(t.config), field(label_at(l.configs, t.config))};
    if (!variants.empty()) row.push_back(field(known ? variant_of(l.configs[c]) : ""));
    for (const auto& a : axes) {
      const json& o = known ? l.overrides[c] : json();
      row.push_back(o.is_object() && o.contains(a) ? json_cell(o[a]) : "");
    }
    row.push_back(std::to_string(t.trial));
    row.push_back(field(label_at(l.methods, t.method)));
    for (const char* part : {"estimator", "risk", "planner"}) {
      std::string type;
      if (known && l.resolved[c].is_object() && l.resolved[c].contains("methods")) {
        const json& ms = l.resolved[c]["methods"];
        if (ms.is_array() && t.method >= 0 && static_cast<size_t>(t.method) < ms.size()) {
          const json& m = ms[static_cast<size_t>(t.method)];
          if (m.contains(part) && m[part].is_object()) type = m[part].value("type", "");
        }
      }
      row.push_back(field(type));
    }
    row.push_back(std::to_string(t.seed));
    row.push_back(t.success ? "1" : "0");
    row.push_back(field(t.failure));
    row.push_back(std::to_string(t.ticks));
    row.push_back(t.success ? real(t.path_length) : "");
    row.push_back(std::to_string(t.plans));
    for (double v : {t.planning_time_ms_total, t.planning_time_ms_median}) row.push_back(real(v));
    row.push_back(std::to_string(t.expansions_total));
    for (double v : {t.estimation_time_ms, t.risk_time_ms, t.tracking_rmse, t.min_clearance}) row.push_back(real(v));
    row.push_back(std::to_string(t.filter_faults));
    row.push_back(std::to_string(t.measurements_rejected));
    row.push_back(std::to_string(t.plan_times_ms.size()));
    add_row(out, row);
  }
  write_output_file(file, out, force);
}

// A study's table with its two label columns in place of the indices' names.
void export_study(bool force, const Reader& r, const std::string& file, const std::string& table, const std::string& a,
                  const std::string& b) {
  const Labels l = read_labels(r);
  std::string out;
  bool header = false;
  r.each("SELECT * FROM " + table + " ORDER BY 1, 2, 3", [&](sqlite3_stmt* st) {
    const int n = sqlite3_column_count(st);
    if (!header) {
      std::vector<std::string> h;
      for (int c = 0; c < n; ++c) {
        const std::string name = sqlite3_column_name(st, c);
        if (name == "row_hash") continue;  // integrity data, not a result
        h.push_back(field(name));
        if (name == a) h.push_back(field(a + "_label"));
        if (name == b) h.push_back(field(b + "_label"));
      }
      add_row(out, h);
      header = true;
    }
    std::vector<std::string> row;
    for (int c = 0; c < n; ++c) {
      const std::string name = sqlite3_column_name(st, c);
      if (name == "row_hash") continue;
      row.push_back(cell(st, c));
      const int i = sqlite3_column_int(st, c);
      if (name == a) row.push_back(field(label_at(l.configs, i)));
      if (name == b) row.push_back(field(i < 0 ? std::string("constant velocity") : label_at(l.methods, i)));
    }
    add_row(out, row);
  });
  write_output_file(file, out, force);
}

}  // namespace

std::string axis_column(const std::string& pointer, int n) {
  const auto t = tokens_of(pointer);
  std::string s;
  for (size_t i = t.size() > static_cast<size_t>(n) ? t.size() - static_cast<size_t>(n) : 0; i < t.size(); ++i)
    s += (s.empty() ? "" : "_") + t[i];
  return s.empty() ? pointer : s;
}

std::string results_kind(const std::string& db) {
  (void)read_recorded_run(db);
  const Reader r(db);
  if (r.count("trials") > 0) return "planning";
  if (r.count("tracking_runs") > 0) return "tracking";
  if (r.count("pedestrian_scores") > 0) return "pedestrians";
  // An empty database: what its experiment file says.
  std::string kind = "planning";
  r.each("SELECT spec_json FROM experiment WHERE id = 1", [&](sqlite3_stmt* st) {
    const json s = json::parse(text(st, 0), nullptr, false);
    if (s.is_object() && s.contains("kind") && s["kind"].is_string()) kind = s["kind"].get<std::string>();
  });
  return kind;
}

void export_tidy_csv(const std::string& db, const std::string& file, bool force) {
  const std::string kind = results_kind(db);
  const Reader r(db);
  check_output_target(file, force);  // a FIFO or symbolic link refused before the work
  if (kind == "tracking") export_study(force, r, file, "tracking_runs", "scenario", "filter");
  else if (kind == "pedestrians") export_study(force, r, file, "pedestrian_scores", "scene", "filter");
  else export_planning(r, db, file, force);
}

void export_calls_csv(const std::string& db, const std::string& file, bool force) {
  const std::string kind = results_kind(db);
  if (kind != "planning")
    throw InputError(db, "holds a " + kind + " study, which makes no planning calls: --csv-calls is for planning "
                         "experiments (use --csv)");
  check_output_target(file, force);
  const Reader r(db);
  const Labels l = read_labels(r);
  std::string out = "config,config_label,trial,method,call,time_ms\r\n";
  for (const TrialResult& t : read_trials(db)) {
    const std::string prefix = std::to_string(t.config) + "," + field(label_at(l.configs, t.config)) + "," +
                               std::to_string(t.trial) + "," + field(label_at(l.methods, t.method)) + ",";
    for (size_t k = 0; k < t.plan_times_ms.size(); ++k) {
      char b[32];
      std::snprintf(b, sizeof b, "%.9g", static_cast<double>(t.plan_times_ms[k]));
      out += prefix + std::to_string(k) + "," + b + "\r\n";
    }
  }
  write_output_file(file, out, force);
}

}  // namespace foresight::experiments
