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
// The adapted Q is a per-step matrix for the length of the first step; a
// step of another length (beyond 0.1 %: a gap in the data) is predicted with
// the model's Q(dt) and does not adapt Q. An update whose normalised
// innovation is beyond the 1 - 1e-6 chi-square gate is applied but does not
// adapt Q and R (a fault: an outlier must not blow the noise estimates up).
//
// Parameters: forgetting a in [0, 1] (0.3), adapt (both, q, r), and the UKF's.
#pragma once

#include <cmath>

#include "estimators/ukf.hpp"

namespace foresight::estimators {

template <int N>
struct AdaptiveBelief {
  Gaussian<N> g;
  MatN<N> Q = MatN<N>::Zero();
  Mat2d R = Mat2d::Zero();
  bool q_set = false;
  double step = 0.0;         // the step length Q was adapted for (the first prediction's)
  bool step_matches = true;  // the last prediction had that length

  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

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
      b.Q = m_.Q(dt);
      b.step = dt;
      b.q_set = true;
    }
    // The adapted Q belongs to one step length: a gap or a short step takes
    // the model's Q(dt), and its correction does not teach Q.
    b.step_matches = std::abs(dt - b.step) <= 1e-3 * b.step;
    return ukf_.predict_with(b.g, dt, b.step_matches ? b.Q : m_.Q(dt));
  }
  /// Chi-square gate, 2 dof, 1 - 1e-6: an innovation beyond it is an
  /// outlier (or a lost track) and must not teach Q and R.
  static constexpr double kAdaptGate = 27.631021115928547;

  Outcome update(Belief& b, const Vec2d& z) const {
    UpdateInfo<N> info;
    Outcome o = ukf_.update_with(b.g, z, b.R, &info);
    if (o == Outcome::rejected) return o;
    // Without the gate one 1000-sigma outlier inflates R and Q by ~1e5; the
    // gain then vanishes, the residuals stay large and keep R large: the
    // filter coasts away for good (tests/estimators/stress_test.cpp).
    if (!(info.nis <= kAdaptGate)) return Outcome::repaired;
    const double a = s_.forgetting;
    if (s_.adapt_q && b.step_matches) {
      const VecN<N> kd = info.gain * info.innovation;
      b.Q = a * b.Q + (1.0 - a) * kd * kd.transpose();
      symmetrise<N>(b.Q);
    }
    if (s_.adapt_r) {
      Vec2d zm;
      Mat2d S;
      MatN<N, 2> Pxz;
      ukf_.measure(b.g, zm, S, Pxz, o);
      const Vec2d e = z_.residual(z, zm);
      b.R = a * b.R + (1.0 - a) * (e * e.transpose() + S);
      symmetrise<2>(b.R);
      if (!positive_definite<2>(b.R)) {
        b.R = z_.R();
        o = Outcome::repaired;
      }
    }
    return o;
  }
  Gaussian<N> gaussian(const Belief& b) const { return b.g; }

 private:
  M m_;
  Z z_;
  FilterSettings s_;
  Ukf<M, Z> ukf_;
};

}  // namespace foresight::estimators
