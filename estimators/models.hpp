// Motion and measurement models, apart from the filters that use them.
//
// Every state starts with the position: x = (px, py, vx, vy[, omega]), in
// the caller's units (cells and ticks in trials, metres and seconds in
// `foresight track`). A motion model offers (static interface, so that
// filters are templates over fixed-size Eigen types):
//   kDim, kLinear         state size; f(x) = F x exactly (the KF applies)
//   f(x, dt)              one step, in place
//   jacobian(x, dt)       df/dx at x (analytic), for the EKF
//   Q(dt)                 process noise covariance of one step of length dt
//   affine_over(m,P,c,dt) f is affine on the ellipsoid m +/- c sqrt(P), so
//                         the unscented transform is exact there (UKF shortcut)
//   project(x)            keeps a mean inside the model's domain
// A measurement model (z is 2-D for both) offers kLinear, h(x),
// jacobian(x), R(), residual(a, b), mean of sigma-point images, and the
// position (with covariance) a single measurement implies, to start a track.
//
// Motion models (process noise per axis; q is a spectral density, units^2/time^3):
//   cv         constant velocity, white-noise acceleration:
//              Q = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]   (Bar-Shalom, Li &
//              Kirubarajan, "Estimation with Applications to Tracking and
//              Navigation", 2001, §6.2.2, the DWNA's continuous counterpart)
//   cv_bounce  cv inside [0, max_x] x [0, max_y], mirrored at the walls with
//              the velocity component reversed (the paper's obstacles, §2.4):
//              piecewise linear, so non-linear where the belief meets a wall
//   ct         coordinated turn with unknown turn rate, x = (px, py, vx, vy, w)
//              (Bar-Shalom et al. §11.7.2): the velocity rotates by w dt per
//              step; Q = cv's on (p, v) plus q_turn dt on w
//   rw         random-walk velocity: p' = p + v dt, v' = v + e, e ~ N(0, q dt I)
//              (the discrete random-walk velocity model; no noise enters the
//              position within the step)
// Measurement models:
//   position       z = (px, py) + v, v ~ N(0, r^2 I)
//   range_bearing  z = (|p - s|, atan2(py - sy, px - sx)) + v from a sensor
//                  at s, v ~ N(0, diag(range_std^2, bearing_std^2)); bearing
//                  residuals are wrapped to (-pi, pi] and sigma-point means
//                  of bearings are circular means
#pragma once

#include <algorithm>
#include <cmath>

#include "estimators/gaussian.hpp"

namespace foresight::estimators {

using Vec4 = VecN<4>;
using Mat4 = MatN<4>;
using Vec2d = VecN<2>;
using Mat2d = MatN<2>;

/// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  constexpr double kPi = 3.14159265358979323846;
  if (a > -kPi && a <= kPi) return a;
  a = std::remainder(a, 2.0 * kPi);  // in [-pi, pi]
  return a <= -kPi ? a + 2.0 * kPi : a;
}

/// One step of the bounded constant-velocity model, in place (folds by as many
/// reflections as it takes: a sigma point may travel further than the grid is wide).
void cv_bounce(Vec4& x, double dt, double max_x, double max_y);

/// White-noise acceleration covariance for (px, py, vx, vy).
Mat4 white_noise_acceleration(double q, double dt);

/// F P F^T for the constant-velocity step F = [[I, dt I], [0, I]] of
/// (px, py, vx, vy), in closed form on P's 2 x 2 blocks [[A, B], [B^T, C]]:
///   [[A + dt (B + B^T) + dt^2 C, B + dt C], [(B + dt C)^T, C]]
/// (some 30 flops against the 224 of two dense 4 x 4 products), taken from
/// P's upper triangle, so the result is exactly symmetric. Equal to the
/// product up to rounding. Filters use it where a model declares kCvStep
/// (F is this step everywhere: cv, rw) or kCvStepWhereAffine (where
/// affine_over holds: cv_bounce away from the walls).
inline Mat4 cv_propagate(const Mat4& P, double dt) {
  Mat4 out;
  const double t2 = dt * dt;
  // velocity block C unchanged; cross block B + dt C; position block.
  const double c00 = P(2, 2), c01 = P(2, 3), c11 = P(3, 3);
  const double b00 = P(0, 2) + dt * c00, b01 = P(0, 3) + dt * c01;
  const double b10 = P(1, 2) + dt * c01, b11 = P(1, 3) + dt * c11;
  const double a00 = P(0, 0) + 2.0 * dt * P(0, 2) + t2 * c00;
  const double a11 = P(1, 1) + 2.0 * dt * P(1, 3) + t2 * c11;
  const double a01 = P(0, 1) + dt * (P(0, 3) + P(1, 2)) + t2 * c01;
  out << a00, a01, b00, b01,  //
      a01, a11, b10, b11,     //
      b00, b10, c00, c01,     //
      b01, b11, c01, c11;
  return out;
}

struct CvModel {
  static constexpr int kDim = 4;
  static constexpr bool kLinear = true;
  static constexpr const char* kName = "cv";
  static constexpr bool kCvStep = true;  // F is cv_propagate's step
  double q = 0.01;

  void f(Vec4& x, double dt) const {
    x(0) += x(2) * dt;
    x(1) += x(3) * dt;
  }
  Mat4 jacobian(const Vec4&, double dt) const {
    Mat4 F = Mat4::Identity();
    F(0, 2) = F(1, 3) = dt;
    return F;
  }
  Mat4 Q(double dt) const { return white_noise_acceleration(q, dt); }
  bool affine_over(const Vec4&, const Mat4&, double, double) const { return true; }
  void project(Vec4&) const {}
};

