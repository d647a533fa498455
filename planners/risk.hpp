// Risk models: how a planner sees the forecast.
//
// ---- In brief, for trial code (fallbacks) and other readers ---------------
// A RiskMap has layers k = 0 .. layers() - 1 (tick t0 + k; every lookup
// clamps k to the last layer). Every map answers
//   blocked(cell, k)      the cell may not be entered at tick t0 + k;
//   has_probability()     whether it carries occupancy probabilities, and
//   probability(cell, k)  P(some dynamic obstacle occupies the cell at tick
//                         t0 + k); 0 on a map without them (the gate models);
//   has_cost(), cost(cell, k)  the risk cost a planner adds for each tick the
//                         robot is in the cell (0 when the model has none).
// A fallback that picks the safest next move reads probability(cell, 1),
// the next tick, on the robot's cell and its neighbours.
// Registered risk models with probability layers (planners/risk_models.hpp):
//   "chance"    block where p > epsilon (a per-cell chance constraint);
//   "risk_cost" add lambda * -log(1 - p) (or lambda * p) per tick in a cell;
//   "chance_cost" both.
// Planners that read them: "astar" (the cost at the arrival depth),
// "spacetime_astar" and "sipp" (the cost per tick, waits included: the
// length + lambda * risk optimum), "risk_bounded" (the shortest path whose
// summed per-step probability stays <= a bound, planners/risk_bounded.hpp).
// ---------------------------------------------------------------------------
//
// A RiskMap is a stack of blocked-cell layers over the grid. Layer k says
// which cells are blocked for a robot that arrives there after k moves
// (tick t0 + k); static cells are blocked in every layer. Lookups clamp k to
// the last layer, so an untimed map (one layer) answers the same at every
// k. Layers are flat byte arrays, rebuilt in place each tick (no allocation
// once sized). Each layer keeps a box that holds every cell it changed since
// the last reset (blocked or stamped); a reset over the same grid restores
// only those boxes, and block_above and copy_layer work only inside them, so
// a build costs what it stamps, not the grid's size.
//
// Gates: a predicted position N(m, C) covers the cells whose centres c
// satisfy (c - m)^T C^-1 (c - m) <= gamma, with gamma = -2 ln(1 - p) the
// chi-square quantile with 2 degrees of freedom for probability p (exact
// for 2 dof); the cell containing m is always covered. The gate's half
// widths are capped at `max_radius` cells. A gate is not the probability
// that the obstacle is in a cell (a cell whose centre lies outside the gate
// can hold much of the mass): the probability layers are.
//
// Probability layers. Cell (x, y) is the unit square [x - 1/2, x + 1/2] x
// [y - 1/2, y + 1/2] (core/grid.hpp, cell_of). An obstacle whose centre is
// distributed N(m, C) and whose footprint is a square of half-width e (its
// extent; 0 for the point obstacles of today's worlds) occupies the cell
// when its centre lies in the cell widened by e on every side:
//   p_i(cell) = P(X in [x - 1/2 - e, x + 1/2 + e] x [y - 1/2 - e, y + 1/2 + e]).
// - Diagonal C (|rho| < kDiagonalRho): a product of two normal CDF
//   differences, Phi taken from a table of Phi and phi at steps h = 1/32 on
//   [-8, 8] with cubic Hermite interpolation (in Horner form): |error of
//   Phi| <= h^4/384 * max|Phi''''| = 3.5e-9 (max|phi'''| = 1.38), so a
//   cell's mass is off by at most 1.5e-8 (normal_cdf_fast is checked against
//   erfc in the tests). Treating |rho| < kDiagonalRho = 1e-6 as 0 adds at
//   most (2/pi) |rho| / sqrt(1 - rho^2) < 7e-7 (d Phi2 / d rho = phi2 <= 1 /
//   (2 pi sqrt(1 - rho^2)), at each of the 4 corners). Cost: O(w + h) Phi
//   per stamp of w x h cells, one multiply per cell.
// - Correlated C, |rho| up to about 0.42: the Mehler (tetrachoric) series,
//   phi2(x, y; rho) = phi(x) phi(y) sum_n rho^n / n! He_n(x) He_n(y) (He the
//   probabilists' Hermite polynomials; Kendall & Stuart, The Advanced Theory
//   of Statistics, vol. 2, 1979), integrated over the cell [h0, h1] x [k0, k1]
//   in standard units: since d/dz (He_{n-1} phi) = -He_n phi,
//     mass = sum_{n>=0} rho^n / n! A_n B_n,  A_0 = Phi(h1) - Phi(h0),
//     A_n = g_{n-1}(h1) - g_{n-1}(h0), g_m = He_m phi (B_n likewise in k):
//   separable, so a stamp costs O(N (w + h)) edge terms and N + 1 multiply-
//   adds per cell. Tail bound: Cramer's inequality |He_m(z)| <= k sqrt(m!)
//   e^(z^2/4), k = 1.086435 (Abramowitz & Stegun 22.14.17, with He_m(z) =
//   2^(-m/2) H_m(z / sqrt 2)), gives |g_m| <= k sqrt(m!) / sqrt(2 pi), so
//   term n is at most (2 k^2 / pi) |rho|^n / n and the terms after N sum to
//   at most 0.7515 |rho|^(N+1) / ((N + 1) (1 - |rho|)). N is the smallest
//   with that bound <= kSeriesTolerance = 1e-9, if N <= kSeriesTerms = 20
//   (|rho| <= 0.42); a cell's mass is then off by at most 1.5e-8 (fast Phi
//   in A_0 B_0) + 1e-9 (tests: rect_mass_fast against rect_mass on seeded
//   random covariances, and Monte Carlo).
// - Correlated C beyond the series: exact, by inclusion-exclusion of the
//   bivariate normal CDF at the 4 corners, Phi2(h, k; rho) = (Phi(h) +
//   Phi(k)) / 2 - T(h, a_h) - T(k, a_k) - beta (Owen, Ann. Math. Statist.
//   27(4), 1956, eq. 3.1), with Owen's T from Boost.Math (Patefield & Tandy,
//   J. Stat. Softw. 5(5), 2000; near double precision): a cell's mass is off
//   by < 1e-12 (the 4-term difference's rounding; tests: Monte Carlo with
//   10^6 samples and the closed forms). Corners shared by neighbouring cells
//   are evaluated once. It costs tens of times the diagonal path per cell
//   (docs/performance.md).
// - A mixture forecast (core/forecast.hpp, components(k, i) > 1) gives the
//   weighted sum of its components' masses, p_i = sum_j w_j p_ij.
// - Truncation: a component is stamped only on the cells that meet the box
//   m +- r sigma (sigma per axis, r = -Phi^-1(truncation)). A cell outside
//   it lies wholly beyond r sigma on one axis, so the mass it misses is <=
//   truncation (typ. 1e-4, r = 3.72); the box misses <= 4 truncation in all.
//   A diagonal component (the product path) is also trimmed in two
//   dimensions: its box loses outer rows and columns while every cell in
//   them has a computed mass below truncation - 2e-8, so below truncation
//   (the fast Phi is within 1.5e-8). Every cell left out still misses <=
//   truncation; the trimmed rows and columns add at most truncation per
//   cell in them to the component's total.
// - Several obstacles: p(cell) = 1 - prod_i (1 - p_i(cell)), which assumes
//   the obstacles' positions independent (the trackers forecast each
//   obstacle alone; correlations such as obstacles avoiding each other are
//   not modelled). A layer stores the float prod_i (1 - p_i), 1 where no
//   obstacle reaches, so p carries float rounding (~6e-8).
// - A point forecast (a variance < kPointVariance, e.g. the oracle) has p = 1
//   in the cells that its centre's widened square meets.
// Cost: a probability layer is 4 bytes a cell; stamping allocates nothing
// once sized.
#pragma once

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdint>
#include <vector>

