// Fixed-size Gaussian beliefs and the covariance repair every filter shares.
//
// A covariance must stay symmetric positive definite. After each step the
// filters symmetrise P = (P + P^T)/2; when a Cholesky factorisation then
// fails, repair_covariance clamps the eigenvalues of the symmetric part to
// at least `floor` (the nearest SPD matrix in the Frobenius norm with that
// floor, N. J. Higham, "Computing a nearest symmetric positive
// semidefinite matrix", Linear Algebra Appl. 103, 1988). A repair is a
// reported fault, never an assert.
#pragma once

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace foresight::estimators {

template <int N>
using VecN = Eigen::Matrix<double, N, 1>;
template <int R, int C = R>
using MatN = Eigen::Matrix<double, R, C>;

/// A Gaussian belief N(x, P) over an N-dimensional state; x(0), x(1) are the position.
template <int N>
struct Gaussian {
  static constexpr int kDim = N;
  VecN<N> x = VecN<N>::Zero();
  MatN<N> P = MatN<N>::Identity();
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

/// P = (P + P^T) / 2 in place.
template <int N>
inline void symmetrise(MatN<N>& P) {
  for (int j = 0; j < N; ++j)
    for (int i = j + 1; i < N; ++i) P(i, j) = P(j, i) = 0.5 * (P(i, j) + P(j, i));
}

/// Cholesky factor L (P = L L^T, lower) of a small fixed-size matrix, by the
/// textbook recurrence (loops the compiler unrolls for N <= 5; Eigen's LLT
/// is not unrolled and took a third of a Kalman step). Returns false when P
/// is not positive definite (a pivot <= 0 or not finite); L is then partial.
template <int N>
inline bool cholesky(const MatN<N>& P, MatN<N>& L) {
  for (int j = 0; j < N; ++j) {
    double d = P(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    const double ljj = std::sqrt(d), inv = 1.0 / ljj;
    L(j, j) = ljj;
    for (int i = j + 1; i < N; ++i) {
      double v = P(i, j);
      for (int k = 0; k < j; ++k) v -= L(i, k) * L(j, k);
      L(i, j) = v * inv;
      L(j, i) = 0.0;
    }
  }
  return true;
}

/// The inverse of a symmetric 2 x 2 matrix in closed form; false unless it is
/// positive definite.
inline bool inverse_spd2(const MatN<2>& S, MatN<2>& inv) {
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  if (!(det > 0.0) || !(S(0, 0) > 0.0) || !std::isfinite(det)) return false;
  inv(0, 0) = S(1, 1) / det;
  inv(1, 1) = S(0, 0) / det;
  inv(0, 1) = inv(1, 0) = -0.5 * (S(0, 1) + S(1, 0)) / det;
  return true;
}

/// Symmetrises P and, when it is not positive definite (or not finite),
/// repairs it. Returns true when a repair was needed (a fault).
template <int N>
bool repair_covariance(MatN<N>& P, double floor = 1e-9) {
  if (!P.allFinite()) {
    P = MatN<N>::Identity();
    return true;
  }
  bool repaired = false;
  const MatN<N> S = 0.5 * (P + P.transpose());
  if ((S - P).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + P.cwiseAbs().maxCoeff())) repaired = true;
  P = S;
  MatN<N> L;
  if (cholesky<N>(P, L)) return repaired;
  Eigen::SelfAdjointEigenSolver<MatN<N>> es(P);
  const VecN<N> ev = es.eigenvalues().cwiseMax(floor);
  P = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  symmetrise<N>(P);
  return true;
}

/// True when P is finite and its Cholesky factorisation succeeds.
/// The same test as cholesky() succeeding, by the square-root-free L D L^T
/// recurrence (positive definite iff every pivot d_j > 0): one division per
/// pivot and no square roots.
template <int N>
inline bool positive_definite(const MatN<N>& P) {
  MatN<N> L;  // unit lower triangle, strictly below the diagonal
  double d[N], inv[N];
  for (int j = 0; j < N; ++j) {
    double dj = P(j, j);
    for (int k = 0; k < j; ++k) dj -= L(j, k) * L(j, k) * d[k];
    if (!(dj > 0.0) || !std::isfinite(dj)) return false;
    d[j] = dj;
    inv[j] = 1.0 / dj;
    for (int i = j + 1; i < N; ++i) {
      double v = P(i, j);
      for (int k = 0; k < j; ++k) v -= L(i, k) * L(j, k) * d[k];
      L(i, j) = v * inv[j];
    }
  }
  return true;
}

}  // namespace foresight::estimators
