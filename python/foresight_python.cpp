// The Python module `foresight` (pybind11): experiments, estimators and
// planners from Python, with results as pandas DataFrames (docs/python.md).
//
//   foresight.run(exp, trials=None, sets=(), jobs=1, profile="") -> DataFrame
//       one row per (configuration, trial, method), as `foresight export --csv`
//       gives them: the sweep/variant values as typed columns, the method's
//       estimator/risk/planner names, every metric;
//   foresight.track(estimator, measurements, ...) -> dict of NumPy arrays
//       any registered estimator over an (n, 4) array of (tick, id, x, y);
//   foresight.plan(grid, start, goal, planner="astar", params=None) -> dict
//       any registered untimed-capable planner on a NumPy occupancy grid;
//   foresight.register_estimator(name, cls, params=None, doc="")
//   foresight.register_planner(name, cls, params=None, doc="")
//       a Python class as a plugin of the module's registry, usable by name
//       in run(), track() and plan() (slow: every call crosses into Python;
//       runs hold the GIL only inside those calls).
//
// Every call uses one module-wide plugin table: the built-in plugins plus
// those registered from Python.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/forecast.hpp"
#include "core/grid.hpp"
#include "core/measurement.hpp"
#include "core/params.hpp"
#include "core/timer.hpp"
#include "experiments/run/run.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/version.hpp"

namespace py = pybind11;
using namespace foresight;
using foresight::experiments::Plugins;

namespace {

Plugins& plugins() {
  static Plugins* p = [] {
    auto* q = new Plugins();  // lives for the interpreter's lifetime
    experiments::register_builtin(*q);
    return q;
  }();
  return *p;
}

// --- JSON <-> Python, through the json module (exact for what JSON holds).
json to_json(const py::handle& obj) {
  py::module_ js = py::module_::import("json");
  return json::parse(py::str(js.attr("dumps")(obj)).cast<std::string>());
}
py::object from_json(const json& j) {
  py::module_ js = py::module_::import("json");
  return js.attr("loads")(j.dump());
}

// Errors as Python exceptions: bad input is ValueError with the one-line message.
template <class F>
auto guarded(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    throw py::value_error(e.what());
  }
}

// ParamSpecs from a Python dict name -> default (bool, int, float or str).
ParamSpecs specs_from(const py::object& params) {
  ParamSpecs out;
  if (params.is_none()) return out;
  for (auto item : params.cast<py::dict>()) {
    const std::string name = py::str(item.first);
    const py::handle v = item.second;
    if (py::isinstance<py::bool_>(v))
      out.push_back(param::boolean(name, v.cast<bool>(), "Python plugin parameter"));
    else if (py::isinstance<py::int_>(v))
      out.push_back(param::integer(name, v.cast<long long>(), -1e18, 1e18, "Python plugin parameter"));
    else if (py::isinstance<py::float_>(v))
      out.push_back(param::number(name, v.cast<double>(), -std::numeric_limits<double>::infinity(),
                                  std::numeric_limits<double>::infinity(), "Python plugin parameter"));
    else if (py::isinstance<py::str>(v))
      out.push_back(param::string(name, v.cast<std::string>(), "Python plugin parameter"));
    else
      throw py::type_error("parameter '" + name + "': a default must be bool, int, float or str");
  }
  return out;
}

