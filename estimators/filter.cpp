#include "estimators/filter.hpp"

#include <algorithm>
#include <vector>

#include "core/error.hpp"

namespace foresight::estimators {

namespace {

// Forecast steps: the particle filter's come from a stream restarted per
// forecast (filters.hpp); the Gaussian filters' are their predictions.
template <class F>
void begin_forecast(const F& f, std::uint64_t key) {
  if constexpr (requires { f.begin_forecast(key); }) f.begin_forecast(key);
}
template <class F>
void forecast_step(const F& f, typename F::Belief& b, double dt) {
  if constexpr (requires { f.forecast_predict(b, dt); })
    f.forecast_predict(b, dt);
  else
    f.predict(b, dt);
}

struct ModelTraits {
  const char* name;
  bool linear;
  bool jacobian;
};
constexpr ModelTraits kMotions[] = {{"cv", true, true},
                                    {"cv_bounce", false, true},
                                    {"ct", false, true},
                                    {"rw", true, true}};
constexpr ModelTraits kMeasurements[] = {{"position", true, true}, {"range_bearing", false, true}};

template <size_t K>
const ModelTraits& traits(const ModelTraits (&table)[K], const std::string& name) {
  for (const auto& t : table)
    if (name == t.name) return t;
  return table[0];  // unreachable: choices are validated
}

FilterSettings settings_from(const Params& p, const FilterContext& c) {
  FilterSettings s;
  s.v0 = p.number("v0");
  s.w0 = p.number("w0");
  const json& j = p.raw();
  if (j.contains("sigma_points")) {
    s.julier = p.string("sigma_points") == "julier";
    s.alpha = p.number("alpha");
    s.beta = p.number("beta");
    s.kappa = p.number("kappa");
    s.linear_shortcut = p.boolean("linear_shortcut");
  }
  if (j.contains("forgetting")) {
    s.forgetting = p.number("forgetting");
    const std::string a = p.string("adapt");
    s.adapt_q = a == "both" || a == "q";
    s.adapt_r = a == "both" || a == "r";
  }
  if (j.contains("particles")) {
    s.particles = static_cast<int>(p.integer("particles"));
    s.resample_threshold = p.number("resample_threshold");
  }
  s.seed = c.seed;
  return s;
}

// Calls visit(filter) with the typed filter the parameters name.
template <class Visit>
auto dispatch(const std::string& type, const Params& p, const FilterContext& c, Visit&& visit) {
  const FilterSettings s = settings_from(p, c);
  const double q = p.number("q");
  const double r = p.number("r") > 0.0 ? p.number("r") : c.r;
  auto with_filter = [&](auto m, auto z) {
    using M = decltype(m);
    using Z = decltype(z);
    if (type == "ekf") return visit(Ekf<M, Z>(m, z, s));
    if (type == "aukf") return visit(Aukf<M, Z>(m, z, s));
    if (type == "pf") return visit(Pf<M, Z>(m, z, s));
    if constexpr (M::kLinear && Z::kLinear) {
      if (type == "kf") return visit(Kf<M, Z>(m, z, s));
    }
    return visit(Ukf<M, Z>(m, z, s));  // "ukf" (kf on a non-linear model is refused earlier)
  };
  auto with_motion = [&](auto m) {
    if (p.string("measurement") == "range_bearing") {
      RangeBearingMeasurement z;
      z.sensor = c.sensor_given ? c.sensor : Vec2d(p.number("sensor_x"), p.number("sensor_y"));
      z.range_std = c.sensor_given ? c.range_std : p.number("range_std");
      z.bearing_std = c.sensor_given ? c.bearing_std : p.number("bearing_std");
      return with_filter(m, z);
    }
    return with_filter(m, PositionMeasurement{r});
  };
  const std::string motion = p.string("motion");
  if (motion == "cv_bounce") {
    if (!(c.max_x >= 0.0 && c.max_y >= 0.0))
      throw InputError("motion", "cv_bounce needs the walls of a grid world; use cv, ct or rw here");
    return with_motion(CvBounceModel{q, c.max_x, c.max_y});
  }
  if (motion == "ct") return with_motion(CtModel{q, p.number("q_turn")});
  if (motion == "rw") {
    RandomWalkModel m;
    m.q = q;
    return with_motion(m);
  }
  return with_motion(CvModel{q});
}

// ---- one track -----------------------------------------------------------

template <class F>
class FilterAdapter final : public Filter {
 public:
  explicit FilterAdapter(F f) : f_(std::move(f)) {}
  int dim() const override { return F::N; }
  bool started() const override { return started_; }
  void start(const Vec2& z) override {
    b_ = f_.init(z);
    started_ = true;
  }
  Outcome predict(double dt) override {
    ++steps_;
    return f_.predict(b_, dt);
  }
  Outcome update(const Vec2& z) override {
    ++steps_;
    return f_.update(b_, z);
  }
  TrackEstimate estimate() const override {
    const auto g = f_.gaussian(b_);
    TrackEstimate e;
    e.dim = F::N;
    e.x.template head<F::N>() = g.x;
    e.P.template topLeftCorner<F::N, F::N>() = g.P;
    return e;
  }
  void predict_positions(int K, double dt, Vec2* means, Mat2* covs) const override {
    scratch_ = b_;
    begin_forecast(f_, steps_);
    for (int k = 0; k < K; ++k) {
      forecast_step(f_, scratch_, dt);
      const auto g = f_.gaussian(scratch_);
      means[k] = g.x.template head<2>();
      covs[k] = g.P.template topLeftCorner<2, 2>();
    }
  }

