#include "experiments/analysis/baseline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "experiments/spec/spec.hpp"

namespace foresight::experiments {

namespace {

constexpr const char* kFormat = "foresight-baseline 1";

std::string g6(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string interval_text(const json& ci) {
  return "[" + g6(ci[0].get<double>()) + ", " + g6(ci[1].get<double>()) + "]";
}

const json* find_group(const json& groups, const std::string& config, const std::string& method) {
  for (const auto& g : groups)
    if (g["config"] == config && g["method"] == method) return &g;
  return nullptr;
}

}  // namespace

const std::vector<std::string>& baseline_metrics() {
  static const std::vector<std::string> m = {"failure_rate",       "path_length_mean", "plans_mean",
                                             "expansions_mean",    "tracking_rmse_mean", "ticks_mean"};
  return m;
}

json read_run_summary(const std::string& dir) {
  const std::string file = (std::filesystem::path(dir) / "summary.json").string();
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError(dir, "no summary.json in this results directory");
  json s = read_json_file(file);
  const Location at{file, ""};
  if (!s.is_object() || !s.contains("experiment") || !s["experiment"].is_string())
    input_error(at.child("experiment"), "expected the summary of a planning experiment");
  if (!s.contains("groups") || !s["groups"].is_array())
    input_error(at.child("groups"), "expected a list of groups");
  for (size_t i = 0; i < s["groups"].size(); ++i) {
    const json& g = s["groups"][i];
    const Location gl = at.child("groups").child(i);
    if (!g.is_object() || !g.contains("config") || !g["config"].is_object() ||
        !g["config"].contains("label") || !g.contains("method") || !g["method"].is_string())
      input_error(gl, "expected a group with config.label and method");
    for (const auto& m : baseline_metrics()) {
      if (!g.contains(m) || !(g[m].is_number() || g[m].is_null()))
        input_error(gl.child(m), "expected a number or null (a planning experiment's summary)");
      const std::string ci = m == "failure_rate" ? "failure_rate_ci95" : m + "_ci95";
      if (!g.contains(ci) || !(g[ci].is_null() || (g[ci].is_array() && g[ci].size() == 2 &&
                                                   g[ci][0].is_number() && g[ci][1].is_number())))
        input_error(gl.child(ci), "expected [lo, hi] or null (a summary from this version)");
    }
  }
  return s;
}

json baseline_entry(const json& s) {
  json groups = json::array();
  for (const auto& g : s["groups"]) {
    json metrics = json::object();
    for (const auto& m : baseline_metrics()) {
      const std::string ci = m == "failure_rate" ? "failure_rate_ci95" : m + "_ci95";
      metrics[m] = {{"value", g[m]}, {"ci95", g[ci]}};
    }
    groups.push_back({{"config", g["config"]["label"]}, {"method", g["method"]}, {"metrics", metrics}});
  }
  return {{"experiment", s["experiment"]}, {"file", s.value("file", "")},
          {"digest", s.value("digest", "")}, {"seed", s.value("seed", json(nullptr))},
          {"trials", s.value("trials", json(nullptr))}, {"groups", groups}};
}

json read_baseline(const std::string& file) {
  json b = read_json_file(file);
  const Location at{file, ""};
  if (!b.is_object()) input_error(at, "a baseline is a JSON object");
  if (b.value("format", "") != kFormat)
    input_error(at.child("format"), std::string("expected \"") + kFormat + "\"");
  if (!b.contains("experiments") || !b["experiments"].is_array())
    input_error(at.child("experiments"), "expected a list of experiments");
  for (size_t e = 0; e < b["experiments"].size(); ++e) {
    const json& x = b["experiments"][e];
    const Location el = at.child("experiments").child(e);
    if (!x.is_object() || !x.contains("experiment") || !x["experiment"].is_string())
      input_error(el.child("experiment"), "expected the experiment's name");
    if (!x.contains("groups") || !x["groups"].is_array()) input_error(el.child("groups"), "expected a list");
    for (size_t i = 0; i < x["groups"].size(); ++i) {
      const json& g = x["groups"][i];
      const Location gl = el.child("groups").child(i);
      if (!g.is_object() || !g.contains("config") || !g["config"].is_string() || !g.contains("method") ||
          !g["method"].is_string() || !g.contains("metrics") || !g["metrics"].is_object())
        input_error(gl, "expected {config, method, metrics}");
      for (auto it = g["metrics"].begin(); it != g["metrics"].end(); ++it) {
        const Location ml = gl.child("metrics").child(it.key());
        const auto& known = baseline_metrics();
        if (std::find(known.begin(), known.end(), it.key()) == known.end())
          input_error(ml, "unknown metric (known: failure_rate, path_length_mean, plans_mean, "
                          "expansions_mean, tracking_rmse_mean, ticks_mean)");
        const json& v = *it;
        if (!v.is_object() || !v.contains("value") || !(v["value"].is_number() || v["value"].is_null()))
          input_error(ml.child("value"), "expected a number or null");
        if (!v.contains("ci95") ||
            !(v["ci95"].is_null() || (v["ci95"].is_array() && v["ci95"].size() == 2 &&
                                      v["ci95"][0].is_number() && v["ci95"][1].is_number() &&
                                      v["ci95"][0].get<double>() <= v["ci95"][1].get<double>())))
          input_error(ml.child("ci95"), "expected [lo, hi] with lo <= hi, or null");
      }
    }
  }
  return b;
}

std::vector<std::string> check_against_baseline(const json& baseline, const json& s,
                                                const std::string& where, long long& checked) {
  std::vector<std::string> out;
  const std::string name = s["experiment"].get<std::string>();
  const json* entry = nullptr;
  for (const auto& x : baseline["experiments"])
    if (x["experiment"] == name) entry = &x;
  const std::string exp = where + ": experiment '" + name + "'";
  if (!entry) {
    out.push_back(exp + " is not in the baseline (add it with 'foresight baseline update')");
    return out;
  }
  const json now = baseline_entry(s);
  for (const auto& old : (*entry)["groups"]) {
    const std::string cfg = old["config"], method = old["method"];
    const std::string at = exp + ", configuration '" + cfg + "', method '" + method + "'";
    const json* g = find_group(now["groups"], cfg, method);
    if (!g) {
      out.push_back(at + ": in the baseline but not in this run");
      continue;
    }
    for (auto it = old["metrics"].begin(); it != old["metrics"].end(); ++it) {
      ++checked;
      const std::string& metric = it.key();
      const json& was = *it;
      const json& v = (*g)["metrics"][metric]["value"];
      if (v.is_null() || was["value"].is_null()) {
        if (v.is_null() != was["value"].is_null())
          out.push_back(at + ": " + metric + " is " + (v.is_null() ? "null" : g6(v.get<double>())) +
                        ", the baseline's is " + (was["value"].is_null() ? "null" : g6(was["value"].get<double>())));
        continue;
      }
      const double x = v.get<double>();
      double lo = was["value"].get<double>(), hi = lo;
      if (was["ci95"].is_array()) lo = was["ci95"][0].get<double>(), hi = was["ci95"][1].get<double>();
      const double slack = 1e-9 * std::max({1.0, std::abs(lo), std::abs(hi)});
      if (x >= lo - slack && x <= hi + slack) continue;
      const double by = x < lo ? lo - x : x - hi;
      out.push_back(at + ": " + metric + " = " + g6(x) + " is outside the baseline's 95 % interval " +
                    (was["ci95"].is_array() ? interval_text(was["ci95"]) : "[" + g6(lo) + ", " + g6(hi) + "]") +
                    " (baseline value " + g6(was["value"].get<double>()) + ") by " + g6(by) +
                    (x < lo ? " below" : " above"));
    }
  }
  for (const auto& g : now["groups"])
    if (!find_group((*entry)["groups"], g["config"], g["method"]))
      out.push_back(exp + ", configuration '" + g["config"].get<std::string>() + "', method '" +
                    g["method"].get<std::string>() + "': in this run but not in the baseline");
  return out;
}

json update_baseline(json baseline, const std::vector<json>& summaries) {
  if (!baseline.is_object() || !baseline.contains("experiments"))
    baseline = {{"format", kFormat},
                {"description",
                 "Deterministic metrics of the ablation suite's CI runs (foresight baseline check)."},
                {"experiments", json::array()}};
  json& xs = baseline["experiments"];
  for (const auto& s : summaries) {
    json e = baseline_entry(s);
    bool replaced = false;
    for (auto& x : xs)
      if (x["experiment"] == e["experiment"]) x = e, replaced = true;
    if (!replaced) xs.push_back(e);
  }
  std::stable_sort(xs.begin(), xs.end(), [](const json& a, const json& b) {
    return a["experiment"].get<std::string>() < b["experiment"].get<std::string>();
  });
  return baseline;
}

}  // namespace foresight::experiments
