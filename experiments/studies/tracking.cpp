#include "experiments/studies/tracking.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_01.hpp>
#include <Eigen/Cholesky>

#include "core/chi2.hpp"
#include "core/error.hpp"
#include "core/random.hpp"
#include "estimators/estimator.hpp"
#include "estimators/models.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/analysis/statistics.hpp"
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
      param::integer("tune_runs", 20, 1, 1e6, "held-apart runs per q of a tuned scenario"),
      param::choice("metric", "pred_rmse_10", {"pred_rmse_10", "rmse"},
                    "the metric of the paired tests and of the winner per scenario"),
  };
}

ParamSpecs scenario_params() {
  return {
      param::string("label", "", "scenario name in tables"),
      param::choice("motion", "cv", {"cv", "bounce", "ct", "switch"},
                    "truth motion (switch: a manoeuvring target, cv / turn / stop)"),
      param::number("q", 0.01, 0.0, 1e6, "cv: white-noise acceleration spectral density"),
      param::number("v0", 1.0, 0.0, 1e6, "cv: initial velocity std per axis"),
      param::number("start_x", 0.0, -1e9, 1e9, "cv, ct: start position x"),
      param::number("start_y", 0.0, -1e9, 1e9, "cv, ct: start position y"),
      param::integer("width", 100, 2, 1e6, "bounce: grid width, cells"),
      param::integer("height", 100, 2, 1e6, "bounce: grid height, cells"),
      param::number("speed_min", 0.2, 0.0, 1e6, "bounce: speed range, cells per step"),
      param::number("speed_max", 1.0, 0.0, 1e6, "bounce: speed range; ct, switch: the speed"),
      param::number("turn_min", 0.05, 0.0, 10.0, "ct: turn-rate range, rad per step"),
      param::number("turn_max", 0.2, 0.0, 10.0, "ct: turn-rate range, rad per step"),
      param::number("switch_p", 0.05, 0.0, 1.0,
                    "switch: probability per step of leaving the current mode for one of the other two"),
      param::choice("measurement", "position", {"position", "range_bearing"}, "measurement model"),
      param::number("r", 0.3, 1e-9, 1e6, "position: noise std per axis"),
      param::number("range_std", 0.1, 1e-9, 1e6, "range_bearing: range noise std"),
      param::number("bearing_std", 0.01, 1e-9, 3.0, "range_bearing: bearing noise std, rad"),
      param::number("sensor_x", 0.0, -1e9, 1e9, "range_bearing: sensor x"),
      param::number("sensor_y", 0.0, -1e9, 1e9, "range_bearing: sensor y"),
      param::number("dt", 1.0, 1e-9, 1e6, "time per step"),
      param::number("divergence_error", 5.0, 0.0, 1e9,
                    "a run diverged when its mean position error over the last 10 steps exceeds this"),
      param::boolean("tune", false, "every filter's q chosen on held-apart runs (the study's tune_q)"),
  };
}

// Model keys a scenario may give every filter.
const std::vector<std::string> kFilterKeys = {"motion", "q", "q_turn", "v0", "w0"};

// A magnitude in [lo, hi] with a random sign: the magnitude is drawn first.
double signed_uniform(double lo, double hi, boost::random::uniform_01<double>& u01, Rng& rng) {
  const double magnitude = lo + (hi - lo) * u01(rng);
  return u01(rng) < 0.5 ? -magnitude : magnitude;
}

}  // namespace

