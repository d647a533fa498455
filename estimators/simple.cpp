#include "estimators/simple.hpp"

#include <cmath>
#include <stdexcept>

#include "estimators/filter.hpp"
#include "estimators/imm.hpp"

namespace foresight::estimators {

void LastObservation::reset(const EstimatorSetup& setup) {
  setup_ = setup;
  last_.assign(static_cast<size_t>(setup.count), Vec2::Zero());
  const double r2 = std::max(setup.measurement_std * setup.measurement_std, 1e-12);
  cov_.assign(static_cast<size_t>(setup.count), Mat2::Identity() * r2);
  seen_.assign(static_cast<size_t>(setup.count), 0);
  status_ = {};
  tick_ = 0;
}

void LastObservation::step(int tick, std::span<const Measurement> zs, const TruthWindow*) {
  tick_ = tick;
  for (const auto& m : zs) {
    if (m.id < 0 || m.id >= setup_.count || !m.z.allFinite()) {
      ++status_.rejected;
      continue;
    }
    const auto i = static_cast<size_t>(m.id);
    last_[i] = measured_position(m);
    if (m.kind == MeasurementKind::range_bearing) {
      // The polar noise carried to Cartesian (first order): J diag(sr^2, sb^2) J^T.
      const double c = std::cos(m.z(1)), s = std::sin(m.z(1)), r = m.z(0);
      Mat2 J;
      J << c, -r * s, s, r * c;
      const Vec2 d(setup_.sensor.range_std * setup_.sensor.range_std,
                   setup_.sensor.bearing_std * setup_.sensor.bearing_std);
      cov_[i] = J * d.asDiagonal() * J.transpose() + Mat2::Identity() * 1e-12;
    }
    seen_[i] = 1;
  }
}

void LastObservation::forecast(int horizon, Forecast& out) const {
  out.reset(tick_, setup_.count, horizon);
  for (int i = 0; i < setup_.count; ++i) {
    const auto ui = static_cast<size_t>(i);
    out.set_valid(i, seen_[ui] != 0);
    if (!seen_[ui]) continue;
    for (int k = 0; k <= horizon; ++k) {
      out.mean(k, i) = last_[ui];
      out.cov(k, i) = cov_[ui];
    }
  }
}

void Oracle::step(int tick, std::span<const Measurement> zs, const TruthWindow* truth) {
  tick_ = tick;
  truth_ = truth;
  for (const auto& m : zs)
    if (m.id < 0 || m.id >= count_ || !m.z.allFinite()) ++status_.rejected;
}

void Oracle::forecast(int horizon, Forecast& out) const {
  out.reset(tick_, count_, horizon);
  if (truth_ == nullptr || truth_->horizon < horizon || truth_->count != count_) {
    // The runner promised a window; without one the oracle knows nothing.
    for (int i = 0; i < count_; ++i) out.set_valid(i, false);
    return;
  }
  const Mat2 C = Mat2::Identity() * (std_ * std_);
  for (int i = 0; i < count_; ++i)
    for (int k = 0; k <= horizon; ++k) {
      out.mean(k, i) = truth_->at(k, i);
      out.cov(k, i) = C;
    }
}

void register_plugins(Registry<Estimator>& r) {
  r.add("last_observation", "last measurement, zero velocity: the classic A* baseline's knowledge",
        {}, [](const Params&) { return std::make_unique<LastObservation>(); });
  register_filters(r);
  register_imm(r);
  r.add("oracle", "the true future positions: an upper bound for any filter",
        {param::number("std", 0.05, 1e-6, 10.0, "std of the reported covariance, cells")},
        [](const Params& p) { return std::make_unique<Oracle>(p.number("std")); });
}

}  // namespace foresight::estimators