#include "core/chi2.hpp"
#include "core/forecast.hpp"
#include "core/grid.hpp"
#include "core/registry.hpp"

namespace foresight::planners {

class RiskMap {
 public:
  /// Sizes for `layers` layers over `grid` and fills every layer with the static cells.
  /// `forecast` (optional) is the forecast the layers were built from, kept as a
  /// view for planners that work in continuous space (it must outlive the map's use).
  /// Probability layers and the cost are switched off (enable_probability turns them on).
  void reset(const Grid& grid, int layers, const Forecast* forecast = nullptr);
  const Grid& grid() const { return *grid_; }
  /// The forecast behind the layers, or nullptr when the map was built without one.
  const Forecast* forecast() const { return forecast_; }
  int layers() const { return layers_; }
  /// The chi-square gate gamma (planners/risk_models.hpp, Gate) of the model
  /// that built the map, for planners that grow discs from the forecast
  /// themselves (OMPL); 0 for a model without one (snapshot, the probability
  /// models). reset() clears it.
  double gate() const { return gate_; }
  void set_gate(double gamma) { gate_ = gamma; }
  /// True when layer k (clamped) blocks cell `index`.
  bool blocked(int index, int k) const {
    const int l = k < last_ ? k : last_;
    return data_[static_cast<size_t>(l) * static_cast<size_t>(size_) + static_cast<size_t>(index)] != 0;
  }
  bool blocked_static(int index) const { return grid_->blocked(index); }
  /// Layer k (clamped) as a flat byte array of grid().size() cells, 1 = blocked.
  const std::uint8_t* layer(int k) const {
    const int l = k < last_ ? k : last_;
    return data_.data() + static_cast<size_t>(l) * static_cast<size_t>(size_);
  }
  void block(int index, int layer) {
    revision_ = 0;
    data_[static_cast<size_t>(layer) * static_cast<size_t>(size_) + static_cast<size_t>(index)] = 1;
    const int w = grid_->width();
    dirty_[static_cast<size_t>(layer)].add(index % w, index / w, index % w, index / w);
  }
  /// Marks the cells inside the gate of N(mean, cov) in layers
  /// first .. first + count - 1 (the gate is evaluated once for all). With a
  /// reach set and `radius` >= 0, a gate whose box lies wholly outside the
  /// square of that Chebyshev radius about the reach's origin is left out.
  void block_gate(const Vec2& mean, const Mat2& cov, double gamma, int max_radius, int first,
                  int count = 1, int radius = -1);
  /// Cells blocked by dynamic obstacles in a layer (for statistics).
  int dynamic_blocked(int layer) const;
  /// Cells [x0, x1] x [y0, y1] (empty when x1 < x0), grown to hold others.
  struct Box {
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1;
    bool empty() const { return x1 < x0; }
    bool contains(int x, int y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
    void add(int ax, int ay, int bx, int by) {
      if (empty()) {
        *this = {ax, ay, bx, by};
        return;
      }
      x0 = std::min(x0, ax), y0 = std::min(y0, ay), x1 = std::max(x1, bx), y1 = std::max(y1, by);
    }
  };
  /// A box outside which layer k (clamped) equals the static grid (blocked
  /// exactly where it is, probability and cost 0): the box the stamps since
  /// reset() grew. Planners that read every layer of a cell (SIPP's safe
  /// intervals) skip the reads outside it.
  const Box& dynamic_box(int k) const { return dirty_[static_cast<size_t>(k < last_ ? k : last_)]; }
  /// True when every layer equals the static grid (every dynamic_box is
  /// empty): a planner may then read one layer for all arrival times.
  bool static_only() const {
    for (const Box& b : dirty_)
      if (!b.empty()) return false;
    return true;
  }
  /// Copies layer `from` (blocked bytes, and probabilities when on) onto layer `to`.
  void copy_layer(int from, int to);

