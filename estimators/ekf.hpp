// The extended Kalman filter (A. H. Jazwinski, "Stochastic Processes and
// Filtering Theory", 1970, §8.3; Bar-Shalom, Li & Kirubarajan, "Estimation
// with Applications to Tracking and Navigation", 2001, §10.3): the Kalman
// filter on first-order linearisations, with analytic Jacobians (models.hpp).
//
//   predict  F = df/dx at the prior mean,  x' = f(x),  P' = F P F^T + Q
//   update   H = dh/dx at the predicted mean,  S = H P H^T + R,
//            K = P H^T S^-1,  x += K r(z, h(x))   (r = Z::residual: bearings wrap)
//            P = (I - K H) P (I - K H)^T + K R K^T   (Joseph form, which keeps
//            P symmetric positive semi-definite for any gain)
//
// Parameters: those of the models and v0 (filter_common.hpp).
#pragma once

#include "estimators/filter_common.hpp"

namespace foresight::estimators {

template <class M, class Z>
class Ekf {
 public:
  static constexpr int N = M::kDim;
  using Belief = Gaussian<N>;
  Ekf(M m, Z z, const FilterSettings& s) : m_(m), z_(z), s_(s) {}
  Belief init(const Vec2d& z) const { return initial_belief<M>(z_, z, s_); }
  Outcome predict(Belief& b, double dt) const {
    const MatN<N> F = m_.jacobian(b.x, dt);
    m_.f(b.x, dt);
    b.P = F * b.P * F.transpose() + m_.Q(dt);
    return settle_predicted<N>(b.P);
  }
  Outcome update(Belief& b, const Vec2d& z) const {
    if (!z_.valid(z)) return Outcome::rejected;
    const MatN<2, N> H = z_.template jacobian<N>(b.x);
    const Mat2d R = z_.R();
    const MatN<N, 2> PHt = b.P * H.transpose();
    const Mat2d S = H * PHt + R;
    Mat2d Si;
    if (!inverse_spd2(S, Si)) return settle<N>(b.P, Outcome::repaired);
    const MatN<N, 2> K = PHt.lazyProduct(Si);
    b.x += K * z_.residual(z, z_.template h<N>(b.x));
    const MatN<N> IKH = MatN<N>::Identity() - K * H;
    b.P = IKH * b.P * IKH.transpose() + K * R * K.transpose();
    return settle<N>(b.P);
  }
  Gaussian<N> gaussian(const Belief& b) const { return b; }

 private:
  M m_;
  Z z_;
  FilterSettings s_;
};

}  // namespace foresight::estimators
