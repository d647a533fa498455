#include "estimators/models.hpp"

namespace foresight::estimators {

namespace {
// Folds p into [0, max] by as many mirror reflections as it takes: with
// k = floor(p / max), p - k max for even k; (k + 1) max - p, with the
// velocity reversed, for odd k. Returns true when the velocity was reversed.
inline bool reflect(double& p, double& v, double max) {
  if (p >= 0.0 && p <= max) return false;
  if (!(max > 0.0)) {
    p = 0.0;
    return false;
  }
  if (!std::isfinite(p)) return false;  // left to the covariance repair
  const double k = std::floor(p / max);
  bool odd = false;
  if (std::fmod(std::fabs(k), 2.0) == 0.0) {
    p -= k * max;
  } else {
    p = (k + 1.0) * max - p;
    v = -v;
    odd = true;
  }
  p = std::clamp(p, 0.0, max);
  return odd;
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

Mat4 CvBounceModel::jacobian(const Vec4& x, double dt) const {
  Mat4 F = Mat4::Identity();
  F(0, 2) = F(1, 3) = dt;
  for (int k = 0; k < 2; ++k) {
    double p = x(k) + x(k + 2) * dt, v = x(k + 2);
    if (reflect(p, v, k == 0 ? max_x : max_y)) {
      F.row(k) = -F.row(k);
      F.row(k + 2) = -F.row(k + 2);
    }
  }
  return F;
}

bool CvBounceModel::affine_over(const Vec4& m, const Mat4& P, double c, double dt) const {
  // A point's position after the step lies within c sqrt(e P e^T) of the
  // mean's, e = (1, 0, dt, 0) for x and (0, 1, 0, dt) for y.
  // (mean -+ c sqrt(var) within [0, max], compared squared: no square root.)
  for (int k = 0; k < 2; ++k) {
    const double mean = m(k) + dt * m(k + 2), top = k == 0 ? max_x : max_y;
    if (!(mean >= 0.0 && mean <= top)) return false;
    const double var = P(k, k) + 2.0 * dt * P(k, k + 2) + dt * dt * P(k + 2, k + 2);
    const double room = std::min(mean, top - mean);
    if (!(c * c * std::max(var, 0.0) <= room * room)) return false;
  }
  return true;
}

namespace {
// sin(wT)/w, (1 - cos wT)/w and their derivatives in w, by series near w = 0.
struct TurnTerms {
  double s, c, ds, dc, sn, cs;
  TurnTerms(double w, double T) {
    const double wT = w * T;
    sn = std::sin(wT);
    cs = std::cos(wT);
    if (std::fabs(wT) < 1e-3) {
      const double a = wT * wT;
      s = T * (1.0 - a / 6.0);
      c = T * (wT / 2.0 - wT * a / 24.0);
      ds = -w * T * T * T / 3.0 + w * a * T * T * T / 30.0;
      dc = T * T / 2.0 - a * T * T / 8.0;
    } else {
      s = sn / w;
      c = (1.0 - cs) / w;
      ds = T * cs / w - sn / (w * w);
      dc = T * sn / w - (1.0 - cs) / (w * w);
    }
  }
};
}  // namespace

void CtModel::f(Vec& x, double dt) const {
  const TurnTerms t(x(4), dt);
  const double vx = x(2), vy = x(3);
  x(0) += t.s * vx - t.c * vy;
  x(1) += t.c * vx + t.s * vy;
  x(2) = t.cs * vx - t.sn * vy;
  x(3) = t.sn * vx + t.cs * vy;
}

CtModel::Mat CtModel::jacobian(const Vec& x, double dt) const {
  const TurnTerms t(x(4), dt);
  const double vx = x(2), vy = x(3);
  Mat F = Mat::Identity();
  F(0, 2) = t.s;
  F(0, 3) = -t.c;
  F(0, 4) = t.ds * vx - t.dc * vy;
  F(1, 2) = t.c;
  F(1, 3) = t.s;
  F(1, 4) = t.dc * vx + t.ds * vy;
  F(2, 2) = t.cs;
  F(2, 3) = -t.sn;
  F(2, 4) = -dt * t.sn * vx - dt * t.cs * vy;
  F(3, 2) = t.sn;
  F(3, 3) = t.cs;
  F(3, 4) = dt * t.cs * vx - dt * t.sn * vy;
  return F;
}

CtModel::Mat CtModel::Q(double dt) const {
  Mat Q = Mat::Zero();
  Q.topLeftCorner<4, 4>() = white_noise_acceleration(q, dt);
  Q(4, 4) = q_turn * dt;
  return Q;
}

}  // namespace foresight::estimators
