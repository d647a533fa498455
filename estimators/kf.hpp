// The Kalman filter (R. E. Kalman, "A new approach to linear filtering and
// prediction problems", J. Basic Eng. 82(1), 1960), for linear models only
// (motion cv or rw, measurement position).
//
//   predict  x' = F x,  P' = F P F^T + Q          (F, Q cached per dt)
//   update   S = H P H^T + R,  K = P H^T S^-1,
//            x += K (z - H x),  P -= K S K^T = K (P H^T)^T
//
// For `position`, H = [I 0], so P H^T and H P H^T are blocks of P
// (linear_measure). Parameters: those of the models (q, r) and v0 for the
// track start (filter_common.hpp).
#pragma once

#include "estimators/filter_common.hpp"

namespace foresight::estimators {

template <class M, class Z>
class Kf {
  static_assert(M::kLinear && Z::kLinear, "the Kalman filter needs linear models");

 public:
  static constexpr int N = M::kDim;
  using Belief = Gaussian<N>;
  Kf(M m, Z z, const FilterSettings& s) : m_(m), z_(z), s_(s) {
    H_ = z_.template jacobian<N>(VecN<N>::Zero());
    R_ = z_.R();
  }
  Belief init(const Vec2d& z) const { return initial_belief<M>(z_, z, s_); }
  Outcome predict(Belief& b, double dt) const {
    if (dt != dt_) {
      dt_ = dt;
      F_ = m_.jacobian(b.x, dt);
      Q_ = m_.Q(dt);
    }
    b.x = F_ * b.x;
    if constexpr (requires { M::kCvStep; })
      b.P = cv_propagate(b.P, dt) + Q_;
    else
      b.P = F_ * b.P * F_.transpose() + Q_;
    return settle_predicted<N>(b.P);
  }
  Outcome update(Belief& b, const Vec2d& z) const {
    if (!z_.valid(z)) return Outcome::rejected;
    MatN<N, 2> PHt;
    Mat2d S;
    linear_measure<Z, N>(z_, b.x, b.P, PHt, S);
    S += R_;
    Mat2d Si;
    if (!inverse_spd2(S, Si)) return settle<N>(b.P, Outcome::repaired);
    const MatN<N, 2> K = PHt.lazyProduct(Si);
    b.x += K * (z - H_ * b.x);
    b.P.noalias() -= K.lazyProduct(PHt.transpose());  // K S K^T = K (P H^T)^T
    return settle<N>(b.P);
  }
  Gaussian<N> gaussian(const Belief& b) const { return b; }

 private:
  M m_;
  Z z_;
  FilterSettings s_;
  MatN<2, N> H_;
  Mat2d R_;
  mutable double dt_ = -1.0;
  mutable MatN<N> F_ = MatN<N>::Identity(), Q_ = MatN<N>::Zero();
};

}  // namespace foresight::estimators