  // ---- Probability layers (see the header) ---------------------------------
  /// Gives every layer a probability layer with p = 0 everywhere (call after
  /// reset(); keeps capacity). Without it has_probability() is false.
  void enable_probability();
  bool has_probability() const { return prob_on_; }
  /// P(some dynamic obstacle occupies cell `index` at layer k (clamped)); 0
  /// without probability layers.
  double probability(int index, int k) const {
    return prob_on_ ? 1.0 - static_cast<double>(free_[at(k, index)]) : 0.0;
  }
  /// Layer k (clamped) of prod_i (1 - p_i), flat, grid().size() floats (1 = no obstacle).
  const float* free_probability(int k) const { return free_.data() + at(k, 0); }
  /// Layer `layer` to write (the whole layer then counts as changed).
  float* free_probability(int layer) {
    dirty_[static_cast<size_t>(layer)].add(0, 0, grid_->width() - 1, grid_->height() - 1);
    return free_.data() + static_cast<size_t>(layer) * static_cast<size_t>(size_);
  }
  /// Multiplies (1 - weight * mass) into layer `layer` over the cells of
  /// N(mean, cov) (extent and truncation as in the header).
  void stamp_gaussian(const Vec2& mean, const Mat2& cov, double extent, double truncation,
                      int layer, double weight = 1.0);
  /// Stamps obstacle i of forecast tick k, its mixture or its Gaussian, into
  /// `layer` (whether it meets the reach is stamp_meets_reach's question).
  void stamp_obstacle(const Forecast& f, int k, int i, double extent, double truncation, int layer);
  /// Blocked bytes of layers [first, last] = static | (p > epsilon).
  void block_above(double epsilon, int first, int last);

