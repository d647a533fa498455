// Forecasts at walls as Gaussian mixtures (`wall_mixture`, for the Gaussian
// filters with motion cv_bounce).
//
// A single Gaussian cannot describe a bounce: when the predicted belief
// straddles a wall, part of its mass has reflected and part has not, and a
// filter that pushes sigma points (or a linearisation) through the
// reflection averages the two branches. Instead, the forecast here moves
// the current Gaussian N(x, P) of (p, v) by the unbounded constant-velocity
// model (exact and linear: x_k = F x_{k-1}, P_k = F P_{k-1} F^T + Q) and
// then folds it into the grid [0, max_x] x [0, max_y]: the real line of an
// axis a is tiled by [n L, (n + 1) L] (L = max on that axis), and the part
// of the Gaussian in tile n is
//   weight   w_n = Phi(beta) - Phi(alpha),  alpha, beta = (n L - mu, (n+1) L - mu) / sigma
//   moments  the Gaussian truncated to that tile on axis a: with the
//            truncated mean m_t and variance v_t of the coordinate,
//            K = P e_a / sigma^2,  x' = x + K (m_t - mu),  P' = P - K K^T (sigma^2 - v_t)
//            (the other coordinates follow by Gaussian conditioning; exact
//            first and second moments of the truncated Gaussian, S. Kotz et al.;
//            N. L. Johnson, S. Kotz & N. Balakrishnan, "Continuous
//            Univariate Distributions" vol. 1, 1994, §13.10)
//   mapped   into [0, L]: shifted by -n L for even n; mirrored, p -> (n + 1) L - p
//            and v -> -v, for odd n (the reflection the true motion makes).
// Axis x is split first, then each piece on axis y: at most 2 tiles per
// axis are kept (the two of largest mass; the rest, < 1e-3 of the mass for
// a belief narrower than the grid, is dropped and the weights renormalised),
// so a forecast has at most 4 components; pieces under 1e-6 are dropped.
// The filter's own steps (predict, update) are unchanged: only forecasts
// differ, and the current estimate (k = 0) is the filter's Gaussian.
// Approximation: the second split acts on the moment-matched piece of the
// first (exact when x and y are uncorrelated, as for axis-aligned motion).
#pragma once

#include <algorithm>
#include <cmath>

#include "estimators/filter_common.hpp"

