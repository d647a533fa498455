// The risk models of the foundation.
//
// snapshot     : one layer; each tracked obstacle's current estimated cell
//                is blocked (the classic A* baseline: obstacles where they
//                were last seen).
// swept        : one layer; every cell inside the gate of any predicted
//                position over ticks 0..H is blocked.
// arrival_time : layers 0..H; a cell reached after g moves is judged against
//                the forecast at tick t0 + g (the natural reading of the
//                paper's UKF-A*). With `swap_guard` layer g also holds the
//                gates of tick t0 + g - 1, so a move into a cell an obstacle
//                is just leaving (a swap) is avoided too. Beyond the horizon
//                (g > H) cells are free of dynamic obstacles (`beyond` =
//                "free") or judged against the last layer ("last").
// timed        : layers 0..H, layer k = the gates of tick t0 + k only (no
//                swap guard: planners that know absolute time and wait,
//                space-time A* and SIPP, handle swaps themselves, see
//                below). Beyond the horizon (k > H) the world is judged
//                against the last forecast layer (`beyond` = "last": the
//                RiskMap clamps k to layer H) or against the snapshot, the
//                current estimated cells only ("snapshot", the default: an
//                extra layer H + 1 with those cells). "last" keeps the
//                widest gates forever and often walls the robot in.
//                "free" (new): an extra layer H + 1 with the static cells only.
//                The two older options can seal the map for good ("last"
//                keeps the widest gates, "snapshot" the current cells, for
//                every later tick); "snapshot" stays the default so that
//                the paper's and the ablations' files keep their meaning.
// Parameters: horizon H (ticks, typ. 5-20), gate_probability p (typ. 0.9-0.99),
// max_radius (cells).
//
// Probability models (layers of occupancy probability, planners/risk.hpp):
// chance    : layer k holds p(cell, t0 + k) from the forecast at tick t0 + k
//             and blocks the cells with p > epsilon: a per-cell chance
//             constraint (Blackmore, Ono & Williams, "Chance-constrained
//             optimal path planning with obstacles", IEEE T-RO 27(6), 2011,
//             doi:10.1109/TRO.2011.2161160, give the path-level form that
//             allocates the risk; see planners/risk_bounded.hpp).
//             Typ. epsilon 0.01-0.1.
// risk_cost : the same layers, nothing blocked but the static cells; a planner
//             adds lambda * -log(1 - p) ("log": the sum over a path is
//             -log P(no collision) under independence) or lambda * p
//             ("linear": lambda times the expected number of collisions)
//             per tick the robot spends in a cell, after Greytak & Hover,
//             "Motion planning with an analytic risk cost for holonomic
//             vehicles", IEEE CDC 2009, whose A* adds an analytic
//             collision-risk cost to the path length. Typ. lambda
//             5-100 (cells of detour worth one certain collision).
// chance_cost: both at once: cells with p > epsilon are blocked and the
//             cost is added in the others, so that among the paths the
//             constraint allows a planner prefers the less likely occupied
//             cells (typ. epsilon 0.05, lambda 5-100).
// All three: horizon H (typ. 5-20), truncation (mass a stamped cell may miss,
// typ. 1e-4), extent (obstacle half-width e, cells, default 0 = a point),
// and what lies beyond the horizon (`beyond`, `beyond_ticks` D, typ. 5-20):
//   free     : layer H + 1 holds the static cells only (p = 0);
//   snapshot : layer H + 1 holds the probabilities of tick t0 (the current
//              estimates) once, layer H + 2 is free;
//   last     : layers H + 1 .. H + D repeat layer H, then free;
//   decay    : layer H + j, j = 1 .. D, holds p = pbar + (p_H - pbar)(1 - j /
//              (D + 1)), moving linearly towards the static prior pbar = 1 -
//              (1 - 1/F)^N (N forecast obstacles spread uniformly and
//              independently over the F statically free cells); layer
//              H + D + 1 holds pbar in every free cell for good. chance
//              never blocks on that last layer (pbar may exceed epsilon).
// The last layer (clamped for every later tick) never blocks a dynamic cell,
// so no option seals the map for good. Which planner supports which option:
// space-time A*, SIPP and risk_bounded read every layer and may wait out any
// of them; A* (a 2-D search) reads layer d at depth d, so it supports all
// four but cannot wait; D* Lite and OMPL read layer 0 / the forecast only.
//
// Conflicts read from timed layers (docs/risk.md). A robot
// moving a -> b between ticks k and k+1 (a == b: a wait) is in conflict
//   - at a vertex when b is blocked in layer k+1, or
//   - in a swap when a is blocked in layer k+1 and b in layer k.
// Layers carry no obstacle identities, so the swap rule forbids every move
// that some obstacle going b -> a could explain; it is conservative (two
// different obstacles, or one gate covering both cells, also forbid it) but
// never misses a true swap of the forecast's means. At tick t0 the robot's
// own cell is where it is: layer 0 is never checked at the start cell.
#pragma once

#include "planners/risk.hpp"

namespace foresight::planners {

class SnapshotRisk final : public RiskModel {
 public:
  int horizon() const override { return 0; }
  bool timed() const override { return false; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;
};

/// The gate parameters every forecast-reading model declares (register.cpp,
/// gate_params): horizon H, gamma = chi2_quantile(gate_probability, 2), max_radius.
struct Gate {
  explicit Gate(const Params& p);
  int horizon;
  double gamma;
  int max_radius;
};

class SweptRisk final : public RiskModel {
 public:
  explicit SweptRisk(const Params& p);
  int horizon() const override { return g_.horizon; }
  bool timed() const override { return false; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;

 private:
  Gate g_;
};

class ArrivalTimeRisk final : public RiskModel {
 public:
  explicit ArrivalTimeRisk(const Params& p);
  int horizon() const override { return g_.horizon; }
  bool timed() const override { return true; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;

 private:
  Gate g_;
  bool swap_guard_;
  bool beyond_last_;
};

/// A move a -> b (cell indices; a == b is a wait) departing at layer k is free
/// of vertex and swap conflicts (the rule above).
inline bool move_allowed(const RiskMap& r, int a, int b, int k) {
  return !r.blocked(b, k + 1) && !(a != b && r.blocked(a, k + 1) && r.blocked(b, k));
}

class TimedRisk final : public RiskModel {
 public:
  explicit TimedRisk(const Params& p);
  int horizon() const override { return g_.horizon; }
  bool timed() const override { return true; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;

 private:
  Gate g_;
  bool beyond_snapshot_, beyond_free_;
};

/// The beyond-the-horizon options of the probability models (header).
enum class Beyond { free, snapshot, last, decay };

/// chance, risk_cost and chance_cost (header). With a reach set on the map
/// (RiskMap::set_reach), each layer is stamped only within reach; the cells
/// there are bit for bit those of a full build.
class ProbabilityRisk final : public RiskModel {
 public:
  enum class Use { chance, cost, chance_cost };
  ProbabilityRisk(const Params& p, Use use);
  int horizon() const override { return horizon_; }
  bool timed() const override { return true; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;
  /// Layers build() makes for a forecast of horizon h (at most horizon()).
  int layers(int h) const;

 private:
  Use use_;
  int horizon_;
  double epsilon_, truncation_, extent_;
  RiskMap::CostForm form_;
  double lambda_;
  Beyond beyond_;
  int beyond_ticks_;
};

}  // namespace foresight::planners