  // ---- Reach ---------------------------------------------------------------
  /// Declares that the layers will be read only where a robot at `origin`,
  /// making at most one move (8-connected) per tick, can look: layer k at the
  /// cells within Chebyshev distance reach_of(k) = k + 1 of it (it is within
  /// k moves, and a move's swap check reads its target cell in the layer
  /// before the arrival); the final layer, clamped for every later tick, is
  /// read anywhere. A model may then build a layer only there: the
  /// probability models leave out of layer k (and of the beyond-the-horizon
  /// layers copied from it, with their radius) every obstacle whose stamp
  /// lies wholly outside its square, and the gate models every gate, so a
  /// layer is exact within reach and holds a subset of the obstacles outside
  /// it. On a 200 x 200 map with 2000 obstacles at H = 5 a chance build then
  /// takes 0.7-0.8 M instructions instead of 16.4 M (docs/performance.md). The
  /// trial sets it for planners that declare
  /// PlannerCapabilities::reads_within_reach (the grid searches, which read
  /// layer g at search depth g from the robot); reset() keeps it; models that
  /// ignore it build every cell.
  static constexpr int reach_of(int layer) { return layer + 1; }
  void set_reach(Cell origin) {
    reach_on_ = true;
    reach_ = origin;
  }
  void clear_reach() { reach_on_ = false; }
  /// Whether obstacle i's stamp at forecast tick k (truncation radius `sigmas`
  /// = truncation_sigmas(truncation)) may meet the square of Chebyshev radius
  /// `radius` about the reach's origin; true without a reach. A model skips
  /// the stamps for which it is false (the cells inside the square get
  /// exactly what a full build gives them, bit for bit).
  bool stamp_meets_reach(const Forecast& f, int k, int i, double extent, double sigmas, int radius) const {
    if (!reach_on_ || radius < 0) return true;
    const int n = f.components(k, i);
    if (n <= 1) return box_meets(f.mean(k, i), f.cov(k, i), extent, sigmas, radius);
    for (int j = 0; j < n; ++j)
      if (box_meets(f.mean(k, i, j), f.cov(k, i, j), extent, sigmas, radius)) return true;
    return false;
  }
  bool has_reach() const { return reach_on_; }
  Cell reach_origin() const { return reach_; }

  // ---- Risk cost -----------------------------------------------------------
  /// How cost() turns p into a cost: none; log, lambda * -log(1 - p) with p
  /// capped at 1 - 1e-6 (so at most 13.8 lambda); linear, lambda * p.
  enum class CostForm { none, log, linear };
  /// Needs the probability layers; lambda <= 0 means no cost.
  void set_cost(CostForm form, double lambda) {
    cost_form_ = prob_on_ && lambda > 0.0 ? form : CostForm::none;
    lambda_ = lambda;
  }
  bool has_cost() const { return cost_form_ != CostForm::none; }
  /// Cost of being in cell `index` at layer k (clamped), >= 0: planners add it
  /// for every tick the robot spends in a cell (moving in or waiting).
  double cost(int index, int k) const {
    if (cost_form_ == CostForm::none) return 0.0;
    const float f = free_[at(k, index)];
    if (f >= 1.0f) return 0.0;
    if (cost_form_ == CostForm::linear) return lambda_ * (1.0 - static_cast<double>(f));
    return -lambda_ * std::log(std::max(static_cast<double>(f), 1e-6));
  }
  /// A number that identifies the layers' contents: equal for two calls only
  /// if no layer changed in between (reset() and block() renew it), and
  /// never shared by two maps (a process-wide counter, assigned lazily).
  /// Planners use it to keep what they derived from a layer (JPS's bit grids).
  std::uint64_t revision() const {
    if (revision_ == 0) {
      static std::atomic<std::uint64_t> counter{0};
      revision_ = ++counter;
    }
    return revision_;
  }

 private:
  size_t at(int k, int index) const {
    const int l = k < last_ ? k : last_;
    return static_cast<size_t>(l) * static_cast<size_t>(size_) + static_cast<size_t>(index);
  }
  void stamp_box(const Vec2& mean, const Mat2& cov, double extent, double sigmas, double truncation,
                 double weight, float* layer, double* into);
  // False when the stamp box of N(m, c) (axis_box in risk.cpp: the cells
  // that meet m +- (r sd + 1/2 + e) on each axis) surely misses the square
  // of `radius` about the reach's origin: |m - o| - radius - 1/2 - e > r sd,
  // tested without a square root and with a margin of 1e-9 cells, so that no
  // box that meets it is ever left out.
  bool box_meets(const Vec2& m, const Mat2& c, double e, double r, int radius) const {
    const double dx = std::abs(m.x() - reach_.x) - radius - 0.5 - e - 1e-9;
    const double dy = std::abs(m.y() - reach_.y) - radius - 0.5 - e - 1e-9;
    return !((dx > 0.0 && dx * dx > r * r * std::max(c(0, 0), 0.0)) ||
             (dy > 0.0 && dy * dy > r * r * std::max(c(1, 1), 0.0)));
  }
  /// Layer `layer` of free_ to write, its box left to the writer.
  float* layer_free(int layer) { return free_.data() + static_cast<size_t>(layer) * static_cast<size_t>(size_); }

