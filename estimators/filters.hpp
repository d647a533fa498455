// The filters, as templates over a motion model M and a measurement model Z
// (models.hpp), on fixed-size Eigen types. Each offers
//   Belief init(z)                     a track from its first measurement
//   Outcome predict(Belief&, dt)       one step of length dt
//   Outcome update(Belief&, z)         one measurement
//   Gaussian<N> gaussian(const Belief&)
// and never throws: a covariance that lost positive definiteness is
// repaired and the step reports Outcome::repaired; a non-finite measurement
// is Outcome::rejected and leaves the belief unchanged.
//
// Track start (all filters): position and its covariance from the
// measurement (Z::position_of; for `position`, z and r^2 I), velocity 0 with
// std v0 per axis, turn rate 0 with std w0 (ct).
//
// kf    Kalman filter (R. E. Kalman, 1960), linear models only:
//       x' = F x, P' = F P F^T + Q; K = P H^T S^-1, S = H P H^T + R,
//       x += K (z - H x), P -= K S K^T. F, Q are cached per dt.
// ekf   extended Kalman filter: x' = f(x), F = df/dx at the prior mean;
//       H = dh/dx at the predicted mean; residuals through Z::residual;
//       Joseph-form covariance update (I - KH) P (I - KH)^T + K R K^T.
// ukf   unscented Kalman filter (S. J. Julier & J. K. Uhlmann, Proc. IEEE
//       92(3), 2004; E. A. Wan & R. van der Merwe, AS-SPCC 2000), additive
//       noise: sigma points of (x, P) through f, then redrawn from the
//       prediction and passed through h; Merwe scaled or Julier points
//       (sigma_points.hpp). `linear_shortcut`: where the model says f is
//       affine over the sigma points (always for cv and rw, away from the
//       walls for cv_bounce) the transform is exactly F x, F P F^T + Q, and
//       for a linear h the update is exactly the Kalman one; both are taken
//       in closed form (identical up to rounding, several times cheaper).
// aukf  adaptive UKF after S. Akhlaghi, N. Zhou & Z. Huang, "Adaptive
//       adjustment of noise covariance in Kalman filter for dynamic state
//       estimation", IEEE PES General Meeting 2017: with the innovation
//       d = z - z^-, gain K and post-update residual e = z - h(x^+),
//         Q <- a Q + (1 - a) K d d^T K^T,
//         R <- a R + (1 - a) (e e^T + S^+),  S^+ = covariance of h over the
//       posterior sigma points (H P^+ H^T for a linear h); a = `forgetting`
//       (0.3 in the reference). Q and R start from the models. The adapted Q
//       is a per-step matrix for the length of the first step; a step of
//       another length (beyond 0.1 %: a gap in the data) is predicted with
//       the model's Q(dt) and does not adapt Q. An update
//       whose normalised innovation is beyond the 1 - 1e-6 chi-square gate
//       is applied but does not adapt Q and R (a fault: an outlier must not
//       blow the noise estimates up).
// pf    bootstrap particle filter (N. J. Gordon, D. J. Salmond & A. F. M.
//       Smith, IEE Proc. F 140(2), 1993): particles through f plus noise
//       drawn from Q (its symmetric square root, so a singular Q works),
//       weights times the Gaussian likelihood of the residual, systematic
//       resampling (G. Kitagawa, JCGS 5(1), 1996) when the effective sample
//       size 1 / sum w^2 falls under `resample_threshold` N. All draws come
//       from the filter's own seeded Boost generator. A likelihood that
//       underflows for every particle resets the weights to uniform (a fault).
//       A measurement outside the 1 - 1e-6 gate of every particle means the
//       cloud lost the target (after a long gap in time, or a manoeuvre the
//       model cannot follow): the cloud restarts from that measurement, as at
//       track start (a fault). Without it a bootstrap filter whose cloud was
//       spread over hundreds of cells by a gap keeps one particle's velocity.
#pragma once

#include <cstdint>
#include <limits>
#include <type_traits>

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_01.hpp>

#include "core/random.hpp"
#include "estimators/models.hpp"
#include "estimators/sigma_points.hpp"

