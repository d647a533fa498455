// The interacting multiple model estimator (H. A. P. Blom & Y. Bar-Shalom,
// "The interacting multiple model algorithm for systems with Markovian
// switching coefficients", IEEE Trans. Automatic Control 33(8), 1988;
// Bar-Shalom, Li & Kirubarajan, "Estimation with Applications to Tracking and
// Navigation", 2001, §11.6.6).
//
// r = 3 mode-matched extended Kalman filters (ekf.hpp) on one state
// x = (px, py, vx, vy, w):
//   0 cv    constant velocity (p += v dt; mirrored at the grid's walls in
//           trials when `walls`), w carried unchanged (noise q_turn dt);
//           Q = white-noise acceleration q on (p, v)
//   1 ct    coordinated turn (models.hpp's CtModel: q on (p, v), q_turn on w)
//   2 stop  near stop: the velocity decays, v' = a v with a = exp(-dt / tau),
//           p' = p + tau (1 - a) v; Q = white-noise acceleration q_stop
// and a Markov chain over the modes with, per step of length dt,
//   Pi_jj = p_stay^dt,  Pi_ij = (1 - Pi_jj) / (r - 1)   (p_stay per time unit).
// One cycle, from mode estimates (x_i, P_i) and probabilities mu_i:
//   mixing      c_j = sum_i Pi_ij mu_i,  mu_i|j = Pi_ij mu_i / c_j,
//               x0_j = sum_i mu_i|j x_i,
//               P0_j = sum_i mu_i|j (P_i + (x_i - x0_j)(x_i - x0_j)^T)
//   filtering   each mode's EKF predicts (x0_j, P0_j) by its model and
//               updates with z; its likelihood is
//               L_j = N(r_j; 0, S_j), r_j = z - h(x_j^-), S_j = H P_j^- H^T + R
//   mode update mu_j = L_j c_j / sum_k L_k c_k   (log-sum-exp: no underflow)
//   combination x = sum_j mu_j x_j,  P = sum_j mu_j (P_j + (x_j - x)(x_j - x)^T)
// predict() is mixing + mode-matched prediction (mu <- c); update() is the
// rest. A measurement beyond the 1 - 1e-6 chi-square gate of every mode is
// an outlier: not applied (a fault); 5 in a row restart the track there. A mode with c_j = 0 (possible only with p_stay = 1) keeps its own
// estimate. With p_stay = 1 and all prior weight on one mode the IMM is that
// mode's EKF exactly (tests/estimators/imm_test.cpp).
//
// Forecasts carry the modes as a Gaussian mixture (core/forecast.hpp): at
// k ticks ahead, without measurements, the IMM predictor (mixing and
// prediction, mode probabilities c) gives three components with weights mu_j.
//
// Parameters (typical values): q 0.01 (cv, ct), q_turn 1e-3 rad^2/time^3,
// q_stop 1e-4, tau_stop 1 time unit, p_stay 0.95, prior mu_cv 0.8, mu_ct 0.1,
// mu_stop 0.1, v0 and w0 as for the other filters, and the measurement model
// (position with r, or range_bearing).
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "core/registry.hpp"
#include "estimators/ekf.hpp"
#include "estimators/estimator.hpp"
#include "estimators/filter_common.hpp"

namespace foresight::estimators {

/// The IMM's cv mode on the 5-state: cv (or cv_bounce) on (p, v), w carried.
struct ImmCvModel {
  static constexpr int kDim = 5;
  static constexpr bool kLinear = false;
  using Vec = VecN<5>;
  using Mat = MatN<5>;
  double q = 0.01, q_turn = 1e-3;
  bool bounce = false;  // mirrored at the walls 0..max_x, 0..max_y
  double max_x = 0.0, max_y = 0.0;

  void f(Vec& x, double dt) const {
    Vec4 y = x.head<4>();
    if (bounce)
      cv_bounce(y, dt, max_x, max_y);
    else
      CvModel{q}.f(y, dt);
    x.head<4>() = y;
  }
  Mat jacobian(const Vec& x, double dt) const {
    Mat F = Mat::Identity();
    const Vec4 y = x.head<4>();
    F.topLeftCorner<4, 4>() =
        bounce ? CvBounceModel{q, max_x, max_y}.jacobian(y, dt) : CvModel{q}.jacobian(y, dt);
    return F;
  }
  Mat Q(double dt) const {
    Mat Q = Mat::Zero();
    Q.topLeftCorner<4, 4>() = white_noise_acceleration(q, dt);
    Q(4, 4) = q_turn * dt;
    return Q;
  }
};

/// The IMM's near-stop mode: a decaying velocity, w carried.
struct ImmStopModel {
  static constexpr int kDim = 5;
  static constexpr bool kLinear = true;
  using Vec = VecN<5>;
  using Mat = MatN<5>;
  double q = 1e-4, q_turn = 1e-3, tau = 1.0;