namespace foresight::estimators {

namespace wall_detail {

inline double normal_pdf(double x) { return 0.3989422804014327 * std::exp(-0.5 * x * x); }
inline double normal_cdf(double x) { return 0.5 * std::erfc(-x * 0.7071067811865476); }

struct Piece {
  double w = 1.0;
  Vec4 x = Vec4::Zero();
  Mat4 P = Mat4::Identity();
};

/// Splits `in` along axis a (0: x, 1: y) into at most 2 folded pieces.
inline int fold_axis(const Piece& in, int a, double L, Piece* out) {
  const double mu = in.x(a), var = in.P(a, a);
  if (!(L > 0.0) || !std::isfinite(mu) || !std::isfinite(var)) {
    out[0] = in;
    return 1;
  }
  const double sigma = std::sqrt(std::max(var, 0.0));
  auto map_into = [&](Piece& p, long n) {  // tile n -> [0, L]
    if (n % 2 == 0) {
      p.x(a) -= static_cast<double>(n) * L;
    } else {
      p.x(a) = static_cast<double>(n + 1) * L - p.x(a);
      p.x(a + 2) = -p.x(a + 2);
      for (int k : {a, a + 2}) {
        p.P.row(k) = -p.P.row(k);
        p.P.col(k) = -p.P.col(k);
      }
    }
    p.x(a) = std::clamp(p.x(a), 0.0, L);
  };
  if (sigma < 1e-9 * (1.0 + L)) {  // a point: its own tile
    out[0] = in;
    map_into(out[0], static_cast<long>(std::floor(mu / L)));
    return 1;
  }
  // Tiles within 8 sigma, at most 64 of them (the two heaviest are kept).
  const long first = static_cast<long>(std::floor((mu - 8.0 * sigma) / L));
  const long last = std::min(first + 63, static_cast<long>(std::floor((mu + 8.0 * sigma) / L)));
  long best[2] = {first, first};
  double mass[2] = {-1.0, -1.0};
  for (long n = first; n <= last; ++n) {
    const double m = normal_cdf((static_cast<double>(n + 1) * L - mu) / sigma) -
                     normal_cdf((static_cast<double>(n) * L - mu) / sigma);
    if (m > mass[0]) {
      mass[1] = mass[0];
      best[1] = best[0];
      mass[0] = m;
      best[0] = n;
    } else if (m > mass[1]) {
      mass[1] = m;
      best[1] = n;
    }
  }
  const int count = mass[1] > 1e-6 * mass[0] && best[1] != best[0] ? 2 : 1;
  const double total = count == 2 ? mass[0] + mass[1] : mass[0];
  for (int j = 0; j < count; ++j) {
    const long n = best[j];
    const double al = (static_cast<double>(n) * L - mu) / sigma;
    const double be = (static_cast<double>(n + 1) * L - mu) / sigma;
    const double Zm = std::max(mass[j], 1e-300);
    const double pa = normal_pdf(al), pb = normal_pdf(be);
    const double r = (pa - pb) / Zm;
    const double mt = mu + sigma * r;
    // Guard the products alpha phi(alpha) at infinite-looking bounds.
    const double ta = std::isfinite(al) ? al * pa : 0.0, tb = std::isfinite(be) ? be * pb : 0.0;
    const double vt = std::max(var * (1.0 + (ta - tb) / Zm - r * r), 1e-12 * var);
    Piece& p = out[j];
    const Vec4 K = in.P.col(a) / var;
    p.x = in.x + K * (mt - mu);
    p.P = in.P - K * K.transpose() * (var - vt);
    symmetrise<4>(p.P);
    p.w = in.w * mass[j] / total;
    map_into(p, n);
  }
  return count;
}

}  // namespace wall_detail

/// Filter F (with a CvBounceModel) whose forecasts are folded mixtures.
template <class F>
class WallMixture {
 public:
  static constexpr int N = F::N;
  static constexpr int kMaxComponents = 4;
  using Belief = typename F::Belief;
  struct ForecastState {
    Vec4 x = Vec4::Zero();
    Mat4 P = Mat4::Identity();
    EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  };

  WallMixture(F f, const CvBounceModel& walls) : f_(std::move(f)), m_(walls) {}
  Belief init(const Vec2d& z) const { return f_.init(z); }
  Outcome predict(Belief& b, double dt) const { return f_.predict(b, dt); }
  Outcome update(Belief& b, const Vec2d& z) const { return f_.update(b, z); }
  Gaussian<N> gaussian(const Belief& b) const { return f_.gaussian(b); }

  void forecast_start(const Belief& b, ForecastState& s) const {
    const Gaussian<N> g = f_.gaussian(b);
    s.x = g.x;
    s.P = g.P;
  }
  /// The unbounded cv step (the fold comes when the components are written).
  void forecast_advance(ForecastState& s, double dt) const {
    const CvModel cv{m_.q};
    const Mat4 J = cv.jacobian(s.x, dt);
    cv.f(s.x, dt);
    s.P = J * s.P * J.transpose() + cv.Q(dt);
    symmetrise<4>(s.P);
  }
  template <class C>
  int forecast_components(const ForecastState& s, C* out) const {
    wall_detail::Piece in;
    in.x = s.x;
    in.P = s.P;
    wall_detail::Piece px[2], pxy[2];
    const int nx = wall_detail::fold_axis(in, 0, m_.max_x, px);
    int n = 0;
    for (int i = 0; i < nx; ++i) {
      const int ny = wall_detail::fold_axis(px[i], 1, m_.max_y, pxy);
      for (int j = 0; j < ny; ++j) {
        if (pxy[j].w < 1e-6 && n > 0) continue;
        out[n].w = pxy[j].w;
        out[n].m = pxy[j].x.template head<2>();
        out[n].C = pxy[j].P.template topLeftCorner<2, 2>();
        ++n;
      }
    }
    return n;
  }
  const F& inner() const { return f_; }

 private:
  F f_;
  CvBounceModel m_;
};

}  // namespace foresight::estimators