struct RandomWalkModel : CvModel {
  static constexpr const char* kName = "rw";
  Mat4 Q(double dt) const {
    Mat4 Q = Mat4::Zero();
    Q(2, 2) = Q(3, 3) = q * dt;
    return Q;
  }
};

struct CvBounceModel {
  static constexpr int kDim = 4;
  static constexpr bool kLinear = false;
  static constexpr const char* kName = "cv_bounce";
  static constexpr bool kCvStepWhereAffine = true;  // no wall met: F is cv_propagate's step
  double q = 0.01;
  double max_x = 0.0, max_y = 0.0;  // walls at 0 and max (cells: W-1, H-1)

  void f(Vec4& x, double dt) const { cv_bounce(x, dt, max_x, max_y); }
  /// Exact almost everywhere: an odd number of reflections on an axis
  /// negates that axis's row of the cv Jacobian.
  Mat4 jacobian(const Vec4& x, double dt) const;
  Mat4 Q(double dt) const { return white_noise_acceleration(q, dt); }
  /// True when every point of m +/- c sqrt(P) stays inside the walls after the step.
  bool affine_over(const Vec4& m, const Mat4& P, double c, double dt) const;
  /// A mean outside the walls (possible when alpha < 1 makes the centre
  /// weight negative) is projected back (D. Simon, IET Control Theory Appl.
  /// 4(8), 2010, estimate projection).
  void project(Vec4& x) const {
    x(0) = std::clamp(x(0), 0.0, max_x);
    x(1) = std::clamp(x(1), 0.0, max_y);
  }
};

struct CtModel {
  static constexpr int kDim = 5;
  static constexpr bool kLinear = false;
  static constexpr const char* kName = "ct";
  using Vec = VecN<5>;
  using Mat = MatN<5>;
  double q = 0.01;
  double q_turn = 1e-4;  // turn-rate noise spectral density, rad^2/time^3

  void f(Vec& x, double dt) const;
  Mat jacobian(const Vec& x, double dt) const;
  Mat Q(double dt) const;
  bool affine_over(const Vec&, const Mat&, double, double) const { return false; }
  void project(Vec&) const {}
};

struct PositionMeasurement {
  static constexpr bool kLinear = true;
  static constexpr const char* kName = "position";
  double r = 0.3;  // noise std per axis

  template <int N>
  Vec2d h(const VecN<N>& x) const {
    return x.template head<2>();
  }
  template <int N>
  MatN<2, N> jacobian(const VecN<N>&) const {
    MatN<2, N> H = MatN<2, N>::Zero();
    H(0, 0) = H(1, 1) = 1.0;
    return H;
  }
  Mat2d R() const { return Mat2d::Identity() * (r * r); }
  Vec2d residual(const Vec2d& a, const Vec2d& b) const { return a - b; }
  template <int P>
  Vec2d mean(const MatN<2, P>& Z, double wm0, double wi) const {
    Vec2d m = wm0 * Z.col(0);
    for (int i = 1; i < P; ++i) m += wi * Z.col(i);
    return m;
  }
  bool valid(const Vec2d& z) const { return z.allFinite(); }
  /// The position a measurement implies, and its covariance.
  void position_of(const Vec2d& z, Vec2d& p, Mat2d& C) const {
    p = z;
    C = R();
  }
};

struct RangeBearingMeasurement {
  static constexpr bool kLinear = false;
  static constexpr const char* kName = "range_bearing";
  Vec2d sensor = Vec2d::Zero();
  double range_std = 0.1;
  double bearing_std = 0.01;  // rad

  template <int N>
  Vec2d h(const VecN<N>& x) const {
    const double dx = x(0) - sensor(0), dy = x(1) - sensor(1);
    return Vec2d(std::hypot(dx, dy), std::atan2(dy, dx));
  }
  template <int N>
  MatN<2, N> jacobian(const VecN<N>& x) const {
    const double dx = x(0) - sensor(0), dy = x(1) - sensor(1);
    const double r2 = std::max(dx * dx + dy * dy, 1e-18), r = std::sqrt(r2);
    MatN<2, N> H = MatN<2, N>::Zero();
    H(0, 0) = dx / r;
    H(0, 1) = dy / r;
    H(1, 0) = -dy / r2;
    H(1, 1) = dx / r2;
    return H;
  }
  Mat2d R() const {
    Mat2d R = Mat2d::Zero();
    R(0, 0) = range_std * range_std;
    R(1, 1) = bearing_std * bearing_std;
    return R;
  }
  Vec2d residual(const Vec2d& a, const Vec2d& b) const {
    return Vec2d(a(0) - b(0), wrap_angle(a(1) - b(1)));
  }
  /// Weighted mean of sigma-point images: range linearly, bearing as the
  /// direction of the weighted sum of unit vectors (a circular mean).
  template <int P>
  Vec2d mean(const MatN<2, P>& Z, double wm0, double wi) const {
    double r = 0.0, s = 0.0, c = 0.0;
    for (int i = 0; i < P; ++i) {
      const double w = i == 0 ? wm0 : wi;
      r += w * Z(0, i);
      s += w * std::sin(Z(1, i));
      c += w * std::cos(Z(1, i));
    }
    return Vec2d(r, std::atan2(s, c));
  }
  bool valid(const Vec2d& z) const { return z.allFinite() && z(0) >= 0.0; }
  void position_of(const Vec2d& z, Vec2d& p, Mat2d& C) const {
    const double c = std::cos(z(1)), s = std::sin(z(1));
    p = sensor + z(0) * Vec2d(c, s);
    Mat2d J;
    J << c, -z(0) * s, s, z(0) * c;
    C = J * R() * J.transpose();
    // A target at the sensor has no bearing information: keep C definite.
    C += Mat2d::Identity() * (range_std * range_std * 1e-6 + 1e-12);
  }
};

}  // namespace foresight::estimators
