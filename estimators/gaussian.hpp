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
  P = (0.5 * (P + P.transpose())).eval();  // eval: P and P^T alias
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
  Eigen::LLT<MatN<N>> llt(P);
  if (llt.info() == Eigen::Success) return repaired;
  Eigen::SelfAdjointEigenSolver<MatN<N>> es(P);
  const VecN<N> ev = es.eigenvalues().cwiseMax(floor);
  P = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  symmetrise<N>(P);
  return true;
}

/// True when P is finite and its Cholesky factorisation succeeds.
template <int N>
inline bool positive_definite(const MatN<N>& P) {
  return P.allFinite() && Eigen::LLT<MatN<N>>(P).info() == Eigen::Success;
}

}  // namespace foresight::estimators
