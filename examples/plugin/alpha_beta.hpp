// An alpha-beta tracker bank: an estimator plugin written outside the tree.
//
// Per obstacle, position x and velocity v (cells, cells per second) with the
// fixed-gain update of the alpha-beta filter (Kalata 1984, "The tracking
// index", IEEE Trans. AES 20(2)), the steady-state Kalman filter of a
// constant-velocity target with position measurements:
//   predict:  x- = x + v dt
//   update:   r = z - x-,  x = x- + alpha r,  v = v + (beta / dt) r
// The filter has no covariance of its own; for the risk models its forecast
// reports s^2 (1 + beta k^2) I at k ticks ahead, s^2 being an exponentially
// weighted mean (weight 0.1) of the squared innovations per axis, started at
// the sensor's variance: a spread that grows with the horizon (as a velocity
// error of about sqrt(beta) s per tick would) and with the tracker's recent
// surprise; a heuristic, not a calibrated covariance.
//
// Parameters: alpha in (0, 1] (typical 0.5; 1 trusts every measurement),
// beta in (0, 1] (typical 0.1; larger follows speed changes sooner).
#pragma once

#include <vector>

#include "estimators/estimator.hpp"

namespace lab {

class AlphaBeta final : public foresight::estimators::Estimator {
 public:
  AlphaBeta(double alpha, double beta) : alpha_(alpha), beta_(beta) {}
  void reset(const foresight::estimators::EstimatorSetup& setup) override;
  void step(int tick, std::span<const foresight::Measurement> measurements,
            const foresight::TruthWindow* truth) override;
  void forecast(int horizon, foresight::Forecast& out) const override;
  foresight::estimators::EstimatorStatus status() const override { return status_; }

 private:
  struct Track {
    foresight::Vec2 x = foresight::Vec2::Zero();
    foresight::Vec2 v = foresight::Vec2::Zero();
    double s2 = 1.0;  // innovation variance estimate per axis
    int last = 0;     // tick of the state
    bool seen = false;
  };
  double alpha_, beta_;
  foresight::estimators::EstimatorSetup setup_;
  std::vector<Track> tracks_;
  foresight::estimators::EstimatorStatus status_;
  int tick_ = 0;
};

}  // namespace lab