 private:
  F f_;
  typename F::Belief b_{};
  mutable typename F::Belief scratch_{};
  bool started_ = false;
  std::uint64_t steps_ = 0;
};

// ---- a bank of tracks ----------------------------------------------------

template <class F>
class TypedBank final : public Estimator {
 public:
  TypedBank(F f, const EstimatorSetup& setup) : f_(std::move(f)), setup_(setup) {
    beliefs_.resize(static_cast<size_t>(setup.count));
    last_tick_.assign(static_cast<size_t>(setup.count), -1);
  }
  void reset(const EstimatorSetup&) override {}  // rebuilt by FilterBank
  void step(int tick, std::span<const Measurement> zs, const TruthWindow*) override {
    tick_ = tick;
    for (size_t i = 0; i < beliefs_.size(); ++i) {
      if (last_tick_[i] < 0) continue;
      for (int t = last_tick_[i]; t < tick; ++t) count(f_.predict(beliefs_[i], setup_.dt));
      last_tick_[i] = tick;
    }
    for (const auto& m : zs) {
      if (m.id < 0 || m.id >= setup_.count) {
        ++status_.rejected;
        continue;
      }
      const auto i = static_cast<size_t>(m.id);
      if (last_tick_[i] < 0) {
        if (!m.z.allFinite()) {
          ++status_.rejected;
          continue;
        }
        beliefs_[i] = f_.init(m.z);
        last_tick_[i] = tick;
        continue;
      }
      count(f_.update(beliefs_[i], m.z));
    }
  }
  void forecast(int horizon, Forecast& out) const override {
    out.reset(tick_, setup_.count, horizon);
    for (int i = 0; i < setup_.count; ++i) {
      const auto ui = static_cast<size_t>(i);
      if (last_tick_[ui] < 0) {
        out.set_valid(i, false);
        continue;
      }
      const auto g0 = f_.gaussian(beliefs_[ui]);
      out.mean(0, i) = g0.x.template head<2>();
      out.cov(0, i) = g0.P.template topLeftCorner<2, 2>();
      if (horizon == 0) continue;
      scratch_ = beliefs_[ui];
      begin_forecast(f_, (static_cast<std::uint64_t>(tick_) << 32) ^ ui);
      for (int k = 1; k <= horizon; ++k) {
        forecast_step(f_, scratch_, setup_.dt);
        const auto g = f_.gaussian(scratch_);
        out.mean(k, i) = g.x.template head<2>();
        out.cov(k, i) = g.P.template topLeftCorner<2, 2>();
      }
    }
  }
  EstimatorStatus status() const override { return status_; }

 private:
  void count(Outcome o) {
    if (o == Outcome::repaired) ++status_.faults;
    if (o == Outcome::rejected) ++status_.rejected;
  }
  F f_;
  EstimatorSetup setup_;
  std::vector<typename F::Belief, Eigen::aligned_allocator<typename F::Belief>> beliefs_;
  mutable typename F::Belief scratch_{};
  std::vector<int> last_tick_;
  int tick_ = 0;
  EstimatorStatus status_;
};

// The registered estimator: keeps the parameters, builds the typed bank at reset.
class FilterBank final : public Estimator {
 public:
  FilterBank(std::string type, Params p) : type_(std::move(type)), p_(std::move(p)) {}
  EstimatorCapabilities capabilities() const override {
    const bool position = p_.string("measurement") == "position";
    return {.needs_truth = false, .position_measurements = position,
            .range_bearing_measurements = !position};
  }
  void reset(const EstimatorSetup& setup) override {
    FilterContext c;
    c.max_x = setup.width - 1;
    c.max_y = setup.height - 1;
    c.r = setup.measurement_std;
    c.seed = setup.seed;
    if (setup.sensor.kind == MeasurementKind::range_bearing) {
      c.sensor_given = true;
      c.sensor = setup.sensor.origin;
      c.range_std = setup.sensor.range_std;
      c.bearing_std = setup.sensor.bearing_std;
    }
    bank_ = dispatch(type_, p_, c, [&](auto f) -> std::unique_ptr<Estimator> {
      return std::make_unique<TypedBank<decltype(f)>>(std::move(f), setup);
    });
  }
  void step(int tick, std::span<const Measurement> z, const TruthWindow* t) override {
    bank_->step(tick, z, t);
  }
  void forecast(int horizon, Forecast& out) const override { bank_->forecast(horizon, out); }
  EstimatorStatus status() const override { return bank_ ? bank_->status() : EstimatorStatus{}; }