// --- A Python estimator. The class is called with its resolved parameters
// (a dict); the instance has
//   reset(setup: dict)  with width, height, count, dt, measurement_std, seed
//   step(tick: int, measurements: ndarray (m, 3) of id, x, y)
//   forecast(horizon: int) -> (means (H+1, n, 2), covs (H+1, n, 2, 2), valid (n,))
class PyEstimator final : public estimators::Estimator {
 public:
  explicit PyEstimator(py::object obj) : obj_(std::move(obj)) {}
  ~PyEstimator() override {
    py::gil_scoped_acquire gil;
    obj_ = py::object();
  }
  void reset(const estimators::EstimatorSetup& s) override {
    py::gil_scoped_acquire gil;
    count_ = s.count;
    py::dict d;
    d["width"] = s.width;
    d["height"] = s.height;
    d["count"] = s.count;
    d["dt"] = s.dt;
    d["measurement_std"] = s.measurement_std;
    d["seed"] = s.seed;
    obj_.attr("reset")(d);
  }
  void step(int tick, std::span<const Measurement> z, const TruthWindow*) override {
    py::gil_scoped_acquire gil;
    py::array_t<double> a({static_cast<py::ssize_t>(z.size()), py::ssize_t{3}});
    auto m = a.mutable_unchecked<2>();
    for (size_t i = 0; i < z.size(); ++i) {
      m(static_cast<py::ssize_t>(i), 0) = z[i].id;
      m(static_cast<py::ssize_t>(i), 1) = z[i].z.x();
      m(static_cast<py::ssize_t>(i), 2) = z[i].z.y();
    }
    obj_.attr("step")(tick, a);
  }
  void forecast(int horizon, Forecast& out) const override {
    py::gil_scoped_acquire gil;
    const py::tuple r = obj_.attr("forecast")(horizon);
    if (r.size() != 3) throw InputError("", "python estimator: forecast() must return (means, covs, valid)");
    const auto means = r[0].cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
    const auto covs = r[1].cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
    const auto valid = r[2].cast<py::array_t<bool, py::array::c_style | py::array::forcecast>>();
    const py::ssize_t H = horizon + 1, n = count_;
    if (means.ndim() != 3 || means.shape(0) != H || means.shape(1) != n || means.shape(2) != 2 ||
        covs.ndim() != 4 || covs.shape(0) != H || covs.shape(1) != n || covs.shape(2) != 2 || covs.shape(3) != 2 ||
        valid.ndim() != 1 || valid.shape(0) != n)
      throw InputError("", "python estimator: forecast() shapes must be (H+1, n, 2), (H+1, n, 2, 2), (n,)");
    out.reset(0, count_, horizon);
    auto M = means.unchecked<3>();
    auto C = covs.unchecked<4>();
    auto V = valid.unchecked<1>();
    for (py::ssize_t k = 0; k < H; ++k)
      for (py::ssize_t i = 0; i < n; ++i) {
        const int kk = static_cast<int>(k), ii = static_cast<int>(i);
        out.mean(kk, ii) = Vec2(M(k, i, 0), M(k, i, 1));
        out.cov(kk, ii) << C(k, i, 0, 0), C(k, i, 0, 1), C(k, i, 1, 0), C(k, i, 1, 1);
      }
    for (py::ssize_t i = 0; i < n; ++i) out.set_valid(static_cast<int>(i), V(i));
  }

 private:
  py::object obj_;
  int count_ = 0;
};

// --- A Python planner: an instance of the class (called with its resolved
// parameters) has solve(start: (x, y), goal: (x, y), t0: int,
// blocked: ndarray (layers, height, width) of bool) -> list of (x, y) cells
// from start to goal, or None when there is no path. Moves are one cell (8
// neighbours) per tick; the path is checked against the static grid.
class PyPlanner final : public planners::Planner {
 public:
  explicit PyPlanner(py::object obj) : obj_(std::move(obj)) {}
  ~PyPlanner() override {
    py::gil_scoped_acquire gil;
    obj_ = py::object();
  }
  planners::PlannerCapabilities capabilities() const override {
    planners::PlannerCapabilities c;
    c.timed = true;
    return c;
  }
  void solve(const planners::PlanRequest& req, const planners::RiskMap& risk, const planners::Termination&,
             planners::PlanResult& out) override {
    Stopwatch clock;
    const Grid& g = risk.grid();
    if (auto s = planners::screen_request(req, g, out)) {
      out.status = *s;
      out.stats.time_ms = clock.elapsed_ms();
      return;
    }
    out.status = planners::PlanStatus::no_path;
    try {
      py::gil_scoped_acquire gil;
      const py::ssize_t L = risk.layers(), H = g.height(), W = g.width();
      py::array_t<bool> blocked({L, H, W});
      auto b = blocked.mutable_unchecked<3>();
      for (py::ssize_t k = 0; k < L; ++k)
        for (py::ssize_t y = 0; y < H; ++y)
          for (py::ssize_t x = 0; x < W; ++x)
            b(k, y, x) = risk.blocked(g.index(static_cast<int>(x), static_cast<int>(y)), static_cast<int>(k));
      py::object r = obj_.attr("solve")(py::make_tuple(req.start.x, req.start.y),
                                        py::make_tuple(req.goal.x, req.goal.y), req.t0, blocked);
      if (!r.is_none()) {
        Cell prev{};
        int tick = req.t0;
        bool ok = true;
        for (auto c : r.cast<py::list>()) {
          const auto t = c.cast<py::sequence>();
          const Cell cell{t[0].cast<int>(), t[1].cast<int>()};
          if (!g.in_bounds(cell) || g.blocked(cell) ||
              (!out.path.empty() && (std::abs(cell.x - prev.x) > 1 || std::abs(cell.y - prev.y) > 1))) {
            ok = false;
            break;
          }
          if (!out.path.empty()) out.cost += move_cost(prev, cell);
          out.path.push_back({cell, tick++});
          prev = cell;
        }
        if (ok && !out.path.empty() && out.path.front().cell == req.start && out.path.back().cell == req.goal)
          out.status = planners::PlanStatus::found;
        else {
          out.path.clear();
          out.cost = 0.0;
        }
      }
    } catch (const py::error_already_set&) {
      // A Python error is the planner's failure, reported as no path (never a crash).
      out.path.clear();
      out.status = planners::PlanStatus::no_path;
    }
    out.stats.time_ms = clock.elapsed_ms();
  }

