// The adaptive unscented Kalman filter after S. Akhlaghi, N. Zhou & Z. Huang,
// "Adaptive adjustment of noise covariance in Kalman filter for dynamic
// state estimation", IEEE PES General Meeting 2017: a UKF (ukf.hpp) whose
// process and measurement noise covariances are estimated from the
// innovations. With the innovation d = z - z^-, gain K and post-update
// residual e = z - h(x^+),
//   Q <- a Q + (1 - a) K d d^T K^T,
//   R <- a R + (1 - a) (e e^T + S^+),  S^+ = covariance of h over the
//   posterior sigma points (H P^+ H^T for a linear h);
// a = `forgetting` (0.3 in the reference). Q and R start from the models.
//
// What keeps it from diverging (tests/estimators/stress_test.cpp):
//   bounded adaptation  after each adaptation Q is clamped to
//                       Q0 / q_bound <= Q <= q_bound Q0 and R to
//                       R0 / r_bound <= R <= r_bound R0 (Loewner order; Q0, R0
//                       the models'), by clamping the eigenvalues of
//                       L^-1 Q L^-T to [1 / bound, bound], L L^T = Q0 (+ 1e-12 I
//                       when Q0 is singular, e.g. q = 0: Q then stays ~0);
//   outlier gate        an update whose innovation is beyond the 1 - 1e-6
//                       chi-square gate (2 dof, 27.63) even against the widest
//                       R the bound allows, d^T (H P H^T + r_bound R0)^-1 d, is
//                       not applied and adapts nothing (a fault);
//   reset               after `reset_after` such updates in a row the target is
//                       not where the filter thinks (a gap in time, a
//                       manoeuvre): the track restarts at the measurement, as
//                       at track start, with Q0 and R0 (a fault).
//   bias test           white innovations average out; a filter that lags its
//                       target (R grown to explain its own model error, Q
//                       shrunk, the gain gone: the joint adaptation's known
//                       failure) has innovations of one sign. Their
//                       exponential mean m (weight 0.1, ~10 updates) has
//                       covariance S 0.1 / 1.9 when white (S = H P H^T + R);
//                       m^T (S 0.1 / 1.9)^-1 m beyond the same 27.63 gate, 10
//                       or more updates after a (re)start: the track restarts
//                       as above (a fault). Without it 469 of 4 770 stress
//                       recovery checks failed, errors ~10 units with P ~0.03.
// The adapted Q is a per-step matrix for the length of the first step; a
// step of another length (beyond 0.1 %: a gap in the data) is predicted with
// the model's Q(dt) and does not adapt Q.
//
// Parameters (typical values): forgetting a in [0, 1] (0.3), adapt (both, q,
// r), q_bound and r_bound >= 1 (100: a factor 10 in standard deviation each
// way), reset_after >= 1 (5), and the UKF's.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "estimators/ukf.hpp"

namespace foresight::estimators {

template <int N>
struct AdaptiveBelief {
  Gaussian<N> g;
  MatN<N> Q = MatN<N>::Zero();
  MatN<N> Q0 = MatN<N>::Zero();  // the model's Q for `step`
  Mat2d R = Mat2d::Zero();
  bool q_set = false;
  double step = 0.0;         // the step length Q was adapted for (the first prediction's)
  bool step_matches = true;  // the last prediction had that length
  int violations = 0;        // gated updates in a row
  Vec2d bias = Vec2d::Zero();  // exponential mean of the innovations (bias test)
  int updates = 0;             // updates since the track (re)started

  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

/// X clamped to X0 / bound <= X <= bound X0 (Loewner order), through the
/// eigenvalues of L^-1 X L^-T, L L^T = X0 + floor I.
template <int N>
MatN<N> clamp_covariance(const MatN<N>& X, const MatN<N>& X0, double bound) {
  const double floor = 1e-12 * (1.0 + X0.trace() / N);
  MatN<N> A = X0;
  A.diagonal().array() += floor;
  MatN<N> L;
  if (!cholesky<N>(A, L)) return X0;
  const MatN<N> Li = L.template triangularView<Eigen::Lower>().solve(MatN<N>::Identity());
  MatN<N> M = Li * X * Li.transpose();
  symmetrise<N>(M);
  Eigen::SelfAdjointEigenSolver<MatN<N>> es(M);
  if (es.info() != Eigen::Success || !M.allFinite()) return X0;
  const VecN<N> ev = es.eigenvalues().cwiseMax(1.0 / bound).cwiseMin(bound);
  MatN<N> out = L * (es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose()) *
                L.transpose();
  symmetrise<N>(out);
  return out;
}

template <class M, class Z>
class Aukf {
 public:
  static constexpr int N = M::kDim;
  using Belief = AdaptiveBelief<N>;
  Aukf(M m, Z z, const FilterSettings& s) : m_(m), z_(z), s_(s), ukf_(m, z, s) {}
  Belief init(const Vec2d& z) const {
    Belief b;
    b.g = ukf_.init(z);
    b.R = z_.R();
    return b;
  }
  Outcome predict(Belief& b, double dt) const {
    if (!b.q_set) {
      b.Q0 = b.Q = m_.Q(dt);
      b.step = dt;
      b.q_set = true;
    }
    // The adapted Q belongs to one step length: a gap or a short step takes
    // the model's Q(dt), and its correction does not teach Q.
    b.step_matches = std::abs(dt - b.step) <= 1e-3 * b.step;
    return ukf_.predict_with(b.g, dt, b.step_matches ? b.Q : m_.Q(dt));
  }
  /// Chi-square gate, 2 dof, 1 - 1e-6: an innovation beyond it is an
  /// outlier (or a lost track): not applied, and it teaches Q and R nothing.
  static constexpr double kAdaptGate = 27.631021115928547;
  static constexpr double kBiasWeight = 0.1;  // the bias test's exponential weight (~10 updates)
  static constexpr int kBiasWarmup = 10;      // updates after a (re)start before the test

