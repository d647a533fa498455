#include "planners/risk.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <boost/math/special_functions/erf.hpp>
#include <boost/math/special_functions/owens_t.hpp>

namespace foresight::planners {

double chi2_2dof(double p) { return -2.0 * std::log1p(-p); }

void RiskMap::reset(const Grid& grid, int layers, const Forecast* forecast) {
  grid_ = &grid;
  forecast_ = forecast;
  revision_ = 0;
  size_ = grid.size();
  layers_ = std::max(layers, 1);
  last_ = layers_ - 1;
  prob_on_ = false;
  cost_form_ = CostForm::none;
  lambda_ = 0.0;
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

// ---- Gaussian masses ---------------------------------------------------------

double normal_cdf(double z) { return 0.5 * std::erfc(-z * 0.7071067811865476); }

namespace {

// Phi and phi at z_j = -8 + j / 32, j = 0 .. 512 (normal_cdf_fast).
constexpr double kTableLo = -8.0, kTableStep = 1.0 / 32.0;
constexpr int kTableSize = 513;
struct CdfTable {
  double f[kTableSize], d[kTableSize];
  CdfTable() {
    for (int j = 0; j < kTableSize; ++j) {
      const double z = kTableLo + j * kTableStep;
      f[j] = normal_cdf(z);
      d[j] = 0.3989422804014327 * std::exp(-0.5 * z * z) * kTableStep;  // phi * h
    }
  }
};
const CdfTable& cdf_table() {
  static const CdfTable t;
  return t;
}

}  // namespace

double normal_cdf_fast(double z) {
  const CdfTable& tb = cdf_table();
  const double u = (z - kTableLo) * (1.0 / kTableStep);
  if (!(u > 0.0)) return 0.0;  // z <= -8 (and NaN): Phi(-8) = 6e-16
  if (u >= kTableSize - 1) return 1.0;
  const int j = static_cast<int>(u);
  const double t = u - j, t2 = t * t, t3 = t2 * t;
  // Cubic Hermite on [z_j, z_j+1] from the values and the slopes (phi * h).
  return tb.f[j] * (2 * t3 - 3 * t2 + 1) + tb.d[j] * (t3 - 2 * t2 + t) +
         tb.f[j + 1] * (3 * t2 - 2 * t3) + tb.d[j + 1] * (t3 - t2);
}

double truncation_sigmas(double t) {
  // Models call this with one value per build: keep the last answer (per thread).
  thread_local double last_t = -1.0, last_r = 0.0;
  if (t != last_t) {
    last_r = std::sqrt(2.0) * boost::math::erfc_inv(2.0 * std::clamp(t, 1e-300, 0.5));
    last_t = t;
  }
  return last_r;
}

double bivariate_normal_cdf(double h, double k, double rho) {
  constexpr double kFar = 8.5;  // Phi(-8.5) = 9.5e-18
  if (h < -kFar || k < -kFar) return 0.0;
  if (h > kFar) return normal_cdf(k);
  if (k > kFar) return normal_cdf(h);
  const double s = std::sqrt((1.0 - rho) * (1.0 + rho));
  using boost::math::owens_t;
  // Owen (1956), eq. 3.1; h = 0 or k = 0 by continuity (the T of the zero
  // argument tends to +-1/4 and cancels beta).
  if (h == 0.0) return 0.5 * normal_cdf(k) - owens_t(k, -rho / s);
  if (k == 0.0) return 0.5 * normal_cdf(h) - owens_t(h, -rho / s);
  const double beta = (h * k < 0.0) ? 0.5 : 0.0;
  const double v = 0.5 * (normal_cdf(h) + normal_cdf(k)) - owens_t(h, (k - rho * h) / (h * s)) -
                   owens_t(k, (h - rho * k) / (k * s)) - beta;
  return std::clamp(v, 0.0, 1.0);
}

namespace {

// Mass of one axis's N(m, var) on [a, b]; a point when var < kPointVariance
// (the half-open [a, b) of cell_of).
double axis_mass(double m, double var, double a, double b) {
  if (var < kPointVariance) return (m >= a && m < b) ? 1.0 : 0.0;
  const double s = std::sqrt(var);
  return std::max(0.0, normal_cdf((b - m) / s) - normal_cdf((a - m) / s));
}

}  // namespace

double rect_mass(const Vec2& m, const Mat2& c, double x0, double x1, double y0, double y1) {
  if (!(x1 > x0) || !(y1 > y0)) return 0.0;
  const double vx = c(0, 0), vy = c(1, 1);
  if (vx < kPointVariance || vy < kPointVariance)  // a point on one axis: no correlation left
    return axis_mass(m.x(), vx, x0, x1) * axis_mass(m.y(), vy, y0, y1);
  const double sx = std::sqrt(vx), sy = std::sqrt(vy);
  const double rho = std::clamp(c(0, 1) / (sx * sy), -1.0, 1.0);
  if (std::abs(rho) < kDiagonalRho || std::abs(rho) >= 1.0)
    return axis_mass(m.x(), vx, x0, x1) * axis_mass(m.y(), vy, y0, y1);
  const double h0 = (x0 - m.x()) / sx, h1 = (x1 - m.x()) / sx;
  const double k0 = (y0 - m.y()) / sy, k1 = (y1 - m.y()) / sy;
  const double v = bivariate_normal_cdf(h1, k1, rho) - bivariate_normal_cdf(h0, k1, rho) -
                   bivariate_normal_cdf(h1, k0, rho) + bivariate_normal_cdf(h0, k0, rho);
  return std::clamp(v, 0.0, 1.0);
}

// ---- Probability layers -------------------------------------------------------

void RiskMap::enable_probability() {
  prob_on_ = true;
  free_.assign(static_cast<size_t>(layers_) * static_cast<size_t>(size_), 1.0f);
}

void RiskMap::copy_layer(int from, int to) {
  revision_ = 0;
  const auto n = static_cast<size_t>(size_);
  std::memcpy(data_.data() + static_cast<size_t>(to) * n, data_.data() + static_cast<size_t>(from) * n, n);
  if (prob_on_)
    std::memcpy(free_.data() + static_cast<size_t>(to) * n, free_.data() + static_cast<size_t>(from) * n,
                n * sizeof(float));
}

namespace {

// The cells [lo, hi] of one axis that meet m +- r sd widened by e (a point:
// those whose widened half-open square holds m), clipped to [0, n - 1].
void axis_box(double m, double sd, double r, double e, int n, int& lo, int& hi) {
  const double reach = sd * r + 0.5 + e;
  lo = std::max(0, static_cast<int>(std::ceil(m - reach)));
  hi = std::min(n - 1, static_cast<int>(std::floor(m + reach)));
}

// Masses of one axis's cells lo..hi into out[0 .. hi - lo] (fast Phi).
void axis_masses(double m, double var, double e, int lo, int hi, std::vector<double>& out) {
  out.resize(static_cast<size_t>(hi - lo + 1));
  if (var < kPointVariance) {
    for (int x = lo; x <= hi; ++x) out[static_cast<size_t>(x - lo)] = (m >= x - 0.5 - e && m < x + 0.5 + e) ? 1.0 : 0.0;
    return;
  }
  const double inv = 1.0 / std::sqrt(var);
  if (e == 0.0) {  // shared edges
    double prev = normal_cdf_fast((lo - 0.5 - m) * inv);
    for (int x = lo; x <= hi; ++x) {
      const double next = normal_cdf_fast((x + 0.5 - m) * inv);
      out[static_cast<size_t>(x - lo)] = std::max(0.0, next - prev);
      prev = next;
    }
    return;
  }
  for (int x = lo; x <= hi; ++x)
    out[static_cast<size_t>(x - lo)] =
        std::max(0.0, normal_cdf_fast((x + 0.5 + e - m) * inv) - normal_cdf_fast((x - 0.5 - e - m) * inv));
}

}  // namespace

// Visits the cells of one component's box with their mass: put(index, mass).
// `into` == nullptr: multiplies (1 - weight * mass) into `layer`; else adds
// weight * mass into into[(y - by) * bw + (x - bx)] (a mixture's box).
void RiskMap::stamp_box(const Vec2& m, const Mat2& c, double e, double r, double weight,
                        float* layer, double* into) {
  const Grid& g = *grid_;
  const int w = g.width();
  const double vx = c(0, 0), vy = c(1, 1);
  if (!(vx >= 0.0) || !(vy >= 0.0) || !std::isfinite(vx + vy + m.x() + m.y())) return;
  const bool px = vx < kPointVariance, py = vy < kPointVariance;
  const double sx = px ? 0.0 : std::sqrt(vx), sy = py ? 0.0 : std::sqrt(vy);
  int x0, x1, y0, y1;
  axis_box(m.x(), sx, r, e, g.width(), x0, x1);
  axis_box(m.y(), sy, r, e, g.height(), y0, y1);
  if (x0 > x1 || y0 > y1) return;
  // The mixture box origin and width are passed through mix_bx_ etc.
  const int bx = mix_x0_, by = mix_y0_, bw = mix_w_;
  auto put = [&](int x, int y, double mass) {
    if (into) {
      into[(y - by) * bw + (x - bx)] += weight * mass;
    } else {
      float& f = layer[y * w + x];
      f = static_cast<float>(static_cast<double>(f) * (1.0 - std::min(1.0, weight * mass)));
    }
  };
  const double rho = (px || py) ? 0.0 : c(0, 1) / (sx * sy);
  if (std::abs(rho) < kDiagonalRho || std::abs(rho) >= 1.0) {
    axis_masses(m.x(), vx, e, x0, x1, ex_);
    axis_masses(m.y(), vy, e, y0, y1, ey_);
    for (int y = y0; y <= y1; ++y) {
      const double my = ey_[static_cast<size_t>(y - y0)];
      if (my <= 0.0) continue;
      if (!into) {  // the hot loop, written out
        float* row = layer + y * w;
        const double* mx = ex_.data() - x0;
        for (int x = x0; x <= x1; ++x)
          row[x] = static_cast<float>(static_cast<double>(row[x]) * (1.0 - std::min(1.0, weight * mx[x] * my)));
      } else {
        for (int x = x0; x <= x1; ++x) put(x, y, ex_[static_cast<size_t>(x - x0)] * my);
      }
    }
    return;
  }
  // Correlated: Phi2 at the corners, shared between cells when e = 0.
  const double ix = 1.0 / sx, iy = 1.0 / sy;
  if (e == 0.0) {
    const size_t nx = static_cast<size_t>(x1 - x0 + 2);
    ex_.resize(2 * nx);
    double* lo = ex_.data();
    double* hi = ex_.data() + nx;
    auto corners = [&](double* row, int y) {  // Phi2 at (x - 1/2, y + 1/2), x = x0 .. x1 + 1
      const double k = (y + 0.5 - m.y()) * iy;
      for (size_t j = 0; j < nx; ++j)
        row[j] = bivariate_normal_cdf((x0 - 0.5 + static_cast<double>(j) - m.x()) * ix, k, rho);
    };
    corners(lo, y0 - 1);
    for (int y = y0; y <= y1; ++y) {
      corners(hi, y);
      for (int x = x0; x <= x1; ++x) {
        const size_t j = static_cast<size_t>(x - x0);
        const double v = hi[j + 1] - hi[j] - lo[j + 1] + lo[j];
        if (v > 0.0) put(x, y, std::min(1.0, v));
      }
      std::swap(lo, hi);
    }
    return;
  }
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double h0 = (x - 0.5 - e - m.x()) * ix, h1 = (x + 0.5 + e - m.x()) * ix;
      const double k0 = (y - 0.5 - e - m.y()) * iy, k1 = (y + 0.5 + e - m.y()) * iy;
      const double v = bivariate_normal_cdf(h1, k1, rho) - bivariate_normal_cdf(h0, k1, rho) -
                       bivariate_normal_cdf(h1, k0, rho) + bivariate_normal_cdf(h0, k0, rho);
      if (v > 0.0) put(x, y, std::min(1.0, v));
    }
}

void RiskMap::stamp_gaussian(const Vec2& mean, const Mat2& cov, double extent, double truncation,
                             int layer, double weight) {
  stamp_box(mean, cov, extent, truncation_sigmas(truncation), weight, free_probability(layer), nullptr);
}

void RiskMap::stamp_obstacle(const Forecast& f, int k, int i, double extent, double truncation,
                             int layer) {
  const int n = f.components(k, i);
  const double r = truncation_sigmas(truncation);
  float* dst = free_probability(layer);
  if (n <= 1) return stamp_box(f.mean(k, i), f.cov(k, i), extent, r, 1.0, dst, nullptr);
  // A mixture: p_i = sum_j w_j p_ij over the union of the components' boxes,
  // then (1 - p_i) into the layer.
  const Grid& g = *grid_;
  int x0 = g.width(), x1 = -1, y0 = g.height(), y1 = -1;
  for (int j = 0; j < n; ++j) {
    const Mat2& c = f.cov(k, i, j);
    const double sx = c(0, 0) < kPointVariance ? 0.0 : std::sqrt(c(0, 0));
    const double sy = c(1, 1) < kPointVariance ? 0.0 : std::sqrt(c(1, 1));
    int a, b, u, v;
    axis_box(f.mean(k, i, j).x(), sx, r, extent, g.width(), a, b);
    axis_box(f.mean(k, i, j).y(), sy, r, extent, g.height(), u, v);
    if (a > b || u > v) continue;
    x0 = std::min(x0, a), x1 = std::max(x1, b), y0 = std::min(y0, u), y1 = std::max(y1, v);
  }
  if (x0 > x1 || y0 > y1) return;
  mix_x0_ = x0, mix_y0_ = y0, mix_w_ = x1 - x0 + 1;
  mix_.assign(static_cast<size_t>(mix_w_) * static_cast<size_t>(y1 - y0 + 1), 0.0);
  for (int j = 0; j < n; ++j)
    stamp_box(f.mean(k, i, j), f.cov(k, i, j), extent, r, f.weight(k, i, j), dst, mix_.data());
  const int w = g.width();
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const double p = mix_[static_cast<size_t>((y - y0) * mix_w_ + (x - x0))];
      if (p > 0.0) {
        float& fr = dst[y * w + x];
        fr = static_cast<float>(static_cast<double>(fr) * (1.0 - std::min(1.0, p)));
      }
    }
}

void RiskMap::block_above(double epsilon, int first, int last) {
  if (!prob_on_) return;
  revision_ = 0;
  const auto n = static_cast<size_t>(size_);
  const float limit = static_cast<float>(1.0 - epsilon);  // p > eps  <=>  free < 1 - eps
  const std::uint8_t* s = grid_->data().data();
  for (int l = std::max(first, 0); l <= std::min(last, last_); ++l) {
    std::uint8_t* d = data_.data() + static_cast<size_t>(l) * n;
    const float* f = free_.data() + static_cast<size_t>(l) * n;
    for (size_t i = 0; i < n; ++i) d[i] = static_cast<std::uint8_t>(s[i] | (f[i] < limit));
  }
}

}  // namespace foresight::planners
