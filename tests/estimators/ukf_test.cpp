// The UKF (estimators/ukf.hpp) on the paper's bounded-CV model: agreement with a textbook Kalman filter on
// the linear model, the linear shortcut against the full unscented
// transform, the border reflection, covariance repair and the bank's
// bookkeeping.
//
// Tolerance for "equal" filters, 1e-9: positions are <= 1000 cells and
// covariances <= ~2 cells^2, so one rounding is <= 1e-13; a filter step is a
// few dozen operations, with weights up to |Wm0| = 3 (alpha = 0.5), and 100
// steps of a stable filter do not amplify errors, so differences stay near
// 1e-12. Any modelling difference (a missing Q term, a wrong dt, a wrong
// weight) is >= 1e-4.
#include <cmath>
#include <memory>
#include <tuple>
#include <vector>

#include <boost/random/normal_distribution.hpp>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/random.hpp"
#include "estimators/filters.hpp"
#include "tests/estimators/estimator_plugins.hpp"
#include "worlds/axis_bounce.hpp"

namespace foresight::estimators {
namespace {

constexpr double kEqual = 1e-9;
constexpr double kR = 0.3;  // measurement std, cells

template <class Derived>
double max_abs(const Eigen::MatrixBase<Derived>& a) {
  return a.cwiseAbs().maxCoeff();
}

// ---- the bounded-CV UKF with a fixed step, as the bank runs it ----------

using Belief4 = Gaussian<4>;

struct UkfSettings {
  double q = 0.01;
  double alpha = 1.0, beta = 2.0, kappa = 0.0;
  double v0 = 1.0;
  bool linear_shortcut = true;
};

class UkfCore {
 public:
  UkfCore(const UkfSettings& s, double dt, double max_x, double max_y, double r)
      : f_(CvBounceModel{s.q, max_x, max_y}, PositionMeasurement{r}, settings(s)), dt_(dt) {}
  bool predict(Belief4& b) const { return f_.predict(b, dt_) == Outcome::ok; }
  bool update(Belief4& b, const Vec2& z) const { return f_.update(b, z) == Outcome::ok; }
  Belief4 init(const Vec2& z) const { return f_.init(z); }

 private:
  static FilterSettings settings(const UkfSettings& s) {
    FilterSettings f;
    f.alpha = s.alpha;
    f.beta = s.beta;
    f.kappa = s.kappa;
    f.v0 = s.v0;
    f.linear_shortcut = s.linear_shortcut;
    return f;
  }
  Ukf<CvBounceModel, PositionMeasurement> f_;
  double dt_;
};

// ---- a textbook Kalman filter on the constant-velocity model ------------

struct TextbookKf {
  Mat4 F, Q;
  Eigen::Matrix<double, 2, 4> H;
  Mat2 R;
  Vec4 x;
  Mat4 P;

