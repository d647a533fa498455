#include "experiments/studies/tracking.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_01.hpp>
#include <Eigen/Cholesky>

#include "core/chi2.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "estimators/filter.hpp"
#include "estimators/models.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/analysis/summary.hpp"
#include "worlds/axis_bounce.hpp"

namespace foresight::experiments {

namespace {

ParamSpecs study_params() {
  return {
      param::string("name", "tracking", "study name"),
      param::string("description", "", "free text"),
      param::choice("kind", "tracking", {"tracking"}, "a tracking study (filters against truth)"),
      param::integer("seed", 1, 0, 9.2e18, "experiment seed"),
      param::integer("trials", 100, 1, 1e7, "runs per scenario and filter"),
      param::integer("steps", 100, 2, 1e6, "measurements per run"),
      param::integer("burn_in", 10, 0, 1e6, "first steps left out of the metrics"),
      param::integer("predict_every", 5, 1, 1e6, "k-step predictions every this many steps"),
  };
}

ParamSpecs scenario_params() {
  return {
      param::string("label", "", "scenario name in tables"),
      param::choice("motion", "cv", {"cv", "bounce", "ct"}, "truth motion"),
      param::number("q", 0.01, 0.0, 1e6, "cv: white-noise acceleration spectral density"),
      param::number("v0", 1.0, 0.0, 1e6, "cv: initial velocity std per axis"),
      param::number("start_x", 0.0, -1e9, 1e9, "cv, ct: start position x"),
      param::number("start_y", 0.0, -1e9, 1e9, "cv, ct: start position y"),
      param::integer("width", 100, 2, 1e6, "bounce: grid width, cells"),
      param::integer("height", 100, 2, 1e6, "bounce: grid height, cells"),
      param::number("speed_min", 0.2, 0.0, 1e6, "bounce: speed range, cells per step"),
      param::number("speed_max", 1.0, 0.0, 1e6, "bounce: speed range; ct: the speed"),
      param::number("turn_min", 0.05, 0.0, 10.0, "ct: turn-rate range, rad per step"),
      param::number("turn_max", 0.2, 0.0, 10.0, "ct: turn-rate range, rad per step"),
      param::choice("measurement", "position", {"position", "range_bearing"}, "measurement model"),
      param::number("r", 0.3, 1e-9, 1e6, "position: noise std per axis"),
      param::number("range_std", 0.1, 1e-9, 1e6, "range_bearing: range noise std"),
      param::number("bearing_std", 0.01, 1e-9, 3.0, "range_bearing: bearing noise std, rad"),
      param::number("sensor_x", 0.0, -1e9, 1e9, "range_bearing: sensor x"),
      param::number("sensor_y", 0.0, -1e9, 1e9, "range_bearing: sensor y"),
      param::number("dt", 1.0, 1e-9, 1e6, "time per step"),
      param::number("divergence_error", 5.0, 0.0, 1e9,
                    "a run diverged when its mean position error over the last 10 steps exceeds this"),
  };
}

// Model keys a scenario may give every filter.
const std::vector<std::string> kFilterKeys = {"motion", "q", "q_turn", "v0", "w0"};

struct Truth {
  std::vector<estimators::Vec4> x;  // (p, v) per step
  std::vector<Vec2> z;
};

Truth simulate(const TrackingSpec& spec, const json& s, int scenario, int run) {
  Rng rng = make_rng(derive_seed(spec.seed, static_cast<std::uint64_t>(scenario),
                                 static_cast<std::uint64_t>(run), "truth"));
  Rng zrng = make_rng(derive_seed(spec.seed, static_cast<std::uint64_t>(scenario),
                                  static_cast<std::uint64_t>(run), "measurement"));
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  boost::random::uniform_01<double> u01;
  const std::string motion = s.at("motion");
  const double dt = s.at("dt");
  const int T = spec.steps;
  Truth t;
  estimators::Vec4 x(s.at("start_x").get<double>(), s.at("start_y").get<double>(), 0.0, 0.0);
  double omega = 0.0;
  double max_x = 0, max_y = 0;
  if (motion == "cv") {
    x(2) = s.at("v0").get<double>() * n01(rng);
    x(3) = s.at("v0").get<double>() * n01(rng);
  } else if (motion == "bounce") {
    max_x = s.at("width").get<double>() - 1;
    max_y = s.at("height").get<double>() - 1;
    x(0) = u01(rng) * max_x;
    x(1) = u01(rng) * max_y;
    const double lo = s.at("speed_min"), hi = s.at("speed_max");
    const double speed = (lo + (hi - lo) * u01(rng)) * (u01(rng) < 0.5 ? -1.0 : 1.0);
    (u01(rng) < 0.5 ? x(2) : x(3)) = speed;
  } else {  // ct
    const double heading = 2.0 * M_PI * u01(rng), speed = s.at("speed_max");
    x(2) = speed * std::cos(heading);
    x(3) = speed * std::sin(heading);
    const double lo = s.at("turn_min"), hi = s.at("turn_max");
    omega = (lo + (hi - lo) * u01(rng)) * (u01(rng) < 0.5 ? -1.0 : 1.0);
  }
  const double q = s.at("q");
  const estimators::Mat4 L =
      q > 0.0 ? estimators::Mat4(
                    Eigen::LLT<estimators::Mat4>(estimators::white_noise_acceleration(q, dt)).matrixL())
              : estimators::Mat4::Zero();
  const estimators::CtModel ct{0.0, 0.0};
  estimators::RangeBearingMeasurement rb;
  rb.sensor = Vec2(s.at("sensor_x").get<double>(), s.at("sensor_y").get<double>());
  const bool bearing = s.at("measurement") == "range_bearing";
  const double r = s.at("r"), sr = s.at("range_std"), sb = s.at("bearing_std");
  for (int k = 0; k <= T; ++k) {
    if (k > 0) {
      if (motion == "cv") {
        estimators::CvModel{0.0}.f(x, dt);
        x += L * estimators::Vec4(n01(rng), n01(rng), n01(rng), n01(rng));
      } else if (motion == "bounce") {
        double vx = x(2) * dt, vy = x(3) * dt;  // reflect_step moves by v per call
        worlds::reflect_step(x(0), vx, max_x);
        worlds::reflect_step(x(1), vy, max_y);
        x(2) = vx / dt;
        x(3) = vy / dt;
      } else {
        estimators::VecN<5> y;
        y << x, omega;
        ct.f(y, dt);
        x = y.head<4>();
      }
    }
    t.x.push_back(x);
    if (bearing) {
      Vec2 z = rb.h<4>(x);
      z(0) += sr * n01(zrng);
      z(1) = estimators::wrap_angle(z(1) + sb * n01(zrng));
      t.z.push_back(z);
    } else {
      t.z.push_back(x.head<2>() + r * Vec2(n01(zrng), n01(zrng)));
    }
  }
  return t;
}

estimators::FilterContext context(const TrackingSpec& spec, const json& s, int scenario, int run) {
  estimators::FilterContext c;
  if (s.at("motion") == "bounce") {
    c.max_x = s.at("width").get<double>() - 1;
    c.max_y = s.at("height").get<double>() - 1;
  }
  c.r = s.at("r");
  c.seed = derive_seed(spec.seed, static_cast<std::uint64_t>(scenario), static_cast<std::uint64_t>(run),
                       "filter");
  return c;
}

}  // namespace

std::vector<json> filter_list(const json& filters, const Location& at, const Plugins& plugins,
                              std::vector<std::string>& labels) {
  std::vector<json> given;
  for (size_t i = 0; i < filters.size(); ++i) {
    const Location fa = at.child(i);
    const json& f = filters[i];
    if (!f.is_object() || !f.contains("label") || !f["label"].is_string() || !f.contains("estimator"))
      input_error(fa, "a filter is {\"label\": ..., \"estimator\": {...}}");
    for (const auto& [k, v] : f.items())
      if (k != "label" && k != "estimator") input_error(fa.child(k), "unknown key '" + k + "'");
    const std::string label = f["label"];
    if (std::find(labels.begin(), labels.end(), label) != labels.end())
      input_error(fa.child("label"), "label \"" + label + "\" is used twice");
    json e = f["estimator"].is_string() ? json{{"type", f["estimator"]}} : f["estimator"];
    const json resolved = resolve_plugin("estimator", e, fa.child("estimator"), plugins.lookup());
    const auto& names = estimators::filter_names();
    if (std::find(names.begin(), names.end(), resolved["type"].get<std::string>()) == names.end())
      input_error(fa.child("estimator").child("type"),
                  "a study runs filters (kf, ekf, ukf, aukf, pf), not '" +
                      resolved["type"].get<std::string>() + "'");
    labels.push_back(label);
    given.push_back(e);
  }
  return given;
}

bool is_tracking(const json& doc) {
  return doc.is_object() && doc.contains("kind") && doc["kind"] == "tracking";
}

TrackingSpec load_tracking(const std::string& file, const json& doc, int trials,
                           const Plugins& plugins) {
  const Location root{file, ""};
  TrackingSpec spec;
  spec.file = file;
  spec.source = doc;
  json top = doc;
  for (const char* k : {"scenarios", "filters"})
    if (!top.contains(k) || !top[k].is_array() || top[k].empty())
      input_error(root.child(k), std::string("a tracking study needs a non-empty list \"") + k + "\"");
  const json scenarios = top["scenarios"], filters = top["filters"];
  top.erase("scenarios");
  top.erase("filters");
  const json t = resolve_params(study_params(), top, root, plugins.lookup());
  spec.name = t["name"];
  spec.description = t["description"];
  spec.seed = t["seed"].get<std::uint64_t>();
  spec.trials = trials > 0 ? trials : t["trials"].get<int>();
  spec.steps = t["steps"];
  spec.burn_in = t["burn_in"];
  spec.predict_every = t["predict_every"];
  if (spec.burn_in + 10 >= spec.steps)
    input_error(root.child("burn_in"), "burn_in must leave more than 10 steps for the metrics");

  // Filters: each must resolve on its own (typos are errors, not "n/a").
  const std::vector<json> given = filter_list(filters, root.child("filters"), plugins, spec.filters);

  for (size_t i = 0; i < scenarios.size(); ++i) {
    const Location at = root.child("scenarios").child(i);
    json s = scenarios[i];
    if (!s.is_object()) input_error(at, "a scenario is a JSON object");
    json models = json::object();
    if (s.contains("filter")) {
      models = s["filter"];
      if (!models.is_object()) input_error(at.child("filter"), "expected an object of filter model keys");
      for (const auto& [k, v] : models.items())
        if (std::find(kFilterKeys.begin(), kFilterKeys.end(), k) == kFilterKeys.end())
          input_error(at.child("filter").child(k), "unknown filter model key '" + k +
                                                      "' (known: motion, q, q_turn, v0, w0)");
      s.erase("filter");
    }
    TrackingScenario sc;
    sc.truth = resolve_params(scenario_params(), s, at, plugins.lookup());
    sc.label = sc.truth["label"].get<std::string>();
    if (sc.label.empty()) sc.label = "scenario " + std::to_string(i);
    sc.filter = models;
    if (sc.truth["speed_min"].get<double>() > sc.truth["speed_max"].get<double>())
      input_error(at.child("speed_min"), "speed_min is larger than speed_max");
    if (sc.truth["turn_min"].get<double>() > sc.truth["turn_max"].get<double>())
      input_error(at.child("turn_min"), "turn_min is larger than turn_max");
    for (size_t f = 0; f < given.size(); ++f) {
      json e = given[f];
      for (const auto& [k, v] : models.items())
        if (!e.contains(k)) e[k] = v;
      e["measurement"] = sc.truth["measurement"];
      if (sc.truth["measurement"] == "range_bearing") {
        for (const char* k : {"range_std", "bearing_std", "sensor_x", "sensor_y"}) e[k] = sc.truth[k];
      } else {
        e["r"] = sc.truth["r"];
      }
      try {
        const json resolved =
            resolve_plugin("estimator", e, at.child("filter"), plugins.lookup());
        (void)estimators::make_filter(resolved["type"], Params(resolved), context(spec, sc.truth, 0, 0));
        sc.estimators.push_back(resolved);
        sc.not_applicable.emplace_back();
      } catch (const InputError& err) {
        // A combination that cannot work (the kf on a non-linear model) is not run.
        sc.estimators.push_back(nullptr);
        sc.not_applicable.push_back(err.what());
      }
    }
    spec.scenarios.push_back(std::move(sc));
  }
  return spec;
}

TrackingRun run_tracking(const TrackingSpec& spec, int scenario, int filter, int run) {
  const TrackingScenario& sc = spec.scenarios[size_t(scenario)];
  const json& e = sc.estimators[size_t(filter)];
  TrackingRun out;
  out.scenario = scenario;
  out.filter = filter;
  out.run = run;
  const Truth truth = simulate(spec, sc.truth, scenario, run);
  const double dt = sc.truth["dt"];
  const std::string type = e["type"];
  const Params params(e);
  const estimators::FilterContext ctx = context(spec, sc.truth, scenario, run);
  const int T = spec.steps;

  // Pass 1: only the filter, timed.
  {
    auto f = estimators::make_filter(type, params, ctx);
    f->start(truth.z[0]);
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 1; k <= T; ++k) {
      f->predict(dt);
      f->update(truth.z[size_t(k)]);
    }
    const auto t1 = std::chrono::steady_clock::now();
    out.step_us = std::chrono::duration<double, std::micro>(t1 - t0).count() / T;
  }