TrackingTruth simulate_truth(const TrackingSpec& spec, int scenario, int run, bool tuning) {
  const json& s = spec.scenarios.at(size_t(scenario)).truth;
  Rng rng = make_rng(derive_seed(spec.seed, static_cast<std::uint64_t>(scenario),
                                 static_cast<std::uint64_t>(run), tuning ? "tune truth" : "truth"));
  Rng zrng = make_rng(derive_seed(spec.seed, static_cast<std::uint64_t>(scenario),
                                  static_cast<std::uint64_t>(run), tuning ? "tune measurement" : "measurement"));
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  boost::random::uniform_01<double> u01;
  const std::string motion = s.at("motion");
  const double dt = s.at("dt");
  const int T = spec.steps;
  TrackingTruth t;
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
    const double speed = signed_uniform(lo, hi, u01, rng);
    (u01(rng) < 0.5 ? x(2) : x(3)) = speed;
  } else {  // ct, switch: full speed, a uniform heading
    const double heading = 2.0 * M_PI * u01(rng), speed = s.at("speed_max");
    x(2) = speed * std::cos(heading);
    x(3) = speed * std::sin(heading);
  }
  const double turn_lo = s.at("turn_min"), turn_hi = s.at("turn_max");
  const auto draw_turn = [&] { return signed_uniform(turn_lo, turn_hi, u01, rng); };
  if (motion == "ct") omega = draw_turn();
  // switch: mode 0 straight (cv, with q), 1 turning (ct at a new rate), 2
  // stopped (v = 0, still). It starts straight; each step it leaves its mode
  // with probability switch_p for one of the other two, uniformly; a turn
  // draws its rate and sign anew; leaving a stop resumes the velocity it had
  // when it stopped (full speed when q = 0).
  int mode = 0;
  Vec2 resume = x.tail<2>();
  const double switch_p = s.at("switch_p");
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
        x += L * draws<4>(n01, rng);
      } else if (motion == "bounce") {
        double vx = x(2) * dt, vy = x(3) * dt;  // reflect_step moves by v per call
        worlds::reflect_step(x(0), vx, max_x);
        worlds::reflect_step(x(1), vy, max_y);
        x(2) = vx / dt;
        x(3) = vy / dt;
      } else if (motion == "ct") {
        estimators::VecN<5> y;
        y << x, omega;
        ct.f(y, dt);
        x = y.head<4>();
      } else {  // switch
        if (u01(rng) < switch_p) {
          const int next = (mode + 1 + (u01(rng) < 0.5 ? 0 : 1)) % 3;
          if (next == 2) resume = x.tail<2>();
          if (mode == 2) x.tail<2>() = resume;
          if (next == 1) omega = draw_turn();
          mode = next;
        }
        if (mode == 0) {
          estimators::CvModel{0.0}.f(x, dt);
          x += L * draws<4>(n01, rng);
        } else if (mode == 1) {
          estimators::VecN<5> y;
          y << x, omega;
          ct.f(y, dt);
          x = y.head<4>();
        } else {
          x.tail<2>().setZero();
        }
      }
    }
    t.x.push_back(x);
    if (bearing) {
      Vec2 z = rb.h<4>(x);
      z(0) += sr * n01(zrng);
      z(1) = estimators::wrap_angle(z(1) + sb * n01(zrng));
      t.z.push_back(z);
    } else {
      t.z.push_back(x.head<2>() + r * draws<2>(n01, zrng));
    }
  }
  return t;
}

