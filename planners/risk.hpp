// Risk models: how a planner sees the forecast (DESIGN.md §1).
//
// A RiskMap is a stack of blocked-cell layers over the grid. Layer k says
// which cells are blocked for a robot that arrives there after k moves
// (tick t0 + k); static cells are blocked in every layer. Lookups clamp k to
// the last layer, so an untimed map (one layer) answers the same at every
// k. Layers are flat byte arrays, rebuilt in place each tick (no allocation
// once sized).
//
// Gates: a predicted position N(m, C) covers the cells whose centres c
// satisfy (c - m)^T C^-1 (c - m) <= gamma, with gamma = -2 ln(1 - p) the
// chi-square quantile with 2 degrees of freedom for probability p (exact
// for 2 dof); the cell containing m is always covered. The gate's half
// widths are capped at `max_radius` cells.
#pragma once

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
  void reset(const Grid& grid, int layers, const Forecast* forecast = nullptr);
  const Grid& grid() const { return *grid_; }
  /// The forecast behind the layers, or nullptr when the map was built without one.
  const Forecast* forecast() const { return forecast_; }
  int layers() const { return layers_; }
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
    data_[static_cast<size_t>(layer) * static_cast<size_t>(size_) + static_cast<size_t>(index)] = 1;
  }
  /// Marks the cells inside the gate of N(mean, cov) in layers
  /// first .. first + count - 1 (the gate is evaluated once for all).
  void block_gate(const Vec2& mean, const Mat2& cov, double gamma, int max_radius, int first,
                  int count = 1);
  /// Cells blocked by dynamic obstacles in a layer (for statistics).
  int dynamic_blocked(int layer) const;

 private:
  const Grid* grid_ = nullptr;
  const Forecast* forecast_ = nullptr;
  int size_ = 0;
  int layers_ = 0;
  int last_ = 0;
  std::vector<std::uint8_t> data_;
};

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