  // Pass 2: the same filter (same seed, same numbers), measured.
  auto f = estimators::make_filter(type, params, ctx);
  f->start(truth.z[0]);
  const double lo = chi2_quantile(0.025, 4), hi = chi2_quantile(0.975, 4);
  double se = 0, nees = 0, in_band = 0, tail = 0;
  long n = 0, tail_n = 0;
  double sp[3] = {0, 0, 0};
  long np[3] = {0, 0, 0};
  const int ks[3] = {1, 5, 10};
  Vec2 means[10];
  Mat2 covs[10];
  for (int k = 1; k <= T; ++k) {
    auto o1 = f->predict(dt);
    auto o2 = f->update(truth.z[size_t(k)]);
    out.faults += (o1 == estimators::Outcome::repaired) + (o2 == estimators::Outcome::repaired);
    const auto est = f->estimate();
    if (!est.x.allFinite() || !est.P.allFinite()) {
      out.diverged = true;
      break;
    }
    const estimators::Vec4 d = est.x.head<4>() - truth.x[size_t(k)];
    if (k > T - 10) {
      tail += d.head<2>().norm();
      ++tail_n;
    }
    if (k <= spec.burn_in) continue;
    se += d.head<2>().squaredNorm();
    const estimators::Mat4 P = est.P.topLeftCorner<4, 4>();
    Eigen::LLT<estimators::Mat4> llt(P);
    const double e2 = llt.info() == Eigen::Success ? d.dot(llt.solve(d)) : std::nan("");
    nees += e2;
    in_band += e2 >= lo && e2 <= hi;
    ++n;
    if ((k - spec.burn_in) % spec.predict_every == 0 && k + 1 <= T) {
      const int K = std::min(10, T - k);
      f->predict_positions(K, dt, means, covs);
      for (int j = 0; j < 3; ++j)
        if (ks[j] <= K) {
          sp[j] += (means[ks[j] - 1] - truth.x[size_t(k + ks[j])].head<2>()).squaredNorm();
          ++np[j];
        }
    }
  }
  const double nan = std::nan("");
  out.rmse = n ? std::sqrt(se / n) : nan;
  out.nees = n ? nees / n : nan;
  out.nees_in_band = n ? in_band / n : nan;
  out.pred1 = np[0] ? std::sqrt(sp[0] / np[0]) : nan;
  out.pred5 = np[1] ? std::sqrt(sp[1] / np[1]) : nan;
  out.pred10 = np[2] ? std::sqrt(sp[2] / np[2]) : nan;
  if (!out.diverged && tail_n > 0 && tail / tail_n > sc.truth["divergence_error"].get<double>())
    out.diverged = true;
  if (out.diverged) out.rmse = out.nees = out.pred1 = out.pred5 = out.pred10 = out.nees_in_band = nan;
  return out;
}