namespace {

estimators::TrackSetup context(const TrackingSpec& spec, const json& s, int scenario, int run,
                               bool tuning = false) {
  estimators::TrackSetup c;
  c.dt = s.at("dt");
  if (s.at("motion") == "bounce") {
    c.max_x = s.at("width").get<double>() - 1;
    c.max_y = s.at("height").get<double>() - 1;
  }
  c.measurement_std = s.at("r");
  c.seed = derive_seed(spec.seed, static_cast<std::uint64_t>(scenario), static_cast<std::uint64_t>(run),
                       tuning ? "tune filter" : "filter");
  return c;
}

bool declares(const PluginInfo& p, const std::string& key) {
  for (const auto& spec : p.params)
    if (spec.name == key) return true;
  return false;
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
    if (plugins.estimators.make(resolved)->capabilities().needs_truth)
      input_error(fa.child("estimator").child("type"),
                  "'" + resolved["type"].get<std::string>() +
                      "' needs the true future; a study runs estimators on measurements");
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
  spec.registry = &plugins.estimators;
  spec.source = doc;
  json top = doc;
  for (const char* k : {"scenarios", "filters"})
    if (!top.contains(k) || !top[k].is_array() || top[k].empty())
      input_error(root.child(k), std::string("a tracking study needs a non-empty list \"") + k + "\"");
  const json scenarios = top["scenarios"], filters = top["filters"];
  top.erase("scenarios");
  top.erase("filters");
  top.erase("plugins");  // plugin libraries: loaded by the command line before the file is read
  if (top.contains("tune_q")) {
    const json& g = top["tune_q"];
    if (!g.is_array() || g.empty()) input_error(root.child("tune_q"), "expected a non-empty list of q values");
    for (size_t i = 0; i < g.size(); ++i) {
      if (!g[i].is_number() || !(g[i].get<double>() >= 0.0))
        input_error(root.child("tune_q").child(i), "a q is a number >= 0");
      spec.tune_q.push_back(g[i].get<double>());
    }
    top.erase("tune_q");
  }
  json references = json::array();
  if (top.contains("references")) {
    references = top["references"];
    if (!references.is_array()) input_error(root.child("references"), "expected a list of filter labels");
    top.erase("references");
  }
  const json t = resolve_params(study_params(), top, root, plugins.lookup());
  spec.name = t["name"];
  spec.description = t["description"];
  spec.seed = t["seed"].get<std::uint64_t>();
  spec.trials = trials > 0 ? trials : t["trials"].get<int>();
  spec.steps = t["steps"];
  spec.burn_in = t["burn_in"];
  spec.predict_every = t["predict_every"];
  spec.tune_runs = t["tune_runs"];
  spec.metric = t["metric"];
  if (spec.burn_in + 10 >= spec.steps)
    input_error(root.child("burn_in"), "burn_in must leave more than 10 steps for the metrics");

  // Filters: each must resolve on its own (typos are errors, not "n/a").
  const std::vector<json> given = filter_list(filters, root.child("filters"), plugins, spec.filters);
  for (size_t i = 0; i < references.size(); ++i) {
    const json& r = references[i];
    if (!r.is_string() || std::find(spec.filters.begin(), spec.filters.end(), r.get<std::string>()) ==
                              spec.filters.end())
      input_error(root.child("references").child(i), "not the label of one of the filters");
    spec.references.push_back(r);
  }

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
    sc.tune = sc.truth["tune"];
    if (sc.tune && spec.tune_q.empty())
      input_error(at.child("tune"), "a tuned scenario needs the study's \"tune_q\" grid");
    if (sc.tune && models.contains("q"))
      input_error(at.child("filter").child("q"), "a tuned scenario chooses q; give none");
    if (sc.truth["speed_min"].get<double>() > sc.truth["speed_max"].get<double>())
      input_error(at.child("speed_min"), "speed_min is larger than speed_max");
    if (sc.truth["turn_min"].get<double>() > sc.truth["turn_max"].get<double>())
      input_error(at.child("turn_min"), "turn_min is larger than turn_max");
    for (size_t f = 0; f < given.size(); ++f) {
      json e = given[f];
      // The scenario's model keys go to every estimator that declares them.
      const PluginInfo& info = *plugins.estimators.find(e["type"].get<std::string>());
      auto give = [&](const std::string& k, const json& v, bool keep) {
        if (declares(info, k) && !(keep && e.contains(k))) e[k] = v;
      };
      for (const auto& [k, v] : models.items()) give(k, v, true);
      give("measurement", sc.truth["measurement"], false);
      if (sc.truth["measurement"] == "range_bearing") {
        for (const char* k : {"range_std", "bearing_std", "sensor_x", "sensor_y"}) give(k, sc.truth[k], false);
      } else {
        give("r", sc.truth["r"], false);
      }
      try {
        const json resolved =
            resolve_plugin("estimator", e, at.child("filter"), plugins.lookup());
        auto est = plugins.estimators.make(resolved);
        const bool positions = sc.truth["measurement"] == "position";
        if (est->capabilities().position_measurements != positions)
          throw InputError(at.child("measurement").text(),
                           std::string("the estimator takes ") +
                               (positions ? "range and bearing" : "positions only"));
        (void)estimators::make_track(std::move(est), context(spec, sc.truth, 0, 0));
        sc.estimators.push_back(resolved);
        sc.not_applicable.emplace_back();
      } catch (const InputError& err) {
        // A combination that cannot work (the kf on a non-linear model) is not run.
        sc.estimators.push_back(nullptr);
        sc.not_applicable.push_back(err.what());
      }
    }
    sc.tuning.assign(given.size(), nullptr);
    spec.scenarios.push_back(std::move(sc));
  }
  return spec;
}

