#include "experiments/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "experiments/recorder.hpp"

namespace foresight::experiments {

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

double median(std::vector<float>& v) {
  if (v.empty()) return std::nan("");
  const size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(h), v.end());
  double m = v[h];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<long>(h)));
  return m;
}

std::pair<double, double> wilson95(long long k, long long n) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / static_cast<double>(n), nn = static_cast<double>(n);
  const double z2 = kZ95 * kZ95;
  const double denom = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2 * nn)) / denom;
  const double half = kZ95 * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

json summarize(const ExperimentSpec& spec, const std::vector<TrialResult>& results) {
  json groups = json::array();
  for (const auto& cfg : spec.configs) {
    for (size_t m = 0; m < spec.methods.size(); ++m) {
      long long trials = 0, successes = 0, plans = 0, expansions = 0, faults = 0;
      double plan_time = 0;
      std::map<std::string, long long> failures;
      Moments path, rmse, ticks, plan_total, plans_per, clearance, est, risk;
      std::vector<float> calls;
      for (const auto& r : results) {
        if (r.config != cfg.index || r.method != static_cast<int>(m)) continue;
        ++trials;
        if (r.success) {
          ++successes;
          path.add(r.path_length);
        } else {
          ++failures[r.failure];
        }
        plans += r.plans;
        expansions += r.expansions_total;
        plan_time += r.planning_time_ms_total;
        faults += r.filter_faults;
        rmse.add(r.tracking_rmse);
        ticks.add(r.ticks);
        plan_total.add(r.planning_time_ms_total);
        plans_per.add(static_cast<double>(r.plans));
        clearance.add(r.min_clearance);
        est.add(r.ticks > 0 ? r.estimation_time_ms / r.ticks : std::nan(""));
        risk.add(r.ticks > 0 ? r.risk_time_ms / r.ticks : std::nan(""));
        calls.insert(calls.end(), r.plan_times_ms.begin(), r.plan_times_ms.end());
      }
      const auto ci = wilson95(trials - successes, trials);
      json g;
      g["config"] = {{"index", cfg.index}, {"label", cfg.label}, {"overrides", cfg.overrides}};
      g["method"] = spec.methods[m];
      g["trials"] = trials;
      g["successes"] = successes;
      g["failure_rate"] = trials ? static_cast<double>(trials - successes) / static_cast<double>(trials) : 0.0;
      g["failure_rate_ci95"] = {ci.first, ci.second};
      g["failures"] = failures;
      g["path_length_mean"] = number_or_null(path.mean());
      g["path_length_std"] = number_or_null(path.std());
      g["path_length_ci95_half"] = number_or_null(path.half95());
      g["planning_time_ms_mean"] = number_or_null(plans ? plan_time / static_cast<double>(plans) : std::nan(""));
      g["planning_time_ms_median"] = number_or_null(median(calls));
      g["plans_mean"] = number_or_null(plans_per.mean());
      g["planning_time_ms_total_mean"] = number_or_null(plan_total.mean());
      g["expansions_mean"] = number_or_null(plans ? static_cast<double>(expansions) / static_cast<double>(plans) : std::nan(""));
      g["tracking_rmse_mean"] = number_or_null(rmse.mean());
      g["ticks_mean"] = number_or_null(ticks.mean());
      g["min_clearance_mean"] = number_or_null(clearance.mean());
      g["estimation_time_ms_per_tick_mean"] = number_or_null(est.mean());
      g["risk_time_ms_per_tick_mean"] = number_or_null(risk.mean());
      g["filter_faults"] = faults;
      groups.push_back(g);
    }
  }
  json configs = json::array();
  for (const auto& c : spec.configs)
    configs.push_back({{"index", c.index}, {"label", c.label}, {"overrides", c.overrides}});
  return {{"experiment", spec.name}, {"file", spec.file},   {"seed", spec.seed},
          {"trials", spec.trials},   {"version", version_string()}, {"digest", spec.digest},
          {"methods", spec.methods}, {"configs", configs},  {"groups", groups}};
}

