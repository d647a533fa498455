// make_track, and the bank run as one track (for an estimator without a
// single-track filter of its own).
//
// BankTrack: the estimator is reset for one obstacle (id 0) with tick length
// setup.dt. Time advances by the steps the caller gives; a measurement
// belongs to the tick nearest its time, round(t / dt) (exact when the data
// are sampled at multiples of dt, which is how `track` and the studies run
// it). A prediction only moves the clock: the bank steps to the new tick
// with the next update (or with an empty measurement list when asked for an
// estimate before one). Its estimate is the forecast at k = 0 (positions
// only, dim 2); a prediction k dt ahead reads the bank's forecast at tick
// k round(dt / setup.dt). Outcomes come from the bank's status counters.
#include <cmath>
#include <vector>

#include "core/error.hpp"
#include "estimators/estimator.hpp"

namespace foresight::estimators {

namespace {

class BankTrack final : public Track {
 public:
  BankTrack(std::unique_ptr<Estimator> e, const TrackSetup& s) : e_(std::move(e)), dt_(s.dt) {
    EstimatorSetup es;
    es.width = s.max_x >= 0.0 ? static_cast<int>(std::lround(s.max_x)) + 1 : 0;
    es.height = s.max_y >= 0.0 ? static_cast<int>(std::lround(s.max_y)) + 1 : 0;
    es.count = 1;
    es.dt = s.dt;
    es.measurement_std = s.measurement_std;
    es.seed = s.seed;
    e_->reset(es);
  }
  bool started() const override { return started_; }
  Outcome start(const Vec2& z) override {
    if (!z.allFinite()) return Outcome::rejected;
    started_ = true;
    time_ = 0.0;
    tick_ = stepped_ = 0;
    return step({Measurement{0, z}});
  }
  Outcome predict(double dt) override {
    time_ += dt;
    tick_ = std::max(tick_, static_cast<int>(std::lround(time_ / dt_)));
    return Outcome::ok;
  }
  Outcome update(const Vec2& z) override { return step({Measurement{0, z}}); }
  TrackEstimate estimate() const override {
    flush();
    e_->forecast(0, f_);
    TrackEstimate t;
    t.dim = 2;
    if (f_.count() < 1 || !f_.valid(0)) {
      t.x.setConstant(std::nan(""));
      return t;
    }
    t.x.head<2>() = f_.mean(0, 0);
    t.P.topLeftCorner<2, 2>() = f_.cov(0, 0);
    return t;
  }
  void predict_positions(int K, double dt, Vec2* means, Mat2* covs) const override {
    flush();
    const int m = std::max(1, static_cast<int>(std::lround(dt / dt_)));
    e_->forecast(K * m, f_);
    for (int k = 1; k <= K; ++k) {
      const bool ok = f_.count() >= 1 && f_.valid(0);
      means[k - 1] = ok ? f_.mean(k * m, 0) : Vec2::Constant(std::nan(""));
      covs[k - 1] = ok ? f_.cov(k * m, 0) : Mat2::Constant(std::nan(""));
    }
  }

 private:
  Outcome step(std::vector<Measurement> z) const {
    const EstimatorStatus before = e_->status();
    e_->step(tick_, z, nullptr);
    stepped_ = tick_;
    const EstimatorStatus after = e_->status();
    if (after.rejected > before.rejected) return Outcome::rejected;
    if (after.faults > before.faults) return Outcome::repaired;
    return Outcome::ok;
  }
  // Brings the bank to the clock's tick before it is read.
  void flush() const {
    if (started_ && stepped_ < tick_) step({});
  }

  std::unique_ptr<Estimator> e_;
  double dt_;
  bool started_ = false;
  double time_ = 0.0;
  int tick_ = 0;
  mutable int stepped_ = 0;
  mutable Forecast f_;
};

}  // namespace

std::unique_ptr<Track> make_track(std::unique_ptr<Estimator> e, const TrackSetup& setup) {
  if (!e) throw InputError("estimator", "no estimator");
  if (e->capabilities().needs_truth)
    throw InputError("estimator", "needs the true future, which a track of measurements does not have");
  if (!(setup.dt > 0.0) || !std::isfinite(setup.dt))
    throw InputError("dt", "a track needs a positive step");
  if (auto t = e->single_track(setup)) return t;
  return std::make_unique<BankTrack>(std::move(e), setup);
}

}  // namespace foresight::estimators
