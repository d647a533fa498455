#include "planners/risk.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <boost/math/special_functions/erf.hpp>
#include <boost/math/special_functions/owens_t.hpp>

namespace foresight::planners {

void RiskMap::reset(const Grid& grid, int layers, const Forecast* forecast) {
  const int n = std::max(layers, 1);
  const auto& s = grid.data();
  // Over the same static cells with as many layers, only the changed boxes go back.
  const bool same = !statics_.empty() && n == layers_ && grid.width() == width_ &&
                    grid.size() == size_ && std::memcmp(statics_.data(), s.data(), s.size()) == 0;
  grid_ = &grid;
  forecast_ = forecast;
  revision_ = 0;
  gate_ = 0.0;
  size_ = grid.size();
  width_ = grid.width();
  layers_ = n;
  last_ = layers_ - 1;
  prob_on_ = false;
  cost_form_ = CostForm::none;
  lambda_ = 0.0;
  touch_ = nullptr;
  const auto cells = static_cast<size_t>(size_), w = static_cast<size_t>(width_);
  if (same) {
    for (int l = 0; l < layers_; ++l) {
      Box& b = dirty_[static_cast<size_t>(l)];
      if (b.empty()) continue;
      const auto len = static_cast<size_t>(b.x1 - b.x0 + 1);
      for (int y = b.y0; y <= b.y1; ++y) {
        const size_t at = static_cast<size_t>(y) * w + static_cast<size_t>(b.x0);
        std::memcpy(data_.data() + static_cast<size_t>(l) * cells + at, s.data() + at, len);
        if (free_ready_) std::fill_n(free_.data() + static_cast<size_t>(l) * cells + at, len, 1.0f);
      }
      b = Box{};
    }
    return;
  }
  data_.resize(static_cast<size_t>(layers_) * cells);
  for (int l = 0; l < layers_; ++l) std::memcpy(data_.data() + static_cast<size_t>(l) * cells, s.data(), cells);
  statics_.assign(s.begin(), s.end());
  dirty_.assign(static_cast<size_t>(layers_), Box{});
  free_ready_ = false;
}

void RiskMap::block_gate(const Vec2& mean, const Mat2& cov, double gamma, int max_radius,
                         int first, int count, int radius) {
  const Grid& g = *grid_;
  count = std::min(count, layers_ - first);
  if (count <= 0) return;
  if (reach_on_ && radius >= 0) {
    // The gate's cells lie within max(1/2, r) of the mean on each axis (the
    // mean's own cell, and the box below with r = min(sqrt(gamma var),
    // max_radius)); a margin of 1e-9 cells keeps every gate that meets the square.
    auto misses = [&](double m, double var, int o) {
      const double d = std::abs(m - static_cast<double>(o)) - radius - 1e-9;
      const double cap = static_cast<double>(max_radius);
      return d > 0.5 && d * d > std::min(gamma * std::max(var, 0.0), cap * cap);
    };
    if (misses(mean.x(), cov(0, 0), reach_.x) || misses(mean.y(), cov(1, 1), reach_.y)) return;
  }
  revision_ = 0;
  const auto cells = static_cast<size_t>(size_);
  auto mark = [&](int index) {
    for (int l = first; l < first + count; ++l) data_[static_cast<size_t>(l) * cells + static_cast<size_t>(index)] = 1;
  };
  auto touch = [&](int ax, int ay, int bx, int by) {
    for (int l = first; l < first + count; ++l) dirty_[static_cast<size_t>(l)].add(ax, ay, bx, by);
  };
  const Cell c = cell_of(mean);
  if (g.in_bounds(c)) {
    mark(g.index(c));
    touch(c.x, c.y, c.x, c.y);
  }
  const double det = cov(0, 0) * cov(1, 1) - cov(0, 1) * cov(1, 0);
  if (!(det > 0.0) || !std::isfinite(det)) return;
  const double rx = std::min<double>(std::sqrt(gamma * cov(0, 0)), max_radius);
  const double ry = std::min<double>(std::sqrt(gamma * cov(1, 1)), max_radius);
  const int x0 = std::max(0, static_cast<int>(std::ceil(mean.x() - rx)));
  const int x1 = std::min(g.width() - 1, static_cast<int>(std::floor(mean.x() + rx)));
  const int y0 = std::max(0, static_cast<int>(std::ceil(mean.y() - ry)));
  const int y1 = std::min(g.height() - 1, static_cast<int>(std::floor(mean.y() + ry)));
  if (x0 <= x1 && y0 <= y1) touch(x0, y0, x1, y1);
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

// Phi on [z_j, z_j+1], z_j = -8 + j / 32, j = 0 .. 511, as the cubic Hermite
// interpolant of Phi and phi at the two ends, in Horner form:
// Phi(z_j + t h) ~ c0 + t (c1 + t (c2 + t c3)), 0 <= t < 1.
constexpr double kTableLo = -8.0, kTableStep = 1.0 / 32.0, kTableInv = 32.0;
constexpr int kTableSize = 513;  // knots
constexpr double kInvSqrt2Pi = 0.3989422804014327;
struct CdfTable {
  double c[kTableSize - 1][4];
  CdfTable() {
    double f0 = normal_cdf(kTableLo), d0 = kInvSqrt2Pi * std::exp(-0.5 * kTableLo * kTableLo) * kTableStep;
    for (int j = 0; j + 1 < kTableSize; ++j) {
      const double z = kTableLo + (j + 1) * kTableStep;
      const double f1 = normal_cdf(z), d1 = kInvSqrt2Pi * std::exp(-0.5 * z * z) * kTableStep;  // phi * h
      c[j][0] = f0;
      c[j][1] = d0;
      c[j][2] = 3.0 * (f1 - f0) - 2.0 * d0 - d1;
      c[j][3] = 2.0 * (f0 - f1) + d0 + d1;
      f0 = f1, d0 = d1;
    }
  }
};
// Built at load time (no guard on every use; nothing calls it during static initialisation).
const CdfTable kCdfTable;
inline const CdfTable& cdf_table() { return kCdfTable; }

inline double cdf_fast(const CdfTable& tb, double z) {
  const double u = (z - kTableLo) * kTableInv;
  if (!(u > 0.0)) return 0.0;  // z <= -8 (and NaN): Phi(-8) = 6e-16
  if (u >= kTableSize - 1) return 1.0;
  const int j = static_cast<int>(u);
  const double t = u - j;
  const double* c = tb.c[j];
  return c[0] + t * (c[1] + t * (c[2] + t * c[3]));
}

// cdf_fast at table coordinate u = (z + 8) * 32 for finite u, without
// branches: u clamped to [0, 512) (maxsd, minsd), the interval j = floor(u)
// by truncation (u >= 0), t = u - j in [0, 1).
inline double cdf_at(const CdfTable& tb, double u) {
  constexpr double kTop = kTableSize - 1.0 - 1e-9;
  u = std::min(std::max(u, 0.0), kTop);
  const int j = static_cast<int>(u);
  const double t = u - static_cast<double>(j);
  const double* c = tb.c[j];
  return c[0] + t * (c[1] + t * (c[2] + t * c[3]));
}

}  // namespace

double normal_cdf_fast(double z) { return cdf_fast(cdf_table(), z); }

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
  const size_t need = static_cast<size_t>(layers_) * static_cast<size_t>(size_);
  if (free_ready_ && free_.size() == need) return;  // 1 everywhere: reset restored the boxes
  free_.resize(need);
  std::fill(free_.begin(), free_.end(), 1.0f);
  free_ready_ = true;
}