namespace foresight::estimators {

enum class Outcome { ok, repaired, rejected };

/// Settings shared by the filters (each reads the ones it uses).
struct FilterSettings {
  double v0 = 1.0;  // initial velocity std per axis
  double w0 = 0.1;  // initial turn-rate std (ct), rad per time unit
  // ukf, aukf
  bool julier = false;  // Julier's points instead of Merwe's
  double alpha = 1.0, beta = 2.0, kappa = 0.0;
  bool linear_shortcut = true;
  // aukf
  double forgetting = 0.3;
  bool adapt_q = true, adapt_r = true;
  // pf
  int particles = 1000;
  double resample_threshold = 0.5;
  std::uint64_t seed = 1;
};

template <class M, class Z>
Gaussian<M::kDim> initial_belief(const Z& zm, const Vec2d& z, const FilterSettings& s) {
  constexpr int N = M::kDim;
  Gaussian<N> b;
  Vec2d p;
  Mat2d C;
  zm.position_of(z, p, C);
  b.x.setZero();
  b.x.template head<2>() = p;
  b.P.setZero();
  b.P.template topLeftCorner<2, 2>() = C;
  b.P(2, 2) = b.P(3, 3) = s.v0 * s.v0;
  if constexpr (N == 5) b.P(4, 4) = s.w0 * s.w0;
  return b;
}

/// Checks, repairs and reports a covariance after an update (where a
/// subtraction can cost definiteness): symmetrise, then a Cholesky test.
template <int N>
inline Outcome settle(MatN<N>& P, Outcome o = Outcome::ok) {
  symmetrise<N>(P);
  if (!positive_definite<N>(P)) {
    repair_covariance<N>(P);
    return Outcome::repaired;
  }
  return o;
}

/// The same after a prediction F P F^T + Q, which keeps a definite P
/// definite: symmetrise and check finiteness only (a P that lost
/// definiteness by rounding is caught by the next update's test or by the
/// next sigma-point factorisation).
template <int N>
inline Outcome settle_predicted(MatN<N>& P, Outcome o = Outcome::ok) {
  symmetrise<N>(P);
  if (!P.allFinite()) {
    repair_covariance<N>(P);
    return Outcome::repaired;
  }
  return o;
}

/// P H^T and H P H^T of a linear measurement model; for `position` (H = [I 0])
/// they are blocks of P, with no product.
template <class Z, int N>
inline void linear_measure(const Z& z, const VecN<N>& x, const MatN<N>& P, MatN<N, 2>& PHt,
                           Mat2d& HPHt) {
  if constexpr (std::is_same_v<Z, PositionMeasurement>) {
    (void)z;
    (void)x;
    PHt = P.template leftCols<2>();
    HPHt = P.template topLeftCorner<2, 2>();
  } else {
    const MatN<2, N> H = z.template jacobian<N>(x);
    PHt = P * H.transpose();
    HPHt = H * PHt;
  }
}

// ---- kf ------------------------------------------------------------------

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

// ---- ekf -----------------------------------------------------------------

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

// ---- ukf -----------------------------------------------------------------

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
      const MatN<N> F = m_.jacobian(b.x, dt);
      m_.f(b.x, dt);
      b.P = F * b.P * F.transpose() + Q;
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

// ---- aukf ----------------------------------------------------------------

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

// ---- pf ------------------------------------------------------------------

template <int N>
struct ParticleSet {
  Eigen::Matrix<double, N, Eigen::Dynamic> X;  // one particle per column
  Eigen::VectorXd w;                           // normalised weights
};

template <class M, class Z>
class Pf {
 public:
  static constexpr int N = M::kDim;
  using Belief = ParticleSet<N>;
  /// Squared Mahalanobis distance of the measurement from the nearest
  /// particle beyond which the cloud has lost the target: chi-square, 2 dof,
  /// 1 - 1e-6 (-2 ln 1e-6).
  static constexpr double kLostGate = 27.631021115928547;

  Pf(M m, Z z, const FilterSettings& s) : m_(m), z_(z), s_(s), rng_(make_rng(s.seed)) {
    const int n = std::max(s.particles, 1);
    q_.resize(n);
    scratch_.resize(N, n);
    Rinv_ = z_.R().inverse();
  }
  int particles() const { return static_cast<int>(q_.size()); }