  Outcome update(Belief& b, const Vec2d& z) const {
    if (!z_.valid(z)) return Outcome::rejected;
    // The gate measures the innovation against the widest R the bounds allow
    // (r_bound R0): what a learnable R explains is not an outlier.
    {
      Vec2d zm;
      Mat2d Szz, Si;
      MatN<N, 2> Pxz;
      Outcome om = Outcome::ok;
      ukf_.measure(b.g, zm, Szz, Pxz, om);
      const Vec2d d = z_.residual(z, zm);
      const Mat2d wide = Szz + s_.r_bound * z_.R();
      if (inverse_spd2(wide, Si) && !(d.dot(Si * d) <= kAdaptGate)) {
        if (++b.violations >= std::max(s_.reset_after, 1)) restart(b, z);
        return Outcome::repaired;
      }
      // Bias test: white innovations average out; a filter that lags the
      // target (R grown to explain its own model error, Q shrunk, the gain
      // gone) has innovations of one sign. Their exponential mean m has
      // covariance S l / (2 - l) when white (S = Szz + R, l = kBiasWeight);
      // m beyond the same gate: the track restarts.
      b.bias = (1.0 - kBiasWeight) * b.bias + kBiasWeight * d;
      ++b.updates;
      const Mat2d Sm = (Szz + b.R) * (kBiasWeight / (2.0 - kBiasWeight));
      if (b.updates >= kBiasWarmup && inverse_spd2(Sm, Si) && !(b.bias.dot(Si * b.bias) <= kAdaptGate)) {
        restart(b, z);
        return Outcome::repaired;
      }
    }
    UpdateInfo<N> info;
    Gaussian<N> g = b.g;
    Outcome o = ukf_.update_with(g, z, b.R, &info);
    if (o == Outcome::rejected) return o;
    // Without the gate one 1000-sigma outlier inflates R and Q by ~1e5; the
    // gain then vanishes, the residuals stay large and keep R large: the
    // filter coasts away for good (tests/estimators/stress_test.cpp).
    b.violations = 0;
    b.g = g;
    const double a = s_.forgetting;
    if (s_.adapt_q && b.step_matches) {
      const VecN<N> kd = info.gain * info.innovation;
      b.Q = clamp_covariance<N>(a * b.Q + (1.0 - a) * kd * kd.transpose(), b.Q0, s_.q_bound);
    }
    if (s_.adapt_r) {
      Vec2d zm;
      Mat2d S;
      MatN<N, 2> Pxz;
      ukf_.measure(b.g, zm, S, Pxz, o);
      const Vec2d e = z_.residual(z, zm);
      const Mat2d R0 = z_.R();
      b.R = clamp_covariance<2>(a * b.R + (1.0 - a) * (e * e.transpose() + S), R0, s_.r_bound);
      if (!positive_definite<2>(b.R)) {
        b.R = R0;
        o = Outcome::repaired;
      }
    }
    return o;
  }
  Gaussian<N> gaussian(const Belief& b) const { return b.g; }

 private:
  // The track restarts at z with the models' noise (the step length is kept).
  void restart(Belief& b, const Vec2d& z) const {
    b.g = ukf_.init(z);
    b.R = z_.R();
    b.Q = b.Q0;
    b.violations = 0;
    b.bias.setZero();
    b.updates = 0;
  }

  M m_;
  Z z_;
  FilterSettings s_;
  Ukf<M, Z> ukf_;
};

}  // namespace foresight::estimators
