// The bootstrap particle filter (N. J. Gordon, D. J. Salmond & A. F. M.
// Smith, "Novel approach to nonlinear/non-Gaussian Bayesian state
// estimation", IEE Proc. F 140(2), 1993).
//
// N particles x_i with weights w_i:
//   predict  x_i <- f(x_i) + L e_i,  e_i ~ N(0, I),  L L^T = Q (its
//            symmetric square root, so a singular Q works)
//   update   w_i <- w_i exp(-1/2 r_i^T R^-1 r_i),  r_i = r(z, h(x_i)), normalised
//   resample systematic (G. Kitagawa, "Monte Carlo filter and smoother for
//            non-Gaussian nonlinear state space models", JCGS 5(1), 1996)
//            when the effective sample size 1 / sum w_i^2 < resample_threshold N,
//            then regularised (the post-regularised PF of C. Musso, N. Oudjane &
//            F. Le Gland, "Improving regularised particle filters", in Doucet, de
//            Freitas & Gordon (eds.), Sequential Monte Carlo Methods in Practice,
//            2001, ch. 12): every particle moves by a draw of the Gaussian kernel,
//              x_i <- x_i + h D e_i,  e_i ~ N(0, I),  D D^T = the weighted
//              covariance of the cloud before resampling,
//              h = kernel_scale h_opt,  h_opt = (4 / (N (n + 2)))^(1 / (n + 4))
//            (the bandwidth that minimises the mean integrated square error for a
//            Gaussian density of dimension n). Without it the duplicates a
//            resampling makes collapse the cloud (PF-100's NEES reached 1e11 on a
//            linear scenario); kernel_scale = 0 is the plain bootstrap filter.
//            A degenerate update (effective sample size below n + 1: the
//            weighted covariance of fewer effective particles than n + 1 is
//            near singular, PF-100's NEES then reached 1e18) takes the kernel
//            from the prior cloud's moments updated in closed form instead,
//            statistically linearised over the particles as an ensemble
//            Kalman filter would, P_k = P - C S^-1 C^T (C = cov(x, h(x)),
//            S = cov(h(x)) + R, prior weights), with bandwidth 1: the
//            resampled duplicates carry no spread of their own.
//   gaussian mean sum w_i x_i, covariance sum w_i (x_i - m)(x_i - m)^T
// All draws come from the filter's own seeded Boost generator.
// Forecasts (`forecast`):
//   moments  (default) every particle moves by f without noise and the
//            process noise enters in closed form: S_k = F S_{k-1} F^T + Q,
//            S_0 = 0, F = df/dx at the cloud's mean; the forecast at k is the
//            cloud's weighted mean and covariance plus S_k. Exact moments for
//            the linear models (cv, rw), a linearisation of the noise part for
//            cv_bounce near the walls and for ct. No draws: ~25x cheaper than
//            sampling at 500 particles (tests/bench/filter_bench.cpp).
//   sampled  particles through f plus drawn noise, from a second stream
//            restarted per forecast (begin_forecast), so a forecast neither
//            changes the filter's stream nor differs between two calls.
// A likelihood that underflows for every particle resets the weights to
// uniform (a fault). A measurement outside the 1 - 1e-6 gate of every
// particle means the cloud lost the target (after a long gap in time, or a
// manoeuvre the model cannot follow): the cloud restarts from that
// measurement, as at track start (a fault). Without it a bootstrap filter
// whose cloud was spread over hundreds of cells by a gap keeps one
// particle's velocity.
//
// Parameters: particles N (1000; 100 is a cheap bank), resample_threshold
// in [0, 1] (0.5), kernel_scale >= 0 (1: Musso et al.'s h_opt; 0: none),
// forecast (moments, sampled), and the models' and v0.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_01.hpp>

#include "core/random.hpp"
#include "estimators/filter_common.hpp"

namespace foresight::estimators {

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

