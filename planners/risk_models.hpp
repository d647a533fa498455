// The risk models of the foundation (DESIGN.md §1).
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
// Parameters: horizon H (ticks, typ. 5-20), gate_probability p (typ. 0.9-0.99),
// max_radius (cells).
//
// Conflicts read from timed layers (DESIGN.md §3, Collisions). A robot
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
  bool beyond_snapshot_;
};

}  // namespace foresight::planners
