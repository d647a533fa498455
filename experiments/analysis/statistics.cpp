#include "experiments/analysis/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <boost/math/distributions/binomial.hpp>
#include <boost/random/mersenne_twister.hpp>

namespace foresight::experiments {

namespace {
constexpr double kZ = 1.959963984540054;
// Differences and |d| closer than this count as zero / tied (metrics are ms and cells).
constexpr double kTieTol = 1e-9;

// Type-7 quantile of sorted x.
double quantile_sorted(const std::vector<double>& x, double q) {
  const double h = (static_cast<double>(x.size()) - 1) * q;
  const size_t lo = static_cast<size_t>(std::floor(h));
  if (lo + 1 >= x.size()) return x.back();
  return x[lo] + (h - static_cast<double>(lo)) * (x[lo + 1] - x[lo]);
}
}  // namespace

std::pair<double, double> wilson95(long long k, long long n) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / static_cast<double>(n), nn = static_cast<double>(n);
  const double z2 = kZ * kZ;
  const double denom = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2 * nn)) / denom;
  const double half = kZ * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / denom;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

std::vector<std::pair<double, double>> bootstrap_ratio_ci95(const std::vector<RatioSample>& metrics,
                                                            int b, std::uint64_t seed) {
  const size_t m = metrics.size();
  const double nan = std::nan("");
  std::vector<std::pair<double, double>> out(m, {nan, nan});
  if (m == 0) return out;
  const size_t n = metrics[0].num.size();
  if (n == 0 || b < 1) return out;
  // Distinct columns, interleaved [trial][column]; an all-ones column is the
  // resample size itself (kOnes). num and den of the metrics share columns.
  constexpr size_t kOnes = static_cast<size_t>(-1);
  std::vector<const std::vector<double>*> cols;
  auto column = [&](const std::vector<double>& v) {
    if (std::all_of(v.begin(), v.end(), [](double x) { return x == 1.0; })) return kOnes;
    for (size_t c = 0; c < cols.size(); ++c)
      if (*cols[c] == v) return c;
    cols.push_back(&v);
    return cols.size() - 1;
  };
  std::vector<size_t> num_col(m), den_col(m);
  std::vector<bool> any(m, false);
  for (size_t k = 0; k < m; ++k) {
    num_col[k] = column(metrics[k].num);
    den_col[k] = column(metrics[k].den);
    any[k] = std::any_of(metrics[k].den.begin(), metrics[k].den.end(), [](double x) { return x > 0; });
  }
  const size_t nc = cols.size();
  std::vector<double> data(n * nc);
  for (size_t c = 0; c < nc; ++c)
    for (size_t i = 0; i < n; ++i) data[i * nc + c] = (*cols[c])[i];

  // Each replicate: n indices drawn uniformly (Lemire's multiply-shift of the
  // engine's 64-bit output, bias < n / 2^64), counted, then one pass of
  // count-weighted column sums in trial order.
  boost::random::mt19937_64 rng(seed);
  std::vector<std::uint32_t> count(n);
  std::vector<double> sum(nc);
  std::vector<std::vector<double>> reps(m);
  for (auto& r : reps) r.reserve(static_cast<size_t>(b));
  __extension__ typedef unsigned __int128 u128;  // GCC and Clang on 64-bit targets
  const u128 range = n;
  for (int rep = 0; rep < b; ++rep) {
    std::fill(count.begin(), count.end(), 0u);
    for (size_t i = 0; i < n; ++i) ++count[static_cast<size_t>((static_cast<u128>(rng()) * range) >> 64)];
    std::fill(sum.begin(), sum.end(), 0.0);
    for (size_t i = 0; i < n; ++i) {  // no branch on count[i] == 0: it is a coin flip
      const double w = count[i];
      const double* row = &data[i * nc];
      for (size_t c = 0; c < nc; ++c) sum[c] += w * row[c];
    }
    const double size = static_cast<double>(n);
    for (size_t k = 0; k < m; ++k) {
      const double num = num_col[k] == kOnes ? size : sum[num_col[k]];
      const double den = den_col[k] == kOnes ? size : sum[den_col[k]];
      if (den > 0) reps[k].push_back(num / den);
    }
  }
  for (size_t k = 0; k < m; ++k) {
    if (!any[k] || reps[k].empty()) continue;
    std::sort(reps[k].begin(), reps[k].end());
    out[k] = {quantile_sorted(reps[k], 0.025), quantile_sorted(reps[k], 0.975)};
  }
  return out;
}