  /// The forecast (header): the cloud, and the process noise accumulated in
  /// closed form (moments) or drawn (sampled).
  struct ForecastState {
    Belief cloud;
    MatN<N> S = MatN<N>::Zero();
    EIGEN_MAKE_ALIGNED_OPERATOR_NEW
  };
  /// Forecast draws (sampled) come from their own stream, restarted at `key`.
  void begin_forecast(std::uint64_t key) const { frng_.seed(splitmix64(s_.seed ^ splitmix64(key))); }
  void forecast_start(const Belief& b, ForecastState& f) const {
    f.cloud.X = b.X;  // same size every call: no allocation after the first
    f.cloud.w = b.w;
    f.S.setZero();
  }
  void forecast_advance(ForecastState& f, double dt) const {
    if (s_.sampled_forecast) {
      propagate(f.cloud, dt, frng_);
      return;
    }
    const VecN<N> mean = f.cloud.X * f.cloud.w;
    const MatN<N> F = m_.jacobian(mean, dt);
    f.S = F * f.S * F.transpose() + Q(dt);
    symmetrise<N>(f.S);
    for (int i = 0; i < f.cloud.X.cols(); ++i) {
      VecN<N> x = f.cloud.X.col(i);
      m_.f(x, dt);
      f.cloud.X.col(i) = x;
    }
  }
  template <class C>
  int forecast_components(const ForecastState& f, C* out) const {
    const Eigen::Matrix<double, N, Eigen::Dynamic>& X = f.cloud.X;
    const Vec2d m = X.template topRows<2>() * f.cloud.w;
    Mat2d C2 = Mat2d::Zero();
    for (int i = 0; i < X.cols(); ++i) {
      const Vec2d d = X.template block<2, 1>(0, i) - m;
      C2.noalias() += f.cloud.w(i) * d * d.transpose();
    }
    C2 += f.S.template topLeftCorner<2, 2>();
    symmetrise<2>(C2);
    out[0].w = 1.0;
    out[0].m = m;
    out[0].C = C2;
    return 1;
  }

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
    w_prior_ = b.w;  // same size every call: no allocation after the first
    double sum = 0.0;
    for (int i = 0; i < n; ++i) sum += (b.w(i) *= std::exp(-0.5 * (q_(i) - qmin)));
    Outcome o = Outcome::ok;
    if (!(sum > 0.0) || !std::isfinite(sum)) {
      b.w.setConstant(n, 1.0 / n);
      o = Outcome::repaired;
    } else {
      b.w /= sum;
    }
    const double ess = 1.0 / b.w.squaredNorm();
    if (ess < s_.resample_threshold * n) {
      const bool degenerate = ess < N + 1.0 && s_.kernel_scale > 0.0;
      const MatN<N> P = degenerate ? linearised_posterior(b) : gaussian(b).P;
      resample(b);
      regularise(b, P, degenerate ? 1.0 : bandwidth(n));
    }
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
  const MatN<N>& Q(double dt) const {
    if (dt != dt_) {
      dt_ = dt;
      Q_ = m_.Q(dt);
      Lq_ = sqrt_psd(Q_);
    }
    return Q_;
  }
  Outcome propagate(Belief& b, double dt, Rng& rng) const {
    (void)Q(dt);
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
  double bandwidth(int n) const { return s_.kernel_scale * std::pow(4.0 / (n * (N + 2.0)), 1.0 / (N + 4.0)); }
  // The prior cloud (weights w_prior_) updated in closed form, statistically
  // linearised over the particles (header): P - C S^-1 C^T.
  MatN<N> linearised_posterior(const Belief& b) const {
    const int n = static_cast<int>(b.X.cols());
    const VecN<N> m = b.X * w_prior_;
    const Vec2d zref = z_.template h<N>(m);
    Vec2d zbar = Vec2d::Zero();
    for (int i = 0; i < n; ++i) zbar += w_prior_(i) * z_.residual(z_.template h<N>(VecN<N>(b.X.col(i))), zref);
    MatN<N> P = MatN<N>::Zero();
    MatN<N, 2> C = MatN<N, 2>::Zero();
    Mat2d S = z_.R();
    for (int i = 0; i < n; ++i) {
      const VecN<N> dx = b.X.col(i) - m;
      const Vec2d dz = z_.residual(z_.template h<N>(VecN<N>(b.X.col(i))), zref) - zbar;
      P.noalias() += w_prior_(i) * dx * dx.transpose();
      C.noalias() += w_prior_(i) * dx * dz.transpose();
      S.noalias() += w_prior_(i) * dz * dz.transpose();
    }
    Mat2d Si;
    if (inverse_spd2(S, Si)) P -= C * Si * C.transpose();
    symmetrise<N>(P);
    return P;
  }
  // The post-regularisation kernel step (header): x_i += h D e_i.
  void regularise(Belief& b, const MatN<N>& P, double h) const {
    if (!(h > 0.0)) return;
    const int n = static_cast<int>(b.X.cols());
    MatN<N> D;
    if (!cholesky<N>(P, D)) D = sqrt_psd(P);  // a degenerate cloud: the symmetric root
    D *= h;
    for (int i = 0; i < n; ++i) b.X.col(i) += D * normal_vector(rng_);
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
  mutable Eigen::VectorXd q_, w_prior_;
  mutable Eigen::Matrix<double, N, Eigen::Dynamic> scratch_;
  mutable double dt_ = -1.0;
  mutable MatN<N> Lq_ = MatN<N>::Zero(), Q_ = MatN<N>::Zero();
  Mat2d Rinv_;
};

}  // namespace foresight::estimators
