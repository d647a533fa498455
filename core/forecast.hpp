// The forecast: the contract between estimation and planning
// (docs/architecture.md).
//
// For ticks t0 .. t0 + H and every tracked obstacle i, a Gaussian over the
// obstacle's position: mean (cells) and 2x2 covariance (cells^2). k = 0 is
// the current estimate after the tick's update. Planners read only this,
// through a risk model; they never see an estimator.
//
// Mixtures. A forecast may also carry, per obstacle and tick, a small
// Gaussian mixture sum_j w_j N(m_j, C_j) (at most max_components() terms,
// weights summing to 1): the reflected branches of a bounce at a wall, or
// the modes of an interacting-multiple-model filter. mean(k, i) and
// cov(k, i) are then the mixture's moment-matched Gaussian,
//   m = sum_j w_j m_j,  C = sum_j w_j (C_j + (m_j - m)(m_j - m)^T),
// so a reader that knows only one Gaussian stays correct to second order.
// Without a mixture (the default), components(k, i) is 1 and component 0 is
// (1, mean(k, i), cov(k, i)). Writers call set_components(k, i, n) and fill
// the components, then finish_mixture(k, i) to set the moments.
#pragma once

#include <cassert>
#include <vector>

#include "core/grid.hpp"

namespace foresight {

class Forecast {
 public:
  /// Resizes for `count` obstacles and ticks 0..horizon, with room for
  /// mixtures of up to `max_components` terms; keeps capacity. Every
  /// (tick, obstacle) starts as a single Gaussian.
  void reset(int t0, int count, int horizon, int max_components = 1) {
    t0_ = t0;
    count_ = count;
    horizon_ = horizon;
    max_components_ = max_components < 1 ? 1 : max_components;
    const size_t n = static_cast<size_t>(count) * static_cast<size_t>(horizon + 1);
    mean_.resize(n);
    cov_.resize(n);
    valid_.assign(static_cast<size_t>(count), 1);
    if (max_components_ > 1) {
      ncomp_.assign(n, 1);
      const size_t m = n * static_cast<size_t>(max_components_);
      cw_.resize(m);
      cmean_.resize(m);
      ccov_.resize(m);
    } else {
      ncomp_.clear();
    }
  }

  int t0() const { return t0_; }
  int count() const { return count_; }
  int horizon() const { return horizon_; }

  Vec2& mean(int k, int i) { return mean_[idx(k, i)]; }
  const Vec2& mean(int k, int i) const { return mean_[idx(k, i)]; }
  Mat2& cov(int k, int i) { return cov_[idx(k, i)]; }
  const Mat2& cov(int k, int i) const { return cov_[idx(k, i)]; }

  /// An obstacle not (yet) tracked has no forecast and blocks nothing.
  bool valid(int i) const { return valid_[static_cast<size_t>(i)] != 0; }
  void set_valid(int i, bool v) { valid_[static_cast<size_t>(i)] = v ? 1 : 0; }

  // --- Mixtures -----------------------------------------------------------
  int max_components() const { return max_components_; }
  /// Terms of the mixture at (k, i); 1 when the forecast is one Gaussian.
  int components(int k, int i) const {
    return max_components_ > 1 ? ncomp_[idx(k, i)] : 1;
  }
  double weight(int k, int i, int j) const {
    return max_components_ > 1 && ncomp_[idx(k, i)] > 1 ? cw_[cidx(k, i, j)] : 1.0;
  }
  const Vec2& mean(int k, int i, int j) const {
    return max_components_ > 1 && ncomp_[idx(k, i)] > 1 ? cmean_[cidx(k, i, j)] : mean_[idx(k, i)];
  }
  const Mat2& cov(int k, int i, int j) const {
    return max_components_ > 1 && ncomp_[idx(k, i)] > 1 ? ccov_[cidx(k, i, j)] : cov_[idx(k, i)];
  }
  /// Declares n terms (1 <= n <= max_components()) at (k, i); with n = 1 the
  /// forecast there is mean(k, i), cov(k, i) as before.
  void set_components(int k, int i, int n) {
    assert(n >= 1 && n <= max_components_);
    if (max_components_ > 1) ncomp_[idx(k, i)] = static_cast<unsigned char>(n);
  }
  /// Writes term j at (k, i) (only when components(k, i) > 1).
  void set_component(int k, int i, int j, double w, const Vec2& m, const Mat2& c) {
    const size_t q = cidx(k, i, j);
    cw_[q] = w;
    cmean_[q] = m;
    ccov_[q] = c;
  }
  /// Sets mean(k, i) and cov(k, i) to the mixture's moments (header formula);
  /// renormalises the weights. No-op for a single Gaussian.
  void finish_mixture(int k, int i) {
    const int n = components(k, i);
    if (n <= 1) return;
    double wsum = 0.0;
    for (int j = 0; j < n; ++j) wsum += cw_[cidx(k, i, j)];
    if (!(wsum > 0.0)) wsum = 1.0;
    Vec2 m = Vec2::Zero();
    for (int j = 0; j < n; ++j) {
      cw_[cidx(k, i, j)] /= wsum;
      m += cw_[cidx(k, i, j)] * cmean_[cidx(k, i, j)];
    }
    Mat2 c = Mat2::Zero();
    for (int j = 0; j < n; ++j) {
      const Vec2 d = cmean_[cidx(k, i, j)] - m;
      c += cw_[cidx(k, i, j)] * (ccov_[cidx(k, i, j)] + d * d.transpose());
    }
    mean_[idx(k, i)] = m;
    cov_[idx(k, i)] = c;
  }

 private:
  size_t idx(int k, int i) const { return static_cast<size_t>(k) * count_ + i; }
  size_t cidx(int k, int i, int j) const {
    return idx(k, i) * static_cast<size_t>(max_components_) + static_cast<size_t>(j);
  }
  int t0_ = 0;
  int count_ = 0;
  int horizon_ = 0;
  int max_components_ = 1;
  std::vector<Vec2, Eigen::aligned_allocator<Vec2>> mean_;
  std::vector<Mat2, Eigen::aligned_allocator<Mat2>> cov_;
  std::vector<unsigned char> valid_;
  // Mixture storage, used only when max_components_ > 1.
  std::vector<unsigned char> ncomp_;
  std::vector<double> cw_;
  std::vector<Vec2, Eigen::aligned_allocator<Vec2>> cmean_;
  std::vector<Mat2, Eigen::aligned_allocator<Mat2>> ccov_;
};

}  // namespace foresight