std::vector<TrackingRun> run_tracking_study(const TrackingSpec& spec, int jobs,
                                            const std::string& db, const std::string& command,
                                            const ProgressFn& progress) {
  struct Job {
    int s, f;
  };
  std::vector<Job> pairs;
  for (size_t s = 0; s < spec.scenarios.size(); ++s)
    for (size_t f = 0; f < spec.filters.size(); ++f)
      if (!spec.scenarios[s].estimators[f].is_null()) pairs.push_back({int(s), int(f)});
  std::unique_ptr<Recorder> recorder;
  if (!db.empty()) {
    RecordHeader h;
    h.name = spec.name;
    h.file = spec.file;
    h.seed = spec.seed;
    h.trials = spec.trials;
    h.source = spec.source;
    for (size_t s = 0; s < spec.scenarios.size(); ++s) {
      json resolved = spec.scenarios[s].truth;
      resolved["filters"] = spec.scenarios[s].estimators;
      h.configs.push_back({int(s), spec.scenarios[s].label, json::object(), resolved});
    }
    h.methods = spec.filters;
    h.set_digest();
    recorder = std::make_unique<Recorder>(db, h, command);
  }
  const long long total = static_cast<long long>(pairs.size()) * spec.trials;
  std::vector<TrackingRun> runs(static_cast<size_t>(total));
  parallel_for(
      total, jobs,
      [&](long long i) {
        const Job& j = pairs[size_t(i / spec.trials)];
        runs[size_t(i)] = run_tracking(spec, j.s, j.f, static_cast<int>(i % spec.trials));
        if (recorder) recorder->add(runs[size_t(i)]);
      },
      progress);
  return runs;
}