  TextbookKf(double q, double dt, double r, const Vec2& z0, double v0) {
    F = Mat4::Identity();
    F.topRightCorner<2, 2>() = dt * Mat2::Identity();  // [[I, dt I], [0, I]]
    Q = white_noise_acceleration(q, dt);
    H.setZero();
    H.leftCols<2>() = Mat2::Identity();  // [I 0]
    R = r * r * Mat2::Identity();
    x << z0, 0.0, 0.0;
    P = Vec4(r * r, r * r, v0 * v0, v0 * v0).asDiagonal();
  }
  void predict() {
    x = F * x;
    P = F * P * F.transpose() + Q;
  }
  void update(const Vec2& z) {
    const Mat2 S = H * P * H.transpose() + R;
    const Eigen::Matrix<double, 4, 2> K = P * H.transpose() * S.inverse();
    x = x + K * (z - H * x);
    P = (Mat4::Identity() - K * H) * P;
  }
};

TEST(WhiteNoiseAcceleration, KnownMatrix) {
  // q = 0.5, dt = 2: dt^3/3 q = 4/3, dt^2/2 q = 1, dt q = 1 on each axis.
  const Mat4 Q = white_noise_acceleration(0.5, 2.0);
  Mat4 E;
  E << 4.0 / 3, 0, 1, 0,  //
      0, 4.0 / 3, 0, 1,   //
      1, 0, 1, 0,         //
      0, 1, 0, 1;
  EXPECT_LT(max_abs(Q - E), 1e-15);
}

TEST(CvBounce, StepsAndReflectsLikeTheWorld) {
  // Same hand-worked numbers as tests/worlds/bounce_test.cpp, both axes at once:
  // x: 3.7 +0.7 -> 4.4 mirrored to 3.6, v = -0.7 (max 4); y: 0.1 -0.4 -> -0.3 -> 0.3, v = +0.4.
  Vec4 x(3.7, 0.1, 0.7, -0.4);
  cv_bounce(x, 1.0, 4.0, 3.0);
  EXPECT_LT(max_abs(x - Vec4(3.6, 0.3, -0.7, 0.4)), 1e-12);
  // dt = 0.5 halves the displacement: 1 + 0.5 * 0.8 = 1.4.
  Vec4 y(1.0, 2.0, 0.8, 0.0);
  cv_bounce(y, 0.5, 4.0, 3.0);
  EXPECT_LT(max_abs(y - Vec4(1.4, 2.0, 0.8, 0.0)), 1e-12);
  // And it agrees with the world's reflect_step over many ticks.
  Vec4 f(0.2, 2.9, -0.9, 0.55);
  double px = f(0), vx = f(2), py = f(1), vy = f(3);
  for (int k = 0; k < 40; ++k) {
    cv_bounce(f, 1.0, 6.0, 5.0);
    worlds::reflect_step(px, vx, 6.0);
    worlds::reflect_step(py, vy, 5.0);
    ASSERT_EQ(f, Vec4(px, py, vx, vy)) << "tick " << k;
  }
}

// ---- UKF = KF on the linear model ----------------------------------------

using KfCase = std::tuple<double /*alpha*/, bool /*linear_shortcut*/, double /*dt*/>;

class UkfEqualsKf : public ::testing::TestWithParam<KfCase> {};

TEST_P(UkfEqualsKf, FarFromTheWalls) {
  const auto [alpha, shortcut, dt] = GetParam();
  UkfSettings s;
  s.q = 0.02;
  s.alpha = alpha;
  s.v0 = 1.0;
  s.linear_shortcut = shortcut;
  // 1000 x 1000 cells, the obstacle in the middle: ~100 steps at < 1 cell per
  // tick never bring a sigma point near a wall.
  const UkfCore ukf(s, dt, 999.0, 999.0, kR);
  Rng rng = make_rng(42);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  Vec2 p(500.0, 480.0), v(0.6, -0.35);
  auto measure = [&] { return Vec2(p.x() + kR * n01(rng), p.y() + kR * n01(rng)); };

  const Vec2 z0 = measure();
  Belief4 b = ukf.init(z0);
  TextbookKf kf(s.q, dt, kR, z0, s.v0);
  ASSERT_LT(max_abs(b.x - kf.x), kEqual);
  ASSERT_LT(max_abs(b.P - kf.P), kEqual);
  for (int k = 1; k <= 100; ++k) {
    // A slowly turning truth, so the velocity keeps being learnt.
    v = Eigen::Rotation2Dd(0.01 * dt) * v;
    p += v * dt;
    EXPECT_TRUE(ukf.predict(b));
    kf.predict();
    EXPECT_LT(max_abs(b.x - kf.x), kEqual) << "predicted mean, step " << k;
    EXPECT_LT(max_abs(b.P - kf.P), kEqual) << "predicted covariance, step " << k;
    const Vec2 z = measure();
    EXPECT_TRUE(ukf.update(b, z));
    kf.update(z);
    EXPECT_LT(max_abs(b.x - kf.x), kEqual) << "updated mean, step " << k;
    EXPECT_LT(max_abs(b.P - kf.P), kEqual) << "updated covariance, step " << k;
  }
  // The filter learnt the velocity (so the comparison was not between two priors).
  EXPECT_LT((b.x.tail<2>() - v).norm(), 0.1);
}

INSTANTIATE_TEST_SUITE_P(Settings, UkfEqualsKf,
                         ::testing::Combine(::testing::Values(1.0, 0.5),
                                            ::testing::Bool(), ::testing::Values(1.0, 0.5)));

// ---- the shortcut near walls ---------------------------------------------

class ShortcutNearWalls : public ::testing::TestWithParam<double /*alpha*/> {};

// Obstacles bouncing on a 12 x 9 grid: the shortcut must fall back to sigma
// points whenever one of them would cross a wall, so on and off agree at every
// step; the run has both kinds of step (checked), or the test would be empty.
TEST_P(ShortcutNearWalls, OnAndOffAgree) {
  UkfSettings on;
  on.alpha = GetParam();
  on.q = 0.01;
  UkfSettings off = on;
  off.linear_shortcut = false;
  const double mx = 11.0, my = 8.0;
  const UkfCore a(on, 1.0, mx, my, kR), b(off, 1.0, mx, my, kR);
  Mat4 F = Mat4::Identity();
  F(0, 2) = F(1, 3) = 1.0;
  const Mat4 Q = white_noise_acceleration(on.q, 1.0);

  const Grid grid(12, 9);
  const worlds::AxisBounce motion(4, 0.2, 1.0, false);
  std::vector<worlds::Obstacle> truth{{Vec2(2.0, 4.0), Vec2(0.8, 0.0)},
                                      {Vec2(6.0, 1.0), Vec2(0.0, -0.45)},
                                      {Vec2(10.0, 7.0), Vec2(-1.0, 0.0)},
                                      {Vec2(5.0, 5.0), Vec2(0.0, 0.3)}};
  Rng rng = make_rng(7);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Belief4, Eigen::aligned_allocator<Belief4>> ba, bb;
  for (const auto& o : truth) {
    const Vec2 z = o.p + kR * draws<2>(n01, rng);
    ba.push_back(a.init(z));
    bb.push_back(b.init(z));
  }
  int linear = 0, nonlinear = 0;
  for (int k = 1; k <= 200; ++k) {
    motion.step(grid, truth);
    for (size_t i = 0; i < truth.size(); ++i) {
      const Vec4 fx = F * bb[i].x;
      const Mat4 fp = F * bb[i].P * F.transpose() + Q;
      a.predict(ba[i]);
      b.predict(bb[i]);
      ASSERT_LT(max_abs(ba[i].x - bb[i].x), kEqual) << "obstacle " << i << " step " << k;
      ASSERT_LT(max_abs(ba[i].P - bb[i].P), kEqual) << "obstacle " << i << " step " << k;
      if (max_abs(bb[i].x - fx) > 1e-6 || max_abs(bb[i].P - fp) > 1e-6) ++nonlinear;
      else ++linear;
      const Vec2 z = truth[i].p + kR * draws<2>(n01, rng);
      a.update(ba[i], z);
      b.update(bb[i], z);
      ASSERT_LT(max_abs(ba[i].x - bb[i].x), kEqual) << "obstacle " << i << " step " << k;
      ASSERT_LT(max_abs(ba[i].P - bb[i].P), kEqual) << "obstacle " << i << " step " << k;
    }
  }
  EXPECT_GT(linear, 50);
  EXPECT_GT(nonlinear, 50);
}

INSTANTIATE_TEST_SUITE_P(Alpha, ShortcutNearWalls, ::testing::Values(1.0, 0.5));

// ---- the reflection matters ----------------------------------------------

TEST(UkfReflection, PredictionAtTheWallDiffersFromTheLinearModel) {
  UkfSettings s;  // alpha = 1: non-negative weights
  const double mx = 9.0;
  const UkfCore ukf(s, 1.0, mx, 6.0, kR);
  Belief4 b;
  b.x = Vec4(8.6, 3.0, 0.8, 0.0);
  b.P = Vec4(0.09, 0.09, 0.04, 0.04).asDiagonal();
  // The linear model would put the mean at 8.6 + 0.8 = 9.4, outside [0, 9].
  ASSERT_TRUE(ukf.predict(b));
  EXPECT_LE(b.x(0), mx);
  EXPECT_GT(std::abs(b.x(0) - 9.4), 0.3);
  // Some sigma points turned round: the mean velocity dropped well below 0.8.
  EXPECT_LT(b.x(2), 0.5);
  // ... and the velocity is now uncertain (two branches), far above the
  // linear 0.04 + q.
  EXPECT_GT(b.P(2, 2), 0.2);
  // The y axis, far from its walls, is exactly linear.
  EXPECT_NEAR(b.x(1), 3.0, 1e-12);
  EXPECT_NEAR(b.P(1, 1), 0.09 + 0.04 + s.q / 3.0, 1e-12);
}

// With alpha = 1 (Wm0 = 0, Wi = 1/8: a convex combination of reflected
// sigma points) the predicted mean cannot leave the grid, however long the
// forecast and however often it crosses a wall.
TEST(UkfReflection, ForecastMeansStayInsideTheGrid) {
  testing::EstimatorPlugins plugins;
  const auto bank = plugins.make(json{{"type", "ukf"}, {"q", 0.01}, {"alpha", 1.0}});
  const int W = 10, H = 7;
  bank->reset({W, H, 3, 1.0, kR});
  // Three obstacles near walls, moving into them: learn their velocities.
  std::vector<worlds::Obstacle> truth{{Vec2(6.0, 3.0), Vec2(0.9, 0.0)},
                                      {Vec2(4.0, 2.0), Vec2(0.0, -0.6)},
                                      {Vec2(0.5, 5.0), Vec2(-0.3, 0.0)}};
  const worlds::AxisBounce motion(3, 0.2, 1.0, false);
  const Grid grid(W, H);
  Rng rng = make_rng(3);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Measurement> z;
  Forecast f;
  int outside_linear = 0;
  for (int t = 0; t < 30; ++t) {
    if (t > 0) motion.step(grid, truth);
    z.clear();
    for (int i = 0; i < 3; ++i) z.push_back({i, truth[i].p + kR * draws<2>(n01, rng)});
    bank->step(t, z, nullptr);
    bank->forecast(40, f);
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(f.valid(i));
      for (int k = 1; k <= 40; ++k) {
        const Vec2& m = f.mean(k, i);
        EXPECT_GE(m.x(), 0.0) << "obstacle " << i << " tick " << t << " +" << k;
        EXPECT_LE(m.x(), W - 1.0) << "obstacle " << i << " tick " << t << " +" << k;
        EXPECT_GE(m.y(), 0.0) << "obstacle " << i << " tick " << t << " +" << k;
        EXPECT_LE(m.y(), H - 1.0) << "obstacle " << i << " tick " << t << " +" << k;
      }
      // Where a linear forecast would have left the grid (so the check has teeth).
      const Vec2 lin = f.mean(0, i) + 40.0 * truth[i].v;
      outside_linear += lin.x() < 0 || lin.x() > W - 1 || lin.y() < 0 || lin.y() > H - 1;
    }
  }
  EXPECT_GT(outside_linear, 30);
}

// With alpha < 1 and kappa = 0 the centre weight is negative (Wm0 = -3 for
// alpha = 0.5), so the predicted mean is no longer a convex combination of
// reflected sigma points. Near a wall a long forecast used to diverge: from
// (8.6, v = 0.8) on [0, 9] the velocity variance grows to ~100 within 13
// ticks, sigma points outran a single reflection, and the mean swung between
// -700 and +700 cells. cv_bounce now folds by repeated reflections and the
// predicted mean is projected inside the walls.
TEST(UkfReflection, ForecastMeansStayInsideTheGridForAlphaHalf) {
  UkfSettings s;
  s.alpha = 0.5;
  const UkfCore ukf(s, 1.0, 9.0, 6.0, kR);
  for (const double x0 : {8.6, 0.2, 5.0})
    for (const double v : {0.8, -0.9}) {
      Belief4 b;
      b.x = Vec4(x0, 3.0, v, 0.0);
      b.P = Vec4(0.09, 0.09, 0.04, 0.04).asDiagonal();
      for (int k = 1; k <= 60; ++k) {
        ukf.predict(b);
        ASSERT_GE(b.x(0), 0.0) << "x0 " << x0 << " v " << v << " tick +" << k;
        ASSERT_LE(b.x(0), 9.0) << "x0 " << x0 << " v " << v << " tick +" << k;
      }
    }
}

// ---- repair_covariance -------------------------------------------------


Mat4 rotation() {
  // An orthonormal matrix from a fixed QR, so the test matrices are full.
  Mat4 A;
  A << 1, 2, 0, -1, 0.5, -1, 3, 0, 2, 0, 1, 1, -1, 1, 0.5, 2;
  return Eigen::HouseholderQR<Mat4>(A).householderQ();
}

TEST(RepairCovariance, LeavesAGoodCovarianceAlone) {
  const Mat4 U = rotation();
  const Mat4 P = U * Vec4(2.0, 0.5, 0.1, 1e-3).asDiagonal() * U.transpose();
  Mat4 Ps = 0.5 * (P + P.transpose());  // exactly symmetric
  const Mat4 before = Ps;
  EXPECT_FALSE(repair_covariance(Ps));
  EXPECT_EQ(Ps, before);
}

TEST(RepairCovariance, SymmetrisesANonSymmetricMatrix) {
  Mat4 P = Vec4(1.0, 2.0, 0.5, 0.3).asDiagonal();
  P(0, 2) = 0.2;  // only the upper triangle
  const Mat4 expected = 0.5 * (P + P.transpose());
  EXPECT_TRUE(repair_covariance(P));
  EXPECT_EQ(P, P.transpose());
  EXPECT_LT(max_abs(P - expected), 1e-15);  // positive definite already: nothing else changes
  EXPECT_TRUE(positive_definite(P));
}

TEST(RepairCovariance, ClampsAnIndefiniteMatrix) {
  const Mat4 U = rotation();
  Mat4 P = U * Vec4(3.0, 1.0, -0.5, 1e-3).asDiagonal() * U.transpose();
  P = 0.5 * (P + P.transpose());
  ASSERT_FALSE(positive_definite(P));
  EXPECT_TRUE(repair_covariance(P, 1e-6));
  EXPECT_EQ(P, P.transpose());
  EXPECT_TRUE(positive_definite(P));
  // The positive eigenvalues are kept, the negative one is raised to the floor.
  Vec4 ev = Eigen::SelfAdjointEigenSolver<Mat4>(P).eigenvalues();  // ascending
  EXPECT_NEAR(ev(0), 1e-6, 1e-12);
  EXPECT_NEAR(ev(1), 1e-3, 1e-12);
  EXPECT_NEAR(ev(2), 1.0, 1e-12);
  EXPECT_NEAR(ev(3), 3.0, 1e-12);
}

TEST(RepairCovariance, NonSymmetricAndIndefinite) {
  Mat4 P = Mat4::Identity();
  P(0, 1) = 3.0;  // symmetric part has eigenvalues 1 +/- 1.5 on the first block
  EXPECT_TRUE(repair_covariance(P));
  EXPECT_EQ(P, P.transpose());
  EXPECT_TRUE(positive_definite(P));
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<Mat4>(P).eigenvalues().minCoeff(), 1e-9 * (1 - 1e-6));
}

