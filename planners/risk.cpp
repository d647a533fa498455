#include "planners/risk.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace foresight::planners {

void RiskMap::reset(const Grid& grid, int layers, const Forecast* forecast) {
  grid_ = &grid;
  forecast_ = forecast;
  size_ = grid.size();
  layers_ = std::max(layers, 1);
  last_ = layers_ - 1;
  data_.resize(static_cast<size_t>(layers_) * static_cast<size_t>(size_));
  const auto& s = grid.data();
  for (int l = 0; l < layers_; ++l)
    std::memcpy(data_.data() + static_cast<size_t>(l) * static_cast<size_t>(size_), s.data(),
                static_cast<size_t>(size_));
}

void RiskMap::block_gate(const Vec2& mean, const Mat2& cov, double gamma, int max_radius,
                         int first, int count) {
  const Grid& g = *grid_;
  count = std::min(count, layers_ - first);
  if (count <= 0) return;
  auto mark = [&](int index) {
    for (int l = first; l < first + count; ++l) block(index, l);
  };
  const Cell c = cell_of(mean);
  if (g.in_bounds(c)) mark(g.index(c));
  const double det = cov(0, 0) * cov(1, 1) - cov(0, 1) * cov(1, 0);
  if (!(det > 0.0) || !std::isfinite(det)) return;
  const double rx = std::min<double>(std::sqrt(gamma * cov(0, 0)), max_radius);
  const double ry = std::min<double>(std::sqrt(gamma * cov(1, 1)), max_radius);
  const int x0 = std::max(0, static_cast<int>(std::ceil(mean.x() - rx)));
  const int x1 = std::min(g.width() - 1, static_cast<int>(std::floor(mean.x() + rx)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(mean.y() - ry)));
  const int y1 = std::min(g.height() - 1, static_cast<int>(std::floor(mean.y() + ry)));
  // Inverse of the 2x2 covariance. (A per-row solution of the quadratic with
  // memset runs measured slower on the paper's small gates.)
  const double ia = cov(1, 1) / det, ib = -cov(0, 1) / det, id = cov(0, 0) / det;
  for (int y = y0; y <= y1; ++y) {
    const double dy = y - mean.y();
    for (int x = x0; x <= x1; ++x) {
      const double dx = x - mean.x();
      if (ia * dx * dx + 2.0 * ib * dx * dy + id * dy * dy <= gamma) mark(g.index(x, y));
    }
  }
}

int RiskMap::dynamic_blocked(int layer) const {
  int n = 0;
  const auto* d = data_.data() + static_cast<size_t>(layer) * static_cast<size_t>(size_);
  for (int i = 0; i < size_; ++i) n += d[i] != 0 && !grid_->blocked(i);
  return n;
}

}  // namespace foresight::planners
