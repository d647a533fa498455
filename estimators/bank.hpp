// A typed filter as a registered estimator: the bank (one filter per
// obstacle, an Estimator) and the single track (a Track), for any filter
// class F of the filter protocol (filter_common.hpp):
//   F::N, F::Belief, init(z), predict(b, dt), update(b, z), gaussian(b)
// and, optionally, forecast hooks:
//   begin_forecast(key)              restart a forecast stream (particle filters)
//   forecast_predict(b, dt)          a forecast step, when it differs from predict
//   F::ForecastState, forecast_start(b, s), forecast_advance(s, dt),
//   forecast_components(s, Component* out) -> n <= F::kMaxComponents
//                                    a forecast carried as a Gaussian mixture
//                                    (the IMM's modes, the reflected branches at
//                                    a wall, wall_mixture.hpp); without them the
//                                    forecast rolls a copy of the belief with
//                                    predict and writes one Gaussian per tick
//   current_components(b, out)       the current estimate (k = 0) as a mixture
//                                    (else the one Gaussian gaussian(b))
// A new filter written to this protocol is an estimator, a `track` filter and
// a study filter with no other code: see BuiltEstimator below and imm.cpp.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/StdVector>

#include "estimators/estimator.hpp"
#include "estimators/filter_common.hpp"

namespace foresight::estimators {

/// What a filter needs from where it runs (built from an EstimatorSetup or a TrackSetup).
struct FilterContext {
  double max_x = -1.0, max_y = -1.0;  // cv_bounce's walls at 0 and max (< 0: none known)
  double r = 0.3;                     // position noise std when the parameter r is 0
  std::uint64_t seed = 1;             // the particle filter's stream
  // Trials with a range_bearing sensor: its station and noise replace the
  // estimator's sensor_x, sensor_y, range_std and bearing_std.
  bool sensor_given = false;
  Vec2 sensor = Vec2::Zero();
  double range_std = 0.1, bearing_std = 0.01;
};

/// One term of a forecast mixture over the position.
struct Component {
  double w = 1.0;
  Vec2 m = Vec2::Zero();
  Mat2 C = Mat2::Identity();
};

namespace detail {

template <class F>
constexpr int max_components() {
  if constexpr (requires { F::kMaxComponents; })
    return F::kMaxComponents;
  else
    return 1;
}

template <class F>
struct ForecastStateOf {
  using type = typename F::Belief;
};
template <class F>
  requires requires { typename F::ForecastState; }
struct ForecastStateOf<F> {
  using type = typename F::ForecastState;
};

/// The forecast protocol with its defaults (header comment).
template <class F>
struct Forecaster {
  using State = typename ForecastStateOf<F>::type;
  static void begin(const F& f, std::uint64_t key) {
    if constexpr (requires { f.begin_forecast(key); }) f.begin_forecast(key);
  }
  static void start(const F& f, const typename F::Belief& b, State& s) {
    if constexpr (requires { f.forecast_start(b, s); })
      f.forecast_start(b, s);
    else
      s = b;
  }
  static void advance(const F& f, State& s, double dt) {
    if constexpr (requires { f.forecast_advance(s, dt); })
      f.forecast_advance(s, dt);
    else if constexpr (requires { f.forecast_predict(s, dt); })
      f.forecast_predict(s, dt);
    else
      f.predict(s, dt);
  }
  /// Writes the mixture (or the one Gaussian) of state s; returns its terms.
  static int components(const F& f, const State& s, Component* out) {
    if constexpr (requires { f.forecast_components(s, out); }) {
      return f.forecast_components(s, out);
    } else {
      const auto g = f.gaussian(s);
      out[0].w = 1.0;
      out[0].m = g.x.template head<2>();
      out[0].C = g.P.template topLeftCorner<2, 2>();
      return 1;
    }
  }
};

/// Moment-matched Gaussian of a mixture (core/forecast.hpp's formula).
inline void moments(const Component* c, int n, Vec2& m, Mat2& C) {
  if (n == 1) {
    m = c[0].m;
    C = c[0].C;
    return;
  }
  double ws = 0.0;
  for (int j = 0; j < n; ++j) ws += c[j].w;
  if (!(ws > 0.0)) ws = 1.0;
  m.setZero();
  for (int j = 0; j < n; ++j) m += (c[j].w / ws) * c[j].m;
  C.setZero();
  for (int j = 0; j < n; ++j) {
    const Vec2 d = c[j].m - m;
    C += (c[j].w / ws) * (c[j].C + d * d.transpose());
  }
}

}  // namespace detail

// ---- one track -----------------------------------------------------------

template <class F>
class FilterTrack final : public Track {
 public:
  explicit FilterTrack(F f) : f_(std::move(f)) {}
  bool started() const override { return started_; }
  Outcome start(const Vec2& z) override {
    if (!z.allFinite()) return Outcome::rejected;
    b_ = f_.init(z);
    started_ = true;
    return Outcome::ok;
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
    using Fc = detail::Forecaster<F>;
    Fc::begin(f_, steps_);
    Fc::start(f_, b_, scratch_);
    Component c[detail::max_components<F>()];
    for (int k = 0; k < K; ++k) {
      Fc::advance(f_, scratch_, dt);
      detail::moments(c, Fc::components(f_, scratch_, c), means[k], covs[k]);
    }
  }
  const F& filter() const { return f_; }
  const typename F::Belief& belief() const { return b_; }