 private:
  py::object obj_;
};

// --- run(): an experiment in memory, rows as a DataFrame.
py::object run(const py::object& exp, py::object trials, std::vector<std::string> sets, int jobs,
               std::string profile) {
  experiments::Overrides ov;
  ov.trials = trials.is_none() ? 0 : trials.cast<int>();
  ov.sets = std::move(sets);
  ov.profile = std::move(profile);
  experiments::ExperimentSpec spec;
  if (py::isinstance<py::str>(exp)) {
    const std::string file = exp.cast<std::string>();
    spec = guarded([&] { return experiments::load_experiment(file, ov, plugins()); });
  } else {
    json doc = to_json(exp);
    spec = guarded([&] { return experiments::load_experiment("<dict>", std::move(doc), ov, plugins()); });
  }
  std::vector<experiments::TrialResult> rows;
  {
    py::gil_scoped_release release;  // Python plugins take it back inside their calls
    rows = experiments::run_experiment(plugins(), spec, jobs < 1 ? 1 : jobs, nullptr, {});
  }
  // Columns: the configuration's sweep/variant values (typed), the method and its plugins, the metrics.
  std::vector<std::string> axes;
  for (const auto& c : spec.configs)
    for (auto it = c.overrides.begin(); it != c.overrides.end(); ++it)
      if (std::find(axes.begin(), axes.end(), it.key()) == axes.end()) axes.push_back(it.key());
  py::dict cols;
  auto column = [&](const std::string& name) -> py::list {
    if (!cols.contains(name)) cols[py::str(name)] = py::list();
    return cols[py::str(name)].cast<py::list>();
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& r : rows) {
    const auto& c = spec.configs[static_cast<size_t>(r.config)];
    const auto& m = c.methods[static_cast<size_t>(r.method)];
    column("config").append(r.config);
    column("config_label").append(c.label);
    column("variant").append(c.variant);
    for (const auto& a : axes) column(a).append(c.overrides.contains(a) ? from_json(c.overrides.at(a)) : py::none());
    column("trial").append(r.trial);
    column("method").append(m.label);
    column("estimator").append(m.estimator.value("type", ""));
    column("risk").append(m.risk.value("type", ""));
    column("planner").append(m.planner.value("type", ""));
    column("seed").append(py::int_(r.seed));
    column("success").append(r.success);
    column("failure").append(r.failure);
    column("ticks").append(r.ticks);
    column("path_length").append(r.success ? r.path_length : nan);
    column("plans").append(r.plans);
    column("planning_time_ms_total").append(r.planning_time_ms_total);
    column("planning_time_ms_median").append(r.planning_time_ms_median);
    column("expansions_total").append(r.expansions_total);
    column("estimation_time_ms").append(r.estimation_time_ms);
    column("risk_time_ms").append(r.risk_time_ms);
    column("tracking_rmse").append(r.tracking_rmse);
    column("min_clearance").append(r.min_clearance);
    column("filter_faults").append(r.filter_faults);
    column("measurements_rejected").append(r.measurements_rejected);
  }
  py::module_ pd = py::module_::import("pandas");
  py::object df = pd.attr("DataFrame")(cols);
  df.attr("attrs")["experiment"] = spec.name;
  df.attr("attrs")["digest"] = spec.digest;
  return df;
}

