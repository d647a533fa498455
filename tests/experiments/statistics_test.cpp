// Known answers for experiments/analysis/statistics.hpp.
//
// Reference numbers were computed by hand from the formulas in the header
// (exact fractions for the binomial and signed-rank distributions) and
// checked against scipy 1.10.1 (Debian 12 python3-scipy):
//   scipy.stats.wilcoxon(x, y)                                  (exact, no ties)
//   scipy.stats.wilcoxon(d, zero_method="wilcox", correction=True, mode="approx")
//   scipy.stats.binomtest(k, n, 0.5).pvalue                     (exact McNemar)
// Tests do not need scipy; the numbers are written here.
#include <gtest/gtest.h>

#include <cmath>

#include "experiments/analysis/statistics.hpp"

using namespace foresight::experiments;

TEST(Statistics, WilsonKnownValues) {
  // z = 1.959964, n = 10: centre (p + z^2/2n) / (1 + z^2/n), half z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n).
  auto [lo, hi] = wilson95(0, 10);  // centre = half = 0.1387664
  EXPECT_NEAR(lo, 0.0, 1e-12);
  EXPECT_NEAR(hi, 0.277532800, 1e-9);
  std::tie(lo, hi) = wilson95(5, 10);
  EXPECT_NEAR(lo, 0.236593091, 1e-9);
  EXPECT_NEAR(hi, 0.763406909, 1e-9);
  std::tie(lo, hi) = wilson95(10, 10);
  EXPECT_NEAR(lo, 0.722467200, 1e-9);
  EXPECT_NEAR(hi, 1.0, 1e-12);
  std::tie(lo, hi) = wilson95(100, 100);
  EXPECT_NEAR(lo, 0.963007, 1e-6);
  EXPECT_NEAR(hi, 1.0, 1e-12);
  std::tie(lo, hi) = wilson95(0, 0);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);
}

TEST(Statistics, WilcoxonHollanderWolfeExact) {
  // Hollander & Wolfe, Nonparametric Statistical Methods (1973), p. 29, Example 3.1
  // (Hamilton depression scale, first and second visit), the example of R's
  // ?wilcox.test: V = 40, one-sided p = 10/512 = 0.01953, two-sided 0.0390625.
  const double x[] = {1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30};
  const double y[] = {0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29};
  std::vector<double> d;
  for (int i = 0; i < 9; ++i) d.push_back(x[i] - y[i]);
  const Wilcoxon w = wilcoxon_signed_rank(d);
  EXPECT_EQ(w.n, 9);
  EXPECT_EQ(w.n_nonzero, 9);
  EXPECT_TRUE(w.exact);
  EXPECT_DOUBLE_EQ(w.w_plus, 40.0);
  EXPECT_NEAR(w.p, 0.0390625, 1e-12);
  EXPECT_NEAR(w.rank_biserial, (40.0 - 5.0) / 45.0, 1e-12);  // Kerby: (W+ - W-) / (W+ + W-)
  EXPECT_NEAR(w.median_diff, 0.49, 1e-12);
  // Swapping a and b mirrors the statistic, keeps p, flips r.
  for (auto& v : d) v = -v;
  const Wilcoxon m = wilcoxon_signed_rank(d);
  EXPECT_DOUBLE_EQ(m.w_plus, 5.0);
  EXPECT_NEAR(m.p, 0.0390625, 1e-12);
  EXPECT_NEAR(m.rank_biserial, -35.0 / 45.0, 1e-12);
}

TEST(Statistics, SignedRankDistribution) {
  // n = 3: subset sums of {1, 2, 3} are 0,1,2,3,3,4,5,6 -> P(W <= 3) = 5/8.
  EXPECT_DOUBLE_EQ(signed_rank_cdf(3, 3), 5.0 / 8.0);
  EXPECT_DOUBLE_EQ(signed_rank_cdf(-1, 3), 0.0);
  EXPECT_DOUBLE_EQ(signed_rank_cdf(6, 3), 1.0);
  // n = 10: P(W <= 8) = 25/1024 (Hollander & Wolfe, Table A.4, lower tail 0.024).
  EXPECT_NEAR(signed_rank_cdf(8, 10), 25.0 / 1024.0, 1e-15);
}

TEST(Statistics, WilcoxonNormalApproximationTiesAndZeros) {
  // d_i = ((7 i) mod 11) - 5, plus 0.5 where i mod 13 = 0, i = 0..59: 5 zeros
  // (dropped), 55 non-zero with tied |d| -> normal approximation with the
  // tie-corrected variance and continuity correction. By hand (mid-ranks):
  // W+ = 787, W- = 753, sigma = 118.903322073, z = (787 - 770 - 0.5) / sigma
  // = 0.138768200, p = 0.889633323; scipy (zero_method="wilcox",
  // correction=True, mode="approx") gives statistic min(W+, W-) = 753 and the
  // same p.
  std::vector<double> d;
  for (int i = 0; i < 60; ++i) d.push_back(((7 * i) % 11) - 5 + (i % 13 == 0 ? 0.5 : 0.0));
  const Wilcoxon w = wilcoxon_signed_rank(d);
  EXPECT_EQ(w.n, 60);
  EXPECT_EQ(w.n_nonzero, 55);
  EXPECT_FALSE(w.exact);
  EXPECT_DOUBLE_EQ(w.w_plus, 787.0);
  EXPECT_NEAR(w.p, 0.889633323389, 1e-9);
  EXPECT_NEAR(w.rank_biserial, 34.0 / 1540.0, 1e-12);
  EXPECT_DOUBLE_EQ(w.median_diff, 0.0);
}

