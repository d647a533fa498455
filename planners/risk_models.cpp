#include "planners/risk_models.hpp"

namespace foresight::planners {

Gate::Gate(const Params& p)
    : horizon(int(p.integer("horizon"))), gamma(chi2_quantile(p.number("gate_probability"), 2)),
      max_radius(int(p.integer("max_radius"))) {}

void SnapshotRisk::build(const Grid& grid, const Forecast& f, RiskMap& out) const {
  out.reset(grid, 1, &f);
  for (int i = 0; i < f.count(); ++i) {
    if (!f.valid(i)) continue;
    const Cell c = cell_of(f.mean(0, i));
    if (grid.in_bounds(c)) out.block(grid.index(c), 0);
  }
}

SweptRisk::SweptRisk(const Params& p)
    : g_(p) {}

void SweptRisk::build(const Grid& grid, const Forecast& f, RiskMap& out) const {
  out.reset(grid, 1, &f);
  const int h = std::min(g_.horizon, f.horizon());
  for (int i = 0; i < f.count(); ++i) {
    if (!f.valid(i)) continue;
    for (int k = 0; k <= h; ++k) out.block_gate(f.mean(k, i), f.cov(k, i), g_.gamma, g_.max_radius, 0);
  }
}

ArrivalTimeRisk::ArrivalTimeRisk(const Params& p)
    : g_(p), swap_guard_(p.boolean("swap_guard")),
      beyond_last_(p.string("beyond") == "last") {}

void ArrivalTimeRisk::build(const Grid& grid, const Forecast& f, RiskMap& out) const {
  const int h = std::min(g_.horizon, f.horizon());
  // Layers 0..h, plus a static-only layer h+1 for "beyond the horizon is free".
  out.reset(grid, beyond_last_ ? h + 1 : h + 2, &f);
  for (int i = 0; i < f.count(); ++i) {
    if (!f.valid(i)) continue;
    // Tick k's gate goes into layer k, and with the swap guard into layer k + 1 too.
    for (int k = 0; k <= h; ++k)
      out.block_gate(f.mean(k, i), f.cov(k, i), g_.gamma, g_.max_radius, k,
                     swap_guard_ && k + 1 <= h ? 2 : 1);
  }
}

TimedRisk::TimedRisk(const Params& p)
    : g_(p), beyond_snapshot_(p.string("beyond") == "snapshot") {}

void TimedRisk::build(const Grid& grid, const Forecast& f, RiskMap& out) const {
  const int h = std::min(g_.horizon, f.horizon());
  out.reset(grid, beyond_snapshot_ ? h + 2 : h + 1, &f);
  for (int i = 0; i < f.count(); ++i) {
    if (!f.valid(i)) continue;
    for (int k = 0; k <= h; ++k) out.block_gate(f.mean(k, i), f.cov(k, i), g_.gamma, g_.max_radius, k);
    if (beyond_snapshot_) {
      const Cell c = cell_of(f.mean(0, i));
      if (grid.in_bounds(c)) out.block(grid.index(c), h + 1);
    }
  }
}

}  // namespace foresight::planners