// --- track(): a registered estimator over recorded measurements.
py::dict track(const std::string& name, py::array_t<double, py::array::c_style | py::array::forcecast> z,
               const py::object& params, int horizon, double measurement_std, int width, int height,
               std::uint64_t seed) {
  if (z.ndim() != 2 || z.shape(1) != 4)
    throw py::value_error("measurements: an (n, 4) array of tick, id, x, y is needed");
  const auto Z = z.unchecked<2>();
  const py::ssize_t n = z.shape(0);
  int count = 0, last_tick = -1;
  for (py::ssize_t r = 0; r < n; ++r) {
    if (!std::isfinite(Z(r, 0)) || Z(r, 0) != std::floor(Z(r, 0)) || Z(r, 0) < 0 || Z(r, 0) > 1e7)
      throw py::value_error("measurements row " + std::to_string(r) + ": tick must be an integer in [0, 1e7]");
    if (Z(r, 0) < last_tick)
      throw py::value_error("measurements row " + std::to_string(r) + ": ticks must not decrease");
    if (!(Z(r, 1) >= 0 && Z(r, 1) < 1e6 && Z(r, 1) == std::floor(Z(r, 1))))
      throw py::value_error("measurements row " + std::to_string(r) + ": id must be an integer in [0, 1e6)");
    last_tick = static_cast<int>(Z(r, 0));
    count = std::max(count, static_cast<int>(Z(r, 1)) + 1);
  }
  json given = params.is_none() ? json::object() : to_json(params);
  given["type"] = name;
  const json resolved = guarded([&] {
    return resolve_plugin("estimator", given, Location{"<track>", ""}, plugins().lookup());
  });
  auto est = guarded([&] { return plugins().estimators.make(resolved); });
  if (est->capabilities().needs_truth)
    throw py::value_error("estimator '" + name + "' needs the true future (an oracle): not for recorded data");
  est->reset({width, height, count, 1.0, measurement_std, seed});
  std::vector<Measurement> tickz;
  Forecast f;
  std::vector<double> ticks, ids, means, covs, fmeans, fcovs;
  std::vector<unsigned char> valid;
  const int first = n ? static_cast<int>(Z(0, 0)) : 0;
  py::ssize_t r = 0;
  {
    py::gil_scoped_release release;
    for (int t = first; t <= last_tick; ++t) {
      tickz.clear();
      for (; r < n && static_cast<int>(Z(r, 0)) == t; ++r)
        tickz.push_back({static_cast<int>(Z(r, 1)), Vec2(Z(r, 2), Z(r, 3))});
      est->step(t, tickz, nullptr);
      est->forecast(horizon, f);
      for (int i = 0; i < count; ++i) {
        ticks.push_back(t);
        ids.push_back(i);
        valid.push_back(f.valid(i));
        for (int k = 0; k <= horizon; ++k) {
          const Vec2& m = f.mean(k, i);
          const Mat2& c = f.cov(k, i);
          auto& M = k == 0 ? means : fmeans;
          auto& C = k == 0 ? covs : fcovs;
          M.insert(M.end(), {m.x(), m.y()});
          C.insert(C.end(), {c(0, 0), c(0, 1), c(1, 0), c(1, 1)});
        }
      }
    }
  }
  const py::ssize_t rows = static_cast<py::ssize_t>(ticks.size());
  py::dict out;
  out["tick"] = py::array_t<double>(rows, ticks.data()).attr("astype")("int64");
  out["id"] = py::array_t<double>(rows, ids.data()).attr("astype")("int64");
  out["valid"] = py::array_t<unsigned char>(rows, valid.data()).attr("astype")("bool");
  out["mean"] = py::array_t<double>({rows, py::ssize_t{2}}, means.data());
  out["cov"] = py::array_t<double>({rows, py::ssize_t{2}, py::ssize_t{2}}, covs.data());
  if (horizon > 0) {
    out["forecast_mean"] = py::array_t<double>({rows, py::ssize_t{horizon}, py::ssize_t{2}}, fmeans.data());
    out["forecast_cov"] =
        py::array_t<double>({rows, py::ssize_t{horizon}, py::ssize_t{2}, py::ssize_t{2}}, fcovs.data());
  }
  const auto st = est->status();
  out["faults"] = st.faults;
  out["rejected"] = st.rejected;
  return out;
}

