#include "alpha_beta.hpp"

#include <algorithm>
#include <cmath>

namespace lab {

using foresight::Vec2;

void AlphaBeta::reset(const foresight::estimators::EstimatorSetup& setup) {
  setup_ = setup;
  tracks_.assign(static_cast<size_t>(std::max(setup.count, 0)), Track{});
  for (auto& t : tracks_) t.s2 = std::max(setup.measurement_std * setup.measurement_std, 1e-6);
  status_ = {};
  tick_ = 0;
}

void AlphaBeta::step(int tick, std::span<const foresight::Measurement> zs, const foresight::TruthWindow*) {
  tick_ = tick;
  for (const auto& m : zs) {
    if (m.id < 0 || m.id >= static_cast<int>(tracks_.size()) || !m.z.allFinite()) {
      ++status_.rejected;
      continue;
    }
    Track& t = tracks_[static_cast<size_t>(m.id)];
    const Vec2 z = foresight::measured_position(m);
    if (!t.seen) {
      t.x = z;
      t.seen = true;
      t.last = tick;
      continue;
    }
    const double dt = std::max(tick - t.last, 1) * setup_.dt;
    const Vec2 predicted = t.x + t.v * dt;
    const Vec2 r = z - predicted;
    t.x = predicted + alpha_ * r;
    t.v += (beta_ / dt) * r;
    t.s2 = 0.9 * t.s2 + 0.1 * 0.5 * r.squaredNorm();
    t.last = tick;
  }
}

void AlphaBeta::forecast(int horizon, foresight::Forecast& out) const {
  out.reset(tick_, static_cast<int>(tracks_.size()), horizon);
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const Track& t = tracks_[i];
    const int id = static_cast<int>(i);
    out.set_valid(id, t.seen);
    if (!t.seen) continue;
    for (int k = 0; k <= horizon; ++k) {
      const double ahead = (tick_ - t.last + k) * setup_.dt;
      out.mean(k, id) = t.x + t.v * ahead;
      out.cov(k, id) = foresight::Mat2::Identity() * (t.s2 * (1.0 + beta_ * k * k));
    }
  }
}

}  // namespace lab