void RiskMap::copy_layer(int from, int to) {
  revision_ = 0;
  // Outside both boxes both layers hold the static cells (and p = 0).
  const Box src = dirty_[static_cast<size_t>(from)];
  Box u = dirty_[static_cast<size_t>(to)];
  if (!src.empty()) u.add(src.x0, src.y0, src.x1, src.y1);
  if (u.empty()) return;
  const auto n = static_cast<size_t>(size_), w = static_cast<size_t>(width_);
  const auto len = static_cast<size_t>(u.x1 - u.x0 + 1);
  for (int y = u.y0; y <= u.y1; ++y) {
    const size_t at = static_cast<size_t>(y) * w + static_cast<size_t>(u.x0);
    std::memcpy(data_.data() + static_cast<size_t>(to) * n + at, data_.data() + static_cast<size_t>(from) * n + at, len);
    if (prob_on_)
      std::memcpy(free_.data() + static_cast<size_t>(to) * n + at, free_.data() + static_cast<size_t>(from) * n + at,
                  len * sizeof(float));
  }
  dirty_[static_cast<size_t>(to)] = src;
}

namespace {

// floor / ceil of v for |v| < 2^31, without a libm call.
inline int floor_int(double v) {
  const int i = static_cast<int>(v);
  return i - (v < static_cast<double>(i));
}
inline int ceil_int(double v) {
  const int i = static_cast<int>(v);
  return i + (v > static_cast<double>(i));
}

// The cells [lo, hi] of one axis that meet m +- r sd widened by e (a point:
// those whose widened half-open square holds m), clipped to [0, n - 1]. The
// ends are clamped to [-1, n] first (same clipped box, and in int range).
inline void axis_box(double m, double sd, double r, double e, int n, int& lo, int& hi) {
  const double reach = sd * r + 0.5 + e, top = static_cast<double>(n);
  lo = std::max(0, ceil_int(std::clamp(m - reach, -1.0, top)));
  hi = std::min(n - 1, floor_int(std::clamp(m + reach, -1.0, top)));
}

// Scratch of at least n doubles (grows, never shrinks: no allocation once sized).
double* scratch(std::vector<double>& v, size_t n) {
  if (v.size() < n) v.resize(n);
  return v.data();
}

// Masses of one axis's cells lo..hi of N(m, sd^2) (fast Phi; sd = 0: a
// point), times `scale`, each capped at 1, into out[0 .. hi - lo].
void axis_masses(const CdfTable& tb, double m, double sd, double e, int lo, int hi, double scale,
                 double* out) {
  const int n = hi - lo + 1;
  const double cap = std::min(1.0, scale);
  if (sd == 0.0) {
    for (int i = 0; i < n; ++i) {
      const int x = lo + i;
      out[i] = (m >= x - 0.5 - e && m < x + 0.5 + e) ? cap : 0.0;
    }
    return;
  }
  const double du = kTableInv / sd;  // table coordinate per cell
  if (e == 0.0) {  // shared edges, at u0 + i du: their CDFs first, then differences
    const double u0 = (lo - 0.5 - m) * du - kTableLo * kTableInv;
    for (int i = 0; i <= n; ++i) out[i] = u0 + i * du;
    for (int i = 0; i <= n; ++i) out[i] = cdf_at(tb, out[i]);
    for (int i = 0; i < n; ++i) {
      const double d = out[i + 1] - out[i];
      out[i] = std::min(cap, scale * (d > 0.0 ? d : 0.0));
    }
    return;
  }
  const double ua = (lo - 0.5 - e - m) * du - kTableLo * kTableInv, w = (1.0 + 2.0 * e) * du;
  for (int i = 0; i < n; ++i) {
    const double d = cdf_at(tb, ua + i * du + w) - cdf_at(tb, ua + i * du);
    out[i] = std::min(cap, scale * (d > 0.0 ? d : 0.0));
  }
}

// ---- The Mehler (tetrachoric) series for a correlated cell (see the header) --

constexpr double kCramer = 0.7515;  // >= 2 k^2 / pi = 0.75143, k = 1.086435 (Cramer's inequality)

// Terms N beyond the product that bring the tail bound kCramer |rho|^(N+1) /
// ((N + 1) (1 - |rho|)) to kSeriesTolerance or below; -1 when more than
// kSeriesTerms would be needed (the exact path then).
int series_terms(double a) {
  if (!(a < 1.0)) return -1;
  double pw = 1.0;
  for (int n = 0; n <= kSeriesTerms; ++n) {
    pw *= a;
    if (kCramer * pw / ((n + 1) * (1.0 - a)) <= kSeriesTolerance) return n;
  }
  return -1;
}

// Phi(z) (fast) and g_{n-1}(z) = He_{n-1}(z) phi(z), n = 1 .. nt - 1, into out[0 .. nt - 1].
void edge_terms(const CdfTable& tb, double z, int nt, double* out) {
  out[0] = cdf_fast(tb, z);
  if (!(std::abs(z) < 38.7)) {  // phi(z) = 0 in double (and no inf * 0)
    for (int n = 1; n < nt; ++n) out[n] = 0.0;
    return;
  }
  const double d = kInvSqrt2Pi * std::exp(-0.5 * z * z);
  double prev = 0.0, he = 1.0;  // He_{n-2}, He_{n-1}
  for (int n = 1; n < nt; ++n) {
    out[n] = he * d;
    const double next = z * he - (n - 1) * prev;
    prev = he, he = next;
  }
}

// One axis's series factors for cells lo..hi: out[(x - lo) nt + n] = scale[n] *
// (E_n(b) - E_n(a)), E_0 = Phi, E_n = g_{n-1}, [a, b] the cell widened by e in
// standard units. `edge` is scratch for 2 nt doubles.
void axis_series(const CdfTable& tb, double m, double sd, double e, int lo, int hi, int nt,
                 const double* scale, double* edge, double* out) {
  const double inv = 1.0 / sd;
  double* ea = edge;
  double* eb = edge + nt;
  if (e == 0.0) edge_terms(tb, (lo - 0.5 - m) * inv, nt, ea);
  for (int x = lo; x <= hi; ++x) {
    if (e != 0.0) edge_terms(tb, (x - 0.5 - e - m) * inv, nt, ea);
    edge_terms(tb, (x + 0.5 + e - m) * inv, nt, eb);
    double* o = out + static_cast<size_t>(x - lo) * static_cast<size_t>(nt);
    for (int n = 0; n < nt; ++n) o[n] = scale[n] * (eb[n] - ea[n]);
    if (e == 0.0) std::swap(ea, eb);
  }
}

// rho^n / n! times `weight`, n = 0 .. nt - 1.
void series_scale(double rho, double weight, int nt, double* out) {
  double c = weight;
  for (int n = 0; n < nt; ++n) {
    out[n] = c;
    c *= rho / (n + 1);
  }
}

// ---- The product stamp (the hot path) -----------------------------------------

constexpr int kStackCells = 64;  // per-axis cells the product stamp keeps on the stack

// Weighted masses min(cap, scale * max(0, Phi(b_i) - Phi(a_i))) of one
// axis's n cells from lo widened by e (sd > 0; fast Phi), cap = min(1,
// scale), into out[0 .. n - 1]; returns their largest.
inline double axis_product(const CdfTable& tb, double m, double sd, double e, int lo, int n,
                           double scale, double* out) {
  const double du = kTableInv / sd;  // table coordinate per cell
  const double cap = std::min(1.0, scale);
  const double ua = (lo - 0.5 - e - m) * du - kTableLo * kTableInv;
  double top = 0.0;
  if (e == 0.0) {  // shared edges
    double prev = cdf_at(tb, ua);
    for (int i = 0; i < n; ++i) {
      const double next = cdf_at(tb, ua + (i + 1) * du);
      const double d = next - prev;
      const double v = std::min(cap, scale * (d > 0.0 ? d : 0.0));
      out[i] = v;
      top = std::max(top, v);
      prev = next;
    }
    return top;
  }
  const double wd = (1.0 + 2.0 * e) * du;
  for (int i = 0; i < n; ++i) {
    const double d = cdf_at(tb, ua + i * du + wd) - cdf_at(tb, ua + i * du);
    const double v = std::min(cap, scale * (d > 0.0 ? d : 0.0));
    out[i] = v;
    top = std::max(top, v);
  }
  return top;
}

// Multiplies (1 - weight * mx * my) into the cells of a diagonal component
// with sd > 0 on both axes (header, "Truncation"): the box from the axis
// boxes, then its outer rows and columns trimmed while every cell in them
// has a computed weighted mass below t - 2e-8 (so a true mass below t,
// the fast Phi being within 1.5e-8). Returns false (nothing done) when the
// box exceeds kStackCells on an axis: the general path then.
bool stamp_product(const CdfTable& tb, const Vec2& m, double sx, double sy, double e, double r,
                   double t, double weight, int w, int h, float* layer, int* box) {
  int x0, x1, y0, y1;
  axis_box(m.x(), sx, r, e, w, x0, x1);
  axis_box(m.y(), sy, r, e, h, y0, y1);
  if (x0 > x1 || y0 > y1) return true;
  const int nx = x1 - x0 + 1, ny = y1 - y0 + 1;
  if (nx > kStackCells || ny > kStackCells) return false;
  box[0] = x0, box[1] = y0, box[2] = x1, box[3] = y1;  // the cells it may change (and the padding cell's row)
  // cx keeps a zero cell on either side (row padding below).
  double cxs[kStackCells + 2], cy[kStackCells];
  double* cx = cxs + 1;
  const double hx = axis_product(tb, m.x(), sx, e, x0, nx, weight, cx);
  const double hy = axis_product(tb, m.y(), sy, e, y0, ny, 1.0, cy);
  const double keep = t - 2e-8;  // a cell whose computed mass is below it is left out
  int a = 0, b = nx - 1, c = 0, d = ny - 1;
  while (a <= b && cx[a] * hy < keep) ++a;
  while (b > a && cx[b] * hy < keep) --b;
  while (c <= d && cy[c] * hx < keep) ++c;
  while (d > c && cy[d] * hx < keep) --d;
  if (a > b || c > d) return true;
  // Rows in pairs of cells: an odd run gets one more cell inside the grid,
  // of mass 0 (it multiplies by exactly 1).
  if ((b - a) % 2 == 0) {
    if (x0 + b + 1 < w) {
      cx[++b] = 0.0;
    } else if (x0 + a > 0) {
      cx[--a] = 0.0;
    }
  }
  const int n = b - a + 1;
  const double* px = cx + a;
  for (int j = c; j <= d; ++j) {
    const double wy = cy[j];
    float* row = layer + static_cast<size_t>(y0 + j) * static_cast<size_t>(w) + static_cast<size_t>(x0 + a);
    int i = 0;
    for (; i + 1 < n; i += 2) {
      row[i] = static_cast<float>(static_cast<double>(row[i]) * (1.0 - px[i] * wy));
      row[i + 1] = static_cast<float>(static_cast<double>(row[i + 1]) * (1.0 - px[i + 1] * wy));
    }
    if (i < n) row[i] = static_cast<float>(static_cast<double>(row[i]) * (1.0 - px[i] * wy));
  }
  return true;
}

}  // namespace