 private:
  std::string type_;
  Params p_;
  std::unique_ptr<Estimator> bank_;
};

ParamSpecs common_params(const std::string& default_motion) {
  return {
      param::choice("motion", default_motion, {"cv", "cv_bounce", "ct", "rw"},
                    "motion model: constant velocity, with border reflection, coordinated turn, "
                    "random-walk velocity"),
      param::choice("measurement", "position", {"position", "range_bearing"},
                    "measurement model (trials measure positions)"),
      param::number("q", 0.01, 0.0, 1e6,
                    "process noise spectral density (units^2/time^3; rw: velocity variance per time)"),
      param::number("q_turn", 1e-4, 0.0, 1e3, "ct: turn-rate noise spectral density, rad^2/time^3"),
      param::number("v0", 1.0, 1e-6, 1e3, "initial velocity std per axis, units per time"),
      param::number("w0", 0.1, 1e-6, 1e3, "ct: initial turn-rate std, rad per time"),
      param::number("r", 0.0, 0.0, 1e6,
                    "position measurement std; 0: the sensor's (trials) or 0.3 (track)"),
      param::number("range_std", 0.1, 1e-9, 1e6, "range_bearing: range noise std"),
      param::number("bearing_std", 0.01, 1e-9, 3.0, "range_bearing: bearing noise std, rad"),
      param::number("sensor_x", 0.0, -1e9, 1e9, "range_bearing: sensor position x"),
      param::number("sensor_y", 0.0, -1e9, 1e9, "range_bearing: sensor position y"),
  };
}

void append(ParamSpecs& to, ParamSpecs more) {
  for (auto& s : more) to.push_back(std::move(s));
}

ParamSpecs sigma_params() {
  return {
      param::choice("sigma_points", "merwe", {"merwe", "julier"},
                    "Merwe scaled (alpha, beta, kappa) or Julier (kappa) sigma points"),
      param::number("alpha", 1.0, 1e-4, 1.0, "Merwe: sigma-point spread"),
      param::number("beta", 2.0, 0.0, 10.0, "Merwe: prior knowledge of the distribution; 2 for Gaussians"),
      param::number("kappa", 0.0, -3.9, 100.0, "secondary scaling; 0 or 3 - n"),
      param::boolean("linear_shortcut", true,
                     "closed-form steps where the transform is exactly linear"),
  };
}

// kf: linear models only; ekf: a motion model with a Jacobian.
ParamCheck needs(bool linear) {
  return [linear](const json& j, const Location& at) {
    const auto& m = traits(kMotions, j.at("motion").get<std::string>());
    const auto& z = traits(kMeasurements, j.at("measurement").get<std::string>());
    if (linear && !m.linear)
      input_error(at.child("motion"), std::string("the kf needs a linear motion model (cv or rw), not ") + m.name);
    if (linear && !z.linear)
      input_error(at.child("measurement"),
                  std::string("the kf needs a linear measurement model (position), not ") + z.name);
    if (!m.jacobian) input_error(at.child("motion"), std::string(m.name) + " has no Jacobian for the ekf");
    if (!z.jacobian) input_error(at.child("measurement"), std::string(z.name) + " has no Jacobian for the ekf");
  };
}

}  // namespace

std::unique_ptr<Filter> make_filter(const std::string& type, const Params& p,
                                    const FilterContext& c) {
  return dispatch(type, p, c, [](auto f) -> std::unique_ptr<Filter> {
    return std::make_unique<FilterAdapter<decltype(f)>>(std::move(f));
  });
}

const std::vector<std::string>& filter_names() {
  static const std::vector<std::string> names = {"kf", "ekf", "ukf", "aukf", "pf"};
  return names;
}

void register_filters(Registry<Estimator>& r) {
  auto factory = [](const char* type) {
    return [type](const Params& p) { return std::make_unique<FilterBank>(type, p); };
  };
  r.add("kf", "Kalman filter; linear models only (cv or rw, position)", common_params("cv"),
        factory("kf"), needs(true));
  r.add("ekf", "extended Kalman filter, analytic Jacobians", common_params("cv_bounce"),
        factory("ekf"), needs(false));
  ParamSpecs ukf = common_params("cv_bounce");
  append(ukf, sigma_params());
  r.add("ukf", "unscented Kalman filter (paper 2.2); cv_bounce: the paper's obstacles", ukf,
        factory("ukf"));
  ParamSpecs aukf = ukf;
  append(aukf, {param::number("forgetting", 0.3, 0.0, 1.0,
                              "forgetting factor a of the noise estimates (0.3 in Akhlaghi et al.)"),
                param::choice("adapt", "both", {"both", "q", "r"}, "which noise to estimate")});
  r.add("aukf", "adaptive UKF estimating Q and R from innovations (Akhlaghi et al. 2017)", aukf,
        factory("aukf"));
  ParamSpecs pf = common_params("cv_bounce");
  append(pf, {param::integer("particles", 1000, 1, 10000000, "number of particles N"),
              param::number("resample_threshold", 0.5, 0.0, 1.0,
                            "resample when the effective sample size < threshold N")});
  r.add("pf", "bootstrap particle filter, systematic resampling", pf, factory("pf"));
}

}  // namespace foresight::estimators
