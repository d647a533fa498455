// What the filters (kf.hpp, ekf.hpp, ukf.hpp, aukf.hpp, pf.hpp) share.
//
// Every filter is a template over a motion model M and a measurement model Z
// (models.hpp), on fixed-size Eigen types, and offers
//   Belief init(z)                     a track from its first measurement
//   Outcome predict(Belief&, dt)       one step of length dt
//   Outcome update(Belief&, z)         one measurement
//   Gaussian<N> gaussian(const Belief&)
// and never throws: a covariance that lost positive definiteness is
// repaired and the step reports Outcome::repaired (estimator.hpp); a non-finite measurement
// is Outcome::rejected and leaves the belief unchanged.
//
// Track start (all filters, initial_belief): position and its covariance
// from the measurement (Z::position_of; for `position`, z and r^2 I),
// velocity 0 with std v0 per axis, turn rate 0 with std w0 (ct).
#pragma once

#include <cstdint>
#include <type_traits>

#include "estimators/estimator.hpp"  // Outcome
#include "estimators/gaussian.hpp"
#include "estimators/models.hpp"

namespace foresight::estimators {

/// Settings shared by the filters (each reads the ones it uses).
struct FilterSettings {
  double v0 = 1.0;  // initial velocity std per axis
  double w0 = 0.1;  // initial turn-rate std (ct), rad per time unit
  // ukf, aukf
  bool julier = false;  // Julier's points instead of Merwe's
  double alpha = 1.0, beta = 2.0, kappa = 0.0;
  bool linear_shortcut = true;
  // aukf
  double forgetting = 0.3;
  bool adapt_q = true, adapt_r = true;
  double q_bound = 100.0, r_bound = 100.0;  // Q0 / b <= Q <= b Q0, the same for R
  int reset_after = 5;                      // gated updates in a row before a restart
  // pf
  int particles = 1000;
  double resample_threshold = 0.5;
  double kernel_scale = 1.0;  // regularised resampling: bandwidth / h_opt (0: none)
  bool sampled_forecast = false;  // forecasts draw the process noise (else closed form)
  std::uint64_t seed = 1;
};

template <class M, class Z>
Gaussian<M::kDim> initial_belief(const Z& zm, const Vec2d& z, const FilterSettings& s) {
  constexpr int N = M::kDim;
  Gaussian<N> b;
  Vec2d p;
  Mat2d C;
  zm.position_of(z, p, C);
  b.x.setZero();
  b.x.template head<2>() = p;
  b.P.setZero();
  b.P.template topLeftCorner<2, 2>() = C;
  b.P(2, 2) = b.P(3, 3) = s.v0 * s.v0;
  if constexpr (N == 5) b.P(4, 4) = s.w0 * s.w0;
  return b;
}

/// Checks, repairs and reports a covariance after an update (where a
/// subtraction can cost definiteness): symmetrise, then a Cholesky test.
template <int N>
inline Outcome settle(MatN<N>& P, Outcome o = Outcome::ok) {
  symmetrise<N>(P);
  if (!positive_definite<N>(P)) {
    repair_covariance<N>(P);
    return Outcome::repaired;
  }
  return o;
}

/// The same after a prediction F P F^T + Q, which keeps a definite P
/// definite: symmetrise and check finiteness only (a P that lost
/// definiteness by rounding is caught by the next update's test or by the
/// next sigma-point factorisation).
template <int N>
inline Outcome settle_predicted(MatN<N>& P, Outcome o = Outcome::ok) {
  symmetrise<N>(P);
  if (!P.allFinite()) {
    repair_covariance<N>(P);
    return Outcome::repaired;
  }
  return o;
}

/// P H^T and H P H^T of a linear measurement model; for `position` (H = [I 0])
/// they are blocks of P, with no product.
template <class Z, int N>
inline void linear_measure(const Z& z, const VecN<N>& x, const MatN<N>& P, MatN<N, 2>& PHt,
                           Mat2d& HPHt) {
  if constexpr (std::is_same_v<Z, PositionMeasurement>) {
    (void)z;
    (void)x;
    PHt = P.template leftCols<2>();
    HPHt = P.template topLeftCorner<2, 2>();
  } else {
    const MatN<2, N> H = z.template jacobian<N>(x);
    PHt = P * H.transpose();
    HPHt = H * PHt;
  }
}

}  // namespace foresight::estimators