  const Grid* grid_ = nullptr;
  const Forecast* forecast_ = nullptr;
  int size_ = 0;
  int layers_ = 0;
  int last_ = 0;
  std::vector<std::uint8_t> data_;
  // Per layer, a box holding every cell of data_ that may differ from the
  // static cells and (free_ready_) of free_ that may differ from 1.
  std::vector<Box> dirty_;
  std::vector<std::uint8_t> statics_;  // the static cells the layers were reset from
  int width_ = 0;
  bool free_ready_ = false;  // free_ holds layers_ layers, 1 outside the boxes
  Box* touch_ = nullptr;     // the box a stamp in progress grows
  double gate_ = 0.0;
  bool prob_on_ = false;
  CostForm cost_form_ = CostForm::none;
  double lambda_ = 0.0;
  std::vector<float> free_;       // layers x cells: prod_i (1 - p_i)
  std::vector<double> mix_;       // one mixture obstacle's mass over its box
  int mix_x0_ = 0, mix_y0_ = 0, mix_w_ = 0;  // that box's origin and width
  std::vector<double> ex_, ey_;   // per-axis cell masses / series factors / corner CDFs of one component
  std::vector<double> edge_;      // the series' edge terms of one axis
  mutable std::uint64_t revision_ = 0;  // 0: not assigned since the last change
  bool reach_on_ = false;
  Cell reach_{0, 0};
};

/// First tick k >= 1 from which `cell` is free in every layer of `risk`
/// (layers() + 1 when it never is; an untimed map counts as two layers): a goal
/// reached at or after it can be kept. Used by the space-time searches.
inline int free_from(const RiskMap& risk, int cell) {
  const int last = std::max(risk.layers() - 1, 1);
  if (risk.blocked(cell, last)) return last + 1;
  int k = last;
  while (k > 1 && !risk.blocked(cell, k - 1)) --k;
  return k;
}

// ---- Gaussian masses: the exact forms and the fast one the layers use -----
/// |rho| below which a covariance counts as diagonal (error bound in the header).
inline constexpr double kDiagonalRho = 1e-6;
/// Bound on the Mehler series' truncated tail per cell, and the most terms
/// after the product it may take before the exact path is used instead.
inline constexpr double kSeriesTolerance = 1e-9;
inline constexpr int kSeriesTerms = 20;
/// A variance below this (cells^2) makes that axis a point.
inline constexpr double kPointVariance = 1e-18;
/// Standard normal CDF, exact (erfc).
double normal_cdf(double z);
/// Standard normal CDF from the interpolation table, |error| <= 3.5e-9.
double normal_cdf_fast(double z);
/// -Phi^-1(t) for 0 < t < 1/2 (Boost.Math): the truncation radius r in sigmas.
double truncation_sigmas(double t);
/// Bivariate standard normal CDF P(Z1 <= h, Z2 <= k) with corr(Z1, Z2) =
/// rho, |rho| < 1 (Owen's T form; h, k may be +-infinity).
double bivariate_normal_cdf(double h, double k, double rho);
/// Mass of N(mean, cov) over [x0, x1] x [y0, y1], exact (erfc or Owen's T);
/// a variance below kPointVariance makes that axis a point.
double rect_mass(const Vec2& mean, const Mat2& cov, double x0, double x1, double y0, double y1);
/// The same mass as the probability layers compute it: the fast Phi product
/// (|rho| < kDiagonalRho), the Mehler series (|rho| <= ~0.42), else exact
/// (rect_mass); error bounds in the header.
double rect_mass_fast(const Vec2& mean, const Mat2& cov, double x0, double x1, double y0, double y1);
/// Mass over cell c widened by `extent` on each side.
inline double cell_mass(const Vec2& mean, const Mat2& cov, Cell c, double extent = 0.0) {
  return rect_mass(mean, cov, c.x - 0.5 - extent, c.x + 0.5 + extent, c.y - 0.5 - extent,
                   c.y + 0.5 + extent);
}

/// Turns a forecast into a RiskMap (registry kind "risk").
class RiskModel {
 public:
  virtual ~RiskModel() = default;
  /// Ticks of forecast needed (0: only the current estimates).
  virtual int horizon() const = 0;
  /// Whether layers differ by arrival time (planners that cannot use time may refuse).
  virtual bool timed() const = 0;
  virtual void build(const Grid& grid, const Forecast& forecast, RiskMap& out) const = 0;
};

}  // namespace foresight::planners
