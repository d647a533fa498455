#include "planners/risk_models.hpp"

#include <algorithm>
#include <cmath>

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
  out.set_gate(g_.gamma);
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
  out.set_gate(g_.gamma);
  // With a reach (RiskMap::set_reach) a gate of tick k is needed within the
  // radius of the last layer it goes into, and everywhere in the final layer.
  const bool reach = out.has_reach();
  const int final_layer = out.layers() - 1;
  for (int i = 0; i < f.count(); ++i) {
    if (!f.valid(i)) continue;
    // Tick k's gate goes into layer k, and with the swap guard into layer k + 1 too.
    for (int k = 0; k <= h; ++k) {
      const int count = swap_guard_ && k + 1 <= h ? 2 : 1, top = k + count - 1;
      out.block_gate(f.mean(k, i), f.cov(k, i), g_.gamma, g_.max_radius, k, count,
                     reach && top < final_layer ? RiskMap::reach_of(top) : -1);
    }
  }
}

TimedRisk::TimedRisk(const Params& p)
    : g_(p), beyond_snapshot_(p.string("beyond") == "snapshot"),
      beyond_free_(p.string("beyond") == "free") {}

void TimedRisk::build(const Grid& grid, const Forecast& f, RiskMap& out) const {
  const int h = std::min(g_.horizon, f.horizon());
  // "free": layer h + 1 keeps the static cells only.
  out.reset(grid, beyond_snapshot_ || beyond_free_ ? h + 2 : h + 1, &f);
  out.set_gate(g_.gamma);
  const bool reach = out.has_reach();  // as in ArrivalTimeRisk::build
  const int final_layer = out.layers() - 1;
  for (int i = 0; i < f.count(); ++i) {
    if (!f.valid(i)) continue;
    for (int k = 0; k <= h; ++k)
      out.block_gate(f.mean(k, i), f.cov(k, i), g_.gamma, g_.max_radius, k, 1,
                     reach && k < final_layer ? RiskMap::reach_of(k) : -1);
    if (beyond_snapshot_) {
      const Cell c = cell_of(f.mean(0, i));
      if (grid.in_bounds(c)) out.block(grid.index(c), h + 1);
    }
  }
}

namespace {
Beyond beyond_of(const std::string& s) {
  if (s == "snapshot") return Beyond::snapshot;
  if (s == "last") return Beyond::last;
  if (s == "decay") return Beyond::decay;
  return Beyond::free;
}
}  // namespace

ProbabilityRisk::ProbabilityRisk(const Params& p, Use use)
    : use_(use), horizon_(int(p.integer("horizon"))),
      epsilon_(use != Use::cost ? p.number("epsilon") : 1.0),
      truncation_(p.number("truncation")), extent_(p.number("extent")),
      form_(use != Use::chance ? (p.string("form") == "linear" ? RiskMap::CostForm::linear
                                                               : RiskMap::CostForm::log)
                               : RiskMap::CostForm::none),
      lambda_(use != Use::chance ? p.number("lambda") : 0.0), beyond_(beyond_of(p.string("beyond"))),
      beyond_ticks_(int(p.integer("beyond_ticks"))) {}

int ProbabilityRisk::layers(int h) const {
  switch (beyond_) {
    case Beyond::free: return h + 2;
    case Beyond::snapshot: return h + 3;
    case Beyond::last:
    case Beyond::decay: return h + beyond_ticks_ + 2;
  }
  return h + 2;
}

void ProbabilityRisk::build(const Grid& grid, const Forecast& f, RiskMap& out) const {
  const int h = std::min(horizon_, f.horizon());
  const int n = layers(h), final_layer = n - 1;
  out.reset(grid, n, &f);
  out.enable_probability();
  // With a reach (RiskMap::set_reach), layer k is read within reach_of(k),
  // and a beyond-the-horizon layer copied from it within its own: layer 0
  // is copied to H + 1 by snapshot, layer H to H + 1 .. H + D by last and
  // decay. The final layer holds no stamps and is read anywhere.
  const bool reach = out.has_reach();
  const bool keeps_last = beyond_ == Beyond::last || beyond_ == Beyond::decay;
  auto radius = [&](int k) {
    int r = RiskMap::reach_of(k);
    if (k == 0 && beyond_ == Beyond::snapshot) r = std::max(r, RiskMap::reach_of(h + 1));
    if (k == h && keeps_last) r = std::max(r, RiskMap::reach_of(h + beyond_ticks_));
    return r;
  };
  // Layer by layer (each layer sees the obstacles in the same order as
  // before, so its products are the same to the bit).
  const double sigmas = truncation_sigmas(truncation_);
  for (int k = 0; k <= h; ++k) {
    const int r = radius(k);
    for (int i = 0; i < f.count(); ++i)
      if (f.valid(i) && (!reach || out.stamp_meets_reach(f, k, i, extent_, sigmas, r)))
        out.stamp_obstacle(f, k, i, extent_, truncation_, k);
  }
  // Beyond the horizon; the final layer stays static-only unless decay.
  const auto cells = static_cast<size_t>(grid.size());
  switch (beyond_) {
    case Beyond::free: break;
    case Beyond::snapshot: out.copy_layer(0, h + 1); break;
    case Beyond::last:
      for (int l = h + 1; l < final_layer; ++l) out.copy_layer(h, l);
      break;
    case Beyond::decay: {
      int valid = 0;
      for (int i = 0; i < f.count(); ++i) valid += f.valid(i);
      const int free_cells = grid.size() - grid.count_blocked();
      const double prior =
          free_cells > 0 ? 1.0 - std::pow(1.0 - 1.0 / free_cells, static_cast<double>(valid)) : 0.0;
      const float* src = out.free_probability(h);
      const std::uint8_t* stat = grid.data().data();
      const int d = beyond_ticks_;
      for (int j = 1; j <= d + 1; ++j) {
        const double keep = j <= d ? 1.0 - static_cast<double>(j) / (d + 1) : 0.0;
        float* dst = out.free_probability(h + j);
        for (size_t c = 0; c < cells; ++c) {
          if (stat[c]) continue;
          const double p = prior + ((1.0 - static_cast<double>(src[c])) - prior) * keep;
          dst[c] = static_cast<float>(1.0 - p);
        }
      }
      break;
    }
  }
  // The chance constraint on every layer but the final one (which holds no
  // dynamic blocking: p = 0, or decay's prior).
  if (use_ != Use::cost) out.block_above(epsilon_, 0, final_layer - 1);
  out.set_cost(form_, lambda_);
}

}  // namespace foresight::planners
