#include "experiments/report/figures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <set>

#include "core/chi2.hpp"
#include "core/error.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/report/charts.hpp"
#include "experiments/analysis/format.hpp"
#include "experiments/spec/spec.hpp"

namespace fs = std::filesystem;

namespace foresight::experiments {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const FigureSize kDefault{520, 300};

double num(const json& g, const std::string& key) {
  if (!g.is_object() || !g.contains(key)) return kNaN;
  const json& v = g[key];
  return v.is_number() ? v.get<double>() : kNaN;
}

std::pair<double, double> interval(const json& g, const std::string& key) {
  const std::string ci = key + "_ci95";
  if (g.contains(ci) && g[ci].is_array() && g[ci].size() == 2 && g[ci][0].is_number() && g[ci][1].is_number())
    return {g[ci][0].get<double>(), g[ci][1].get<double>()};
  if (key == "path_length_mean") {
    const double m = num(g, key), h = num(g, "path_length_ci95_half");
    if (std::isfinite(h)) return {m - h, m + h};
  }
  return {kNaN, kNaN};
}

// The summary's groups by (configuration label, method).
struct Groups {
  std::map<std::pair<std::string, std::string>, json> by;
  const json* find(const std::string& config, const std::string& method) const {
    const auto it = by.find({config, method});
    return it == by.end() ? nullptr : &it->second;
  }
};

struct Metric {
  const char* key;
  const char* name;   // the figure's name
  const char* title;
  double scale;
  bool time;
};
const Metric kMetrics[] = {
    {"failure_rate", "failure-rate", "Failure rate, %", 100, false},
    {"planning_time_ms_mean", "planning-time", "Planning time per call (mean)", 1, true},
    {"path_length_mean", "path-length", "Path length (successful trials), cells", 1, false}};

Series metric_series(const Groups& groups, const std::string& method, const std::vector<std::string>& configs,
                     const Metric& m) {
  Series s{method, {}, {}, {}};
  for (const auto& c : configs) {
    const json* g = groups.find(c, method);
    const double v = g ? num(*g, m.key) : kNaN;
    const auto ci = g ? interval(*g, m.key) : std::pair{kNaN, kNaN};
    s.y.push_back(v * m.scale);
    s.lo.push_back(ci.first * m.scale);
    s.hi.push_back(ci.second * m.scale);
  }
  return s;
}

// Wider figures for many categories.
FigureSize wide(size_t categories, size_t series) {
  return {std::max(kDefault.width, 90.0 + static_cast<double>(categories * std::max<size_t>(series, 2)) * 16.0),
          kDefault.height};
}

const std::vector<std::string> kReasonColors = {"#d55e00", "#e69f00", "#cc79a7", "#56b4e9", "#999999",
                                                "#000000", "#f0e442", "#009e73"};

void planning_figures(const json& s, const fs::path& db, std::vector<Figure>& out) {
  auto methods = std::make_shared<std::vector<std::string>>();
  for (const auto& m : s.value("methods", json::array())) methods->push_back(m.get<std::string>());
  auto configs = std::make_shared<std::vector<std::string>>();
  std::vector<json> overrides;
  for (const auto& c : s.value("configs", json::array())) {
    configs->push_back(c.value("label", ""));
    overrides.push_back(c.value("overrides", json::object()));
  }
  if (methods->empty() || configs->empty()) return;
  auto groups = std::make_shared<Groups>();
  for (const auto& g : s["groups"])
    if (g.contains("config") && g["config"].is_object())
      groups->by[{g["config"].value("label", ""), g.value("method", "")}] = g;

  const std::string per_config = "Per configuration";
  for (const auto& m : kMetrics) {
    out.push_back({m.name, per_config,
                   std::string(m.title) + " per configuration and method; whiskers: 95 % intervals (" +
                       (m.scale == 100 ? "Wilson" : "bootstrap over trials") + ").",
                   wide(configs->size(), methods->size()), [=](Canvas& c, FigureSize size) {
                     std::vector<Series> series;
                     for (const auto& meth : *methods) series.push_back(metric_series(*groups, meth, *configs, m));
                     dot_chart(c, size, {m.title, "configuration", m.title, m.time}, *configs, series,
                               m.scale == 100 ? LogScale::Never : LogScale::Auto);
                   }});
  }

  // Calibration (summary.json "calibration", experiments/episode/calibration.hpp):
  // per method with probability layers, the realised collision frequency of
  // checked plans (Wilson whiskers) beside the mean predicted risk and the
  // requested bound: a method that promises 5 % and collides 20 % shows it.
  auto calibrated = std::make_shared<std::vector<std::pair<std::string, json>>>();
  for (const auto& c : *configs)
    for (const auto& meth : *methods)
      if (const json* g = groups->find(c, meth); g && g->contains("calibration")) {
        const json& cal = (*g)["calibration"];
        if (std::isfinite(num(cal, "predicted_mean")) && std::isfinite(num(cal, "realised")))
          calibrated->push_back({configs->size() > 1 ? meth + " (" + c + ")" : meth, cal});
      }
  if (!calibrated->empty()) {
    out.push_back({"calibration", "Calibration",
                   "Plans checked against the true future (one per H + 1 ticks): the realised collision "
                   "frequency with its Wilson 95 % interval, the mean predicted risk (Boole's bound over the "
                   "plan's occupancy probabilities) and, for risk-bounded planners, the requested bound; in %.",
                   wide(calibrated->size(), 3), [=](Canvas& c, FigureSize size) {
                     std::vector<std::string> cats;
                     Series realised{"realised", {}, {}, {}}, predicted{"predicted", {}, {}, {}},
                         requested{"requested bound", {}, {}, {}};
                     for (const auto& [label, cal] : *calibrated) {
                       cats.push_back(label);
                       const auto ci = interval(cal, "realised");
                       realised.y.push_back(100 * num(cal, "realised"));
                       realised.lo.push_back(100 * ci.first);
                       realised.hi.push_back(100 * ci.second);
                       for (Series* ser : {&predicted, &requested}) {
                         const double v = 100 * num(cal, ser == &predicted ? "predicted_mean" : "requested");
                         ser->y.push_back(v);
                         ser->lo.push_back(kNaN);
                         ser->hi.push_back(kNaN);
                       }
                     }
                     dot_chart(c, size, {"Requested, predicted and realised risk", "method", "risk per plan, %"},
                               cats, {realised, predicted, requested}, LogScale::Auto);
                   }});
  }

  // Per-trial and per-call data of results.db.
  std::error_code ec;
  if (fs::is_regular_file(db, ec)) {
    auto rows = std::make_shared<std::vector<TrialResult>>(read_trials(db.string()));
    std::map<std::string, int> config_of;  // label -> index
    for (const auto& c : s.value("configs", json::array())) config_of[c.value("label", "")] = c.value("index", 0);
    const size_t nc = configs->size(), nm = methods->size();
    const std::string dist = "Distributions";
    out.push_back({"planning-time-box", dist,
                   "Every planning call's time (plan_times_ms) per configuration and method: box from the lower "
                   "to the upper quartile, the median, whiskers to 1.5 IQR, points beyond.",
                   wide(nc, nm), [=](Canvas& c, FigureSize size) {
                     std::vector<Sample> samples;
                     for (size_t m = 0; m < nm; ++m) {
                       Sample sm{(*methods)[m], std::vector<std::vector<double>>(nc)};
                       for (const auto& r : *rows)
                         if (r.method == static_cast<int>(m) && r.config >= 0 && static_cast<size_t>(r.config) < nc)
                           for (float t : r.plan_times_ms) sm.values[static_cast<size_t>(r.config)].push_back(t);
                       samples.push_back(std::move(sm));
                     }
                     box_chart(c, size, {"Planning time per call", "configuration", "time per call", true}, *configs,
                               samples);
                   }});
    out.push_back({"planning-time-ecdf", dist,
                   "Empirical CDF of every planning call's time per method, all configurations pooled.", kDefault,
                   [=](Canvas& c, FigureSize size) {
                     std::vector<Sample> samples;
                     for (size_t m = 0; m < nm; ++m) {
                       Sample sm{(*methods)[m], {{}}};
                       for (const auto& r : *rows)
                         if (r.method == static_cast<int>(m))
                           for (float t : r.plan_times_ms) sm.values[0].push_back(t);
                       samples.push_back(std::move(sm));
                     }
                     ecdf_chart(c, size, {"Planning time per call: ECDF", "time per call", "calls at most x", true},
                                samples);
                   }});
    out.push_back({"clearance-box", dist,
                   "The closest true obstacle to the robot in each trial (min_clearance, cells), per configuration "
                   "and method.",
                   wide(nc, nm), [=](Canvas& c, FigureSize size) {
                     std::vector<Sample> samples;
                     for (size_t m = 0; m < nm; ++m) {
                       Sample sm{(*methods)[m], std::vector<std::vector<double>>(nc)};
                       for (const auto& r : *rows)
                         if (r.method == static_cast<int>(m) && r.config >= 0 && static_cast<size_t>(r.config) < nc)
                           sm.values[static_cast<size_t>(r.config)].push_back(r.min_clearance);
                       samples.push_back(std::move(sm));
                     }
                     box_chart(c, size, {"Minimum clearance per trial", "configuration", "clearance, cells", false},
                               *configs, samples, LogScale::Never);
                   }});
    const std::string outcomes = "Outcomes";
    out.push_back({"failure-reasons", outcomes,
                   "Failed trials by reason per method, in % of the method's trials over every configuration.",
                   kDefault, [=](Canvas& c, FigureSize size) {
                     std::vector<std::string> reasons;
                     std::vector<double> trials(nm, 0);
                     for (const auto& r : *rows) {
                       if (r.method < 0 || static_cast<size_t>(r.method) >= nm) continue;
                       trials[static_cast<size_t>(r.method)] += 1;
                       if (!r.success && std::find(reasons.begin(), reasons.end(), r.failure) == reasons.end())
                         reasons.push_back(r.failure);
                     }
                     std::sort(reasons.begin(), reasons.end());
                     std::vector<Stack> stacks;
                     for (size_t k = 0; k < reasons.size(); ++k) {
                       Stack st{reasons[k], kReasonColors[k % kReasonColors.size()], std::vector<double>(nm, 0)};
                       for (const auto& r : *rows)
                         if (!r.success && r.failure == reasons[k] && r.method >= 0 && static_cast<size_t>(r.method) < nm)
                           st.values[static_cast<size_t>(r.method)] += 100.0 / trials[static_cast<size_t>(r.method)];
                       stacks.push_back(std::move(st));
                     }
                     stacked_bars(c, size, {"Failures by reason", "method", "% of trials", false}, *methods, stacks);
                   }});
    out.push_back({"success-budget", outcomes,
                   "Trials that reached the goal with every planning call within the time budget, in % of the "
                   "method's trials over every configuration, against the budget.",
                   kDefault, [=](Canvas& c, FigureSize size) {
                     // Per trial: the slowest call (successes only); budgets log-spaced over their range.
                     std::vector<std::vector<double>> slowest(nm);
                     std::vector<double> trials(nm, 0);
                     double lo = std::numeric_limits<double>::infinity(), hi = 0;
                     for (const auto& r : *rows) {
                       if (r.method < 0 || static_cast<size_t>(r.method) >= nm) continue;
                       trials[static_cast<size_t>(r.method)] += 1;
                       if (!r.success) continue;
                       double mx = 0;
                       for (float t : r.plan_times_ms) mx = std::max(mx, static_cast<double>(t));
                       mx = std::max(mx, 1e-6);
                       slowest[static_cast<size_t>(r.method)].push_back(mx);
                       lo = std::min(lo, mx), hi = std::max(hi, mx);
                     }
                     if (!(hi > 0)) lo = 1e-3, hi = 1;
                     const double a = std::log10(lo) - 0.1, b = std::log10(std::max(hi, lo * 10)) + 0.1;
                     std::vector<double> x;
                     for (int i = 0; i <= 60; ++i) x.push_back(std::pow(10.0, a + (b - a) * i / 60.0));
                     std::vector<Series> series;
                     for (size_t m = 0; m < nm; ++m) {
                       Series sr{(*methods)[m], {}, {}, {}};
                       std::sort(slowest[m].begin(), slowest[m].end());
                       for (double budget : x) {
                         const auto k = std::upper_bound(slowest[m].begin(), slowest[m].end(), budget) - slowest[m].begin();
                         sr.y.push_back(trials[m] > 0 ? 100.0 * static_cast<double>(k) / trials[m] : kNaN);
                       }
                       series.push_back(std::move(sr));
                     }
                     LineChartOptions o;
                     o.log_x = LogScale::Always;
                     o.log_y = LogScale::Never;
                     o.steps = true;
                     o.markers = false;
                     line_chart(c, size, {"Success within a time budget per call", "time budget per planning call, ms",
                                          "% of trials", false},
                                x, series, o);
                   }});
  }

  // Metrics against each numeric sweep axis, the other overrides held at each of their combinations.
  std::set<std::string> params;
  for (const auto& o : overrides)
    for (auto it = o.begin(); it != o.end(); ++it)
      if (it.value().is_number()) params.insert(it.key());
  for (const auto& p : params) {
    std::map<std::string, std::vector<size_t>> by_rest;
    for (size_t c = 0; c < overrides.size(); ++c) {
      if (!overrides[c].contains(p) || !overrides[c][p].is_number()) continue;
      json rest = overrides[c];
      rest.erase(p);
      by_rest[rest.dump()].push_back(c);
    }
    const std::string name = axis_name(p, *methods);
    int k = 0;
    for (const auto& [rest, cs] : by_rest) {
      if (cs.size() < 2) continue;
      if (k >= 4) break;  // at most four combinations of the other axes
      std::vector<size_t> order = cs;
      std::sort(order.begin(), order.end(),
                [&](size_t a, size_t b) { return overrides[a][p].get<double>() < overrides[b][p].get<double>(); });
      auto x = std::make_shared<std::vector<double>>();
      auto labels = std::make_shared<std::vector<std::string>>();
      for (size_t c : order) {
        x->push_back(overrides[c][p].get<double>());
        labels->push_back((*configs)[c]);
      }
      std::string sub;
      const json r = json::parse(rest);
      for (auto it = r.begin(); it != r.end(); ++it)
        sub += (sub.empty() ? "" : ", ") + axis_name(it.key(), *methods) + " = " +
               (it.value().is_string() ? it.value().get<std::string>() : it.value().dump());
      for (const auto& m : kMetrics) {
        const std::string fname = "against-" + slug(name) + (k ? "-" + std::to_string(k) : "") + "-" + m.name;
        out.push_back({fname, "Against " + name,
                       std::string(m.title) + " against " + name + (sub.empty() ? "" : " (" + sub + ")") +
                           "; whiskers: 95 % intervals.",
                       kDefault, [=](Canvas& c, FigureSize size) {
                         std::vector<Series> series;
                         for (const auto& meth : *methods) series.push_back(metric_series(*groups, meth, *labels, m));
                         LineChartOptions o;
                         o.log_x = LogScale::Auto;
                         o.log_y = m.scale == 100 ? LogScale::Never : LogScale::Auto;
                         line_chart(c, size, {m.title + (sub.empty() ? "" : " · " + sub), name, m.title, m.time}, *x,
                                    series, o);
                       }});
      }
      ++k;
    }
  }
}

void tracking_figures(const json& s, std::vector<Figure>& out) {
  auto scenarios = std::make_shared<std::vector<std::string>>();
  auto filters = std::make_shared<std::vector<std::string>>();
  auto groups = std::make_shared<Groups>();
  for (const auto& g : s["groups"]) {
    const std::string sc = g.contains("config") ? g["config"].value("label", "") : "", f = g.value("method", "");
    if (std::find(scenarios->begin(), scenarios->end(), sc) == scenarios->end()) scenarios->push_back(sc);
    if (std::find(filters->begin(), filters->end(), f) == filters->end()) filters->push_back(f);
    groups->by[{sc, f}] = g;
  }
  const int runs = s.value("trials", 1);
  for (const auto& sc : *scenarios) {
    out.push_back({"tracking-rmse-" + slug(sc), "Tracking: error against prediction horizon",
                   sc + ": position RMSE of the current estimate (k = 0) and of k-step predictions; whiskers at k = 0 "
                        "and 10: 95 % intervals over runs.",
                   kDefault, [=](Canvas& c, FigureSize size) {
                     std::vector<Series> series;
                     for (const auto& f : *filters) {
                       const json* g = groups->find(sc, f);
                       Series ser{f, {}, {}, {}};
                       if (g && num(*g, "trials") > 0) {
                         const double r0 = num(*g, "rmse_mean"), r10 = num(*g, "pred_rmse_10_mean");
                         const double h0 = num(*g, "rmse_ci95_half"), h10 = num(*g, "pred_rmse_10_ci95_half");
                         ser.y = {r0, num(*g, "pred_rmse_1_mean"), num(*g, "pred_rmse_5_mean"), r10};
                         ser.lo = {r0 - h0, kNaN, kNaN, r10 - h10};
                         ser.hi = {r0 + h0, kNaN, kNaN, r10 + h10};
                       }
                       series.push_back(ser);
                     }
                     line_chart(c, size, {sc + ": RMSE against horizon", "prediction horizon k, steps", "RMSE, cells"},
                                {0, 1, 5, 10}, series);
                   }});
    bool has_series = false;
    for (const auto& f : *filters) {
      const json* g = groups->find(sc, f);
      has_series = has_series || (g && g->contains("error_by_step") && (*g)["error_by_step"].is_array());
    }
    if (!has_series) continue;
    for (const bool nees : {false, true}) {
      const char* key = nees ? "nees_by_step" : "error_by_step";
      out.push_back(
          {std::string(nees ? "tracking-nees-" : "tracking-error-") + slug(sc), "Tracking: against time",
           sc + (nees ? ": NEES of (p, v) at each step, mean over runs; green: the 95 % band of that mean for a "
                        "consistent filter (chi-square with 4 x runs degrees of freedom, divided by the runs)."
                      : ": position error of the current estimate at each step, root mean square over runs."),
           kDefault, [=](Canvas& c, FigureSize size) {
             std::vector<Series> series;
             size_t steps = 0;
             for (const auto& f : *filters) {
               const json* g = groups->find(sc, f);
               Series ser{f, {}, {}, {}};
               if (g && g->contains(key) && (*g)[key].is_array())
                 for (const auto& v : (*g)[key]) ser.y.push_back(v.is_number() ? v.get<double>() : kNaN);
               steps = std::max(steps, ser.y.size());
               series.push_back(ser);
             }
             std::vector<double> x;
             for (size_t i = 0; i < steps; ++i) x.push_back(static_cast<double>(i));
             LineChartOptions o;
             o.markers = false;
             if (nees) o.band = {chi2_quantile(0.025, 4 * runs) / runs, chi2_quantile(0.975, 4 * runs) / runs};
             line_chart(c, size,
                        {sc + (nees ? ": NEES against time" : ": error against time"), "time step",
                         nees ? "mean NEES" : "RMS position error, cells"},
                        x, series, o);
           }});
    }
  }
  const std::string cons = "Tracking: consistency and cost";
  out.push_back({"tracking-nees", cons,
                 "Mean NEES of (p, v) per run by scenario; green: the 95 % chi-square band of one step's NEES "
                 "(4 dof); a consistent filter's mean lies near 4.",
                 kDefault, [=](Canvas& c, FigureSize size) {
                   std::vector<double> x;
                   for (size_t i = 0; i < scenarios->size(); ++i) x.push_back(static_cast<double>(i));
                   std::vector<Series> series;
                   for (const auto& f : *filters) {
                     Series n{f, {}, {}, {}};
                     for (const auto& sc : *scenarios) {
                       const json* g = groups->find(sc, f);
                       n.y.push_back(g ? num(*g, "nees_mean") : kNaN);
                     }
                     series.push_back(n);
                   }
                   LineChartOptions o;
                   o.band = {chi2_quantile(0.025, 4), chi2_quantile(0.975, 4)};
                   o.xlabels = *scenarios;
                   line_chart(c, size, {"NEES by scenario", "scenario", "mean NEES"}, x, series, o);
                 }});
  out.push_back({"tracking-step-time", cons, "Median time per predict + update by scenario and filter.", kDefault,
                 [=](Canvas& c, FigureSize size) {
                   std::vector<Series> series;
                   for (const auto& f : *filters) {
                     Series u{f, {}, {}, {}};
                     for (const auto& sc : *scenarios) {
                       const json* g = groups->find(sc, f);
                       u.y.push_back(g ? num(*g, "step_us_median") / 1000.0 : kNaN);
                     }
                     series.push_back(u);
                   }
                   dot_chart(c, size, {"Time per update (median)", "scenario", "time per update", true}, *scenarios,
                             series);
                 }});
}

}  // namespace

