// The filters and models (estimators/kf.hpp ... pf.hpp, models.hpp, filter.hpp):
// known answers, agreement between filters on linear models, Jacobians
// against finite differences, the unscented transform on linear maps,
// seeded statistics (particle convergence, KF consistency), angle wrapping,
// time gaps, and refusal of combinations that cannot work.
//
// Tolerances: "equal" filters agree to 1e-9 (states of size <= 100, a step
// is a few dozen operations, 100 steps of a stable filter keep rounding near
// 1e-12; a modelling difference is >= 1e-4). Jacobians: central differences
// with h = 1e-6 have truncation error ~h^2 |f'''| ~ 1e-12 and rounding
// ~1e-16 / h = 1e-10, so 1e-6 (relative to 1 + |J|) separates them from
// any wrong derivative term (>= 1e-3 at the test points).
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/random/normal_distribution.hpp>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "estimators/filters.hpp"
#include "tests/estimators/estimator_plugins.hpp"

namespace foresight::estimators {
namespace {

template <class Derived>
double max_abs(const Eigen::MatrixBase<Derived>& a) {
  return a.cwiseAbs().maxCoeff();
}

std::unique_ptr<Track> filter(const json& given, const TrackSetup& c = {}) {
  testing::EstimatorPlugins plugins;
  return plugins.track(given, c);
}

// ---- kf: a two-step example worked by hand -------------------------------

// q = 0, r = 1, v0 = 1, dt = 1, start at z0 = (0, 0). Per axis (p, v):
//   P0 = I; predict: P = [[2, 1], [1, 1]]; z = 2 on x: S = 3, K = (2/3, 1/3),
//   x = (4/3, 2/3), P = [[2/3, 1/3], [1/3, 2/3]];
//   predict: x = (2, 2/3), P = [[2, 1], [1, 2/3]]; z = 3: S = 3, K = (2/3, 1/3),
//   x = (8/3, 1), P = [[2/3, 1/3], [1/3, 1/3]].
// On y the measurements are -1 then -2: x = (-2/3, -1/3), then (-5/3, -2/3).
TEST(Kf, TwoStepsWorkedByHand) {
  auto kf = filter(json{{"type", "kf"}, {"q", 0.0}, {"r", 1.0}, {"v0", 1.0}});
  kf->start(Vec2(0.0, 0.0));
  ASSERT_EQ(kf->predict(1.0), Outcome::ok);
  ASSERT_EQ(kf->update(Vec2(2.0, -1.0)), Outcome::ok);
  TrackEstimate e = kf->estimate();
  EXPECT_NEAR(e.x(0), 4.0 / 3, 1e-14);
  EXPECT_NEAR(e.x(2), 2.0 / 3, 1e-14);
  EXPECT_NEAR(e.x(1), -2.0 / 3, 1e-14);
  EXPECT_NEAR(e.x(3), -1.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(0, 0), 2.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(0, 2), 1.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(2, 2), 2.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(0, 1), 0.0, 1e-14);  // the axes stay independent
  ASSERT_EQ(kf->predict(1.0), Outcome::ok);
  ASSERT_EQ(kf->update(Vec2(3.0, -2.0)), Outcome::ok);
  e = kf->estimate();
  EXPECT_NEAR(e.x(0), 8.0 / 3, 1e-14);
  EXPECT_NEAR(e.x(2), 1.0, 1e-14);
  EXPECT_NEAR(e.x(1), -5.0 / 3, 1e-14);
  EXPECT_NEAR(e.x(3), -2.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(0, 0), 2.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(0, 2), 1.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(2, 2), 1.0 / 3, 1e-14);
  EXPECT_NEAR(e.P(1, 1), 2.0 / 3, 1e-14);
}

// ---- kf with a diffuse start: the smoother-initialised filter -----------

// With q = 0 and a velocity prior far wider than the data (v0 = 1e3, its largest value), the
// Kalman filter's estimate after n measurements is the least-squares line
// through them (the fixed-interval estimate with a diffuse prior, which a
// smoother over the first points would hand the filter as its start:
// J. Durbin & S. J. Koopman, "Time Series Analysis by State Space Methods",
// 2012, §5.2). The default v0 (1 cell or m per time unit) shrinks the
// velocity towards 0 instead. Eight points at dt 0.4, as the pedestrian windows.
TEST(Kf, DiffuseStartIsTheLeastSquaresLine) {
  const double dt = 0.4;
  const Vec2 z[8] = {{0.00, 0.00}, {0.61, -0.13}, {1.02, -0.35}, {1.49, -0.41},
                     {2.13, -0.70}, {2.55, -0.77}, {3.18, -0.93}, {3.59, -1.15}};
  // The line p(t) = a + b t fitted to (t_i, z_i), t_i = 0.4 i, by the normal equations.
  double st = 0, stt = 0;
  Vec2 sz = Vec2::Zero(), stz = Vec2::Zero();
  for (int i = 0; i < 8; ++i) {
    const double t = dt * i;
    st += t;
    stt += t * t;
    sz += z[i];
    stz += t * z[i];
  }
  const Vec2 b = (8 * stz - st * sz) / (8 * stt - st * st);
  const Vec2 a = (sz - b * st) / 8;
  const Vec2 p_end = a + b * (dt * 7);
  auto run = [&](double v0) {
    auto kf = filter(json{{"type", "kf"}, {"q", 0.0}, {"r", 0.1}, {"v0", v0}});
    kf->start(z[0]);
    for (int i = 1; i < 8; ++i) {
      EXPECT_EQ(kf->predict(dt), Outcome::ok);
      EXPECT_EQ(kf->update(z[i]), Outcome::ok);
    }
    return Vec4(kf->estimate().x.head<4>());
  };
  const Vec4 diffuse = run(1e3);
  EXPECT_NEAR((diffuse.head<2>() - p_end).norm(), 0.0, 1e-7);
  EXPECT_NEAR((diffuse.tail<2>() - b).norm(), 0.0, 1e-7);
  const Vec4 shrunk = run(1.0);
  // The narrow prior pulls v towards 0, but over 8 points at r = 0.1 only by
  // about 0.002: why the diffuse start changes little on the pedestrians.
  EXPECT_GT((shrunk.tail<2>() - b).norm(), 1e-3);
  EXPECT_LT((shrunk.tail<2>() - b).norm(), 1e-2);
  EXPECT_LT(shrunk.tail<2>().norm(), b.norm());
}

// ---- ekf, ukf, aukf without adaptation = kf on linear models -------------

struct LinearCase {
  const char* motion;
  json settings;  // merged into the ukf's parameters
};

class EqualsKf : public ::testing::TestWithParam<LinearCase> {};

TEST_P(EqualsKf, EkfAndUkfFollowTheKalmanFilter) {
  const LinearCase c = GetParam();
  const json base = {{"motion", c.motion}, {"q", 0.02}, {"r", 0.3}, {"v0", 0.8}};
  json ukf = base;
  ukf["type"] = "ukf";
  ukf["linear_shortcut"] = false;  // the full transform, not the closed form
  ukf.update(c.settings);
  json ekf = base, kf = base;
  ekf["type"] = "ekf";
  kf["type"] = "kf";
  std::vector<std::unique_ptr<Track>> fs;
  fs.push_back(filter(kf));
  fs.push_back(filter(ekf));
  fs.push_back(filter(ukf));
  Rng rng = make_rng(42);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  Vec2 p(10.0, -4.0), v(0.6, -0.35);
  auto z = [&] { return Vec2(p.x() + 0.3 * n01(rng), p.y() + 0.3 * n01(rng)); };
  const Vec2 z0 = z();
  for (auto& f : fs) f->start(z0);
  const double dts[] = {1.0, 0.5, 2.0, 0.1, 3.0};  // irregular steps, as in recorded data
  for (int k = 1; k <= 100; ++k) {
    const double dt = dts[k % 5];
    v = Eigen::Rotation2Dd(0.02 * dt) * v;
    p += v * dt;
    const Vec2 zk = z();
    for (auto& f : fs) {
      ASSERT_EQ(f->predict(dt), Outcome::ok);
      ASSERT_EQ(f->update(zk), Outcome::ok);
    }
    const TrackEstimate ref = fs[0]->estimate();
    for (size_t i = 1; i < fs.size(); ++i) {
      const TrackEstimate e = fs[i]->estimate();
      ASSERT_LT(max_abs(e.x - ref.x), 1e-9) << (i == 1 ? "ekf" : "ukf") << " step " << k;
      ASSERT_LT(max_abs(e.P - ref.P), 1e-9) << (i == 1 ? "ekf" : "ukf") << " step " << k;
    }
  }
  EXPECT_LT((fs[0]->estimate().x.segment<2>(2) - v).norm(), 0.2);  // it learnt the velocity
}

INSTANTIATE_TEST_SUITE_P(
    SigmaPoints, EqualsKf,
    ::testing::Values(LinearCase{"cv", {{"alpha", 1.0}, {"beta", 2.0}, {"kappa", 0.0}}},
                      LinearCase{"cv", {{"alpha", 0.5}, {"beta", 2.0}, {"kappa", 0.0}}},
                      LinearCase{"cv", {{"alpha", 0.3}, {"beta", 0.0}, {"kappa", 1.0}}},
                      LinearCase{"cv", {{"sigma_points", "julier"}, {"kappa", -1.0}}},
                      LinearCase{"cv", {{"sigma_points", "julier"}, {"kappa", 2.0}}},
                      LinearCase{"rw", {{"alpha", 1.0}}},
                      LinearCase{"rw", {{"sigma_points", "julier"}, {"kappa", 0.5}}}));

// Without adaptation the aukf is the ukf.
TEST(Aukf, WithoutAdaptationItIsTheUkf) {
  // forgetting = 1 keeps Q and R at the models' values.
  auto a = filter(json{{"type", "aukf"}, {"motion", "cv"}, {"forgetting", 1.0}});
  auto u = filter(json{{"type", "ukf"}, {"motion", "cv"}});
  Rng rng = make_rng(3);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  a->start(Vec2(1.0, 2.0));
  u->start(Vec2(1.0, 2.0));
  for (int k = 1; k <= 50; ++k) {
    const Vec2 zk(1.0 + 0.5 * k + 0.3 * n01(rng), 2.0 - 0.2 * k + 0.3 * n01(rng));
    a->predict(1.0);
    u->predict(1.0);
    a->update(zk);
    u->update(zk);
    ASSERT_LT(max_abs(a->estimate().x - u->estimate().x), 1e-12) << k;
    ASSERT_LT(max_abs(a->estimate().P - u->estimate().P), 1e-12) << k;
  }
}

// The adaptive filter learns a measurement noise larger than it was told.
TEST(Aukf, LearnsAnUnderstatedMeasurementNoise) {
  // Truth: r = 1.0; both filters are told r = 0.1. The aukf's R estimate
  // grows towards the truth, so its NEES drops far below the ukf's.
  auto a = filter(json{{"type", "aukf"}, {"motion", "cv"}, {"r", 0.1}, {"q", 1e-4},
                       {"forgetting", 0.95}, {"adapt", "r"}});
  auto u = filter(json{{"type", "ukf"}, {"motion", "cv"}, {"r", 0.1}, {"q", 1e-4}});
  Rng rng = make_rng(9);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  const Vec4 x0(0.0, 0.0, 0.5, 0.2);
  a->start(Vec2(0.0, 0.0));
  u->start(Vec2(0.0, 0.0));
  double nees_a = 0, nees_u = 0;
  for (int k = 1; k <= 400; ++k) {
    const Vec4 truth(0.5 * k, 0.2 * k, 0.5, 0.2);
    const Vec2 zk = truth.head<2>() + draws<2>(n01, rng);
    for (Track* f : {a.get(), u.get()}) {
      f->predict(1.0);
      f->update(zk);
    }
    if (k <= 100) continue;
    for (auto [f, sum] : {std::pair{a.get(), &nees_a}, std::pair{u.get(), &nees_u}}) {
      const TrackEstimate e = f->estimate();
      const Vec2 d = e.x.head<2>() - truth.head<2>();
      *sum += d.dot(e.P.topLeftCorner<2, 2>().inverse() * d) / 300.0;
    }
  }
  (void)x0;
  EXPECT_GT(nees_u, 10.0);  // told r = 0.1 when it is 1: badly overconfident
  EXPECT_LT(nees_a, 4.0);   // 2 dof: near 2 when consistent
}

// ---- Jacobians against finite differences ------------------------------

template <class M>
void expect_motion_jacobian(const M& m, const VecN<M::kDim>& x, double dt) {
  constexpr int N = M::kDim;
  const MatN<N> J = m.jacobian(x, dt);
  MatN<N> D;
  const double h = 1e-6;
  for (int j = 0; j < N; ++j) {
    VecN<N> a = x, b = x;
    a(j) += h;
    b(j) -= h;
    m.f(a, dt);
    m.f(b, dt);
    D.col(j) = (a - b) / (2 * h);
  }
  EXPECT_LT(max_abs(J - D) / (1.0 + max_abs(J)), 1e-6) << M::kName << " at " << x.transpose()
                                                        << "\nanalytic\n" << J << "\nnumeric\n" << D;
}

TEST(Jacobians, MotionModelsMatchFiniteDifferences) {
  expect_motion_jacobian(CvModel{0.1}, Vec4(1.0, 2.0, 0.3, -0.4), 0.7);
  RandomWalkModel rw;
  expect_motion_jacobian(rw, Vec4(1.0, 2.0, 0.3, -0.4), 1.3);
  // cv_bounce away from the kinks: inside, and reflected on x (one wall) and on both.
  const CvBounceModel b{0.1, 9.0, 6.0};
  expect_motion_jacobian(b, Vec4(4.0, 3.0, 0.5, -0.2), 1.0);
  expect_motion_jacobian(b, Vec4(8.7, 3.0, 0.9, -0.2), 1.0);
  expect_motion_jacobian(b, Vec4(0.3, 5.8, -0.8, 0.7), 1.0);
  const Mat4 Jr = b.jacobian(Vec4(8.7, 3.0, 0.9, -0.2), 1.0);
  EXPECT_EQ(Jr(0, 0), -1.0);  // the reflection is in the Jacobian (so the check has teeth)
  EXPECT_EQ(Jr(2, 2), -1.0);
  // ct: a fast turn, a slow one, and one in the series branch (|w dt| < 1e-3).
  const CtModel ct{0.1, 1e-3};
  for (const double w : {0.4, -0.05, 2e-4, 0.0})
    expect_motion_jacobian(ct, VecN<5>(1.0, -2.0, 0.8, 0.3, w), 1.5);
}

TEST(Jacobians, CtStepsAgreeAcrossTheSeriesThreshold) {
  // The closed form and the series for sin(wT)/w, (1 - cos wT)/w meet smoothly.
  const CtModel ct{0.1, 1e-3};
  VecN<5> a(0, 0, 1.0, 0.5, 0.99e-3), b(0, 0, 1.0, 0.5, 1.01e-3);
  ct.f(a, 1.0);
  ct.f(b, 1.0);
  EXPECT_LT(max_abs(a - b), 1e-4);  // the change of w itself moves the state ~1e-5
  // A full circle returns to the start: w = 2 pi / 10, ten steps of 1.
  VecN<5> c(3.0, 4.0, 1.0, 0.0, 2 * M_PI / 10);
  for (int k = 0; k < 10; ++k) ct.f(c, 1.0);
  EXPECT_LT(max_abs(c.head<4>() - Vec4(3.0, 4.0, 1.0, 0.0)), 1e-12);
}

template <class Z>
void expect_measurement_jacobian(const Z& z, const Vec4& x) {
  const MatN<2, 4> J = z.template jacobian<4>(x);
  MatN<2, 4> D;
  const double h = 1e-6;
  for (int j = 0; j < 4; ++j) {
    Vec4 a = x, b = x;
    a(j) += h;
    b(j) -= h;
    D.col(j) = z.residual(z.template h<4>(a), z.template h<4>(b)) / (2 * h);
  }
  EXPECT_LT(max_abs(J - D) / (1.0 + max_abs(J)), 1e-6) << Z::kName << " at " << x.transpose();
}

TEST(Jacobians, MeasurementModelsMatchFiniteDifferences) {
  expect_measurement_jacobian(PositionMeasurement{0.3}, Vec4(1.0, 2.0, 0.3, -0.4));
  RangeBearingMeasurement rb;
  rb.sensor = Vec2d(1.0, -1.0);
  expect_measurement_jacobian(rb, Vec4(4.0, 3.0, 0.3, -0.4));
  expect_measurement_jacobian(rb, Vec4(-5.0, -1.001, 0.3, -0.4));  // bearing near +/- pi
  expect_measurement_jacobian(rb, Vec4(1.2, -0.9, 0.0, 0.0));      // close to the sensor
}

// ---- the unscented transform is exact for linear maps ---------------------

TEST(UnscentedTransform, RecoversMeanAndCovarianceOfALinearMap) {
  Vec4 m(1.0, -2.0, 0.5, 0.25);
  Mat4 A;
  A << 1.0, 0.2, -0.3, 0.0, 0.4, 2.0, 0.1, -0.5, 0.0, 0.3, 0.7, 0.2, -0.6, 0.0, 0.25, 1.2;
  const Mat4 P = A * A.transpose() + 0.5 * Mat4::Identity();
  MatN<3, 4> L;  // y = L x + c, a map to 3 dimensions
  L << 1.0, 0.0, 2.0, -1.0, 0.5, 1.5, 0.0, 0.3, -2.0, 0.1, 0.4, 1.0;
  const VecN<3> c(0.1, -0.2, 0.3);
  for (const auto& sp : {MerweScaledSigmaPoints<4>(1.0, 2.0, 0.0),
                         MerweScaledSigmaPoints<4>(0.5, 2.0, 0.0),
                         MerweScaledSigmaPoints<4>(0.1, 2.0, 1.0), julier_sigma_points<4>(-1.0),
                         julier_sigma_points<4>(2.0)}) {
    MerweScaledSigmaPoints<4>::Points X;
    ASSERT_TRUE(sp.points(m, P, X));
    VecN<3> ym = VecN<3>::Zero();
    for (int i = 0; i < 9; ++i) ym += sp.wm(i) * (L * X.col(i) + c);
    MatN<3> Py = MatN<3>::Zero();
    for (int i = 0; i < 9; ++i) {
      const VecN<3> d = L * X.col(i) + c - ym;
      Py += sp.wc(i) * d * d.transpose();
    }
    const double w = std::max(1.0, std::abs(sp.wm0));
    EXPECT_LT(max_abs(ym - (L * m + c)), 1e-12 * w) << "alpha " << sp.alpha << " kappa " << sp.kappa;
    // Wc0 = Wm0 + 1 - alpha^2 + beta only adds to the centre point, whose deviation is 0.
    EXPECT_LT(max_abs(Py - L * P * L.transpose()), 1e-10 * w)
        << "alpha " << sp.alpha << " kappa " << sp.kappa;
  }
}

TEST(SigmaPoints, JulierWeights) {
  // n = 4, kappa = 2: scale sqrt(6), W0 = 2/6, Wi = 1/12, Wc = Wm.
  const auto sp = julier_sigma_points<4>(2.0);
  EXPECT_NEAR(sp.scale, std::sqrt(6.0), 1e-15);
  EXPECT_NEAR(sp.wm(0), 1.0 / 3, 1e-15);
  EXPECT_NEAR(sp.wc(0), 1.0 / 3, 1e-15);
  EXPECT_NEAR(sp.wm(3), 1.0 / 12, 1e-15);
}

// ---- seeded statistics on the linear model -------------------------------

// Truth from exactly the filters' model: x' = F x + w, w ~ N(0, Q), z = p + v;
// initial velocity ~ N(0, v0^2), as the filters assume at track start.
struct LinearRun {
  std::vector<Vec4> x;
  std::vector<Vec2> z;
};

LinearRun simulate_cv(Rng& rng, int steps, double q, double r, double v0) {
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  const Mat4 L = Eigen::LLT<Mat4>(white_noise_acceleration(q, 1.0)).matrixL();
  LinearRun run;
  Vec4 x(50.0, 50.0, v0 * n01(rng), v0 * n01(rng));
  for (int k = 0; k <= steps; ++k) {
    if (k > 0) {
      CvModel{q}.f(x, 1.0);
      x += L * draws<4>(n01, rng);
    }
    run.x.push_back(x);
    run.z.push_back(x.head<2>() + r * draws<2>(n01, rng));
  }
  return run;
}

// Position RMSE over steps 10..end of `runs` for `given`.
double rmse(const json& given, const std::vector<LinearRun>& runs) {
  double sum = 0;
  long n = 0;
  for (size_t r = 0; r < runs.size(); ++r) {
    TrackSetup c;
    c.seed = derive_seed(7, 0, r, "pf");
    auto f = filter(given, c);
    f->start(runs[r].z[0]);
    for (size_t k = 1; k < runs[r].z.size(); ++k) {
      f->predict(1.0);
      f->update(runs[r].z[k]);
      if (k < 10) continue;
      sum += (f->estimate().x.head<2>() - runs[r].x[k].head<2>()).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

TEST(ParticleFilter, ApproachesTheKalmanFilterAsParticlesGrow) {
  Rng rng = make_rng(2024);
  std::vector<LinearRun> runs;
  for (int r = 0; r < 20; ++r) runs.push_back(simulate_cv(rng, 60, 0.01, 0.3, 1.0));
  const json m = {{"motion", "cv"}, {"q", 0.01}, {"r", 0.3}};
  json kf = m, pf = m;
  kf["type"] = "kf";
  pf["type"] = "pf";
  const double e_kf = rmse(kf, runs);
  std::vector<double> e_pf;
  for (const int n : {30, 300, 3000}) {
    pf["particles"] = n;
    e_pf.push_back(rmse(pf, runs));
  }
  // The KF is optimal here: no filter beats it by more than chance (it is
  // the minimum-variance estimator; a PF can only tie it in the limit).
  for (const double e : e_pf) EXPECT_GT(e, 0.97 * e_kf);
  // The excess error shrinks as particles grow, and 3000 are within 5 %.
  EXPECT_GT(e_pf[0] - e_kf, e_pf[1] - e_kf);
  EXPECT_GT(e_pf[1] - e_kf, e_pf[2] - e_kf);
  EXPECT_LT(e_pf[2], 1.05 * e_kf);
}

// Mean NEES of (p, v) over steps 10..end of `runs` for `given` (+inf when a
// covariance is not positive definite: a cloud of identical particles).
double mean_nees(const json& given, const std::vector<LinearRun>& runs) {
  double sum = 0;
  long n = 0;
  for (size_t r = 0; r < runs.size(); ++r) {
    TrackSetup c;
    c.seed = derive_seed(7, 0, r, "pf");
    auto f = filter(given, c);
    f->start(runs[r].z[0]);
    for (size_t k = 1; k < runs[r].z.size(); ++k) {
      f->predict(1.0);
      f->update(runs[r].z[k]);
      if (k < 10) continue;
      const TrackEstimate e = f->estimate();
      const Vec4 d = e.x.head<4>() - runs[r].x[k];
      const Eigen::LLT<Mat4> llt(Mat4(e.P.topLeftCorner<4, 4>()));
      if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
      sum += d.dot(llt.solve(d));
      ++n;
    }
  }
  return sum / n;
}

// PF-100's cloud must not collapse (pf.hpp: a degenerate update takes the
// regularisation kernel from the linearised posterior). Measured with these
// seeds: 4.95 with the kernel; without it (kernel_scale = 0: the plain
// bootstrap filter) the duplicates collapse the cloud into identical
// particles, whose covariance is singular. The filter-selection study's
// bound is 40 (issue 15), the consistent value 4.
TEST(ParticleFilter, HundredParticlesStayConsistent) {
  Rng rng = make_rng(2025);
  std::vector<LinearRun> runs;
  for (int r = 0; r < 100; ++r) runs.push_back(simulate_cv(rng, 100, 0.01, 0.3, 1.0));
  json pf = {{"type", "pf"}, {"motion", "cv"}, {"q", 0.01}, {"r", 0.3}, {"particles", 100}};
  const double regularised = mean_nees(pf, runs);
  pf["kernel_scale"] = 0.0;
  const double bootstrap = mean_nees(pf, runs);
  std::printf("PF-100 mean NEES: regularised %.3g, bootstrap %.3g\n", regularised, bootstrap);
  EXPECT_GT(regularised, 2.0);
  EXPECT_LT(regularised, 40.0);
  EXPECT_GT(bootstrap, 40.0);  // the test can fail: without the kernel it does
}

// Mean NEES of the KF on data from its own model, per time step over M runs,
// lies inside the two-sided 95 % band chi2(M n)/M (Bar-Shalom et al. §5.4.2)
// at (nearly) every step; and the grand mean is n = 4 within 5 %.
TEST(Kf, NeesIsInsideItsChiSquareBand) {
  const int M = 50, T = 100, n = 4;
  Rng rng = make_rng(77);
  std::vector<double> nees(T + 1, 0.0);
  for (int r = 0; r < M; ++r) {
    const LinearRun run = simulate_cv(rng, T, 0.05, 0.3, 1.0);
    auto kf = filter(json{{"type", "kf"}, {"q", 0.05}, {"r", 0.3}, {"v0", 1.0}});
    kf->start(run.z[0]);
    for (int k = 0; k <= T; ++k) {
      if (k > 0) {
        kf->predict(1.0);
        kf->update(run.z[size_t(k)]);
      }
      const TrackEstimate e = kf->estimate();
      const Vec4 d = e.x.head<4>() - run.x[size_t(k)];
      nees[size_t(k)] += d.dot(e.P.topLeftCorner<4, 4>().llt().solve(d)) / M;
    }
  }
  const boost::math::chi_squared chi(M * n);
  const double lo = boost::math::quantile(chi, 0.025) / M, hi = boost::math::quantile(chi, 0.975) / M;
  int inside = 0;
  double grand = 0;
  for (double v : nees) {
    inside += v >= lo && v <= hi;
    grand += v / (T + 1);
  }
  EXPECT_GE(inside, static_cast<int>(0.88 * (T + 1))) << "band [" << lo << ", " << hi << "]";
  EXPECT_NEAR(grand, n, 0.2);
}

// ---- range-bearing across the +/- pi line ---------------------------------

class RangeBearingWrap : public ::testing::TestWithParam<std::string> {};

TEST_P(RangeBearingWrap, CrossingThePiLineStaysFiniteAndClose) {
  // Sensor at the origin; the target moves down along x = -10 from y = 4 to
  // y = -4, so its bearing passes from about +158 to -158 degrees through pi.
  json given = testing::EstimatorPlugins().declared(
      GetParam(), {{"motion", "cv"}, {"measurement", "range_bearing"}, {"range_std", 0.05},
                   {"bearing_std", 0.005}, {"q", 0.01}});
  if (GetParam() == "pf") given["particles"] = 2000;
  auto f = filter(given);
  RangeBearingMeasurement rb;
  rb.range_std = 0.05;
  rb.bearing_std = 0.005;
  Rng rng = make_rng(5);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  auto measure = [&](const Vec2& p) {
    Vec2 z = rb.h<2>(p);
    z(0) += 0.05 * n01(rng);
    z(1) = wrap_angle(z(1) + 0.005 * n01(rng));
    return z;
  };
  Vec2 p(-10.0, 4.0);
  f->start(measure(p));
  int crossed = 0;
  double last_bearing = std::atan2(p.y(), p.x());
  for (int k = 1; k <= 40; ++k) {
    p.y() -= 0.2;
    const Vec2 z = measure(p);
    crossed += (last_bearing > 0) != (z(1) > 0) && std::abs(z(1)) > 3.0;
    last_bearing = z(1);
    f->predict(1.0);
    f->update(z);
    const TrackEstimate e = f->estimate();
    ASSERT_TRUE(e.x.allFinite()) << "step " << k;
    ASSERT_TRUE(e.P.allFinite()) << "step " << k;
    if (k >= 10) {
      EXPECT_LT((e.x.head<2>() - p).norm(), 0.3) << "step " << k;
    }
  }
  EXPECT_EQ(crossed, 1);  // the measurements did cross the line
  EXPECT_LT((f->estimate().x.segment<2>(2) - Vec2(0.0, -0.2)).norm(), 0.1);
}

// Every registered filter that takes range and bearing.
INSTANTIATE_TEST_SUITE_P(Filters, RangeBearingWrap,
                         ::testing::ValuesIn(testing::EstimatorPlugins().filters_accepting(
                             {{"motion", "cv"}, {"measurement", "range_bearing"}})));

TEST(RangeBearing, ResidualsAndMeansAreAngles) {
  RangeBearingMeasurement rb;
  const Vec2 r = rb.residual(Vec2(5.0, -3.1), Vec2(4.0, 3.1));
  EXPECT_NEAR(r(0), 1.0, 1e-15);
  EXPECT_NEAR(r(1), 2 * M_PI - 6.2, 1e-12);  // the short way round, not -6.2
  MatN<2, 3> Z;
  Z << 1.0, 1.0, 1.0, M_PI - 0.1, -M_PI + 0.1, M_PI;
  const Vec2 m = rb.mean(Z, 1.0 / 3, 1.0 / 3);
  EXPECT_NEAR(std::abs(m(1)), M_PI, 1e-12);  // not the arithmetic mean, ~ pi / 3
  EXPECT_NEAR(wrap_angle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(-M_PI), M_PI, 1e-12);
}

// ---- robustness ------------------------------------------------------------

class EveryFilter : public ::testing::TestWithParam<std::string> {};

// A large gap in time (dt from the data): the prediction over the gap keeps
// the covariance definite and finite, and the track recovers afterwards.
TEST_P(EveryFilter, SurvivesALargeGapInTime) {
  json given = testing::EstimatorPlugins().declared(GetParam(), {{"motion", "cv"}, {"q", 0.01}, {"r", 0.3}});
  if (GetParam() == "pf") given["particles"] = 2000;
  auto f = filter(given);
  Rng rng = make_rng(13);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  auto at = [](double t) { return Vec2(1.0 + 0.5 * t, 2.0 - 0.25 * t); };
  f->start(at(0.0) + 0.3 * draws<2>(n01, rng));
  double t = 0;
  for (int k = 1; k <= 60; ++k) {
    const double dt = k == 30 ? 500.0 : 1.0;  // the gap
    t += dt;
    EXPECT_NE(f->predict(dt), Outcome::rejected);
    const TrackEstimate e = f->estimate();
    ASSERT_TRUE(e.x.allFinite() && e.P.allFinite()) << "step " << k;
    ASSERT_TRUE(Eigen::LLT<Mat4>(e.P.topLeftCorner<4, 4>()).info() == Eigen::Success) << "step " << k;
    f->update(at(t) + 0.3 * draws<2>(n01, rng));
  }
  EXPECT_LT((f->estimate().x.head<2>() - at(t)).norm(), 0.5);
}

TEST_P(EveryFilter, RejectsNonFiniteMeasurementsAndKeepsItsBelief) {
  auto f = filter(testing::EstimatorPlugins().declared(GetParam(), {{"motion", "cv"}}));
  f->start(Vec2(1.0, 1.0));
  f->predict(1.0);
  const TrackEstimate before = f->estimate();
  EXPECT_EQ(f->update(Vec2(std::nan(""), 1.0)), Outcome::rejected);
  EXPECT_EQ(f->update(Vec2(1.0, std::numeric_limits<double>::infinity())), Outcome::rejected);
  EXPECT_EQ(f->estimate().x, before.x);
  EXPECT_EQ(f->estimate().P, before.P);
}

INSTANTIATE_TEST_SUITE_P(Filters, EveryFilter, ::testing::ValuesIn(testing::registered_filters()));

// ---- combinations that cannot work are refused -----------------------------

TEST(Refusal, KfNeedsLinearModels) {
  testing::EstimatorPlugins plugins;
  for (const auto& [key, value] : {std::pair{"motion", "ct"}, std::pair{"motion", "cv_bounce"},
                                   std::pair{"measurement", "range_bearing"}}) {
    try {
      plugins.resolve(json{{"type", "kf"}, {key, value}});
      ADD_FAILURE() << key << " = " << value << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("/") + key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("linear"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(plugins.resolve(json{{"type", "kf"}, {"motion", "rw"}}));
}

TEST(Refusal, CvBounceNeedsWalls) {
  EXPECT_THROW(filter(json{{"type", "ukf"}, {"motion", "cv_bounce"}}), InputError);
  TrackSetup c;
  c.max_x = 9;
  c.max_y = 9;
  EXPECT_NO_THROW(filter(json{{"type", "ukf"}, {"motion", "cv_bounce"}}, c));
}

TEST(Refusal, TrialsRefuseRangeBearingEstimators) {
  testing::EstimatorPlugins plugins;
  auto e = plugins.make(json{{"type", "ukf"}, {"measurement", "range_bearing"}});
  EXPECT_FALSE(e->capabilities().position_measurements);
  EXPECT_TRUE(plugins.make(json{{"type", "ukf"}})->capabilities().position_measurements);
}

// ---- the coordinated-turn filters track a turning target -------------------

class TurnTracking : public ::testing::TestWithParam<std::string> {};

TEST_P(TurnTracking, CtBeatsCvOnATurn) {
  // A target turning at 0.1 rad per step, speed 1, measured with r = 0.3.
  const CtModel truth_model{0.0, 0.0};
  auto run = [&](const char* motion) {
    json given = {{"type", GetParam()}, {"motion", motion}, {"q", 0.01}, {"r", 0.3}};
    if (GetParam() == "pf") given["particles"] = 3000;
    auto f = filter(given);
    Rng rng = make_rng(21);
    boost::random::normal_distribution<double> n01(0.0, 1.0);
    VecN<5> x(0.0, 0.0, 1.0, 0.0, 0.1);
    f->start(x.head<2>() + 0.3 * draws<2>(n01, rng));
    double sum = 0;
    for (int k = 1; k <= 100; ++k) {
      truth_model.f(x, 1.0);
      f->predict(1.0);
      f->update(x.head<2>() + 0.3 * draws<2>(n01, rng));
      if (k > 20) {
        // 5-step prediction error: where the model matters most.
        Vec2 means[5];
        Mat2 covs[5];
        f->predict_positions(5, 1.0, means, covs);
        VecN<5> y = x;
        for (int j = 0; j < 5; ++j) truth_model.f(y, 1.0);
        sum += (means[4] - y.head<2>()).squaredNorm();
      }
    }
    return std::sqrt(sum / 80);
  };
  const double ct = run("ct"), cv = run("cv");
  EXPECT_LT(ct, 0.6 * cv) << "ct " << ct << " cv " << cv;
}

// Every registered filter with a choice between the ct and cv motion models.
INSTANTIATE_TEST_SUITE_P(Filters, TurnTracking,
                         ::testing::ValuesIn(testing::EstimatorPlugins().filters_accepting(
                             {{"motion", "ct"}})));

}  // namespace
}  // namespace foresight::estimators