json summarize_tracking(const TrackingSpec& spec, const std::vector<TrackingRun>& runs) {
  json groups = json::array();
  std::map<std::pair<int, int>, std::vector<const TrackingRun*>> by;
  for (const auto& r : runs) by[{r.scenario, r.filter}].push_back(&r);
  for (size_t s = 0; s < spec.scenarios.size(); ++s)
    for (size_t f = 0; f < spec.filters.size(); ++f) {
      json g = {{"config", {{"label", spec.scenarios[s].label}}}, {"method", spec.filters[f]}};
      if (spec.scenarios[s].estimators[f].is_null()) {
        g["trials"] = 0;
        g["not_applicable"] = spec.scenarios[s].not_applicable[f];
        groups.push_back(g);
        continue;
      }
      g["estimator"] = spec.scenarios[s].estimators[f];
      Moments rmse, p1, p5, p10, nees, band, faults;
      std::vector<float> us;
      long long diverged = 0;
      const auto& rs = by[{int(s), int(f)}];
      for (const TrackingRun* r : rs) {
        rmse.add(r->rmse);
        p1.add(r->pred1);
        p5.add(r->pred5);
        p10.add(r->pred10);
        nees.add(r->nees);
        band.add(r->nees_in_band);
        faults.add(double(r->faults));
        us.push_back(float(r->step_us));
        diverged += r->diverged;
      }
      const auto n = static_cast<long long>(rs.size());
      g["trials"] = n;
      g["rmse_mean"] = number_or_null(rmse.mean());
      g["rmse_ci95_half"] = number_or_null(rmse.half95());
      g["pred_rmse_1_mean"] = number_or_null(p1.mean());
      g["pred_rmse_5_mean"] = number_or_null(p5.mean());
      g["pred_rmse_10_mean"] = number_or_null(p10.mean());
      g["pred_rmse_10_ci95_half"] = number_or_null(p10.half95());
      g["nees_mean"] = number_or_null(nees.mean());
      g["nees_in_band_mean"] = number_or_null(band.mean());
      g["step_us_median"] = number_or_null(median(us));
      g["diverged"] = diverged;
      g["diverged_rate_ci95"] = {wilson95(diverged, n).first, wilson95(diverged, n).second};
      g["faults_mean"] = number_or_null(faults.mean());
      groups.push_back(g);
    }
  return {{"experiment", spec.name}, {"kind", "tracking"}, {"seed", spec.seed},
          {"version", version_string()}, {"trials", spec.trials}, {"steps", spec.steps},
          {"groups", groups}};
}

