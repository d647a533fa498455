// Forecasts folded at the walls (estimators/wall_mixture.hpp): known answers
// for the fold, and the bouncing obstacles' 10-step prediction against the
// single-Gaussian UKF and EKF.
//
// The error used: the negative log-likelihood of the true position 10 ticks
// ahead under the forecast, -ln p(truth), p the mixture density
// sum_j w_j N(truth; m_j, C_j) for the mixture forecast and N(truth; m, C)
// for a single Gaussian; averaged over the forecasts whose 10 ticks contain
// a reflection of the truth (where the forecasts differ). It scores both the
// place and the stated uncertainty; the distance from the truth to the
// moment-matched mean and to the nearest component's mean are printed too.
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "core/random.hpp"
#include "estimators/wall_mixture.hpp"
#include "tests/estimators/estimator_plugins.hpp"
#include "worlds/axis_bounce.hpp"
#include "worlds/gaussian_sensor.hpp"
#include "worlds/world.hpp"

namespace foresight::estimators {
namespace {

double gaussian_density(const Vec2& x, const Vec2& m, const Mat2& C) {
  const double det = C(0, 0) * C(1, 1) - C(0, 1) * C(1, 0);
  if (!(det > 0.0)) return 0.0;
  Mat2 Ci;
  Ci << C(1, 1), -C(0, 1), -C(1, 0), C(0, 0);
  Ci /= det;
  const Vec2 d = x - m;
  return std::exp(-0.5 * d.dot(Ci * d)) / (2.0 * M_PI * std::sqrt(det));
}

TEST(WallFold, AGaussianInsideStaysOne) {
  wall_detail::Piece in;
  in.x = Vec4(5.0, 5.0, 1.0, 0.0);
  in.P = Mat4::Identity() * 0.01;
  wall_detail::Piece out[2];
  ASSERT_EQ(wall_detail::fold_axis(in, 0, 20.0, out), 1);
  EXPECT_LT((out[0].x - in.x).norm(), 1e-9);
  EXPECT_NEAR(out[0].w, 1.0, 1e-12);
}

// A Gaussian centred on the wall at L: half of it stays (mean at L - sigma
// sqrt(2 / pi), the half-normal's), half is mirrored back to the same place
// with its velocity reversed; each half has the half-normal's variance
// sigma^2 (1 - 2 / pi).
TEST(WallFold, AGaussianOnTheWallSplitsIntoTwoHalves) {
  const double L = 10.0, s = 0.5;
  wall_detail::Piece in;
  in.x = Vec4(L, 3.0, 0.8, 0.0);
  in.P = Mat4::Identity() * 1e-4;
  in.P(0, 0) = s * s;
  wall_detail::Piece out[2];
  ASSERT_EQ(wall_detail::fold_axis(in, 0, L, out), 2);
  const double half_mean = L - s * std::sqrt(2.0 / M_PI), half_var = s * s * (1.0 - 2.0 / M_PI);
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(out[j].w, 0.5, 1e-9);
    EXPECT_NEAR(out[j].x(0), half_mean, 1e-9);
    EXPECT_NEAR(out[j].P(0, 0), half_var, 1e-9);
    EXPECT_NEAR(out[j].x(1), 3.0, 1e-12);
  }
  // One keeps its velocity, the mirrored one reverses it.
  EXPECT_NEAR(out[0].x(2) * out[1].x(2), -0.64, 1e-9);
}

// Position correlated with velocity: the truncated piece's velocity moves
// with its position by the regression P_pv / P_pp (Gaussian conditioning).
TEST(WallFold, OtherCoordinatesFollowByConditioning) {
  const double L = 10.0;
  wall_detail::Piece in;
  in.x = Vec4(L, 3.0, 1.0, 0.0);
  in.P = Mat4::Identity() * 0.04;
  in.P(0, 2) = in.P(2, 0) = 0.03;
  wall_detail::Piece out[2];
  ASSERT_EQ(wall_detail::fold_axis(in, 0, L, out), 2);
  const double shift = 0.2 * std::sqrt(2.0 / M_PI);  // |truncated mean - mu|
  const double dv = 0.03 / 0.04 * shift;
  // The piece inside (kept) has the lower velocity, the mirrored one the
  // higher velocity, reversed.
  EXPECT_NEAR(out[0].x(2) + out[1].x(2), -2.0 * dv, 1e-9);
}

struct Scores {
  double nll = 0, mean_error = 0, nearest_error = 0;
  long n = 0;
};

// Runs the bank on the bouncing world and scores its 10-tick forecasts.
Scores run(const json& given) {
  constexpr int kW = 40, kH = 30, kCount = 40, kTicks = 260, kBurnIn = 20, kH10 = 10;
  testing::EstimatorPlugins plugins;
  const auto bank = plugins.make(given);
  const Grid grid(kW, kH);
  auto motion = std::make_shared<worlds::AxisBounce>(kCount, 0.2, 1.0, false);
  Rng rng = make_rng(derive_seed(17, 0, 0, "world"));
  std::vector<worlds::Obstacle> obs;
  motion->place(grid, {1, 1}, {kW - 2, kH - 2}, rng, obs);
  worlds::World world(grid, Cell{1, 1}, Cell{kW - 2, kH - 2}, motion, std::move(obs));
  worlds::GaussianSensor sensor(Params(json{{"noise_std", 0.3}, {"range", 0.0}, {"detection_prob", 1.0}}));
  Rng srng = make_rng(derive_seed(17, 0, 0, "sensor"));
  bank->reset({kW, kH, kCount, 1.0, 0.3});
  std::vector<Measurement> z;
  Forecast f;
  TruthWindow tw;
  Scores s;
  for (int t = 0; t < kTicks; ++t) {
    if (t > 0) world.step();
    sensor.measure(world, world.start(), srng, z);
    bank->step(t, z, nullptr);
    if (t < kBurnIn) continue;
    bank->forecast(kH10, f);
    world.truth_window(kH10, tw);
    for (int i = 0; i < kCount; ++i) {
      if (!f.valid(i)) continue;
      // A reflection within the window: an increment changes sign on an axis.
      bool reflected = false;
      for (int k = 1; k < kH10 && !reflected; ++k)
        for (int a = 0; a < 2; ++a) {
          const double d0 = tw.at(k, i)(a) - tw.at(k - 1, i)(a), d1 = tw.at(k + 1, i)(a) - tw.at(k, i)(a);
          if (d0 * d1 < 0.0) reflected = true;
        }
      if (!reflected) continue;
      const Vec2 truth = tw.at(kH10, i);
      double p = 0, nearest = std::numeric_limits<double>::infinity();
      for (int j = 0; j < f.components(kH10, i); ++j) {
        p += f.weight(kH10, i, j) * gaussian_density(truth, f.mean(kH10, i, j), f.cov(kH10, i, j));
        nearest = std::min(nearest, (f.mean(kH10, i, j) - truth).norm());
      }
      s.nll += -std::log(std::max(p, 1e-300));
      s.mean_error += (f.mean(kH10, i) - truth).norm();
      s.nearest_error += nearest;
      ++s.n;
    }
  }
  s.nll /= double(s.n);
  s.mean_error /= double(s.n);
  s.nearest_error /= double(s.n);
  return s;
}

TEST(WallMixture, BouncingObstaclesTenStepsBeyondTheSingleGaussianFilters) {
  const Scores ukf = run(json{{"type", "ukf"}});
  const Scores ekf = run(json{{"type", "ekf"}});
  const Scores mix = run(json{{"type", "ukf"}, {"wall_mixture", true}});
  const Scores emix = run(json{{"type", "ekf"}, {"wall_mixture", true}});
  for (const auto& [name, s] : {std::pair{"ukf", ukf}, std::pair{"ekf", ekf},
                                std::pair{"ukf + wall_mixture", mix}, std::pair{"ekf + wall_mixture", emix}})
    std::printf("%-18s %ld forecasts with a reflection: NLL %.3f, |mean - truth| %.3f, nearest component %.3f\n",
                name, s.n, s.nll, s.mean_error, s.nearest_error);
  ASSERT_GT(mix.n, 200);
  EXPECT_EQ(mix.n, ukf.n);
  EXPECT_LT(mix.nll, ukf.nll);
  EXPECT_LT(mix.nll, ekf.nll);
  EXPECT_LT(emix.nll, ekf.nll);
}

}  // namespace
}  // namespace foresight::estimators