  Mat jacobian(const Vec&, double dt) const {
    const double a = std::exp(-dt / tau), b = tau * (1.0 - a);
    Mat F = Mat::Identity();
    F(0, 2) = F(1, 3) = b;
    F(2, 2) = F(3, 3) = a;
    return F;
  }
  void f(Vec& x, double dt) const { x = jacobian(x, dt) * x; }
  Mat Q(double dt) const {
    Mat Q = Mat::Zero();
    Q.topLeftCorner<4, 4>() = white_noise_acceleration(q, dt);
    Q(4, 4) = q_turn * dt;
    return Q;
  }
};

struct ImmSettings {
  double p_stay = 0.95;                      // per time unit
  std::array<double, 3> prior = {0.8, 0.1, 0.1};  // cv, ct, stop
  double v0 = 1.0, w0 = 0.1;
};

template <int R = 3>
struct ImmBelief {
  std::array<Gaussian<5>, R> mode;
  std::array<double, R> mu{};
  int violations = 0;  // gated measurements in a row
  EIGEN_MAKE_ALIGNED_OPERATOR_NEW
};

template <class Z>
class Imm {
 public:
  static constexpr int N = 5;
  static constexpr int kModes = 3;
  static constexpr int kMaxComponents = kModes;
  using Belief = ImmBelief<kModes>;

  Imm(ImmCvModel cv, CtModel ct, ImmStopModel stop, Z z, const ImmSettings& s)
      : cv_(cv), ct_(ct), stop_(stop), z_(z), s_(s) {
    FilterSettings fs;
    fs.v0 = s.v0;
    fs.w0 = s.w0;
    fs_ = fs;
  }

  Belief init(const Vec2d& z) const {
    Belief b;
    const Gaussian<5> g = initial_belief<CtModel>(z_, z, fs_);
    double sum = 0.0;
    for (double p : s_.prior) sum += p;
    for (int j = 0; j < kModes; ++j) {
      b.mode[j] = g;
      b.mu[j] = sum > 0.0 ? s_.prior[j] / sum : 1.0 / kModes;
    }
    return b;
  }

  /// Mixing, then each mode's prediction; mu becomes the predicted c.
  Outcome predict(Belief& b, double dt) const {
    const double stay = std::pow(s_.p_stay, dt), move = (1.0 - stay) / (kModes - 1);
    std::array<double, kModes> c{};
    for (int j = 0; j < kModes; ++j)
      for (int i = 0; i < kModes; ++i) c[j] += (i == j ? stay : move) * b.mu[i];
    std::array<Gaussian<5>, kModes> mixed;
    for (int j = 0; j < kModes; ++j) {
      if (!(c[j] > 0.0)) {  // unreachable mode (p_stay = 1 and mu_j = 0): its own estimate
        mixed[j] = b.mode[j];
        continue;
      }
      VecN<5> x = VecN<5>::Zero();
      std::array<double, kModes> w{};
      for (int i = 0; i < kModes; ++i) {
        w[i] = (i == j ? stay : move) * b.mu[i] / c[j];
        x += w[i] * b.mode[i].x;
      }
      MatN<5> P = MatN<5>::Zero();
      for (int i = 0; i < kModes; ++i) {
        if (w[i] == 0.0) continue;
        const VecN<5> d = b.mode[i].x - x;
        P += w[i] * (b.mode[i].P + d * d.transpose());
      }
      mixed[j].x = x;
      mixed[j].P = P;
    }
    Outcome o = Outcome::ok;
    merge(o, ekf(cv_).predict(mixed[0], dt));
    merge(o, ekf(ct_).predict(mixed[1], dt));
    merge(o, ekf(stop_).predict(mixed[2], dt));
    b.mode = mixed;
    double sum = 0.0;
    for (double v : c) sum += v;
    for (int j = 0; j < kModes; ++j) b.mu[j] = c[j] / sum;
    return o;
  }