double rect_mass_fast(const Vec2& m, const Mat2& c, double x0, double x1, double y0, double y1) {
  if (!(x1 > x0) || !(y1 > y0)) return 0.0;
  const double vx = c(0, 0), vy = c(1, 1);
  if (vx < kPointVariance || vy < kPointVariance) return rect_mass(m, c, x0, x1, y0, y1);
  const double sx = std::sqrt(vx), sy = std::sqrt(vy);
  const double rho = c(0, 1) / (sx * sy);
  const CdfTable& tb = cdf_table();
  if (std::abs(rho) < kDiagonalRho) {
    const double mx = std::max(0.0, cdf_fast(tb, (x1 - m.x()) / sx) - cdf_fast(tb, (x0 - m.x()) / sx));
    const double my = std::max(0.0, cdf_fast(tb, (y1 - m.y()) / sy) - cdf_fast(tb, (y0 - m.y()) / sy));
    return std::min(1.0, mx) * std::min(1.0, my);
  }
  const int n = series_terms(std::abs(rho));
  if (n < 0) return rect_mass(m, c, x0, x1, y0, y1);
  const int nt = n + 1;
  double scale[kSeriesTerms + 1], a[kSeriesTerms + 1], b[kSeriesTerms + 1], ea[kSeriesTerms + 1],
      eb[kSeriesTerms + 1];
  series_scale(rho, 1.0, nt, scale);
  edge_terms(tb, (x0 - m.x()) / sx, nt, ea);
  edge_terms(tb, (x1 - m.x()) / sx, nt, eb);
  for (int j = 0; j < nt; ++j) a[j] = scale[j] * (eb[j] - ea[j]);
  edge_terms(tb, (y0 - m.y()) / sy, nt, ea);
  edge_terms(tb, (y1 - m.y()) / sy, nt, eb);
  for (int j = 0; j < nt; ++j) b[j] = eb[j] - ea[j];
  double v = 0.0;
  for (int j = 0; j < nt; ++j) v += a[j] * b[j];
  return std::clamp(v, 0.0, 1.0);
}