std::string slug(const std::string& text) {
  std::string s;
  for (unsigned char ch : text) {
    if (std::isalnum(ch)) s += static_cast<char>(std::tolower(ch));
    else if (!s.empty() && s.back() != '-') s += '-';
  }
  while (!s.empty() && s.back() == '-') s.pop_back();
  return s.empty() ? "x" : s;
}

std::string axis_name(const std::string& pointer, const std::vector<std::string>& methods) {
  std::vector<std::string> tokens;
  size_t at = 1;
  while (at <= pointer.size() && !pointer.empty()) {
    const size_t next = pointer.find('/', at);
    tokens.push_back(pointer.substr(at, next == std::string::npos ? std::string::npos : next - at));
    if (next == std::string::npos) break;
    at = next + 1;
  }
  std::string out;
  for (size_t i = 0; i < tokens.size(); ++i) {
    std::string t = tokens[i];
    if (i == 0 && tokens.size() > 2 && t != "methods") continue;  // "/world/..." -> "..."
    if (t == "methods" && i + 1 < tokens.size()) {
      const std::string& idx = tokens[i + 1];
      const bool digits = !idx.empty() && std::all_of(idx.begin(), idx.end(), ::isdigit);
      if (digits && std::stoul(idx) < methods.size()) t = methods[std::stoul(idx)];
      else t = "method " + idx;
      ++i;
    }
    for (char& ch : t)
      if (ch == '_') ch = ' ';
    out += (out.empty() ? "" : " ") + t;
  }
  return out.empty() ? pointer : out;
}

std::vector<Figure> report_figures(const std::string& dir) {
  const fs::path d = dir, sj = d / "summary.json";
  std::error_code ec;
  if (!fs::is_directory(d, ec)) throw InputError(dir, "not a results directory");
  if (!fs::exists(sj, ec)) throw InputError(sj.string(), "missing: run 'foresight run' (or 'foresight summary') first");
  const json s = read_json_file(sj.string());
  if (!s.is_object() || !s.contains("groups") || !s["groups"].is_array())
    throw InputError(sj.string() + ": /groups", "expected a summary with a list of groups");
  std::vector<Figure> out;
  const std::string kind = s.value("kind", "");
  if (kind == "tracking") tracking_figures(s, out);
  else if (kind.empty()) planning_figures(s, d / "results.db", out);
  return out;
}

}  // namespace foresight::experiments