  Belief init(const Vec2d& z) const {
    const Gaussian<N> g = initial_belief<M>(z_, z, s_);
    const MatN<N> L = sqrt_psd(g.P);
    Belief b;
    const int n = particles();
    b.X.resize(N, n);
    b.w.setConstant(n, 1.0 / n);
    for (int i = 0; i < n; ++i) b.X.col(i) = g.x + L * normal_vector(rng_);
    return b;
  }

  Outcome predict(Belief& b, double dt) const { return propagate(b, dt, rng_); }

  /// Forecast steps draw from their own stream, restarted at `key` by
  /// begin_forecast, so a forecast neither changes the filter's stream nor
  /// differs between two calls on the same belief.
  void begin_forecast(std::uint64_t key) const { frng_.seed(splitmix64(s_.seed ^ splitmix64(key))); }
  Outcome forecast_predict(Belief& b, double dt) const { return propagate(b, dt, frng_); }

  Outcome update(Belief& b, const Vec2d& z) const {
    if (!z_.valid(z)) return Outcome::rejected;
    const int n = static_cast<int>(b.X.cols());
    double qmin = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const Vec2d r = z_.residual(z, z_.template h<N>(VecN<N>(b.X.col(i))));
      q_(i) = r.dot(Rinv_ * r);
      qmin = std::min(qmin, q_(i));
    }
    if (!(qmin <= kLostGate)) {  // no particle near the measurement: the cloud lost the target
      b = init(z);
      return Outcome::repaired;
    }
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += (b.w(i) *= std::exp(-0.5 * (q_(i) - qmin)));
    Outcome o = Outcome::ok;
    if (!(sum > 0.0) || !std::isfinite(sum)) {
      b.w.setConstant(n, 1.0 / n);
      o = Outcome::repaired;
    } else {
      b.w /= sum;
    }
    if (1.0 / b.w.squaredNorm() < s_.resample_threshold * n) resample(b);
    return o;
  }

  Gaussian<N> gaussian(const Belief& b) const {
    Gaussian<N> g;
    g.x = b.X * b.w;
    g.P.setZero();
    for (int i = 0; i < b.X.cols(); ++i) {
      const VecN<N> d = b.X.col(i) - g.x;
      g.P.noalias() += b.w(i) * d * d.transpose();
    }
    symmetrise<N>(g.P);
    return g;
  }

 private:
  Outcome propagate(Belief& b, double dt, Rng& rng) const {
    if (dt != dt_) {
      dt_ = dt;
      Lq_ = sqrt_psd(m_.Q(dt));
    }
    for (int i = 0; i < b.X.cols(); ++i) {
      VecN<N> x = b.X.col(i);
      m_.f(x, dt);
      b.X.col(i) = x + Lq_ * normal_vector(rng);
    }
    return Outcome::ok;
  }
  VecN<N> normal_vector(Rng& rng) const {
    VecN<N> v;
    for (int k = 0; k < N; ++k) v(k) = normal_(rng);
    return v;
  }
  // A symmetric square root V sqrt(max(l, 0)) V^T: works for a singular Q.
  static MatN<N> sqrt_psd(const MatN<N>& P) {
    Eigen::SelfAdjointEigenSolver<MatN<N>> es(P);
    return es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal() *
           es.eigenvectors().transpose();
  }
  // Systematic resampling: one uniform offset, N evenly spaced pointers.
  void resample(Belief& b) const {
    const int n = static_cast<int>(b.X.cols());
    if (scratch_.cols() != n) scratch_.resize(N, n);
    const double step = 1.0 / n;
    double u = uniform_(rng_) * step, c = b.w(0);
    int j = 0;
    for (int i = 0; i < n; ++i) {
      while (u > c && j < n - 1) c += b.w(++j);
      scratch_.col(i) = b.X.col(j);
      u += step;
    }
    b.X.swap(scratch_);
    b.w.setConstant(n, step);
  }

  M m_;
  Z z_;
  FilterSettings s_;
  mutable Rng rng_;
  mutable Rng frng_;
  mutable boost::random::normal_distribution<double> normal_;
  mutable boost::random::uniform_01<double> uniform_;
  mutable Eigen::VectorXd q_;
  mutable Eigen::Matrix<double, N, Eigen::Dynamic> scratch_;
  mutable double dt_ = -1.0;
  mutable MatN<N> Lq_ = MatN<N>::Zero();
  Mat2d Rinv_;
};

}  // namespace foresight::estimators