TEST(RepairCovariance, NonFiniteBecomesIdentity) {
  Mat4 P = Mat4::Identity();
  P(2, 3) = std::nan("");
  EXPECT_TRUE(repair_covariance(P));
  EXPECT_EQ(P, Mat4::Identity());
  P(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(repair_covariance(P));
  EXPECT_TRUE(P.allFinite());
}

// The sigma-point path needs a Cholesky factor: an indefinite covariance is
// repaired and reported. (With linear_shortcut on and no wall near, predict
// does not factor P, so the repair waits for the next update; see the report.)
TEST(UkfCore, PredictRepairsAnIndefiniteCovarianceAndReportsIt) {
  UkfSettings s;
  s.linear_shortcut = false;
  const UkfCore ukf(s, 1.0, 99.0, 99.0, kR);
  Belief4 b;
  b.x = Vec4(50, 50, 0.5, 0);
  b.P = Mat4::Identity();
  b.P(3, 3) = -0.5;
  EXPECT_FALSE(ukf.predict(b));
  EXPECT_TRUE(b.P.allFinite());
  EXPECT_TRUE(positive_definite(b.P));
  EXPECT_TRUE(ukf.predict(b));  // repaired once, fine afterwards
}

TEST(UkfCore, UpdateRepairsAnIndefiniteCovarianceAndReportsIt) {
  const UkfCore ukf(UkfSettings{}, 1.0, 99.0, 99.0, kR);
  Belief4 b;
  b.x = Vec4(50, 50, 0.5, 0);
  b.P = Mat4::Identity();
  b.P(3, 3) = -0.5;
  EXPECT_FALSE(ukf.update(b, Vec2(50.2, 49.9)));
  EXPECT_TRUE(b.P.allFinite());
  EXPECT_TRUE(positive_definite(b.P));
  EXPECT_TRUE(ukf.update(b, Vec2(50.2, 49.9)));
}

// Covariances leave update and the sigma-point predict exactly symmetric
// (both symmetrise), so a consumer may read either triangle. The linear
// shortcut's F P F^T + Q is symmetric only up to rounding (one ulp, ~1e-16
// for entries of size ~1): 1e-14 allows for it.
TEST(UkfCore, CovariancesStayExactlySymmetric) {
  for (const bool shortcut : {false, true}) {
    UkfSettings s;
    s.linear_shortcut = shortcut;
    const UkfCore ukf(s, 1.0, 20.0, 20.0, kR);
    Rng rng = make_rng(11);
    boost::random::normal_distribution<double> n01(0.0, 1.0);
    Belief4 b = ukf.init(Vec2(10.0, 3.0));
    Vec2 p(10.0, 3.0);
    for (int k = 0; k < 60; ++k) {
      p.x() += 0.7;
      if (p.x() > 20.0) p.x() = 40.0 - p.x();
      ukf.predict(b);
      if (shortcut)
        ASSERT_LT(max_abs(b.P - b.P.transpose()), 1e-14) << "after predict " << k;
      else
        ASSERT_EQ(b.P, b.P.transpose()) << "after predict " << k;
      ukf.update(b, p + kR * draws<2>(n01, rng));
      ASSERT_EQ(b.P, b.P.transpose()) << "after update " << k << ", shortcut " << shortcut;
    }
  }
}

// ---- the bank's bookkeeping ---------------------------------------------

TEST(UkfBank, InitialisesAtTheFirstMeasurementAndPredictsSkippedTicks) {
  testing::EstimatorPlugins plugins;
  const auto bank = plugins.make(json{{"type", "ukf"}, {"q", 0.05}, {"v0", 0.7}});
  bank->reset({200, 100, 2, 1.0, kR});
  const std::vector<Measurement> z0{{1, Vec2(20.0, 30.0)}};
  bank->step(0, z0, nullptr);
  Forecast f;
  bank->forecast(2, f);
  EXPECT_FALSE(f.valid(0));
  ASSERT_TRUE(f.valid(1));
  EXPECT_EQ(f.mean(0, 1), Vec2(20.0, 30.0));  // position = z, velocity 0
  EXPECT_LT((f.cov(0, 1) - kR * kR * Mat2::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  // k ticks ahead: P_pp = r^2 + k^2 v0^2 + q k^3 / 3 (no cross term at first).
  EXPECT_NEAR(f.cov(2, 1)(0, 0), 0.09 + 4 * 0.49 + 0.05 * 8 / 3.0, 1e-12);

  // Next measurement three ticks later: the bank predicts three times.
  UkfSettings s;
  s.q = 0.05;
  s.v0 = 0.7;
  const UkfCore core(s, 1.0, 199.0, 99.0, kR);
  Belief4 b = core.init(Vec2(20.0, 30.0));
  for (int k = 0; k < 3; ++k) core.predict(b);
  core.update(b, Vec2(21.5, 29.0));
  const std::vector<Measurement> z3{{1, Vec2(21.5, 29.0)}};
  bank->step(3, z3, nullptr);
  bank->forecast(0, f);
  EXPECT_LT((f.mean(0, 1) - b.x.head<2>()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((f.cov(0, 1) - b.P.topLeftCorner<2, 2>()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(bank->status().faults, 0);
}

}  // namespace
}  // namespace foresight::estimators
