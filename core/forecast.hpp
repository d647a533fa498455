// The forecast: the contract between estimation and planning (DESIGN.md §1).
//
// For ticks t0 .. t0 + H and every tracked obstacle i, a Gaussian over the
// obstacle's position: mean (cells) and 2x2 covariance (cells^2). k = 0 is
// the current estimate after the tick's update. Planners read only this,
// through a risk model; they never see an estimator.
#pragma once

#include <vector>

#include "core/grid.hpp"

namespace foresight {

class Forecast {
 public:
  /// Resizes for `count` obstacles and ticks 0..horizon; keeps capacity.
  void reset(int t0, int count, int horizon) {
    t0_ = t0;
    count_ = count;
    horizon_ = horizon;
    const size_t n = static_cast<size_t>(count) * static_cast<size_t>(horizon + 1);
    mean_.resize(n);
    cov_.resize(n);
    valid_.assign(static_cast<size_t>(count), 1);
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

 private:
  size_t idx(int k, int i) const { return static_cast<size_t>(k) * count_ + i; }
  int t0_ = 0;
  int count_ = 0;
  int horizon_ = 0;
  std::vector<Vec2, Eigen::aligned_allocator<Vec2>> mean_;
  std::vector<Mat2, Eigen::aligned_allocator<Mat2>> cov_;
  std::vector<unsigned char> valid_;
};

}  // namespace foresight