namespace {
TrackingRun run_with(const TrackingSpec& spec, int scenario, int filter, const json& e, int run,
                     bool tuning) {
  const TrackingScenario& sc = spec.scenarios[size_t(scenario)];
  TrackingRun out;
  out.scenario = scenario;
  out.filter = filter;
  out.run = run;
  const TrackingTruth truth = simulate_truth(spec, scenario, run, tuning);
  const double dt = sc.truth["dt"];
  const estimators::TrackSetup ctx = context(spec, sc.truth, scenario, run, tuning);
  const int T = spec.steps;
  auto make = [&] { return estimators::make_track(spec.registry->make(e), ctx); };

  // Pass 1: only the filter, timed.
  {
    auto f = make();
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
  auto f = make();
  f->start(truth.z[0]);
  // NEES of (p, v), or of p alone for an estimator that reports positions only.
  const int dof = f->estimate().dim >= 4 ? 4 : 2;
  const double lo = chi2_quantile(0.025, dof), hi = chi2_quantile(0.975, dof);
  double se = 0, nees = 0, in_band = 0, tail = 0;
  bool broken = false;
  long n = 0, tail_n = 0;
  double sp[3] = {0, 0, 0};
  long np[3] = {0, 0, 0};
  const int ks[3] = {1, 5, 10};
  Vec2 means[10];
  Mat2 covs[10];
  out.err2_by_step.assign(size_t(T), std::nanf(""));
  out.nees_by_step.assign(size_t(T), std::nanf(""));
  for (int k = 1; k <= T; ++k) {
    auto o1 = f->predict(dt);
    auto o2 = f->update(truth.z[size_t(k)]);
    out.faults += (o1 == estimators::Outcome::repaired) + (o2 == estimators::Outcome::repaired);
    const auto est = f->estimate();
    if (!est.x.allFinite() || !est.P.allFinite()) {
      out.diverged = true;
      broken = true;
      break;
    }
    const estimators::Vec4 d = est.x.head<4>() - truth.x[size_t(k)];
    if (k > T - 10) {
      tail += d.head<2>().norm();
      ++tail_n;
    }
    double e2 = std::nan("");
    if (dof == 4) {
      Eigen::LLT<estimators::Mat4> llt(est.P.topLeftCorner<4, 4>());
      if (llt.info() == Eigen::Success) e2 = d.dot(llt.solve(d));
    } else {
      Eigen::LLT<Mat2> llt(est.P.topLeftCorner<2, 2>());
      const Vec2 dp = d.head<2>();
      if (llt.info() == Eigen::Success) e2 = dp.dot(llt.solve(dp));
    }
    out.err2_by_step[size_t(k - 1)] = float(d.head<2>().squaredNorm());
    out.nees_by_step[size_t(k - 1)] = float(e2);
    if (k <= spec.burn_in) continue;
    se += d.head<2>().squaredNorm();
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
  // A diverged run keeps its errors (reported apart); a broken one has none.
  if (broken) out.rmse = out.nees = out.pred1 = out.pred5 = out.pred10 = out.nees_in_band = nan;
  return out;
}

// Median with NaN (a broken run) as +inf; NaN when there is no value.
double median_inf(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  for (double& x : v)
    if (std::isnan(x)) x = std::numeric_limits<double>::infinity();
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

TrackingRun run_tracking(const TrackingSpec& spec, int scenario, int filter, int run) {
  return run_with(spec, scenario, filter, spec.scenarios[size_t(scenario)].estimators[size_t(filter)], run,
                  false);
}

void tune_tracking(TrackingSpec& spec, int jobs) {
  struct Job {
    int s, f, q;
  };
  std::vector<Job> cells;
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    if (!spec.scenarios[s].tune) continue;
    for (size_t f = 0; f < spec.filters.size(); ++f) {
      // Estimators without a q (last_observation, a plugin's) run as given.
      const json& e = spec.scenarios[s].estimators[f];
      if (!e.is_null() && e.contains("q"))
        for (size_t q = 0; q < spec.tune_q.size(); ++q) cells.push_back({int(s), int(f), int(q)});
    }
  }
  if (cells.empty()) return;
  const long long per = spec.tune_runs, total = static_cast<long long>(cells.size()) * per;
  std::vector<double> nees(static_cast<size_t>(total));
  parallel_for(total, jobs, [&](long long i) {
    const Job& j = cells[size_t(i / per)];
    json e = spec.scenarios[size_t(j.s)].estimators[size_t(j.f)];
    e["q"] = spec.tune_q[size_t(j.q)];
    nees[size_t(i)] = run_with(spec, j.s, j.f, e, static_cast<int>(i % per), true).nees;
  }, nullptr);
  struct Best {
    double score = std::numeric_limits<double>::infinity();
    double q = 0;
    json grid = json::array();
  };
  std::map<std::pair<int, int>, Best> best;  // (scenario, filter)
  for (size_t c = 0; c < cells.size(); ++c) {
    const Job& j = cells[c];
    const double q = spec.tune_q[size_t(j.q)];
    const double m = median_inf(std::vector<double>(nees.begin() + long(c) * per, nees.begin() + long(c + 1) * per));
    const double score =
        std::isfinite(m) && m > 0 ? std::fabs(std::log(m / 4.0)) : std::numeric_limits<double>::infinity();
    auto [it, fresh] = best.try_emplace({j.s, j.f});
    Best& b = it->second;
    if (fresh) b.q = q;  // every score infinite: the first q of the grid
    b.grid.push_back({{"q", q}, {"nees_median", number_or_null(m)}});
    if (score < b.score) {  // strictly: ties go to the earlier q of the grid
      b.score = score;
      b.q = q;
    }
  }
  for (auto& [key, b] : best) {
    auto& sc = spec.scenarios[size_t(key.first)];
    sc.estimators[size_t(key.second)]["q"] = b.q;
    sc.tuning[size_t(key.second)] = {{"q", b.q}, {"grid", b.grid},
                                     {"rule", "median NEES of (p, v) over held-apart runs closest to 4 in |log(NEES / 4)|"}};
  }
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

namespace {
// Paired tests per scenario on spec.metric (per-run values; a broken run's is
// +inf, ranked worst): the winner (lowest median) against every other
// filter, and every ukf against each reference. Holm over every test.
json tracking_comparisons(const TrackingSpec& spec, const std::vector<TrackingRun>& runs) {
  const bool p10 = spec.metric == "pred_rmse_10";
  std::map<std::pair<int, int>, std::vector<double>> v;  // (scenario, filter) -> value per run
  for (const auto& r : runs) {
    auto& x = v[{r.scenario, r.filter}];
    if (x.empty()) x.assign(size_t(spec.trials), std::nan(""));
    const double m = p10 ? r.pred10 : r.rmse;
    x[size_t(r.run)] = std::isnan(m) ? 1e300 : m;
  }
  struct Test {
    int s, a, b;
    std::string role;
  };
  std::vector<Test> tests;
  json winners = json::array();
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    int win = -1;
    double best = std::numeric_limits<double>::infinity();
    for (size_t f = 0; f < spec.filters.size(); ++f) {
      auto it = v.find({int(s), int(f)});
      if (it == v.end()) continue;
      const double m = median_inf(it->second);
      if (m < best) {
        best = m;
        win = int(f);
      }
    }
    if (win < 0) continue;
    for (size_t f = 0; f < spec.filters.size(); ++f)
      if (int(f) != win && v.count({int(s), int(f)})) tests.push_back({int(s), win, int(f), "winner"});
    for (size_t f = 0; f < spec.filters.size(); ++f) {
      const json& e = spec.scenarios[s].estimators[f];
      if (e.is_null() || e["type"] != "ukf") continue;
      for (const auto& ref : spec.references) {
        const int b = int(std::find(spec.filters.begin(), spec.filters.end(), ref) - spec.filters.begin());
        if (b != int(f) && v.count({int(s), b})) tests.push_back({int(s), int(f), b, "ukf vs reference"});
      }
    }
    winners.push_back({{"scenario", spec.scenarios[s].label}, {"winner", spec.filters[size_t(win)]},
                       {"median", number_or_null(best)}});
  }
  std::vector<Wilcoxon> w;
  std::vector<double> ps;
  for (const auto& t : tests) {
    const auto& a = v[{t.s, t.a}];
    const auto& b = v[{t.s, t.b}];
    std::vector<double> d;
    for (size_t i = 0; i < a.size(); ++i) {
      if (std::isnan(a[i]) || std::isnan(b[i])) continue;
      d.push_back(a[i] >= 1e300 && b[i] >= 1e300 ? 0.0 : a[i] - b[i]);
    }
    w.push_back(wilcoxon_signed_rank(d));
    ps.push_back(w.back().p);
  }
  const std::vector<double> adj = holm(ps);
  json out = json::array();
  for (size_t i = 0; i < tests.size(); ++i) {
    const auto& t = tests[i];
    out.push_back({{"scenario", spec.scenarios[size_t(t.s)].label}, {"role", t.role},
                   {"a", spec.filters[size_t(t.a)]}, {"b", spec.filters[size_t(t.b)]},
                   {"metric", spec.metric}, {"pairs", w[i].n},
                   {"median_diff", number_or_null(w[i].median_diff)},
                   {"rank_biserial", number_or_null(w[i].rank_biserial)},
                   {"p", number_or_null(w[i].p)}, {"p_holm", number_or_null(adj[i])}});
  }
  return {{"metric", spec.metric}, {"winners", winners}, {"tests", out}};
}
}  // namespace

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
      if (!spec.scenarios[s].tuning[f].is_null()) g["tuning"] = spec.scenarios[s].tuning[f];
      Moments rmse, p1, p5, p10, nees, band, faults, rmse_c, rmse_d, p10_c, p10_d;
      std::vector<float> us;
      std::vector<double> v_rmse, v_p10, v_nees;
      long long diverged = 0, broken = 0;
      const auto& rs = by[{int(s), int(f)}];
      for (const TrackingRun* r : rs) {
        v_rmse.push_back(r->rmse);
        v_p10.push_back(r->pred10);
        v_nees.push_back(r->nees);
        broken += r->diverged && std::isnan(r->rmse);
        (r->diverged ? rmse_d : rmse_c).add(r->rmse);
        (r->diverged ? p10_d : p10_c).add(r->pred10);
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
      g["rmse_median"] = number_or_null(median_inf(v_rmse));
      g["pred_rmse_10_median"] = number_or_null(median_inf(v_p10));
      g["nees_median"] = number_or_null(median_inf(v_nees));
      g["rmse_mean_converged"] = number_or_null(rmse_c.mean());
      g["rmse_mean_diverged"] = number_or_null(rmse_d.mean());
      g["pred_rmse_10_mean_converged"] = number_or_null(p10_c.mean());
      g["pred_rmse_10_mean_diverged"] = number_or_null(p10_d.mean());
      g["diverged"] = diverged;
      g["broken"] = broken;
      g["diverged_rate_ci95"] = {wilson95(diverged, n).first, wilson95(diverged, n).second};
      g["faults_mean"] = number_or_null(faults.mean());
      // Against time: the RMS position error and the mean NEES over the runs that did not diverge, per step.
      json err = json::array(), nees_t = json::array();
      for (int k = 0; k < spec.steps; ++k) {
        Moments e2, ne;
        for (const TrackingRun* r : rs) {
          if (r->diverged || size_t(k) >= r->err2_by_step.size()) continue;
          e2.add(r->err2_by_step[size_t(k)]);
          ne.add(r->nees_by_step[size_t(k)]);
        }
        err.push_back(e2.n ? json(float(std::sqrt(e2.mean()))) : json(nullptr));
        nees_t.push_back(ne.n ? json(float(ne.mean())) : json(nullptr));
      }
      g["error_by_step"] = err;
      g["nees_by_step"] = nees_t;
      groups.push_back(g);
    }
  return {{"experiment", spec.name}, {"kind", "tracking"}, {"seed", spec.seed},
          {"version", version_string()}, {"trials", spec.trials}, {"steps", spec.steps},
          {"groups", groups}, {"comparisons", tracking_comparisons(spec, runs)}};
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
        " steps. Every run counts: RMSE ± 95 % half-width and pred 10 are means over the runs "
        "whose estimate stayed finite, diverged ones included (their own mean in \"div. pred 10\"); "
        "medians over every run (a broken run, non-finite, as +inf); NEES of (p, v), 4 dof "
        "(consistent: 4, 95 % inside the band), mean and median; q: the filter's process noise "
        "(tuned: chosen on held-apart runs, median NEES closest to 4); µs: median time per "
        "predict + update.\n";
  for (size_t s = 0; s < spec.scenarios.size(); ++s) {
    md += "\n### " + spec.scenarios[s].label + "\n\n";
    md += "| filter | q | runs | RMSE | med. RMSE | pred 1 | pred 5 | pred 10 | med. pred 10 | div. pred 10 | "
          "NEES | med. NEES | in band | µs/step | diverged |\n";
    md += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : summary["groups"]) {
      if (g["config"]["label"] != spec.scenarios[s].label) continue;
      if (g.contains("not_applicable")) {
        md += "| " + g["method"].get<std::string>() + " | | – | n/a | | | | | | | | | | | |\n";
        continue;
      }
      const json& e = g["estimator"];
      std::string q;
      if (e.contains("q") && e["q"].is_number()) {
        char b[32];
        std::snprintf(b, sizeof b, "%g", e["q"].get<double>());
        q = b;
      }
      if (g.contains("tuning")) q += " (tuned)";
      md += "| " + g["method"].get<std::string>() + " | " + q + " | " +
            std::to_string(g["trials"].get<long long>()) + " | " + fixed(num(g, "rmse_mean"), 3) + " ± " +
            fixed(num(g, "rmse_ci95_half"), 3) + " | " + fixed(num(g, "rmse_median"), 3) + " | " +
            fixed(num(g, "pred_rmse_1_mean"), 3) + " | " + fixed(num(g, "pred_rmse_5_mean"), 3) + " | " +
            fixed(num(g, "pred_rmse_10_mean"), 3) + " | " + fixed(num(g, "pred_rmse_10_median"), 3) + " | " +
            fixed(num(g, "pred_rmse_10_mean_diverged"), 2) + " | " + nees_text(num(g, "nees_mean")) + " | " +
            nees_text(num(g, "nees_median")) + " | " + fixed(100 * num(g, "nees_in_band_mean"), 0) + " % | " +
            fixed(num(g, "step_us_median"), 2) + " | " + std::to_string(g["diverged"].get<long long>()) +
            " |\n";
    }
  }
  if (summary.contains("comparisons")) {
    const json& c = summary["comparisons"];
    md += "\n### Paired tests (" + c["metric"].get<std::string>() +
          ", Wilcoxon signed-rank over runs, Holm over every test of the study)\n\n";
    md += "| scenario | role | a | b | pairs | median a - b | rank-biserial | p | p (Holm) |\n";
    md += "|---|---|---|---|---|---|---|---|---|\n";
    auto p_text = [](const json& p) {
      if (!p.is_number()) return std::string("–");
      const double v = p.get<double>();
      if (v < 1e-4) {
        char b[32];
        std::snprintf(b, sizeof b, "%.1e", v);
        return std::string(b);
      }
      return fixed(v, 4);
    };
    for (const auto& t : c["tests"]) {
      auto n = [&](const char* k) { return t[k].is_number() ? t[k].get<double>() : std::nan(""); };
      md += "| " + t["scenario"].get<std::string>() + " | " + t["role"].get<std::string>() + " | " +
            t["a"].get<std::string>() + " | " + t["b"].get<std::string>() + " | " +
            std::to_string(t["pairs"].get<long long>()) + " | " + fixed(n("median_diff"), 3) + " | " +
            fixed(n("rank_biserial"), 2) + " | " + p_text(t["p"]) + " | " + p_text(t["p_holm"]) + " |\n";
    }
  }
  return md;
}

}  // namespace foresight::experiments