TEST(Statistics, WilcoxonDegenerate) {
  const Wilcoxon none = wilcoxon_signed_rank({});
  EXPECT_EQ(none.n, 0);
  EXPECT_TRUE(std::isnan(none.p));
  const Wilcoxon zeros = wilcoxon_signed_rank({0.0, 0.0, 0.0});
  EXPECT_EQ(zeros.n, 3);
  EXPECT_EQ(zeros.n_nonzero, 0);
  EXPECT_EQ(zeros.p, 1.0);
  EXPECT_EQ(zeros.rank_biserial, 0.0);
  // All five differences positive, exact: p = 2 / 32.
  const Wilcoxon up = wilcoxon_signed_rank({1, 2, 3, 4, 5});
  EXPECT_NEAR(up.p, 0.0625, 1e-15);
  EXPECT_DOUBLE_EQ(up.rank_biserial, 1.0);
}

TEST(Statistics, McNemarExact) {
  // b = 1, c = 9: 2 (C(10,0) + C(10,1)) / 2^10 = 22/1024 = 0.021484375.
  McNemar m = mcnemar(1, 9);
  EXPECT_NEAR(m.p, 0.021484375, 1e-12);
  ASSERT_TRUE(m.odds_ratio.has_value());
  EXPECT_NEAR(*m.odds_ratio, 1.0 / 9.0, 1e-15);
  // Agresti, Categorical Data Analysis, 2nd ed. (2002), §10.1.1, Table 10.1
  // (presidential approval, two surveys): b = 150, c = 86; Agresti's chi-square
  // 17.36 (p < 0.0001); the exact two-sided binomial p is 3.71593614e-05.
  m = mcnemar(150, 86);
  EXPECT_NEAR(m.p / 3.715936139571e-05, 1.0, 1e-8);
  EXPECT_NEAR(*m.odds_ratio, 150.0 / 86.0, 1e-12);
  // No discordant pairs, equal counts, and c = 0.
  EXPECT_EQ(mcnemar(0, 0).p, 1.0);
  EXPECT_FALSE(mcnemar(0, 0).odds_ratio.has_value());
  EXPECT_EQ(mcnemar(4, 4).p, 1.0);
  m = mcnemar(5, 0);
  EXPECT_NEAR(m.p, 2.0 / 32.0, 1e-15);
  EXPECT_FALSE(m.odds_ratio.has_value());
}

TEST(Statistics, Holm) {
  // Sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04;
  // the running maximum makes the last 0.06.
  const auto a = holm({0.01, 0.04, 0.03, 0.005, std::nan("")});
  EXPECT_NEAR(a[0], 0.03, 1e-15);
  EXPECT_NEAR(a[1], 0.06, 1e-15);
  EXPECT_NEAR(a[2], 0.06, 1e-15);
  EXPECT_NEAR(a[3], 0.02, 1e-15);
  EXPECT_TRUE(std::isnan(a[4]));
  EXPECT_EQ(holm({0.5, 0.9})[1], 1.0);  // capped at 1
}

TEST(Statistics, BootstrapPercentile) {
  // 400 trials, half 0 and half 1: the mean's standard error is 0.025, so the
  // percentile interval is close to 0.5 +/- 1.96 x 0.025 = [0.451, 0.549].
  RatioSample coin, constant, some;
  for (int i = 0; i < 400; ++i) {
    coin.num.push_back(i % 2);
    coin.den.push_back(1);
    constant.num.push_back(3.0);
    constant.den.push_back(1);
    some.num.push_back(i == 7 ? 10.0 : 0.0);  // only trial 7 counts, value 10 over 2 calls
    some.den.push_back(i == 7 ? 2.0 : 0.0);
  }
  RatioSample nothing{std::vector<double>(400, 0.0), std::vector<double>(400, 0.0)};
  const auto ci = bootstrap_ratio_ci95({coin, constant, some, nothing}, 2000, 42);
  EXPECT_NEAR(ci[0].first, 0.451, 0.01);
  EXPECT_NEAR(ci[0].second, 0.549, 0.01);
  EXPECT_LT(ci[0].first, 0.5);
  EXPECT_GT(ci[0].second, 0.5);
  EXPECT_DOUBLE_EQ(ci[1].first, 3.0);
  EXPECT_DOUBLE_EQ(ci[1].second, 3.0);
  EXPECT_DOUBLE_EQ(ci[2].first, 5.0);  // every replicate that holds trial 7 gives 10 / 2
  EXPECT_DOUBLE_EQ(ci[2].second, 5.0);
  EXPECT_TRUE(std::isnan(ci[3].first));
  // Deterministic for a seed, different for another.
  const auto again = bootstrap_ratio_ci95({coin}, 2000, 42);
  EXPECT_EQ(again[0], ci[0]);
  const auto other = bootstrap_ratio_ci95({coin}, 2000, 43);
  EXPECT_NE(other[0], ci[0]);
}
