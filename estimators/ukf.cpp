#include "estimators/ukf.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace foresight::estimators {

namespace {
// Folds p into [0, max] by as many mirror reflections as it takes (sigma
// points of an uncertain velocity may travel further than the grid is wide):
// with k = floor(p / max), p - k max for even k; (k + 1) max - p, with the
// velocity reversed, for odd k.
inline void reflect(double& p, double& v, double max) {
  if (p >= 0.0 && p <= max) return;
  if (!(max > 0.0)) {
    p = 0.0;
    return;
  }
  if (!std::isfinite(p)) return;  // left to the covariance repair
  const double k = std::floor(p / max);
  if (std::fmod(std::fabs(k), 2.0) == 0.0) {
    p -= k * max;
  } else {
    p = (k + 1.0) * max - p;
    v = -v;
  }
  p = std::clamp(p, 0.0, max);
}
}  // namespace

void cv_bounce(Vec4& x, double dt, double max_x, double max_y) {
  x(0) += x(2) * dt;
  x(1) += x(3) * dt;
  reflect(x(0), x(2), max_x);
  reflect(x(1), x(3), max_y);
}

Mat4 white_noise_acceleration(double q, double dt) {
  Mat4 Q = Mat4::Zero();
  const double a = q * dt * dt * dt / 3.0, b = q * dt * dt / 2.0, c = q * dt;
  for (int k = 0; k < 2; ++k) {
    Q(k, k) = a;
    Q(k, k + 2) = Q(k + 2, k) = b;
    Q(k + 2, k + 2) = c;
  }
  return Q;
}

bool repair_covariance(Mat4& P, double floor) {
  bool repaired = false;
  if (!P.allFinite()) {
    P = Mat4::Identity();
    return true;
  }
  const Mat4 S = 0.5 * (P + P.transpose());
  if ((S - P).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + P.cwiseAbs().maxCoeff())) repaired = true;
  P = S;
  Eigen::LLT<Mat4> llt(P);
  if (llt.info() == Eigen::Success) return repaired;
  Eigen::SelfAdjointEigenSolver<Mat4> es(P);
  Vec4 ev = es.eigenvalues().cwiseMax(floor);
  P = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  P = (0.5 * (P + P.transpose())).eval();  // eval: P and P^T alias
  return true;
}

UkfCore::UkfCore(const UkfSettings& s, double dt, double max_x, double max_y, double r)
    : s_(s), sp_(s.alpha, s.beta, s.kappa), dt_(dt), max_x_(max_x), max_y_(max_y), r_(r) {
  F_ = Mat4::Identity();
  F_(0, 2) = F_(1, 3) = dt;
  Q_ = white_noise_acceleration(s.q, dt);
}

Belief4 UkfCore::init(const Vec2& z) const {
  Belief4 b;
  b.x << z.x(), z.y(), 0.0, 0.0;
  const double r2 = std::max(r_ * r_, 1e-12), v2 = s_.v0 * s_.v0;
  b.P = Vec4(r2, r2, v2, v2).asDiagonal();
  return b;
}

bool UkfCore::inside_after_step(const Belief4& b) const {
  // Every sigma point's position after the step lies within
  // scale * sqrt(e P e^T) of the predicted mean, e = (1, 0, dt, 0) for x.
  const double c = sp_.scale;
  for (int k = 0; k < 2; ++k) {
    const double m = b.x(k) + dt_ * b.x(k + 2);
    const double var = b.P(k, k) + 2.0 * dt_ * b.P(k, k + 2) + dt_ * dt_ * b.P(k + 2, k + 2);
    const double spread = c * std::sqrt(std::max(var, 0.0));
    const double max = k == 0 ? max_x_ : max_y_;
    if (!(m - spread >= 0.0 && m + spread <= max)) return false;
  }
  return true;
}

bool UkfCore::predict(Belief4& b) const {
  if (s_.linear_shortcut && inside_after_step(b)) {
    b.x = F_ * b.x;
    b.P = F_ * b.P * F_.transpose() + Q_;
    return true;
  }
  bool ok = true;
  MerweScaledSigmaPoints<4>::Points X;
  if (!sp_.points(b.x, b.P, X)) {
    ok = false;
    repair_covariance(b.P);
    if (!sp_.points(b.x, b.P, X)) {  // cannot happen after a repair, but never loop
      b.P = init(b.x.head<2>()).P;
      sp_.points(b.x, b.P, X);
    }
  }
  for (int i = 0; i < X.cols(); ++i) {
    Vec4 xi = X.col(i);
    cv_bounce(xi, dt_, max_x_, max_y_);
    X.col(i) = xi;
  }
  Vec4 m = Vec4::Zero();
  for (int i = 0; i < X.cols(); ++i) m += sp_.wm(i) * X.col(i);
  // With alpha < 1 the centre weight is negative and the weighted mean of
  // points inside the walls can fall outside them: project it back (estimate
  // projection, D. Simon, IET Control Theory Appl. 4(8), 2010).
  m(0) = std::clamp(m(0), 0.0, max_x_);
  m(1) = std::clamp(m(1), 0.0, max_y_);
  Mat4 P = Q_;
  for (int i = 0; i < X.cols(); ++i) {
    const Vec4 d = X.col(i) - m;
    P.noalias() += sp_.wc(i) * d * d.transpose();
  }
  b.x = m;
  b.P = 0.5 * (P + P.transpose());
  return ok;
}

