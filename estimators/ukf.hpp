// Unscented Kalman filter bank for obstacles moving at constant velocity in
// a bounded grid (the paper's UKF, §2.2).
//
// State x = (px, py, vx, vy) in cells and cells per tick. Motion model
// f (one tick of length dt): p' = p + v dt, then on each axis a position
// outside [0, M] (M = W-1 or H-1) is mirrored and that velocity component
// flips sign: the border reflection of the world, applied to every sigma
// point, so the filter is non-linear near the walls. (A sigma point that
// travels further than M is folded back by repeated reflections; a predicted
// mean outside the walls, possible when alpha < 1 makes the centre weight
// negative, is projected back inside.) Process noise: white
// noise acceleration with spectral density q, per axis
//   Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]   (Bar-Shalom, Li & Kirubarajan,
//   "Estimation with Applications to Tracking and Navigation", 2001, §6.2.2).
// Measurement: z = (px, py) + v, v ~ N(0, r^2 I), r from the sensor.
// Initialisation at an id's first measurement: position = z, velocity 0,
// P = diag(r^2, r^2, v0^2, v0^2).
//
// Prediction is the unscented transform with Merwe scaled sigma points
// (sigma_points.hpp). Update redraws sigma points from the predicted
// (x, P), so that on a linear model the filter equals the Kalman filter
// exactly. Where every sigma point stays inside the walls the transform is
// exactly linear, and `linear_shortcut` then uses x' = F x, P' = F P F^T + Q
// (identical up to rounding, much cheaper: most obstacles are far from a
// wall most of the time); for the same reason (h is linear) the shortcut
// also takes the update in its closed Kalman form. A covariance whose Cholesky fails is symmetrised
// and its eigenvalues clamped; each repair counts as a fault.
//
// Parameters: q (typ. 1e-3 .. 0.1 cells^2/tick^3), alpha, beta, kappa, v0
// (initial velocity std, cells/tick, typ. 1), linear_shortcut.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "estimators/estimator.hpp"
#include "estimators/sigma_points.hpp"

namespace foresight::estimators {

using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4>;

/// One Gaussian belief over (px, py, vx, vy).
struct Belief4 {
  Vec4 x = Vec4::Zero();
  Mat4 P = Mat4::Identity();
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

/// The bounded constant-velocity model: one step of f, in place.
void cv_bounce(Vec4& x, double dt, double max_x, double max_y);

/// Process noise of white-noise acceleration (see above), state order (px, py, vx, vy).
Mat4 white_noise_acceleration(double q, double dt);

/// Symmetrises P and, when it is not positive definite, clamps its
/// eigenvalues to at least `floor`. Returns true when a repair was needed.
bool repair_covariance(Mat4& P, double floor = 1e-9);

struct UkfSettings {
  double q = 0.01;
  double alpha = 1.0, beta = 2.0, kappa = 0.0;
  double v0 = 1.0;
  bool linear_shortcut = true;
  /// From the resolved parameters of UkfBank::params().
  static UkfSettings from(const Params& p);
};

/// The UKF steps on one belief (exposed for tests and other banks).
class UkfCore {
 public:
  UkfCore(const UkfSettings& s, double dt, double max_x, double max_y, double r);
  /// Predicts one tick; returns false when the covariance needed repair.
  bool predict(Belief4& b) const;
  /// Updates with a position measurement; returns false when a repair was needed.
  bool update(Belief4& b, const Vec2& z) const;
  Belief4 init(const Vec2& z) const;
  const MerweScaledSigmaPoints<4>& scheme() const { return sp_; }

 private:
  bool inside_after_step(const Belief4& b) const;
  UkfSettings s_;
  MerweScaledSigmaPoints<4> sp_;
  double dt_, max_x_, max_y_, r_;
  Mat4 F_, Q_;
};

class UkfBank final : public Estimator {
 public:
  explicit UkfBank(const UkfSettings& s) : s_(s) {}
  void reset(const EstimatorSetup& setup) override;
  void step(int tick, std::span<const Measurement> z, const TruthWindow*) override;
  void forecast(int horizon, Forecast& out) const override;
  EstimatorStatus status() const override { return status_; }
  static ParamSpecs params();

 private:
  UkfSettings s_;
  EstimatorSetup setup_;
  std::vector<UkfCore> core_;  // one element (the model), kept in a vector to allow reset
  std::vector<Belief4, Eigen::aligned_allocator<Belief4>> beliefs_;
  std::vector<int> last_tick_;  // -1: not tracked yet
  int tick_ = 0;
  EstimatorStatus status_;
};

}  // namespace foresight::estimators