// --- plan(): one query on a NumPy occupancy grid.
py::dict plan(py::array_t<bool, py::array::c_style | py::array::forcecast> grid, std::pair<int, int> start,
              std::pair<int, int> goal, const std::string& name, const py::object& params,
              long long max_expansions, int connectivity) {
  if (connectivity != 4 && connectivity != 8) throw py::value_error("connectivity: 4 or 8");
  if (grid.ndim() != 2) throw py::value_error("grid: a 2-D array (height, width), True = blocked");
  const py::ssize_t H = grid.shape(0), W = grid.shape(1);
  if (H < 1 || W < 1 || H > 4096 || W > 4096) throw py::value_error("grid: 1..4096 cells per side");
  Grid g(static_cast<int>(W), static_cast<int>(H));
  g.set_connectivity(connectivity == 8 ? Connectivity::eight : Connectivity::four);
  const auto G = grid.unchecked<2>();
  for (py::ssize_t y = 0; y < H; ++y)
    for (py::ssize_t x = 0; x < W; ++x) g.set_blocked({static_cast<int>(x), static_cast<int>(y)}, G(y, x));
  json given = params.is_none() ? json::object() : to_json(params);
  given["type"] = name;
  const json resolved =
      guarded([&] { return resolve_plugin("planner", given, Location{"<plan>", ""}, plugins().lookup()); });
  auto planner = guarded([&] { return plugins().planners.make(resolved); });
  if (planner->capabilities().needs_timed)
    throw py::value_error("planner '" + name + "' searches in time: plan() has a static grid only");
  planners::RiskMap risk;
  risk.reset(g, 1);
  planners::PlanResult res;
  {
    py::gil_scoped_release release;
    planner->solve({{start.first, start.second}, {goal.first, goal.second}, 0}, risk, {max_expansions, 0.0}, res);
  }
  py::list path;
  for (const auto& s : res.path) path.append(py::make_tuple(s.cell.x, s.cell.y));
  py::dict out;
  out["status"] = planners::status_name(res.status);
  out["path"] = path;
  out["cost"] = res.cost;
  out["expansions"] = res.stats.expansions;
  out["time_ms"] = res.stats.time_ms;
  return out;
}

}  // namespace

PYBIND11_MODULE(foresight, m) {
  m.doc() = "foresight: planning on grids among moving obstacles (docs/python.md)";
  m.attr("__version__") = experiments::version_string();

  m.def("plugins", [] {
    py::dict out;
    for (const PluginTable* t : plugins().tables()) {
      py::list names;
      for (const PluginInfo* p : t->plugins()) names.append(p->name);
      out[py::str(t->kind())] = names;
    }
    return out;
  }, "Every registered plugin name, by kind (world, estimator, risk, planner, ...).");

  m.def("run", &run, py::arg("experiment"), py::arg("trials") = py::none(),
        py::arg("sets") = std::vector<std::string>{}, py::arg("jobs") = 1, py::arg("profile") = "",
        "Runs an experiment (a dict, or the path of an experiment file) and returns its rows as a "
        "pandas DataFrame: one row per (configuration, trial, method). `sets` are '--set' overrides "
        "('/pointer=value'). Bad input raises ValueError with the program's one-line message.");

  m.def("track", &track, py::arg("estimator"), py::arg("measurements"), py::arg("params") = py::none(),
        py::arg("horizon") = 0, py::arg("measurement_std") = 0.3, py::arg("width") = 0,
        py::arg("height") = 0, py::arg("seed") = 1,
        "Runs a registered estimator over an (n, 4) array of (tick, id, x, y) measurements, one tick "
        "at a time (ticks without rows are predicted only). Returns a dict of arrays: tick, id, valid, "
        "mean (r, 2), cov (r, 2, 2), and with horizon > 0 forecast_mean (r, H, 2), forecast_cov.");

  m.def("plan", &plan, py::arg("grid"), py::arg("start"), py::arg("goal"), py::arg("planner") = "astar",
        py::arg("params") = py::none(), py::arg("max_expansions") = 0, py::arg("connectivity") = 8,
        "Plans on a static occupancy grid (2-D bool array, [y, x], True = blocked; 8-connected without "
        "corner cutting, or 4) with a registered planner. Returns a dict: status, path [(x, y), ...], "
        "cost, expansions, time_ms.");

  m.def("register_estimator", [](const std::string& name, py::object cls, py::object params, std::string doc) {
    auto specs = specs_from(params);
    plugins().estimators.add(name, doc.empty() ? "Python estimator" : doc, specs,
                             [cls](const Params& p) -> std::unique_ptr<estimators::Estimator> {
                               py::gil_scoped_acquire gil;
                               return std::make_unique<PyEstimator>(cls(from_json(p.raw())));
                             });
  }, py::arg("name"), py::arg("cls"), py::arg("params") = py::none(), py::arg("doc") = "",
     "Registers a Python estimator class under `name` (see the module's docs for its methods).");

  m.def("register_planner", [](const std::string& name, py::object cls, py::object params, std::string doc) {
    auto specs = specs_from(params);
    plugins().planners.add(name, doc.empty() ? "Python planner" : doc, specs,
                           [cls](const Params& p) -> std::unique_ptr<planners::Planner> {
                             py::gil_scoped_acquire gil;
                             return std::make_unique<PyPlanner>(cls(from_json(p.raw())));
                           });
  }, py::arg("name"), py::arg("cls"), py::arg("params") = py::none(), py::arg("doc") = "",
     "Registers a Python planner class under `name`: solve(start, goal, t0, blocked) -> [(x, y), ...] or None.");
}
