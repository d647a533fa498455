// The IMM (imm.hpp) as a registered estimator: cv, ct and near-stop modes,
// any measurement model; a bank in trials, a track in `track` and the studies.
#include "estimators/imm.hpp"

#include <memory>

#include "estimators/bank.hpp"
#include "estimators/filter.hpp"

namespace foresight::estimators {

namespace {

// Calls visit(Imm<Z>) built from the parameters and the context.
template <class Visit>
auto build_imm(const Params& p, const FilterContext& c, Visit&& visit) {
  ImmCvModel cv;
  cv.q = p.number("q");
  cv.q_turn = p.number("q_turn");
  cv.bounce = p.boolean("walls") && c.max_x >= 0.0 && c.max_y >= 0.0;
  cv.max_x = c.max_x;
  cv.max_y = c.max_y;
  const CtModel ct{p.number("q"), p.number("q_turn")};
  ImmStopModel stop;
  stop.q = p.number("q_stop");
  stop.q_turn = p.number("q_turn");
  stop.tau = p.number("tau_stop");
  ImmSettings s;
  s.p_stay = p.number("p_stay");
  s.prior = {p.number("mu_cv"), p.number("mu_ct"), p.number("mu_stop")};
  s.v0 = p.number("v0");
  s.w0 = p.number("w0");
  return with_measurement(p, c, [&](auto z) { return visit(Imm<decltype(z)>(cv, ct, stop, z, s)); });
}

ParamSpecs imm_params() {
  ParamSpecs ps = {
      param::number("q", 0.01, 0.0, 1e6, "cv and ct modes: white-noise acceleration, units^2/time^3"),
      param::number("q_turn", 1e-3, 0.0, 1e3, "turn-rate noise spectral density, rad^2/time^3"),
      param::number("q_stop", 1e-4, 0.0, 1e6, "near-stop mode: white-noise acceleration"),
      param::number("tau_stop", 1.0, 1e-6, 1e6, "near-stop mode: velocity decay time, time units"),
      param::number("p_stay", 0.95, 0.0, 1.0, "probability per time unit of keeping the mode"),
      param::number("mu_cv", 0.8, 0.0, 1.0, "prior probability of the cv mode"),
      param::number("mu_ct", 0.1, 0.0, 1.0, "prior probability of the ct mode"),
      param::number("mu_stop", 0.1, 0.0, 1.0, "prior probability of the near-stop mode"),
      param::boolean("walls", true, "the cv mode mirrors at the grid's walls (trials)"),
      param::number("v0", 1.0, 1e-6, 1e3, "initial velocity std per axis, units per time"),
      param::number("w0", 0.1, 1e-6, 1e3, "initial turn-rate std, rad per time"),
  };
  for (auto& z : measurement_params()) ps.push_back(std::move(z));
  return ps;
}

ParamCheck prior_check() {
  return [](const json& j, const Location& at) {
    if (!(j.at("mu_cv").get<double>() + j.at("mu_ct").get<double>() + j.at("mu_stop").get<double>() > 0.0))
      input_error(at.child("mu_cv"), "the prior mode probabilities sum to 0");
  };
}

}  // namespace

void register_imm(Registry<Estimator>& r) {
  r.add("imm",
        "interacting multiple models (Blom & Bar-Shalom 1988): cv, ct and near-stop EKFs; "
        "forecasts carry the modes as a mixture",
        imm_params(),
        [](const Params& p) {
          EstimatorCapabilities caps;
          caps.position_measurements = p.string("measurement") == "position";
          caps.range_bearing_measurements = !caps.position_measurements;
          caps.full_state = true;
          return make_built_estimator(
              [p](const FilterContext& c, auto visit) { return build_imm(p, c, visit); }, caps);
        },
        prior_check());
}

}  // namespace foresight::estimators