bool UkfCore::update(Belief4& b, const Vec2& z) const {
  bool ok = true;
  Vec2 zm;
  Mat2 S;
  Eigen::Matrix<double, 4, 2> Pxz;
  if (s_.linear_shortcut) {
    // h(x) = (px, py) is linear, so the unscented transform of redrawn sigma
    // points gives exactly zm = H x, S = H P H^T + R, Pxz = P H^T.
    zm = b.x.head<2>();
    S = b.P.topLeftCorner<2, 2>() + Mat2::Identity() * (r_ * r_);
    Pxz = b.P.leftCols<2>();
  } else {
    MerweScaledSigmaPoints<4>::Points X;
    if (!sp_.points(b.x, b.P, X)) {
      ok = false;
      repair_covariance(b.P);
      if (!sp_.points(b.x, b.P, X)) return false;
    }
    // Measurement sigma points Z_i = h(X_i) = position of X_i.
    const Eigen::Matrix<double, 2, 9> Z = X.topRows<2>();
    zm.setZero();
    for (int i = 0; i < 9; ++i) zm += sp_.wm(i) * Z.col(i);
    S = Mat2::Identity() * (r_ * r_);
    Pxz.setZero();
    for (int i = 0; i < 9; ++i) {
      const Vec2 dz = Z.col(i) - zm;
      S.noalias() += sp_.wc(i) * dz * dz.transpose();
      Pxz.noalias() += sp_.wc(i) * (X.col(i) - b.x) * dz.transpose();
    }
  }
  Eigen::LLT<Mat2> llt(S);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 4, 2> K = llt.solve(Pxz.transpose()).transpose();
  b.x += K * (z - zm);
  b.P -= K * S * K.transpose();
  b.P = (0.5 * (b.P + b.P.transpose())).eval();  // eval: b.P and b.P^T alias
  // The linear shortcut never factors P, so check definiteness here.
  if (!b.P.allFinite() || Eigen::LLT<Mat4>(b.P).info() != Eigen::Success) {
    repair_covariance(b.P);
    ok = false;
  }
  return ok;
}

UkfSettings UkfSettings::from(const Params& p) {
  UkfSettings s;
  s.q = p.number("q");
  s.alpha = p.number("alpha");
  s.beta = p.number("beta");
  s.kappa = p.number("kappa");
  s.v0 = p.number("v0");
  s.linear_shortcut = p.boolean("linear_shortcut");
  return s;
}

ParamSpecs UkfBank::params() {
  return {
      param::number("q", 0.01, 0.0, 1e6, "process noise spectral density, cells^2/tick^3"),
      param::number("alpha", 1.0, 1e-4, 1.0, "sigma-point spread (Merwe scaled)"),
      param::number("beta", 2.0, 0.0, 10.0, "prior knowledge of the distribution; 2 for Gaussians"),
      param::number("kappa", 0.0, -3.9, 100.0, "secondary scaling; 0 or 3 - n"),
      param::number("v0", 1.0, 1e-6, 1e3, "initial velocity std, cells per tick"),
      param::boolean("linear_shortcut", true,
                     "use the exact linear step where no sigma point reaches a wall"),
  };
}

void UkfBank::reset(const EstimatorSetup& setup) {
  setup_ = setup;
  core_.clear();
  core_.emplace_back(s_, setup.dt, setup.width - 1, setup.height - 1, setup.measurement_std);
  beliefs_.assign(static_cast<size_t>(setup.count), Belief4{});
  last_tick_.assign(static_cast<size_t>(setup.count), -1);
  status_ = {};
  tick_ = 0;
}

void UkfBank::step(int tick, std::span<const Measurement> zs, const TruthWindow*) {
  const UkfCore& core = core_.front();
  tick_ = tick;
  for (size_t i = 0; i < beliefs_.size(); ++i) {
    if (last_tick_[i] < 0) continue;
    for (int t = last_tick_[i]; t < tick; ++t)
      if (!core.predict(beliefs_[i])) ++status_.faults;
    last_tick_[i] = tick;
  }
  for (const auto& m : zs) {
    if (m.id < 0 || m.id >= setup_.count || !m.z.allFinite()) {
      ++status_.rejected;
      continue;
    }
    const auto i = static_cast<size_t>(m.id);
    if (last_tick_[i] < 0) {
      beliefs_[i] = core.init(m.z);
      last_tick_[i] = tick;
      continue;
    }
    if (!core.update(beliefs_[i], m.z)) ++status_.faults;
  }
}

void UkfBank::forecast(int horizon, Forecast& out) const {
  const UkfCore& core = core_.front();
  out.reset(tick_, setup_.count, horizon);
  for (int i = 0; i < setup_.count; ++i) {
    const auto ui = static_cast<size_t>(i);
    if (last_tick_[ui] < 0) {
      out.set_valid(i, false);
      continue;
    }
    Belief4 b = beliefs_[ui];
    for (int k = 0; k <= horizon; ++k) {
      if (k > 0) core.predict(b);
      out.mean(k, i) = b.x.head<2>();
      out.cov(k, i) = b.P.topLeftCorner<2, 2>();
    }
  }
}

}  // namespace foresight::estimators
