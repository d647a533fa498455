// The unscented Kalman filter, additive noise (S. J. Julier & J. K. Uhlmann,
// "Unscented filtering and nonlinear estimation", Proc. IEEE 92(3), 2004;
// E. A. Wan & R. van der Merwe, "The unscented Kalman filter for nonlinear
// estimation", AS-SPCC 2000).
//
// With sigma points X_i and weights Wm_i, Wc_i of (x, P) (sigma_points.hpp:
// Merwe scaled points with alpha, beta, kappa, or Julier's with kappa):
//   predict  Y_i = f(X_i),  x' = sum Wm_i Y_i,
//            P' = Q + sum Wc_i (Y_i - x')(Y_i - x')^T
//   update   points redrawn from (x', P'),  Z_i = h(X_i),  z^ = mean(Z)
//            (Z::mean: circular for bearings),
//            S = R + sum Wc_i r_i r_i^T,  Pxz = sum Wc_i (X_i - x')(r_i)^T,
//            r_i = r(Z_i, z^);  K = Pxz S^-1,  x += K r(z, z^),  P -= K S K^T
// A predicted mean outside the model's domain (possible when alpha < 1 makes
// Wm_0 negative) is projected back (M::project).
//
// `linear_shortcut`: where the model says f is affine over the sigma points
// (always for cv and rw, away from the walls for cv_bounce) the transform is
// exactly F x, F P F^T + Q, and for a linear h the update is exactly the
// Kalman one; both are taken in closed form (identical up to rounding,
// several times cheaper; F P F^T by blocks for the constant-velocity step,
// models.hpp cv_propagate).
//
// Parameters (typical values): alpha in (0, 1] (1: points at +/- sqrt(n)
// sigma with non-negative weights; 1e-3 the classic small spread), beta = 2
// (Gaussian prior), kappa = 0 (or 3 - n), plus the models' and v0.
#pragma once

#include "estimators/filter_common.hpp"
#include "estimators/sigma_points.hpp"

namespace foresight::estimators {

/// What an update saw, for the adaptive filter.
template <int N>
struct UpdateInfo {
  Vec2d innovation = Vec2d::Zero();
  MatN<N, 2> gain = MatN<N, 2>::Zero();
  double nis = 0.0;  // normalised innovation squared d^T S^-1 d
};

template <class M, class Z>
class Ukf {
 public:
  static constexpr int N = M::kDim;
  static constexpr int kPoints = 2 * N + 1;
  using Belief = Gaussian<N>;
  using Points = MatN<N, kPoints>;

  Ukf(M m, Z z, const FilterSettings& s)
      : m_(m), z_(z), s_(s),
        sp_(s.julier ? julier_sigma_points<N>(s.kappa)
                     : MerweScaledSigmaPoints<N>(s.alpha, s.beta, s.kappa)) {}
  Belief init(const Vec2d& z) const { return initial_belief<M>(z_, z, s_); }
  Outcome predict(Belief& b, double dt) const {
    if (dt != dt_) {  // Q per step length, cached
      dt_ = dt;
      Q_ = m_.Q(dt);
    }
    return predict_with(b, dt, Q_);
  }
  Outcome update(Belief& b, const Vec2d& z) const { return update_with(b, z, R_, nullptr); }
  Gaussian<N> gaussian(const Belief& b) const { return b; }
  const MerweScaledSigmaPoints<N>& scheme() const { return sp_; }
  const Z& measurement_model() const { return z_; }

  Outcome predict_with(Belief& b, double dt, const MatN<N>& Q) const {
    if (s_.linear_shortcut && m_.affine_over(b.x, b.P, sp_.scale, dt)) {
      if constexpr (requires { M::kCvStep; } || requires { M::kCvStepWhereAffine; }) {
        b.P = cv_propagate(b.P, dt) + Q;
      } else {
        const MatN<N> F = m_.jacobian(b.x, dt);
        b.P = F * b.P * F.transpose() + Q;
      }
      m_.f(b.x, dt);
      return settle_predicted<N>(b.P);
    }
    Outcome o = Outcome::ok;
    Points X;
    points(b, X, o);
    for (int i = 0; i < kPoints; ++i) {
      VecN<N> xi = X.col(i);
      m_.f(xi, dt);
      X.col(i) = xi;
    }
    VecN<N> mean = sp_.wm0 * X.col(0);
    for (int i = 1; i < kPoints; ++i) mean += sp_.wi * X.col(i);
    m_.project(mean);
    MatN<N> P = Q;
    for (int i = 0; i < kPoints; ++i) {
      const VecN<N> d = X.col(i) - mean;
      P.noalias() += sp_.wc(i) * d * d.transpose();
    }
    b.x = mean;
    b.P = P;
    return settle_predicted<N>(b.P, o);
  }

  /// Measurement mean and covariance (without R) of h over (x, P), and the cross covariance.
  void measure(const Belief& b, Vec2d& zm, Mat2d& S, MatN<N, 2>& Pxz, Outcome& o) const {
    if (s_.linear_shortcut && Z::kLinear) {
      zm = z_.template h<N>(b.x);
      linear_measure<Z, N>(z_, b.x, b.P, Pxz, S);
      return;
    }
    Points X;
    Belief c = b;
    points(c, X, o);
    MatN<2, kPoints> Zs;
    for (int i = 0; i < kPoints; ++i) Zs.col(i) = z_.template h<N>(VecN<N>(X.col(i)));
    zm = z_.mean(Zs, sp_.wm0, sp_.wi);
    S.setZero();
    Pxz.setZero();
    for (int i = 0; i < kPoints; ++i) {
      const Vec2d dz = z_.residual(Vec2d(Zs.col(i)), zm);
      S.noalias() += sp_.wc(i) * dz * dz.transpose();
      Pxz.noalias() += sp_.wc(i) * (X.col(i) - c.x) * dz.transpose();
    }
  }

  Outcome update_with(Belief& b, const Vec2d& z, const Mat2d& R, UpdateInfo<N>* info) const {
    if (!z_.valid(z)) return Outcome::rejected;
    Outcome o = Outcome::ok;
    Vec2d zm;
    Mat2d S;
    MatN<N, 2> Pxz;
    measure(b, zm, S, Pxz, o);
    S += R;
    Mat2d Si;
    if (!inverse_spd2(S, Si)) return settle<N>(b.P, Outcome::repaired);
    const MatN<N, 2> K = Pxz.lazyProduct(Si);
    const Vec2d d = z_.residual(z, zm);
    b.x += K * d;
    b.P.noalias() -= K.lazyProduct(Pxz.transpose());  // K S K^T = K Pxz^T
    if (info) {
      info->innovation = d;
      info->gain = K;
      info->nis = d.dot(Si * d);
    }
    return settle<N>(b.P, o);
  }

 private:
  // Sigma points of b; a covariance that cannot be factored is repaired first.
  void points(Belief& b, Points& X, Outcome& o) const {
    if (sp_.points(b.x, b.P, X)) return;
    o = Outcome::repaired;
    repair_covariance<N>(b.P);
    if (!sp_.points(b.x, b.P, X)) {  // cannot happen after a repair; never loop
      b.P = MatN<N>::Identity();
      sp_.points(b.x, b.P, X);
    }
  }

  M m_;
  Z z_;
  FilterSettings s_;
  MerweScaledSigmaPoints<N> sp_;
  Mat2d R_ = z_.R();
  mutable double dt_ = -1.0;
  mutable MatN<N> Q_ = MatN<N>::Zero();
};

}  // namespace foresight::estimators
