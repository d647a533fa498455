#include "experiments/analysis/summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "core/escape.hpp"
#include "core/random.hpp"
#include "experiments/version.hpp"
#include "experiments/analysis/format.hpp"

namespace foresight::experiments {

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

double requested_risk_bound(const MethodSpec& method) {
  for (const json* part : {&method.planner, &method.risk})
    if (part->is_object())
      for (const char* key : {"bound", "risk_bound"})
        if (part->contains(key) && (*part)[key].is_number()) return (*part)[key].get<double>();
  return std::nan("");
}

const std::vector<std::string>& bootstrap_metrics() {
  static const std::vector<std::string> m = {"path_length_mean", "planning_time_ms_mean",
                                             "planning_time_ms_total_mean", "plans_mean",
                                             "expansions_mean", "tracking_rmse_mean", "ticks_mean"};
  return m;
}

namespace {

// One trial's numerator and denominator of each bootstrap metric, in bootstrap_metrics() order.
void add_ratio_terms(std::vector<RatioSample>& s, const TrialResult& r) {
  const bool rmse = std::isfinite(r.tracking_rmse);
  const double plans = static_cast<double>(r.plans);
  const double terms[7][2] = {{r.success ? r.path_length : 0.0, r.success ? 1.0 : 0.0},
                              {r.planning_time_ms_total, plans},
                              {r.planning_time_ms_total, 1.0},
                              {plans, 1.0},
                              {static_cast<double>(r.expansions_total), plans},
                              {rmse ? r.tracking_rmse : 0.0, rmse ? 1.0 : 0.0},
                              {static_cast<double>(r.ticks), 1.0}};
  for (size_t k = 0; k < 7; ++k) {
    s[k].num.push_back(terms[k][0]);
    s[k].den.push_back(terms[k][1]);
  }
}

json wilcoxon_json(const std::vector<double>& d) {
  const Wilcoxon w = wilcoxon_signed_rank(d);
  const bool none = w.n == 0;
  return {{"n", w.n},
          {"n_nonzero", w.n_nonzero},
          {"median_diff", number_or_null(w.median_diff)},
          {"statistic", none ? json(nullptr) : json(w.w_plus)},
          {"p", number_or_null(w.p)},
          {"p_holm", nullptr},
          {"exact", w.exact},
          {"rank_biserial", none ? json(nullptr) : json(w.rank_biserial)}};
}

// Every pair of methods of every configuration, paired by trial index.
json compare_methods(const ExperimentSpec& spec, const std::vector<TrialResult>& results) {
  const size_t nm = spec.methods.size();
  // by[config][method][trial]
  std::vector<std::vector<std::vector<const TrialResult*>>> by(
      spec.configs.size(), std::vector<std::vector<const TrialResult*>>(
                               nm, std::vector<const TrialResult*>(static_cast<size_t>(spec.trials), nullptr)));
  for (const auto& r : results)
    if (r.config >= 0 && static_cast<size_t>(r.config) < by.size() && r.method >= 0 &&
        static_cast<size_t>(r.method) < nm && r.trial >= 0 && r.trial < spec.trials)
      by[static_cast<size_t>(r.config)][static_cast<size_t>(r.method)][static_cast<size_t>(r.trial)] = &r;
  json out = json::array();
  for (const auto& cfg : spec.configs) {
    const auto& trials = by[static_cast<size_t>(cfg.index)];
    for (size_t a = 0; a < nm; ++a)
      for (size_t b = a + 1; b < nm; ++b) {
        long long n = 0, a_only = 0, b_only = 0;
        std::vector<double> dt, dl;
        for (size_t t = 0; t < static_cast<size_t>(spec.trials); ++t) {
          const TrialResult* ra = trials[a][t];
          const TrialResult* rb = trials[b][t];
          if (!ra || !rb) continue;
          ++n;
          if (!ra->success && rb->success) ++a_only;
          if (ra->success && !rb->success) ++b_only;
          if (ra->plans > 0 && rb->plans > 0)
            dt.push_back(ra->planning_time_ms_total / static_cast<double>(ra->plans) -
                         rb->planning_time_ms_total / static_cast<double>(rb->plans));
          if (ra->success && rb->success) dl.push_back(ra->path_length - rb->path_length);
        }
        const McNemar mc = mcnemar(a_only, b_only);
        json c;
        c["config"] = cfg.index;
        c["a"] = spec.methods[a];
        c["b"] = spec.methods[b];
        c["failure"] = {{"n", n},
                        {"a_only", a_only},
                        {"b_only", b_only},
                        {"p", n ? json(mc.p) : json(nullptr)},
                        {"p_holm", nullptr},
                        {"odds_ratio", mc.odds_ratio ? json(*mc.odds_ratio) : json(nullptr)}};
        c["planning_time_ms"] = wilcoxon_json(dt);
        c["path_length"] = wilcoxon_json(dl);
        out.push_back(std::move(c));
      }
  }
  // Holm across the experiment, one family per metric.
  for (const char* key : {"failure", "planning_time_ms", "path_length"}) {
    std::vector<double> p;
    for (const auto& c : out) p.push_back(c[key]["p"].is_number() ? c[key]["p"].get<double>() : std::nan(""));
    const auto adj = holm(p);
    for (size_t i = 0; i < out.size(); ++i) out[i][key]["p_holm"] = number_or_null(adj[i]);
  }
  return out;
}

}  // namespace

json summarize(const ExperimentSpec& spec, const std::vector<TrialResult>& results) {
  json groups = json::array();
  for (const auto& cfg : spec.configs) {
    for (size_t m = 0; m < spec.methods.size(); ++m) {
      std::vector<RatioSample> boot(bootstrap_metrics().size());
      long long trials = 0, successes = 0, plans = 0, expansions = 0, faults = 0;
      double plan_time = 0;
      std::map<std::string, long long> failures;
      Moments path, rmse, ticks, plan_total, plans_per, clearance, est, risk;
      Moments filter_t, forecast_t, plan_t, tick_t, collisions, fallback;
      long long collided = 0, checks = 0, check_hits = 0;
      double predicted = 0.0;
      long long predicted_checks = 0;
      std::vector<float> calls;
      for (const auto& r : results) {
        if (r.config != cfg.index || r.method != static_cast<int>(m)) continue;
        ++trials;
        add_ratio_terms(boot, r);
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
        const double per = r.ticks > 0 ? 1.0 / r.ticks : std::nan("");
        filter_t.add(r.filter_time_ms * per);
        forecast_t.add(r.forecast_time_ms * per);
        plan_t.add(r.planning_time_ms_total * per);
        tick_t.add((r.filter_time_ms + r.forecast_time_ms + r.risk_time_ms + r.planning_time_ms_total) * per);
        collisions.add(static_cast<double>(r.collisions));
        fallback.add(static_cast<double>(r.fallback_ticks));
        if (r.collisions > 0) ++collided;
        checks += r.risk_checks;
        check_hits += r.risk_check_hits;
        if (std::isfinite(r.risk_check_predicted)) {
          predicted += r.risk_check_predicted;
          predicted_checks += r.risk_checks;
        }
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
      g["filter_time_ms_per_tick_mean"] = number_or_null(filter_t.mean());
      g["forecast_time_ms_per_tick_mean"] = number_or_null(forecast_t.mean());
      g["planning_time_ms_per_tick_mean"] = number_or_null(plan_t.mean());
      g["tick_time_ms_mean"] = number_or_null(tick_t.mean());
      g["collisions_mean"] = number_or_null(collisions.mean());
      g["collision_trials"] = collided;
      const auto cc = wilson95(collided, trials);
      g["collision_rate"] = trials ? static_cast<double>(collided) / static_cast<double>(trials) : 0.0;
      g["collision_rate_ci95"] = {cc.first, cc.second};
      g["fallback_ticks_mean"] = number_or_null(fallback.mean());
      // Calibration (experiments/episode/calibration.hpp): plans checked against the truth.
      const MethodSpec& method_spec = cfg.methods[m];
      const double bound = requested_risk_bound(method_spec);
      const auto pc = wilson95(check_hits, checks);
      g["calibration"] = {
          {"requested", number_or_null(bound)},
          {"checks", checks},
          {"hits", check_hits},
          {"realised", checks ? json(static_cast<double>(check_hits) / static_cast<double>(checks)) : json(nullptr)},
          {"realised_ci95", checks ? json{pc.first, pc.second} : json(nullptr)},
          {"predicted_mean", predicted_checks ? json(predicted / static_cast<double>(predicted_checks)) : json(nullptr)},
          {"within_bound", std::isfinite(bound) && checks ? json(pc.first <= bound) : json(nullptr)}};
      g["filter_faults"] = faults;
      const auto cis = bootstrap_ratio_ci95(
          boot, kBootstrapReplicates,
          derive_seed(spec.seed, static_cast<std::uint64_t>(cfg.index), m, "bootstrap"));
      for (size_t k = 0; k < cis.size(); ++k)
        g[bootstrap_metrics()[k] + "_ci95"] =
            std::isfinite(cis[k].first) ? json{cis[k].first, cis[k].second} : json(nullptr);
      groups.push_back(g);
    }
  }
  json configs = json::array();
  for (const auto& c : spec.configs)
    configs.push_back({{"index", c.index}, {"label", c.label}, {"overrides", c.overrides}});
  return {{"experiment", spec.name}, {"file", spec.file},   {"seed", spec.seed},
          {"trials", spec.trials},   {"version", version_string()}, {"digest", spec.digest},
          {"methods", spec.methods}, {"configs", configs},  {"groups", groups},
          {"comparisons", compare_methods(spec, results)}};
}

namespace {
// The summary's groups by (configuration index, method), built once per
// table set: a scan of every group per lookup made the markdown quadratic
// in configurations x methods (89 s for 10 000 configurations).
class GroupIndex {
 public:
  explicit GroupIndex(const json& s) {
    for (const auto& g : s["groups"])
      at_.emplace(std::make_pair(g["config"]["index"].get<int>(), g["method"].get<std::string>()), &g);
  }
  const json* find(int config, const std::string& method) const {
    const auto it = at_.find({config, method});
    return it == at_.end() ? nullptr : it->second;
  }

 private:
  std::map<std::pair<int, std::string>, const json*> at_;
};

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

// "mean [lo, hi]" with the bootstrap interval when there is one.
std::string with_ci(const json& g, const std::string& metric, int digits) {
  std::string cell = fixed(num(g, metric.c_str()), digits);
  const auto it = g.find(metric + "_ci95");
  if (it != g.end() && it->is_array() && it->size() == 2)
    cell += " [" + fixed((*it)[0].get<double>(), digits) + ", " + fixed((*it)[1].get<double>(), digits) + "]";
  return cell;
}

// A time in ms with its bootstrap interval, all in the mean's unit: "12.3 [11.0, 13.9] µs".
std::string time_ci(const json& g, const std::string& metric) {
  const double v = num(g, metric.c_str());
  if (!std::isfinite(v)) return "–";
  const TimeUnit u = time_unit(v);
  std::string cell = sig(v / u.ms, 3);
  const auto it = g.find(metric + "_ci95");
  if (it != g.end() && it->is_array() && it->size() == 2 && (*it)[0].is_number() && (*it)[1].is_number())
    cell += " [" + sig((*it)[0].get<double>() / u.ms, 3) + ", " + sig((*it)[1].get<double>() / u.ms, 3) + "]";
  return cell + " " + u.name;
}

bool significant(const json& test) {
  return test["p_holm"].is_number() && test["p_holm"].get<double>() < 0.05;
}

std::string pvalue(const json& p) {
  if (!p.is_number()) return "–";
  const double v = p.get<double>();
  if (v < 0.001) return "< 0.001";
  return fixed(v, 3);
}

std::string paper_cell(const json& v, const std::string& metric) {
  if (!v.is_number()) return "–";
  if (metric == "failure_rate") return fixed(100 * v.get<double>(), 0) + " %";
  return fixed(v.get<double>(), metric.find("time") != std::string::npos ? 2 : 1);
}
}  // namespace

std::string calibration_markdown(const ExperimentSpec& spec, const json& s) {
  const GroupIndex groups(s);
  std::string rows;
  for (const auto& cfg : spec.configs)
    for (const auto& m : spec.methods) {
      const json* g = groups.find(cfg.index, m);
      if (!g || !g->contains("calibration")) continue;
      const json& c = (*g)["calibration"];
      if (!c["requested"].is_number() && !c["predicted_mean"].is_number()) continue;
      const auto& ci = c["realised_ci95"];
      rows += "| " + cfg.label + " | " + m + " | " +
              (c["requested"].is_number() ? fixed(c["requested"].get<double>(), 3) : "–") + " | " +
              (c["predicted_mean"].is_number() ? fixed(c["predicted_mean"].get<double>(), 4) : "–") + " | " +
              std::to_string(c["checks"].get<long long>()) + " | " + std::to_string(c["hits"].get<long long>()) +
              " | " + (c["realised"].is_number() ? fixed(c["realised"].get<double>(), 4) : "–") + " [" +
              (ci.is_array() ? fixed(ci[0].get<double>(), 4) + ", " + fixed(ci[1].get<double>(), 4) : "–") +
              "] | " +
              (c["within_bound"].is_boolean() ? (c["within_bound"].get<bool>() ? "yes" : "**no**") : "–") + " |\n";
    }
  if (rows.empty()) return "";
  return "## Calibration\n\nPlans checked against the true future over their forecast window (one plan per "
         "non-overlapping window of H + 1 ticks, experiments/episode/calibration.hpp): the requested "
         "path-risk bound, the mean predicted risk of the checked plans (Boole's bound over the occupancy "
         "probabilities), and the realised collision frequency with its Wilson 95 % interval. The bound "
         "is met when the interval's lower end does not exceed it.\n\n"
         "| configuration | method | requested | predicted | checks | collided | realised [95 %] | bound met |\n"
         "|---|---|---|---|---|---|---|---|\n" + rows + "\n";
}

std::string summary_markdown(const ExperimentSpec& spec, const json& s) {
  const GroupIndex groups(s);
  std::string md = "# " + spec.name + "\n\n";
  md += "seed " + std::to_string(spec.seed) + ", " + std::to_string(spec.trials) +
        " trials per configuration, version " + version_string() + "\n\n";
  for (const auto& tab : spec.tables) {
    // Beside a planning-time metric, the whole tick (filter, forecast, risk build and plan).
    const bool tick_column = tab.metric.rfind("planning_time", 0) == 0;
    md += "## " + tab.title + "\n\n| configuration |";
    std::string sep = "|---|";
    for (const auto& m : spec.methods) {
      md += " " + markdown_cell(m) + " |";
      sep += "---|";
      if (tab.paper.contains(m)) {
        md += " " + markdown_cell(m) + " (paper) |";
        sep += "---|";
      }
      if (tick_column) {
        md += " " + m + " whole tick |";
        sep += "---|";
      }
    }
    md += "\n" + sep + "\n";
    for (size_t c = 0; c < tab.configs.size(); ++c) {
      const int ci = tab.configs[c];
      md += "| " + markdown_cell(spec.configs[static_cast<size_t>(ci)].label) + " |";
      for (const auto& m : spec.methods) {
        const json* g = groups.find(ci, m);
        md += " " + (g ? metric_cell(*g, tab.metric) : std::string("–")) + " |";
        if (tab.paper.contains(m)) md += " " + paper_cell(tab.paper[m][c], tab.metric) + " |";
        if (tick_column) md += " " + (g ? fixed(num(*g, "tick_time_ms_mean"), 3) : std::string("–")) + " |";
      }
      md += "\n";
    }
    md += "\n";
  }
  md += "## Every configuration\n\n";
  md += "Failure rate with its Wilson 95 % interval; path length over successful trials, planning "
        "time per call (ms), plans per trial, expansions per call and tracking RMSE of the current "
        "estimates (cells), each mean with its bootstrap 95 % interval; median planning time per "
        "call. The last column names, per method, the methods it beat in a paired test over the same "
        "trials (McNemar on the per-trial failures, Wilcoxon signed-rank on the per-trial "
        "differences of planning time per call and of path length) that is significant after "
        "Holm's adjustment (p_holm < 0.05); the tests are listed under each table (†).\n\n";
  const json none = json::array();
  const json& comps = s.contains("comparisons") ? s["comparisons"] : none;
  for (const auto& cfg : spec.configs) {
    // Significant pairs of this configuration: (column, better method) marks and footnotes.
    std::map<std::string, std::vector<std::string>> wins;  // method -> "fewer failures than B", ...
    std::string notes;
    for (const auto& c : comps) {
      if (c["config"].get<int>() != cfg.index) continue;
      const std::string a = c["a"].get<std::string>(), b = c["b"].get<std::string>();
      const json& f = c["failure"];
      if (significant(f)) {
        const bool a_better = f["a_only"].get<long long>() < f["b_only"].get<long long>();
        wins[a_better ? a : b].push_back("fewer failures than " + (a_better ? b : a));
        notes += "- failure rate: " + (a_better ? a : b) + " < " + (a_better ? b : a) +
                 " (McNemar: " + std::to_string(f["a_only"].get<long long>()) + " trials only " + a +
                 " failed, " + std::to_string(f["b_only"].get<long long>()) + " only " + b +
                 "; p = " + pvalue(f["p"]) + ", p_holm = " + pvalue(f["p_holm"]) +
                 ", odds ratio " + (f["odds_ratio"].is_number() ? fixed(f["odds_ratio"].get<double>(), 2) : "–") +
                 ")\n";
      }
      for (const char* key : {"path_length", "planning_time_ms"}) {
        const json& w = c[key];
        if (!significant(w)) continue;
        const double r = w["rank_biserial"].get<double>();
        const bool a_better = r < 0;
        wins[a_better ? a : b].push_back(std::string(key == std::string("path_length") ? "shorter paths than "
                                                                                        : "faster calls than ") +
                                         (a_better ? b : a));
        notes += std::string("- ") + (key == std::string("path_length") ? "path length" : "planning time") +
                 ": " + (a_better ? a : b) + " < " + (a_better ? b : a) + " (Wilcoxon, " +
                 std::to_string(w["n"].get<long long>()) + " pairs, median difference " + a + " − " + b +
                 " = " + fixed(num(w, "median_diff"), 3) + ", p = " + pvalue(w["p"]) + ", p_holm = " +
                 pvalue(w["p_holm"]) + ", rank-biserial r = " + fixed(r, 2) + ")\n";
      }
    }
    auto won = [&](const std::string& m) {
      std::string w;
      for (const auto& x : wins[m]) w += (w.empty() ? "" : "; ") + x;
      return w.empty() ? std::string("–") : w + " †";
    };
    md += "### " + cfg.label + "\n\n";
    md += "| method | trials | failure rate | failures | path length | planning time/call (mean) | planning time/call (median) | plans/trial | expansions/call | tracking RMSE | collisions/trial | tick ms: filter + forecast + risk + plan = whole | better in paired tests |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& m : spec.methods) {
      const json* g = groups.find(cfg.index, m);
      if (!g) continue;
      std::string fails;
      for (auto it = (*g)["failures"].begin(); it != (*g)["failures"].end(); ++it)
        fails += (fails.empty() ? "" : ", ") + it.key() + " " + std::to_string(it.value().get<long long>());
      md += "| " + markdown_cell(m) + " | " + std::to_string((*g)["trials"].get<long long>()) + " | " +
            metric_cell(*g, "failure_rate") + " | " + (fails.empty() ? "–" : fails) +
            " | " + with_ci(*g, "path_length_mean", 1) + " | " +
            time_ci(*g, "planning_time_ms_mean") + " | " +
            duration_ms(num(*g, "planning_time_ms_median")) + " | " + with_ci(*g, "plans_mean", 1) + " | " +
            with_ci(*g, "expansions_mean", 1) + " | " + with_ci(*g, "tracking_rmse_mean", 3) + " | " +
            fixed(num(*g, "collisions_mean"), 2) + " | " + fixed(num(*g, "filter_time_ms_per_tick_mean"), 3) +
            " + " + fixed(num(*g, "forecast_time_ms_per_tick_mean"), 3) + " + " +
            fixed(num(*g, "risk_time_ms_per_tick_mean"), 3) + " + " +
            fixed(num(*g, "planning_time_ms_per_tick_mean"), 3) + " = " + fixed(num(*g, "tick_time_ms_mean"), 3) +
            " | " + won(m) + " |\n";
    }
    md += "\n";
    if (!notes.empty()) md += "† The paired tests (per-trial values of the same trials; Holm-adjusted over the experiment):\n\n" + notes + "\n";
  }
  md += calibration_markdown(spec, s);
  return md;
}

}  // namespace foresight::experiments