 private:
  F f_;
  typename F::Belief b_{};
  mutable typename detail::Forecaster<F>::State scratch_{};
  bool started_ = false;
  std::uint64_t steps_ = 0;
};

// ---- a bank of tracks ----------------------------------------------------

template <class F>
class FilterBank final : public Estimator {
 public:
  FilterBank(F f, const EstimatorSetup& setup) : f_(std::move(f)), setup_(setup) {
    beliefs_.resize(static_cast<size_t>(setup.count));
    last_tick_.assign(static_cast<size_t>(setup.count), -1);
  }
  void reset(const EstimatorSetup&) override {}  // rebuilt by BuiltEstimator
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
    using Fc = detail::Forecaster<F>;
    constexpr int kMax = detail::max_components<F>();
    out.reset(tick_, setup_.count, horizon, kMax);
    Component c[kMax];
    for (int i = 0; i < setup_.count; ++i) {
      const auto ui = static_cast<size_t>(i);
      if (last_tick_[ui] < 0) {
        out.set_valid(i, false);
        continue;
      }
      const auto g0 = f_.gaussian(beliefs_[ui]);
      out.mean(0, i) = g0.x.template head<2>();
      out.cov(0, i) = g0.P.template topLeftCorner<2, 2>();
      if constexpr (requires { f_.current_components(beliefs_[ui], c); })
        write(out, 0, i, c, f_.current_components(beliefs_[ui], c));  // the IMM's modes
      if (horizon == 0) continue;
      Fc::begin(f_, (static_cast<std::uint64_t>(tick_) << 32) ^ ui);
      Fc::start(f_, beliefs_[ui], scratch_);
      for (int k = 1; k <= horizon; ++k) {
        Fc::advance(f_, scratch_, setup_.dt);
        write(out, k, i, c, Fc::components(f_, scratch_, c));
      }
    }
  }
  EstimatorStatus status() const override { return status_; }

 private:
  static void write(Forecast& out, int k, int i, const Component* c, int n) {
    if (n <= 1) {
      out.mean(k, i) = c[0].m;
      out.cov(k, i) = c[0].C;
      return;
    }
    out.set_components(k, i, n);
    for (int j = 0; j < n; ++j) out.set_component(k, i, j, c[j].w, c[j].m, c[j].C);
    out.finish_mixture(k, i);
  }
  void count(Outcome o) {
    if (o == Outcome::repaired) ++status_.faults;
    if (o == Outcome::rejected) ++status_.rejected;
  }
  F f_;
  EstimatorSetup setup_;
  std::vector<typename F::Belief, Eigen::aligned_allocator<typename F::Belief>> beliefs_;
  mutable typename detail::Forecaster<F>::State scratch_{};
  std::vector<int> last_tick_;
  int tick_ = 0;
  EstimatorStatus status_;
};

// ---- the registered estimator --------------------------------------------

/// Keeps the resolved parameters; builds the typed bank at reset (walls, noise
/// and seed from the setup) and the typed track for make_track. `build` is
///   build(const FilterContext&, auto visit)
/// calling visit(typed filter) once and returning what visit returns
/// (filter.cpp and imm.cpp build theirs from the parameters).
template <class Build>
class BuiltEstimator final : public Estimator {
 public:
  BuiltEstimator(Build build, EstimatorCapabilities caps) : build_(std::move(build)), caps_(caps) {}
  EstimatorCapabilities capabilities() const override { return caps_; }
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
    bank_ = build_(c, [&](auto f) -> std::unique_ptr<Estimator> {
      return std::make_unique<FilterBank<decltype(f)>>(std::move(f), setup);
    });
  }
  void step(int tick, std::span<const Measurement> z, const TruthWindow* t) override {
    bank_->step(tick, z, t);
  }
  void forecast(int horizon, Forecast& out) const override { bank_->forecast(horizon, out); }
  EstimatorStatus status() const override { return bank_ ? bank_->status() : EstimatorStatus{}; }
  std::unique_ptr<Track> single_track(const TrackSetup& s) const override {
    FilterContext c;
    c.max_x = s.max_x;
    c.max_y = s.max_y;
    c.r = s.measurement_std;
    c.seed = s.seed;
    return build_(c, [](auto f) -> std::unique_ptr<Track> {
      return std::make_unique<FilterTrack<decltype(f)>>(std::move(f));
    });
  }

 private:
  Build build_;
  EstimatorCapabilities caps_;
  std::unique_ptr<Estimator> bank_;
};

template <class Build>
std::unique_ptr<Estimator> make_built_estimator(Build build, EstimatorCapabilities caps) {
  return std::make_unique<BuiltEstimator<Build>>(std::move(build), caps);
}

}  // namespace foresight::estimators
