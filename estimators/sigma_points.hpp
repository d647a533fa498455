// Sigma-point schemes for the unscented transform.
//
// Van der Merwe's scaled sigma points (R. van der Merwe, "Sigma-Point Kalman
// Filters for Probabilistic Inference in Dynamic State-Space Models", PhD
// thesis, OGI 2004, §3.2): for a state of dimension n,
//   lambda = alpha^2 (n + kappa) - n,
//   X_0 = m,  X_i = m + sqrt(n + lambda) L_i,  X_{n+i} = m - sqrt(n + lambda) L_i,
// with L = chol(P) (P = L L^T) and weights
//   Wm_0 = lambda / (n + lambda),  Wc_0 = Wm_0 + (1 - alpha^2 + beta),
//   Wm_i = Wc_i = 1 / (2 (n + lambda)).
// alpha (0 < alpha <= 1) sets the spread, beta = 2 is optimal for Gaussian
// priors, kappa is usually 0 or 3 - n. Defaults here: alpha = 1, beta = 2,
// kappa = 0, which puts the points at +/- 2 sigma for n = 4 with
// non-negative covariance weights (so the predicted covariance stays
// positive semi-definite). Small alpha (1e-3) gives large negative weights
// and loses precision.
//
// Julier's symmetric set (S. J. Julier & J. K. Uhlmann, "A new extension of
// the Kalman filter to nonlinear systems", SPIE AeroSense 1997):
//   X_0 = m, X_{+-i} = m +/- sqrt(n + kappa) L_i,
//   W_0 = kappa / (n + kappa), W_i = 1 / (2 (n + kappa)), Wc = Wm;
// it is the Merwe set with alpha = 1, beta = 0 (kappa = 3 - n matches the
// fourth moments of a Gaussian; kappa = 0 drops the centre point).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "estimators/gaussian.hpp"

namespace foresight::estimators {

template <int N>
struct MerweScaledSigmaPoints {
  static constexpr int kPoints = 2 * N + 1;
  using Vector = Eigen::Matrix<double, N, 1>;
  using Matrix = Eigen::Matrix<double, N, N>;
  using Points = Eigen::Matrix<double, N, kPoints>;

  MerweScaledSigmaPoints(double alpha = 1.0, double beta = 2.0, double kappa = 0.0)
      : alpha(alpha), beta(beta), kappa(kappa) {
    lambda = alpha * alpha * (N + kappa) - N;
    scale = std::sqrt(N + lambda);
    wm0 = lambda / (N + lambda);
    wc0 = wm0 + (1.0 - alpha * alpha + beta);
    wi = 1.0 / (2.0 * (N + lambda));
  }

  /// Writes the 2N+1 points as columns. Returns false when P is not positive
  /// definite (its Cholesky factorisation failed); X is then unchanged.
  bool points(const Vector& m, const Matrix& P, Points& X) const {
    Matrix L;
    if (!P.allFinite() || !cholesky<N>(P, L)) return false;
    X.col(0) = m;
    for (int i = 0; i < N; ++i) {
      X.col(1 + i) = m + scale * L.col(i);
      X.col(1 + N + i) = m - scale * L.col(i);
    }
    return true;
  }

  double wm(int i) const { return i == 0 ? wm0 : wi; }
  double wc(int i) const { return i == 0 ? wc0 : wi; }

  double alpha, beta, kappa;
  double lambda, scale, wm0, wc0, wi;
};

/// Julier's set, as a Merwe set with alpha = 1 and beta = 0.
template <int N>
MerweScaledSigmaPoints<N> julier_sigma_points(double kappa) {
  return MerweScaledSigmaPoints<N>(1.0, 0.0, kappa);
}

}  // namespace foresight::estimators
