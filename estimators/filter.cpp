#include "estimators/filter.hpp"

#include <algorithm>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.hpp"
#include "core/params.hpp"
#include "estimators/bank.hpp"
#include "estimators/filters.hpp"
#include "estimators/wall_mixture.hpp"

namespace foresight::estimators {

namespace {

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
    s.q_bound = p.number("q_bound");
    s.r_bound = p.number("r_bound");
    s.reset_after = static_cast<int>(p.integer("reset_after"));
  }
  if (j.contains("particles")) {
    s.particles = static_cast<int>(p.integer("particles"));
    s.resample_threshold = p.number("resample_threshold");
    s.kernel_scale = p.number("kernel_scale");
    s.sampled_forecast = p.string("forecast") == "sampled";
  }
  s.seed = c.seed;
  return s;
}

// Calls visit(filter) with the typed filter the parameters name.
template <class Visit>
auto dispatch(const std::string& type, const Params& p, const FilterContext& c, Visit&& visit) {
  const FilterSettings s = settings_from(p, c);
  const double q = p.number("q");
  const bool mixture = p.raw().contains("wall_mixture") && p.boolean("wall_mixture");
  auto with_filter = [&](auto m, auto z) {
    using M = decltype(m);
    using Z = decltype(z);
    if constexpr (std::is_same_v<M, CvBounceModel>) {  // forecasts folded at the walls
      if (mixture && type == "ekf") return visit(WallMixture<Ekf<M, Z>>(Ekf<M, Z>(m, z, s), m));
      if (mixture && type == "aukf") return visit(WallMixture<Aukf<M, Z>>(Aukf<M, Z>(m, z, s), m));
      if (mixture && type == "ukf") return visit(WallMixture<Ukf<M, Z>>(Ukf<M, Z>(m, z, s), m));
    }
    if (type == "ekf") return visit(Ekf<M, Z>(m, z, s));
    if (type == "aukf") return visit(Aukf<M, Z>(m, z, s));
    if (type == "pf") return visit(Pf<M, Z>(m, z, s));
    if constexpr (M::kLinear && Z::kLinear) {
      if (type == "kf") return visit(Kf<M, Z>(m, z, s));
    }
    return visit(Ukf<M, Z>(m, z, s));  // "ukf" (kf on a non-linear model is refused earlier)
  };
  auto with_motion = [&](auto m) {
    return with_measurement(p, c, [&](auto z) { return with_filter(m, z); });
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

ParamSpecs common_params(const std::string& default_motion) {
  const ParamSpecs z = measurement_params();
  return {
      param::choice("motion", default_motion, {"cv", "cv_bounce", "ct", "rw"},
                    "motion model: constant velocity, with border reflection, coordinated turn, "
                    "random-walk velocity"),
      z[0],
      param::number("q", 0.01, 0.0, 1e6,
                    "process noise spectral density (units^2/time^3; rw: velocity variance per time)"),
      param::number("q_turn", 1e-4, 0.0, 1e3, "ct: turn-rate noise spectral density, rad^2/time^3"),
      param::number("v0", 1.0, 1e-6, 1e3, "initial velocity std per axis, units per time"),
      param::number("w0", 0.1, 1e-6, 1e3, "ct: initial turn-rate std, rad per time"),
      z[1], z[2], z[3], z[4], z[5],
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

ParamSpecs measurement_params() {
  return {
      param::choice("measurement", "position", {"position", "range_bearing"},
                    "measurement model (trials measure positions)"),
      param::number("r", 0.0, 0.0, 1e6,
                    "position measurement std; 0: the sensor's (trials) or 0.3 (track)"),
      param::number("range_std", 0.1, 1e-9, 1e6, "range_bearing: range noise std"),
      param::number("bearing_std", 0.01, 1e-9, 3.0, "range_bearing: bearing noise std, rad"),
      param::number("sensor_x", 0.0, -1e9, 1e9, "range_bearing: sensor position x"),
      param::number("sensor_y", 0.0, -1e9, 1e9, "range_bearing: sensor position y"),
  };
}

void register_filters(Registry<Estimator>& r) {
  auto factory = [](const char* type) {
    return [type](const Params& p) {
      const std::string t = type;
      EstimatorCapabilities caps;
      caps.position_measurements = p.string("measurement") == "position";
      caps.range_bearing_measurements = !caps.position_measurements;
      caps.full_state = true;
      return make_built_estimator(
          [t, p](const FilterContext& c, auto visit) { return dispatch(t, p, c, visit); }, caps);
    };
  };
  r.add("kf", "Kalman filter; linear models only (cv or rw, position)", common_params("cv"),
        factory("kf"), needs(true));
  const ParamSpec mixture = param::boolean(
      "wall_mixture", false,
      "cv_bounce: forecasts as Gaussian mixtures folded at the walls (wall_mixture.hpp)");
  ParamSpecs ekf = common_params("cv_bounce");
  ekf.push_back(mixture);
  r.add("ekf", "extended Kalman filter, analytic Jacobians", ekf, factory("ekf"), needs(false));
  ParamSpecs ukf = common_params("cv_bounce");
  append(ukf, sigma_params());
  ukf.push_back(mixture);
  r.add("ukf", "unscented Kalman filter (paper 2.2); cv_bounce: the paper's obstacles", ukf,
        factory("ukf"));
  ParamSpecs aukf = ukf;
  append(aukf, {param::number("forgetting", 0.3, 0.0, 1.0,
                              "forgetting factor a of the noise estimates (0.3 in Akhlaghi et al.)"),
                param::choice("adapt", "both", {"both", "q", "r"}, "which noise to estimate"),
                param::number("q_bound", 100.0, 1.0, 1e12,
                              "adapted Q stays within [Q0 / q_bound, q_bound Q0] (Q0: the model's)"),
                param::number("r_bound", 100.0, 1.0, 1e12,
                              "adapted R stays within [R0 / r_bound, r_bound R0]"),
                param::integer("reset_after", 5, 1, 1000000,
                               "gated innovations in a row after which the track restarts")});
  r.add("aukf", "adaptive UKF estimating Q and R from innovations (Akhlaghi et al. 2017)", aukf,
        factory("aukf"));
  ParamSpecs pf = common_params("cv_bounce");
  append(pf, {param::integer("particles", 1000, 1, 10000000, "number of particles N"),
              param::number("resample_threshold", 0.5, 0.0, 1.0,
                            "resample when the effective sample size < threshold N"),
              param::number("kernel_scale", 1.0, 0.0, 10.0,
                            "regularised resampling: Gaussian kernel bandwidth in units of "
                            "Musso et al.'s h_opt (0: plain bootstrap)"),
              param::choice("forecast", "moments", {"moments", "sampled"},
                            "forecast: the cloud moved without noise plus the process noise in "
                            "closed form, or with drawn noise (pf.hpp)")});
  r.add("pf", "particle filter, systematic resampling, regularised (Musso et al. 2001)", pf,
        factory("pf"));
}

}  // namespace foresight::estimators