  /// Each mode's EKF update and its likelihood; the mode probabilities.
  Outcome update(Belief& b, const Vec2d& z) const {
    if (!z_.valid(z)) return Outcome::rejected;
    std::array<double, kModes> ll{};
    Outcome o = Outcome::ok;
    double nis = std::numeric_limits<double>::infinity();
    for (int j = 0; j < kModes; ++j) ll[j] = log_likelihood(b.mode[j], z, nis);
    // An outlier no mode explains (beyond the 1 - 1e-6 gate of every mode)
    // is not applied; kReset of them in a row restart the track at z.
    if (!(nis <= kGate)) {
      if (++b.violations >= kReset) b = init(z);
      return Outcome::repaired;
    }
    b.violations = 0;
    merge(o, ekf(cv_).update(b.mode[0], z));
    merge(o, ekf(ct_).update(b.mode[1], z));
    merge(o, ekf(stop_).update(b.mode[2], z));
    double top = -std::numeric_limits<double>::infinity();
    for (int j = 0; j < kModes; ++j)
      if (b.mu[j] > 0.0 && ll[j] > top) top = ll[j];
    if (!std::isfinite(top)) return Outcome::repaired;  // no mode explains z: keep mu (a fault)
    std::array<double, kModes> w{};
    double sum = 0.0;
    for (int j = 0; j < kModes; ++j) {
      w[j] = b.mu[j] > 0.0 && std::isfinite(ll[j]) ? b.mu[j] * std::exp(ll[j] - top) : 0.0;
      sum += w[j];
    }
    for (int j = 0; j < kModes; ++j) b.mu[j] = w[j] / sum;
    return o;
  }

  /// The combination: moment-matched over the modes.
  Gaussian<5> gaussian(const Belief& b) const {
    Gaussian<5> g;
    g.x.setZero();
    for (int j = 0; j < kModes; ++j)
      if (b.mu[j] != 0.0) g.x += b.mu[j] * b.mode[j].x;
    g.P.setZero();
    for (int j = 0; j < kModes; ++j) {
      if (b.mu[j] == 0.0) continue;
      const VecN<5> d = b.mode[j].x - g.x;
      g.P += b.mu[j] * (b.mode[j].P + d * d.transpose());
    }
    symmetrise<5>(g.P);
    return g;
  }

  /// Forecast mixture: one component per mode with weight mu_j.
  template <class C>
  int forecast_components(const Belief& b, C* out) const {
    for (int j = 0; j < kModes; ++j) {
      out[j].w = b.mu[j];
      out[j].m = b.mode[j].x.template head<2>();
      out[j].C = b.mode[j].P.template topLeftCorner<2, 2>();
    }
    return kModes;
  }

  template <class C>
  int current_components(const Belief& b, C* out) const {
    return forecast_components(b, out);
  }

  const ImmSettings& settings() const { return s_; }

 private:
  template <class M>
  Ekf<M, Z> ekf(const M& m) const {
    return Ekf<M, Z>(m, z_, fs_);
  }
  static void merge(Outcome& o, Outcome step) {
    if (step == Outcome::repaired) o = Outcome::repaired;
  }
  static constexpr double kGate = 27.631021115928547;  // chi-square 2 dof, 1 - 1e-6
  static constexpr int kReset = 5;
  // ln N(r; 0, S) of the measurement under one mode's prediction; nis = min(nis, r^T S^-1 r).
  double log_likelihood(const Gaussian<5>& g, const Vec2d& z, double& nis) const {
    const MatN<2, 5> H = z_.template jacobian<5>(g.x);
    const Mat2d S = H * g.P * H.transpose() + z_.R();
    Mat2d Si;
    if (!inverse_spd2(S, Si)) return -std::numeric_limits<double>::infinity();
    const Vec2d r = z_.residual(z, z_.template h<5>(g.x));
    nis = std::min(nis, r.dot(Si * r));
    const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
    constexpr double kLog2Pi = 1.8378770664093453;
    return -0.5 * (r.dot(Si * r) + std::log(det)) - kLog2Pi;
  }

  ImmCvModel cv_;
  CtModel ct_;
  ImmStopModel stop_;
  Z z_;
  ImmSettings s_;
  FilterSettings fs_;
};

/// Registers "imm" (imm.cpp).
void register_imm(Registry<Estimator>& estimators);

}  // namespace foresight::estimators