double binomial_two_sided_half(long long k, long long n) {
  if (n <= 0) return 1.0;
  const long long lo = std::min(k, n - k);
  const boost::math::binomial_distribution<double> bin(static_cast<double>(n), 0.5);
  return std::min(1.0, 2.0 * boost::math::cdf(bin, static_cast<double>(lo)));
}

McNemar mcnemar(long long a_only, long long b_only) {
  McNemar r;
  r.a_only = a_only;
  r.b_only = b_only;
  r.p = binomial_two_sided_half(a_only, a_only + b_only);
  if (b_only > 0) r.odds_ratio = static_cast<double>(a_only) / static_cast<double>(b_only);
  return r;
}

double signed_rank_cdf(long long w, int n) {
  if (w < 0) return 0.0;
  const long long max = static_cast<long long>(n) * (n + 1) / 2;
  if (w >= max) return 1.0;
  // count[s] = subsets of {1..n} with sum s (exact in a double up to n = 60 or so).
  std::vector<double> count(static_cast<size_t>(max) + 1, 0.0);
  count[0] = 1;
  long long top = 0;
  for (int i = 1; i <= n; ++i) {
    top += i;
    for (long long s = top; s >= i; --s) count[static_cast<size_t>(s)] += count[static_cast<size_t>(s - i)];
  }
  double below = 0;
  for (long long s = 0; s <= w; ++s) below += count[static_cast<size_t>(s)];
  return below / std::ldexp(1.0, n);
}

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

Wilcoxon wilcoxon_signed_rank(const std::vector<double>& d_all) {
  Wilcoxon r;
  r.n = static_cast<long long>(d_all.size());
  if (d_all.empty()) {
    r.median_diff = std::nan("");
    r.p = std::nan("");
    return r;
  }
  {
    std::vector<double> s = d_all;
    std::sort(s.begin(), s.end());
    const size_t h = s.size() / 2;
    r.median_diff = s.size() % 2 ? s[h] : 0.5 * (s[h - 1] + s[h]);
  }
  std::vector<double> d;
  for (double v : d_all)
    if (std::abs(v) > kTieTol) d.push_back(v);
  const size_t n = d.size();
  r.n_nonzero = static_cast<long long>(n);
  if (n == 0) return r;  // every difference zero: W+ = 0, p = 1, r = 0
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return std::abs(d[a]) < std::abs(d[b]); });
  std::vector<double> rank(n);
  double tie_term = 0;  // sum of t^3 - t over tie groups
  bool ties = false;
  for (size_t i = 0; i < n;) {
    size_t j = i + 1;
    while (j < n && std::abs(d[order[j]]) - std::abs(d[order[i]]) <= kTieTol) ++j;
    const double mid = 0.5 * static_cast<double>(i + 1 + j);  // mean of ranks i+1..j
    for (size_t k = i; k < j; ++k) rank[order[k]] = mid;
    const double t = static_cast<double>(j - i);
    if (j - i > 1) ties = true;
    tie_term += t * t * t - t;
    i = j;
  }
  double wp = 0, wm = 0;
  for (size_t i = 0; i < n; ++i) (d[i] > 0 ? wp : wm) += rank[i];
  r.w_plus = wp;
  r.rank_biserial = (wp - wm) / (wp + wm);
  const double nn = static_cast<double>(n);
  const double mu = nn * (nn + 1) / 4;
  if (n < 50 && !ties) {
    r.exact = true;
    const long long w = std::llround(wp);
    const double p = wp > mu ? 1.0 - signed_rank_cdf(w - 1, static_cast<int>(n))
                             : signed_rank_cdf(w, static_cast<int>(n));
    r.p = std::min(1.0, 2.0 * p);
  } else {
    const double sigma = std::sqrt(nn * (nn + 1) * (2 * nn + 1) / 24 - tie_term / 48);
    if (!(sigma > 0)) {
      r.p = 1.0;
      return r;
    }
    double z = wp - mu;
    z = (z - (z > 0 ? 0.5 : z < 0 ? -0.5 : 0.0)) / sigma;
    r.p = std::min(1.0, 2.0 * normal_cdf(-std::abs(z)));
  }
  return r;
}

std::vector<double> holm(const std::vector<double>& p) {
  std::vector<double> out(p.size(), std::nan(""));
  std::vector<size_t> idx;
  for (size_t i = 0; i < p.size(); ++i)
    if (std::isfinite(p[i])) idx.push_back(i);
  std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  const double m = static_cast<double>(idx.size());
  double running = 0;
  for (size_t j = 0; j < idx.size(); ++j) {
    running = std::max(running, std::min(1.0, (m - static_cast<double>(j)) * p[idx[j]]));
    out[idx[j]] = running;
  }
  return out;
}

}  // namespace foresight::experiments
