// SIPP: Safe Interval Path Planning (Phillips & Likhachev, "SIPP: Safe
// Interval Path Planning for Dynamic Environments", ICRA 2011;
// doi:10.1109/ICRA.2011.5980306).
//
// A safe interval of a cell is a maximal run of consecutive ticks at which
// the timed RiskMap leaves it free (layer k = tick t0 + k; beyond the last
// layer L every tick reads layer L, so the last interval of a cell free in
// layer L is unbounded). The safe intervals of a cell are computed when the
// search first reaches it.
//
// Cost as in space-time A*: the path's length (1 straight, sqrt 2 diagonal)
// plus wait_cost per tick waited; PlanResult.cost is this cost. Since the
// cost is not the arrival time, one earliest-arrival state per (cell,
// interval), as in the original SIPP, is not exact (a later arrival can be
// shorter). Each (cell, interval) keeps instead a list of labels (arrival
// tick t, cost c) that are not dominated: (t1, c1) dominates (t2, c2) when
// t1 <= t2 and c1 + wait_cost (t2 - t1) <= c2 (the first can wait into the
// second inside the interval); ticks compare clamped to L, beyond which the
// problem is static. This is label-setting search with dominance (as in
// multi-criteria shortest paths) on SIPP's (cell, interval) graph; that SIPP
// must keep more than the earliest-arrival node per interval once the
// earliest arrival no longer dominates is the point of Ali & Yakovlev,
// "Safe Interval Path Planning with Kinodynamic Constraints", AAAI 2023
// (arXiv:2302.00776). Optimality: a dominated label's every completion is
// matched, at no more cost, by waiting from the dominating one.
// A label is an A* node; labels are exact: the cost equals space-time A*'s
// on every instance, 4- and 8-connected (tests/planners/timed_test.cpp).
//
// Successors of a label at (a, [lo_a, hi_a]), arrival t: for each neighbour
// b and each safe interval [lo_b, hi_b] of b, the earliest arrival
// t' = max(t + 1, lo_b) (a later one in the same interval is dominated),
// departing a at t' - 1 <= hi_a, with t' <= hi_b, at cost
// c + wait_cost (t' - 1 - t) + length; the swap rule of
// planners/risk_models.hpp (a blocked at t' and b at t' - 1) can only bite
// when the robot leaves at the last tick of its interval (t' = hi_a + 1),
// where no later departure exists. Vertex and swap conflicts are thus
// exactly those of space-time A*.
//
// Risk cost (risk_cost models; RiskMap::cost, 0 otherwise): as in
// space-time A*, every tick spent in a cell adds risk.cost(cell, tick). A
// safe interval is then a maximal run of free ticks of equal cost (cells no
// obstacle reaches keep one interval), the dominance test charges
// wait_cost + the interval's cost per tick, and a successor interval is
// entered at its earliest tick, or, when waiting in a is cheaper per tick
// than waiting in b, at every tick of the window in which both are free
// (the cost of arriving later is then linear in the arrival with a
// smaller slope, so no single arrival dominates). A label may also wait on
// into the next interval of its own cell when the two touch (only the cost
// changes between them). The cost still equals
// space-time A*'s on every instance (tests/planners/risk_planners_test.cpp).
//
// Heuristic and ties as in space-time A* (moves::timed_bound to the lowest
// tick of the goal's unbounded interval; ties to the larger g); the goal is
// reached only in its unbounded safe interval. Layer 0 is never checked at
// the start cell. The path lists every tick, waits included.
//
// Parameter: wait_cost >= 0 (default 1), as in space-time A*.
// Memory: one 32-byte slot per map cell, holding its first safe interval
// and stamped per call (a label holds its cell, so the slot need not); the
// further intervals (24 B) and the labels (32 B) in two pools
// cleared per call (capacity reused); the open list is a binary heap with
// the best new label held beside it (moves::OpenList), capacity reused.
// Safe intervals are read only where a layer can differ from the static
// grid (RiskMap::dynamic_box): elsewhere a cell is free in that layer.
// Capabilities: timed, waits, needs_timed.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/timer.hpp"
#include "planners/grid_moves.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class Sipp final : public Planner {
 public:
  explicit Sipp(double wait_cost = 1.0) : wait_cost_(wait_cost) {}
  PlannerCapabilities capabilities() const override {
    return {.timed = true, .needs_timed = true, .waits = true, .reads_within_reach = true};
  }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

 private:
  static constexpr int kForever = 1 << 29;
  static constexpr double kEps = 1e-9;  // cost slack in the dominance test
  struct State {  // one safe interval of one cell
    int lo, hi;   // ticks - t0, hi = kForever when unbounded
    int head;     // its newest label, -1 when none
    int count;    // a cell's first interval (in its slot): the cell's safe intervals
    double cost;  // risk cost per tick in this interval (0 without risk_cost)
  };
  struct Label {  // an arrival (tick, cost) in a state: the search's node
    int state;
    int cell;    // the state's cell
    int t;       // arrival tick - t0
    int parent;  // label of the predecessor, -1 at the start
    int next;    // next label of the same state, -1 at the end
    // kClosed | kDead (dominated while open). Four bytes, not one: with a
    // byte, SIPP ran 3-4 % slower (BM_SippOverSpaceTimeAStarReach), most
    // likely as a byte store and a wider read of the same label met.
    std::uint32_t flags;
    double c;    // cost from the start
  };
  static constexpr std::uint32_t kClosed = 1, kDead = 2;
  // State ids: the first safe interval of cell c is state c, held in its
  // slot; a cell's further intervals are states n + i, extra_[i], and
  // follow one another there.
  struct Slot {  // per cell: its intervals, computed in generation `stamp`
    std::uint32_t stamp = 0;
    int more = 0;   // state id of its second interval, when first.count > 1
    State first{};  // its first interval; first.count: its intervals
  };
  static_assert(sizeof(Slot) == 32, "two slots in a cache line");
  State& state(int id) {
    return id < cells_ ? slots_[static_cast<size_t>(id)].first : extra_[static_cast<size_t>(id - cells_)];
  }
  /// The slot of `cell` at (x, y), its intervals computed once per call.
  [[gnu::always_inline]] Slot& slot(int cell, int x, int y) {
    Slot& s = slots_[static_cast<size_t>(cell)];
    if (s.stamp != generation_) compute_intervals(s, cell, x, y);
    return s;
  }
  /// Fills s. A cell outside near_ is free in every layer but perhaps the
  /// last (often the only one stamped far from the robot): one byte decides
  /// its single interval.
  void compute_intervals(Slot& s, int cell, int x, int y);
  /// compute_intervals() for a cell in near_ or with risk costs: reads
  /// every layer. Out of line, so that compute_intervals() stays small (its
  /// far-cell path saves few registers; measured: 4 % fewer instructions).
  [[gnu::noinline]] void scan_layers(Slot& s, int cell, int x, int y);
  /// Id of interval j (0 .. count - 1) of the cell of slot s (state id `cell` for j = 0).
  static int interval_id(const Slot& s, int cell, int j) { return j == 0 ? cell : s.more + j - 1; }
  /// Adds the label (t, c) from `parent` to state `id` of `cell`, st, unless
  /// a label there dominates it; drops the open labels it dominates. True
  /// when added. per_tick: the cost of waiting a tick in st (wait_cost_ + st.cost).
  bool insert(int id, int cell, State& st, int t, double c, int parent, double per_tick) {
    if (st.head >= 0) {  // the newest label, most often the one that dominates, checked here
      const Label& o = labels_[static_cast<size_t>(st.head)];
      const int to = std::min(o.t, last_layer_), tc = std::min(t, last_layer_);
      if (to <= tc && o.c + per_tick * (tc - to) <= c + kEps) return false;
      return insert_among(id, cell, st, t, c, parent, per_tick);
    }
    labels_.push_back({id, cell, t, parent, -1, 0, c});  // the interval's first label
    st.head = static_cast<int>(labels_.size()) - 1;
    return true;
  }
  bool insert_among(int id, int cell, State& st, int t, double c, int parent, double per_tick);
  /// The search from the start's label, `kDirs` moves, risk costs when
  /// kCost; the status and the counts in `out`.
  template <int kDirs, bool kCost>
  PlanStatus search(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                    const Stopwatch& clock, int goal, int goal_lo, PlanResult& out);

  double wait_cost_;
  std::uint32_t generation_ = 0;
  int cells_ = 0;              // cells of the grid of the slots
  moves::RowOf row_of_;        // its rows, without a division
  std::vector<Slot> slots_;    // per cell
  std::vector<State> extra_;   // the second and later intervals of the cells
  std::vector<Label> labels_;
  std::vector<const std::uint8_t*> layers_;  // the RiskMap's layers, for this call
  const std::uint8_t* last_map_ = nullptr;     // layers_'s last: a far cell's one read, a load less
  const RiskMap* risk_ = nullptr;             // the RiskMap of this call (its costs)
  int start_ = 0;                             // this call's start cell (free at layer 0)
  bool one_byte_ = false;                     // no risk cost and more than one layer: see compute_intervals()
  std::vector<RiskMap::Box> boxes_;           // its layers' dynamic boxes: outside, the layer is static
  RiskMap::Box near_;                         // the union of those boxes but the last layer's
  int last_layer_ = 0;                        // layers of this call - 1
  moves::OpenList open_;
};

}  // namespace foresight::planners