namespace {
// NEES means of a filter that collapsed its covariance reach 1e40: print those in e-notation.
std::string nees_text(double v) {
  if (!(std::fabs(v) >= 1e5)) return fixed(v, 2);
  char b[32];
  std::snprintf(b, sizeof b, "%.1e", v);
  return b;
}
}  // namespace

std::string tracking_markdown(const TrackingSpec& spec, const json& summary) {
  auto num = [](const json& g, const char* k) {
    return g.contains(k) && g[k].is_number() ? g[k].get<double>() : std::nan("");
  };
  std::string md = "# " + spec.name + "\n\n";
  if (!spec.description.empty()) md += spec.description + "\n\n";
  md += std::to_string(spec.trials) + " runs of " + std::to_string(spec.steps) +
        " steps per scenario and filter; metrics after " + std::to_string(spec.burn_in) +
        " steps. RMSE ± 95 % half-width over runs; NEES of (p, v), 4 dof (consistent: 4, "
        "95 % inside the band); µs: median time per predict + update.\n";
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    md += "\n### " + spec.scenarios[s].label + "\n\n";
    md += "| filter | runs | RMSE | pred 1 | pred 5 | pred 10 | NEES | in band | µs/step | diverged |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : summary["groups"]) {
      if (g["config"]["label"] != spec.scenarios[s].label) continue;
      if (g.contains("not_applicable")) {
        md += "| " + g["method"].get<std::string>() + " | – | n/a | | | | | | | |\n";
        continue;
      }
      md += "| " + g["method"].get<std::string>() + " | " + std::to_string(g["trials"].get<long long>()) +
            " | " + fixed(num(g, "rmse_mean"), 3) + " ± " + fixed(num(g, "rmse_ci95_half"), 3) + " | " +
            fixed(num(g, "pred_rmse_1_mean"), 3) + " | " + fixed(num(g, "pred_rmse_5_mean"), 3) + " | " +
            fixed(num(g, "pred_rmse_10_mean"), 3) + " | " + nees_text(num(g, "nees_mean")) + " | " +
            fixed(100 * num(g, "nees_in_band_mean"), 0) + " % | " + fixed(num(g, "step_us_median"), 2) +
            " | " + std::to_string(g["diverged"].get<long long>()) + " |\n";
    }
  }
  return md;
}

}  // namespace foresight::experiments