namespace {
const json* find_group(const json& s, int config, const std::string& method) {
  for (const auto& g : s["groups"])
    if (g["config"]["index"].get<int>() == config && g["method"].get<std::string>() == method) return &g;
  return nullptr;
}

double num(const json& g, const char* key) {
  const json& v = g[key];
  return v.is_number() ? v.get<double>() : std::nan("");
}

std::string metric_cell(const json& g, const std::string& metric) {
  if (metric == "failure_rate") {
    const auto& ci = g["failure_rate_ci95"];
    return fixed(100 * num(g, "failure_rate"), 0) + " % [" + fixed(100 * ci[0].get<double>(), 0) + ", " +
           fixed(100 * ci[1].get<double>(), 0) + "]";
  }
  if (metric == "path_length_mean") {
    return fixed(num(g, "path_length_mean"), 1) + " ± " + fixed(num(g, "path_length_ci95_half"), 1);
  }
  const bool time = metric.find("time") != std::string::npos;
  return fixed(num(g, metric.c_str()), time ? 3 : 1);
}

std::string paper_cell(const json& v, const std::string& metric) {
  if (!v.is_number()) return "–";
  if (metric == "failure_rate") return fixed(100 * v.get<double>(), 0) + " %";
  return fixed(v.get<double>(), metric.find("time") != std::string::npos ? 2 : 1);
}
}  // namespace

std::string summary_markdown(const ExperimentSpec& spec, const json& s) {
  std::string md = "# " + spec.name + "\n\n";
  md += "seed " + std::to_string(spec.seed) + ", " + std::to_string(spec.trials) +
        " trials per configuration, version " + version_string() + "\n\n";
  for (const auto& tab : spec.tables) {
    md += "## " + tab.title + "\n\n| configuration |";
    std::string sep = "|---|";
    for (const auto& m : spec.methods) {
      md += " " + m + " |";
      sep += "---|";
      if (tab.paper.contains(m)) {
        md += " " + m + " (paper) |";
        sep += "---|";
      }
    }
    md += "\n" + sep + "\n";
    for (size_t c = 0; c < tab.configs.size(); ++c) {
      const int ci = tab.configs[c];
      md += "| " + spec.configs[static_cast<size_t>(ci)].label + " |";
      for (const auto& m : spec.methods) {
        const json* g = find_group(s, ci, m);
        md += " " + (g ? metric_cell(*g, tab.metric) : std::string("–")) + " |";
        if (tab.paper.contains(m)) md += " " + paper_cell(tab.paper[m][c], tab.metric) + " |";
      }
      md += "\n";
    }
    md += "\n";
  }
  md += "## Every configuration\n\n";
  md += "Failure rate with its Wilson 95 % interval; path length over successful trials "
        "(mean ± 95 % half-width); planning time per call (mean and median, ms); expansions per "
        "call; tracking RMSE of the current estimates (cells).\n\n";
  for (const auto& cfg : spec.configs) {
    md += "### " + cfg.label + "\n\n";
    md += "| method | trials | failure rate | failures | path length | plan ms (mean) | plan ms (median) | plans/trial | expansions/call | tracking RMSE |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& m : spec.methods) {
      const json* g = find_group(s, cfg.index, m);
      if (!g) continue;
      std::string fails;
      for (auto it = (*g)["failures"].begin(); it != (*g)["failures"].end(); ++it)
        fails += (fails.empty() ? "" : ", ") + it.key() + " " + std::to_string(it.value().get<long long>());
      md += "| " + m + " | " + std::to_string((*g)["trials"].get<long long>()) + " | " +
            metric_cell(*g, "failure_rate") + " | " + (fails.empty() ? "–" : fails) + " | " +
            metric_cell(*g, "path_length_mean") + " | " + fixed(num(*g, "planning_time_ms_mean"), 3) +
            " | " + fixed(num(*g, "planning_time_ms_median"), 3) + " | " + fixed(num(*g, "plans_mean"), 1) +
            " | " + fixed(num(*g, "expansions_mean"), 1) + " | " + fixed(num(*g, "tracking_rmse_mean"), 3) +
            " |\n";
    }
    md += "\n";
  }
  return md;
}

}  // namespace foresight::experiments
