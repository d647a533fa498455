// Two reference estimators that bracket the UKF.
//
// `last_observation`: what the classic A* baseline knows. The belief is the
// last measurement with zero velocity; its forecast stays at that position
// with covariance r^2 I at every tick ahead.
//
// `oracle`: the true future positions (an upper bound on any filter), with
// a tiny covariance `std`^2 I, so a Mahalanobis gate covers the true cell.
#pragma once

#include <vector>

#include "estimators/estimator.hpp"

namespace foresight::estimators {

class LastObservation final : public Estimator {
 public:
  /// Positions directly; range and bearing as the position they name, with
  /// the polar noise carried to Cartesian.
  EstimatorCapabilities capabilities() const override {
    return {.position_measurements = true, .range_bearing_measurements = true};
  }
  void reset(const EstimatorSetup& setup) override;
  void step(int tick, std::span<const Measurement> z, const TruthWindow*) override;
  void forecast(int horizon, Forecast& out) const override;
  EstimatorStatus status() const override { return status_; }

 private:
  EstimatorSetup setup_;
  std::vector<Vec2> last_;
  std::vector<Mat2, Eigen::aligned_allocator<Mat2>> cov_;
  std::vector<unsigned char> seen_;
  EstimatorStatus status_;
  int tick_ = 0;
};

class Oracle final : public Estimator {
 public:
  explicit Oracle(double std) : std_(std) {}
  EstimatorCapabilities capabilities() const override {
    return {.needs_truth = true, .position_measurements = true, .range_bearing_measurements = true};
  }
  void reset(const EstimatorSetup& setup) override {
    count_ = setup.count;
    status_ = {};
  }
  /// Keeps the truth; measurements are only checked (and bad ones counted).
  void step(int tick, std::span<const Measurement> z, const TruthWindow* truth) override;
  void forecast(int horizon, Forecast& out) const override;
  EstimatorStatus status() const override { return status_; }

 private:
  double std_;
  int count_ = 0;
  int tick_ = 0;
  const TruthWindow* truth_ = nullptr;
  EstimatorStatus status_;
};

}  // namespace foresight::estimators
