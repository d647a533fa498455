// Statistics of a run: intervals, paired tests, multiplicity (pure functions).
//
// Wilson score interval (E. B. Wilson, JASA 22(158), 1927), for k events in
// n trials, p = k/n, z = 1.959964:
//   centre = (p + z^2/2n) / (1 + z^2/n),
//   half   = z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n).
//
// Bootstrap percentile interval (Efron & Tibshirani, An Introduction to the
// Bootstrap, 1993, ch. 13): trials are resampled with replacement B times
// (B = 2000); each metric is a ratio of sums over the resampled trials,
// sum(num) / sum(den) (a plain mean has den = 1; a per-call mean has
// den = calls), and the interval is the 2.5 % and 97.5 % quantiles of the B
// replicates (linear interpolation between order statistics). Percentile,
// not BCa: no jackknife pass, and for means of tens of trials the two agree
// to well inside the interval's own Monte Carlo noise. Indices come from
// boost::random::mt19937_64 mapped to [0, n) by Lemire's multiply-shift
// (integer arithmetic only, bias < n / 2^64), so the numbers are the same on
// every platform for a given seed.
//
// McNemar's test for paired failures (McNemar, Psychometrika 12, 1947):
// b = trials where only a failed, c = trials where only b failed. Under H0
// b ~ Binomial(b + c, 1/2); the two-sided exact p = min(1, 2 P(X <= min(b, c)))
// (the "exact McNemar", Fagerland, Lydersen & Laake, BMC Med Res Methodol
// 13:91, 2013), used at every count (the binomial cdf comes from Boost.Math's
// incomplete beta, so no chi-square approximation is needed). Effect size:
// the conditional odds ratio b / c (null when c = 0).
//
// Wilcoxon signed-rank test (Wilcoxon 1945; Hollander, Wolfe & Chicken,
// Nonparametric Statistical Methods, 3rd ed., 2014, §3.1): d_i = a_i - b_i;
// zero differences are dropped (Wilcoxon's convention, R's wilcox.test and
// scipy's zero_method="wilcox"); |d| is ranked with mid-ranks for ties;
// W+ = sum of the ranks of positive d. With n' non-zero differences:
//   exact p (n' < 50 and no ties): two-sided, 2 min(P(W <= W+), P(W >= W+)),
//     from the exact null distribution of W (counts of subsets of 1..n');
//   otherwise the normal approximation with continuity correction:
//     mu = n'(n'+1)/4, sigma^2 = n'(n'+1)(2n'+1)/24 - sum(t^3 - t)/48 over tie
//     groups of size t, z = (W+ - mu - 0.5 sign(W+ - mu)) / sigma, p = 2 Phi(-|z|).
// This is R's wilcox.test(x, y, paired = TRUE) rule. Effect size: the
// matched-pairs rank-biserial correlation (Kerby, Comprehensive Psychology 3,
// 2014) r = (W+ - W-) / (W+ + W-), in [-1, 1]; r > 0 when a is larger.
//
// Holm's step-down adjustment (Holm, Scand. J. Statist. 6, 1979): sort the m
// p-values ascending, p_holm(i) = max_{j <= i} min(1, (m - j + 1) p(j)).
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

namespace foresight::experiments {

/// Wilson score interval for k events in n trials, 95 %; [0, 1] when n = 0.
std::pair<double, double> wilson95(long long k, long long n);

/// One metric as a ratio of per-trial sums: value = sum(num) / sum(den).
/// A trial that does not count for the metric has den = 0 and num = 0.
struct RatioSample {
  std::vector<double> num, den;
};

/// Percentile bootstrap 95 % intervals of several ratio metrics over the same
/// n trials (one resample of trial indices serves every metric). `b`
/// replicates (typical 2000), `seed` the stream's seed. An interval is
/// {NaN, NaN} when the metric has no trial with den > 0; replicates in which
/// a metric's den sums to 0 are left out of its quantiles.
std::vector<std::pair<double, double>> bootstrap_ratio_ci95(const std::vector<RatioSample>& metrics,
                                                            int b, std::uint64_t seed);

/// McNemar's exact test; `a_only` = pairs where only a failed, `b_only` where only b failed.
struct McNemar {
  long long a_only = 0, b_only = 0;
  double p = 1.0;
  std::optional<double> odds_ratio;  // a_only / b_only; none when b_only = 0
};
McNemar mcnemar(long long a_only, long long b_only);

/// Two-sided exact binomial p for k successes in n trials with p = 1/2.
double binomial_two_sided_half(long long k, long long n);

/// Wilcoxon signed-rank test of paired differences d = a - b (zeros dropped).
struct Wilcoxon {
  long long n = 0;          // pairs, zeros included
  long long n_nonzero = 0;  // pairs that enter the ranks
  double median_diff = 0;   // median of d over all n pairs (NaN when n = 0)
  double w_plus = 0;        // the statistic W+ (R's V)
  double p = 1.0;           // two-sided; 1 when every difference is zero; NaN when n = 0
  bool exact = false;       // exact null distribution or normal approximation
  double rank_biserial = 0; // (W+ - W-) / (W+ + W-); 0 when every difference is zero
};
Wilcoxon wilcoxon_signed_rank(const std::vector<double>& d);

/// P(W <= w) of the signed-rank statistic for n untied non-zero differences (exact).
double signed_rank_cdf(long long w, int n);

/// Holm-adjusted p-values, in the input's order; NaN inputs stay NaN and are not counted.
std::vector<double> holm(const std::vector<double>& p);

/// Standard normal cdf.
double normal_cdf(double z);

}  // namespace foresight::experiments
