// Known answers for the Merwe scaled sigma points (estimators/sigma_points.hpp).
//
// Tolerance 1e-12: the quantities below are sums of 9 products of numbers of
// size <= 10 with weights of size <= 3; each rounds by ~1e-15, so 1e-12 is
// a thousand times the rounding and far below any wrong weight or point.
// For alpha = 1e-3 the weights reach 1e6 (the cancellation the header warns
// of): there the tolerance is scaled by the largest weight.
#include <algorithm>
#include <cmath>
#include <tuple>

#include <gtest/gtest.h>

#include "estimators/sigma_points.hpp"

namespace foresight::estimators {
namespace {

using SP = MerweScaledSigmaPoints<4>;
constexpr double kTol = 1e-12;

SP::Vector test_mean() { return SP::Vector(1.5, -2.0, 0.3, 0.7); }

// A fixed, well-conditioned, full (non-diagonal) covariance: A A^T + 0.5 I.
SP::Matrix test_cov() {
  SP::Matrix A;
  A << 1.0, 0.2, -0.3, 0.0,  //
      0.4, 2.0, 0.1, -0.5,   //
      0.0, 0.3, 0.7, 0.2,    //
      -0.6, 0.0, 0.25, 1.2;
  return A * A.transpose() + 0.5 * SP::Matrix::Identity();
}

TEST(MerweSigmaPoints, LambdaAndWeightsForAlphaOne) {
  // alpha = 1, kappa = 0, n = 4: lambda = 1 * (4 + 0) - 4 = 0, so
  // sqrt(n + lambda) = 2, Wm0 = 0, Wc0 = 0 + (1 - 1 + 2) = 2, Wi = 1/8.
  const SP sp(1.0, 2.0, 0.0);
  EXPECT_EQ(SP::kPoints, 9);
  EXPECT_NEAR(sp.lambda, 0.0, kTol);
  EXPECT_NEAR(sp.scale, 2.0, kTol);
  EXPECT_NEAR(sp.wm(0), 0.0, kTol);
  EXPECT_NEAR(sp.wc(0), 2.0, kTol);
  for (int i = 1; i < 9; ++i) {
    EXPECT_NEAR(sp.wm(i), 0.125, kTol);
    EXPECT_NEAR(sp.wc(i), 0.125, kTol);
  }
}

TEST(MerweSigmaPoints, LambdaAndWeightsForAlphaHalf) {
  // alpha = 0.5, kappa = 0: lambda = 0.25 * 4 - 4 = -3, sqrt(n + lambda) = 1,
  // Wm0 = -3 / 1 = -3, Wc0 = -3 + (1 - 0.25 + 2) = -0.25, Wi = 1 / (2 * 1) = 1/2.
  const SP sp(0.5, 2.0, 0.0);
  EXPECT_NEAR(sp.lambda, -3.0, kTol);
  EXPECT_NEAR(sp.scale, 1.0, kTol);
  EXPECT_NEAR(sp.wm(0), -3.0, kTol);
  EXPECT_NEAR(sp.wc(0), -0.25, kTol);
  EXPECT_NEAR(sp.wm(5), 0.5, kTol);
}

TEST(MerweSigmaPoints, JuliersKappa) {
  // alpha = 1, kappa = 3 - n = -1: lambda = -1, sqrt(3) spread, Wm0 = -1/3, Wi = 1/6.
  const SP sp(1.0, 2.0, -1.0);
  EXPECT_NEAR(sp.lambda, -1.0, kTol);
  EXPECT_NEAR(sp.scale, std::sqrt(3.0), kTol);
  EXPECT_NEAR(sp.wm(0), -1.0 / 3.0, kTol);
  EXPECT_NEAR(sp.wi, 1.0 / 6.0, kTol);
}

class MerweSigmaPointsP : public ::testing::TestWithParam<std::tuple<double, double, double>> {};

TEST_P(MerweSigmaPointsP, WeightsSumToOne) {
  const auto [alpha, beta, kappa] = GetParam();
  const SP sp(alpha, beta, kappa);
  const double tol = kTol * std::max(1.0, std::abs(sp.wm0));
  double sm = 0, sc = 0;
  for (int i = 0; i < SP::kPoints; ++i) {
    sm += sp.wm(i);
    sc += sp.wc(i);
  }
  EXPECT_NEAR(sm, 1.0, tol);
  // Wc0 carries the extra (1 - alpha^2 + beta).
  EXPECT_NEAR(sc - (1.0 - alpha * alpha + beta), 1.0, tol);
}

TEST_P(MerweSigmaPointsP, PointsReproduceMeanAndCovariance) {
  const auto [alpha, beta, kappa] = GetParam();
  const SP sp(alpha, beta, kappa);
  const double tol = kTol * std::max(1.0, std::abs(sp.wm0));
  const SP::Vector m = test_mean();
  const SP::Matrix P = test_cov();
  SP::Points X;
  ASSERT_TRUE(sp.points(m, P, X));
  EXPECT_EQ(X.col(0), m);
  SP::Vector mean = SP::Vector::Zero();
  for (int i = 0; i < SP::kPoints; ++i) mean += sp.wm(i) * X.col(i);
  SP::Matrix cov = SP::Matrix::Zero();
  for (int i = 0; i < SP::kPoints; ++i) {
    const SP::Vector d = X.col(i) - mean;
    cov += sp.wc(i) * d * d.transpose();
  }
  EXPECT_LT((mean - m).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((cov - P).cwiseAbs().maxCoeff(), tol);
  // Symmetric pairs about the mean, at sqrt(n + lambda) times a square-root column.
  for (int i = 1; i <= 4; ++i) {
    EXPECT_LT((X.col(i) + X.col(4 + i) - 2.0 * m).cwiseAbs().maxCoeff(), kTol);
    const SP::Vector d = (X.col(i) - m) / sp.scale;
    // d^T P^-1 d = 1 for a column of a Cholesky factor of P.
    EXPECT_NEAR(d.dot(P.ldlt().solve(d)), 1.0, 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Settings, MerweSigmaPointsP,
                         ::testing::Values(std::make_tuple(1.0, 2.0, 0.0),
                                           std::make_tuple(0.5, 2.0, 0.0),
                                           std::make_tuple(0.5, 0.0, 1.0),
                                           std::make_tuple(1.0, 2.0, -1.0),
                                           std::make_tuple(1e-3, 2.0, 0.0)));

TEST(MerweSigmaPoints, RejectsIndefiniteCovarianceAndLeavesPointsAlone) {
  const SP sp;
  SP::Points X = SP::Points::Constant(7.0);
  SP::Matrix P = SP::Matrix::Identity();
  P(1, 1) = -1.0;
  EXPECT_FALSE(sp.points(test_mean(), P, X));
  EXPECT_TRUE((X.array() == 7.0).all());
  EXPECT_TRUE(sp.points(test_mean(), SP::Matrix::Identity(), X));
  EXPECT_FALSE((X.array() == 7.0).all());
}

}  // namespace
}  // namespace foresight::estimators