// Visits the cells of one component's box with their weighted mass v:
// `into` == nullptr: multiplies (1 - v) into `layer`; else adds v into
// into[(y - by) * bw + (x - bx)] (a mixture's box).
void RiskMap::stamp_box(const Vec2& m, const Mat2& c, double e, double r, double t, double weight,
                        float* layer, double* into) {
  const Grid& g = *grid_;
  const int w = g.width();
  const double vx = c(0, 0), vy = c(1, 1);
  if (!(vx >= 0.0) || !(vy >= 0.0) || !std::isfinite(vx + vy + m.x() + m.y())) return;
  const bool px = vx < kPointVariance, py = vy < kPointVariance;
  const double sx = px ? 0.0 : std::sqrt(vx), sy = py ? 0.0 : std::sqrt(vy);
  const CdfTable& tb = cdf_table();
  int pb[4] = {0, 0, -1, -1};
  if (!into && !px && !py && std::abs(c(0, 1)) < kDiagonalRho * sx * sy &&
      stamp_product(tb, m, sx, sy, e, r, t, weight, g.width(), g.height(), layer, pb)) {
    if (touch_ && pb[2] >= pb[0]) touch_->add(std::max(pb[0] - 1, 0), pb[1], std::min(pb[2] + 1, w - 1), pb[3]);
    return;
  }
  int x0, x1, y0, y1;
  axis_box(m.x(), sx, r, e, g.width(), x0, x1);
  axis_box(m.y(), sy, r, e, g.height(), y0, y1);
  if (x0 > x1 || y0 > y1) return;
  // The cells it may change, with the padding cell on either side.
  if (touch_ && !into) touch_->add(std::max(x0 - 1, 0), y0, std::min(x1 + 1, w - 1), y1);
  // The mixture box origin and width (stamp_obstacle sets them).
  const int bx = mix_x0_, by = mix_y0_, bw = mix_w_;
  auto put = [&](int x, int y, double v) {  // v: weighted mass
    if (into) {
      into[(y - by) * bw + (x - bx)] += v;
    } else {
      float& f = layer[y * w + x];
      f = static_cast<float>(static_cast<double>(f) * (1.0 - std::min(1.0, v)));
    }
  };
  const size_t nx = static_cast<size_t>(x1 - x0 + 1), ny = static_cast<size_t>(y1 - y0 + 1);
  const double rho = (px || py) ? 0.0 : c(0, 1) / (sx * sy);
  if (std::abs(rho) < kDiagonalRho || std::abs(rho) >= 1.0) {
    // The product: weight * mx <= 1 and my <= 1, so their product needs no cap.
    double* mx = scratch(ex_, nx + 2) + 1;  // room for a padded cell on either side
    double* my = scratch(ey_, ny + 1);
    axis_masses(tb, m.x(), sx, e, x0, x1, weight, mx);
    axis_masses(tb, m.y(), sy, e, y0, y1, 1.0, my);
    if (!into) {
      // Rows in pairs of cells (two lanes; a padded cell has mass 0 and
      // multiplies by exactly 1): one more cell inside the grid when odd.
      int a = x0, b = x1;
      if ((b - a) % 2 == 0) {
        if (b + 1 < w) {
          mx[++b - x0] = 0.0;
        } else if (a > 0) {
          --a;
          --mx;
          mx[0] = 0.0;
        }
      }
      const double* wx = mx - a;
      for (int y = y0; y <= y1; ++y) {
        const double wy = my[y - y0];
        if (wy <= 0.0) continue;
        float* row = layer + y * w;
        int x = a;
        for (; x < b; x += 2) {  // the hot loop
          row[x] = static_cast<float>(static_cast<double>(row[x]) * (1.0 - wx[x] * wy));
          row[x + 1] = static_cast<float>(static_cast<double>(row[x + 1]) * (1.0 - wx[x + 1] * wy));
        }
        if (x == b) row[x] = static_cast<float>(static_cast<double>(row[x]) * (1.0 - wx[x] * wy));
      }
      return;
    }
    for (int y = y0; y <= y1; ++y) {
      const double wy = my[y - y0];
      if (wy <= 0.0) continue;
      for (int x = x0; x <= x1; ++x) put(x, y, mx[x - x0] * wy);
    }
    return;
  }
  const int n = series_terms(std::abs(rho));
  if (n >= 0) {  // correlated, the series: sum_n ax_n(x) by_n(y) per cell
    const int nt = n + 1;
    const size_t st = static_cast<size_t>(nt);
    double scale[kSeriesTerms + 1], one[kSeriesTerms + 1];
    series_scale(rho, weight, nt, scale);
    std::fill(one, one + nt, 1.0);
    double* ax = scratch(ex_, nx * st);
    double* ay = scratch(ey_, ny * st);
    double* edge = scratch(edge_, 2 * st);
    axis_series(tb, m.x(), sx, e, x0, x1, nt, scale, edge, ax);
    axis_series(tb, m.y(), sy, e, y0, y1, nt, one, edge, ay);
    const double cap = std::min(weight, 1.0);
    for (int y = y0; y <= y1; ++y) {
      const double* b = ay + static_cast<size_t>(y - y0) * st;
      for (int x = x0; x <= x1; ++x) {
        const double* a = ax + static_cast<size_t>(x - x0) * st;
        double v = 0.0;
        for (int j = 0; j < nt; ++j) v += a[j] * b[j];
        if (v > 0.0) put(x, y, std::min(v, cap));
      }
    }
    return;
  }
  // Strongly correlated: Phi2 at the corners (exact), shared between cells when e = 0.
  const double ix = 1.0 / sx, iy = 1.0 / sy;
  if (e == 0.0) {
    const size_t nc = nx + 1;
    double* lo = scratch(ex_, 2 * nc);
    double* hi = lo + nc;
    auto corners = [&](double* row, int y) {  // Phi2 at (x - 1/2, y + 1/2), x = x0 .. x1 + 1
      const double k = (y + 0.5 - m.y()) * iy;
      for (size_t j = 0; j < nc; ++j)
        row[j] = bivariate_normal_cdf((x0 - 0.5 + static_cast<double>(j) - m.x()) * ix, k, rho);
    };
    corners(lo, y0 - 1);
    for (int y = y0; y <= y1; ++y) {
      corners(hi, y);
      for (int x = x0; x <= x1; ++x) {
        const size_t j = static_cast<size_t>(x - x0);
        const double v = hi[j + 1] - hi[j] - lo[j + 1] + lo[j];
        if (v > 0.0) put(x, y, weight * std::min(1.0, v));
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
      if (v > 0.0) put(x, y, weight * std::min(1.0, v));
    }
}

void RiskMap::stamp_gaussian(const Vec2& mean, const Mat2& cov, double extent, double truncation,
                             int layer, double weight) {
  revision_ = 0;
  touch_ = &dirty_[static_cast<size_t>(layer)];
  stamp_box(mean, cov, extent, truncation_sigmas(truncation), truncation, weight, layer_free(layer),
            nullptr);
}

void RiskMap::stamp_obstacle(const Forecast& f, int k, int i, double extent, double truncation,
                             int layer) {
  const int n = f.components(k, i);
  const double r = truncation_sigmas(truncation);
  revision_ = 0;
  touch_ = &dirty_[static_cast<size_t>(layer)];
  float* dst = layer_free(layer);
  if (n <= 1) return stamp_box(f.mean(k, i), f.cov(k, i), extent, r, truncation, 1.0, dst, nullptr);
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
  touch_->add(x0, y0, x1, y1);
  mix_x0_ = x0, mix_y0_ = y0, mix_w_ = x1 - x0 + 1;
  mix_.assign(static_cast<size_t>(mix_w_) * static_cast<size_t>(y1 - y0 + 1), 0.0);
  for (int j = 0; j < n; ++j)
    stamp_box(f.mean(k, i, j), f.cov(k, i, j), extent, r, truncation, f.weight(k, i, j), dst, mix_.data());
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
  const auto n = static_cast<size_t>(size_), w = static_cast<size_t>(width_);
  const float limit = static_cast<float>(1.0 - epsilon);  // p > eps  <=>  free < 1 - eps
  const std::uint8_t* s = grid_->data().data();
  for (int l = std::max(first, 0); l <= std::min(last, last_); ++l) {
    // Outside the box p = 0 (free = 1), which blocks nothing unless limit > 1.
    Box& b = dirty_[static_cast<size_t>(l)];
    if (limit > 1.0f) b.add(0, 0, grid_->width() - 1, grid_->height() - 1);
    if (b.empty()) continue;
    std::uint8_t* d = data_.data() + static_cast<size_t>(l) * n;
    const float* f = free_.data() + static_cast<size_t>(l) * n;
    for (int y = b.y0; y <= b.y1; ++y)
      for (size_t i = static_cast<size_t>(y) * w + static_cast<size_t>(b.x0),
                  e = static_cast<size_t>(y) * w + static_cast<size_t>(b.x1);
           i <= e; ++i)
        d[i] = static_cast<std::uint8_t>(s[i] | (f[i] < limit));
  }
}

}  // namespace foresight::planners
