// D* Lite (Koenig & Likhachev, "D* Lite", AAAI 2002; the optimized version,
// Fig. 4 of the paper): an incremental, backward A* that keeps its search
// between calls and repairs it when cells change.
//
// Graph: the grid's cells, 4- or 8-connected, no static corner cut. The
// cost of a move u -> v is its length (1 or sqrt 2), or infinite when v is
// blocked in layer 0 of the RiskMap (static or dynamic); leaving a blocked
// cell is allowed, as in A*. D* Lite reads only layer 0: it plans on the
// current, untimed map (the runner refuses a timed risk model for it).
//
// Search: from the goal towards the robot; g and rhs per cell, the key
// [min(g, rhs) + h(start, s) + km; min(g, rhs)], h the Manhattan (4) or
// octile (8) distance, km the key modifier that grows by h(last, start)
// when the robot moves, so the queue need not be reordered.
//
// Between calls: layer 0 is compared with the map the search last saw (the
// changed cells counted by a loop the compiler vectorises, the restart limit
// checked every 512 cells; then the changes found eight bytes at a time);
// for each changed cell v the edges u -> v into it change and rhs(u) is
// repaired by Fig. 4's rule (lower it when the edge got cheaper, recompute
// it when the edge it came through got dearer). A new
// grid (another size, connectivity or static map), a new goal or clear()
// restarts the search.
//
// Keys: when 8-connected, keys are snapped to multiples of 2^-24, so that
// sums of 1 and sqrt 2 taken in different orders (octile h, km) tie as they
// do in exact arithmetic; without it, last-bit noise ordered tied keys so
// that stale cells were left in the queue behind a larger k2 and the path
// extraction below looped (seen in tests/planners/dstar_lite_test.cpp).
//
// Path: from the start, the successor minimising c(s, s') + g(s') (ties to
// the smaller h to the goal, then the smaller index), at most one visit per
// cell and at most one step per cell, and the path's cost must equal
// rhs(start). This guards against the oscillation of D* Lite's extraction
// after many changes: if the walk revisits a cell, dead-ends or costs more,
// the search restarts from scratch once; if that fails too the result is
// no_path, never a loop. After a fresh 4-connected search that settled the
// start (below), the path instead follows from each cell the move that gave
// it its rhs (one byte per cell, written by that search): g falls by 1 a
// step, so it is optimal by construction and no neighbour is scanned.
//
// Restart: when more than restart_fraction of the cells changed since the
// last call, the search starts afresh instead of repairing (many changes
// make the repair dearer than a new search). A fresh 4-connected search is
// the backward A* it amounts to (every vertex is overconsistent when
// popped), run with A*'s two-list bucket queue on integer f (f moves by 0
// or 2 per move; deeper entries first within a level); the cells it leaves
// open (finite rhs, infinite g) then form D* Lite's queue with their keys,
// so the invariants of Fig. 4 hold as after the heap-based search and the
// next call repairs from there. They are queued only when a repair needs
// them (the next call repairs instead of restarting, or this search goes on
// in Fig. 4's loop); a call that restarts drops them unqueued. Once it has settled the start, the call
// ends there: Fig. 4's loop would go on to expand the open cells whose keys
// tie with the start's at a smaller k2, which the next repair does if it
// needs them. 8-connected searches use the heap. A restart resets only the
// cells whose rhs became finite since the last one (touched_), not the grid.
// Parameter: restart_fraction in [0, 1] (default 0.005, measured on
// experiments/examples/dstar_lite.json: docs/performance.md).
//
// Termination: an expansion or time limit stops the repair with
// limit_reached; the queue is kept, so the next call resumes.
// Capabilities: incremental.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "core/timer.hpp"
#include "planners/grid_moves.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class DStarLite final : public Planner {
 public:
  explicit DStarLite(double restart_fraction = 0.005) : restart_fraction_(restart_fraction) {}
  PlannerCapabilities capabilities() const override { return {.incremental = true}; }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

  /// Searches restarted from scratch since construction (for tests and benchmarks).
  long long restarts() const { return restarts_; }

 private:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  struct Key {
    double k1, k2;
  };
  struct Entry {
    Key key;
    int cell;
  };
  static bool less(const Key& a, const Key& b) {
    return a.k1 < b.k1 || (a.k1 == b.k1 && a.k2 < b.k2);
  }
  static bool before(const Entry& a, const Entry& b) {
    return less(a.key, b.key) || (!less(b.key, a.key) && a.cell < b.cell);
  }

  /// Starts the search afresh; same_static: static_ already holds the grid's static cells.
  void restart(const Grid& grid, const std::uint8_t* layer0, Cell start, Cell goal, bool same_static);
  void apply_changes(const std::uint8_t* layer0);
  /// Cost of the move u -> v, m its direction code (infinite into a blocked cell).
  double cost(int v, int m) const {
    return map_[static_cast<size_t>(v)] ? kInf : moves::length(m);
  }
  /// Whether the move from (x, y) in direction m stays on the grid and cuts no static corner.
  bool geometric(int x, int y, int m) const {
    const int nx = x + moves::kDx[m], ny = y + moves::kDy[m];
    if (nx < 0 || ny < 0 || nx >= width_ || ny >= height_) return false;
    if (m < 4) return true;
    return !static_[static_cast<size_t>(y * width_ + nx)] && !static_[static_cast<size_t>(ny * width_ + x)];
  }
  double heuristic(int a, int b) const;
  Key key_of(int s) const;
  double best_successor(int s, int* arg) const;  // min c(s, s') + g(s'), and s'
  void update_vertex(int u);
  bool compute(const Termination& limit, long long& expansions, long long& generated,
               const Stopwatch& clock);
  bool extract(const PlanRequest& req, PlanResult& out);
  /// The path of a fresh 4-connected search that settled the start: from
  /// each cell the move that last lowered its rhs (next_), cost 1 a step.
  void follow_moves(const PlanRequest& req, PlanResult& out);
  /// The first search after restart(), 4-connected: a backward A* with a
  /// bucket queue; leaves the open cells in its lists (hand_over). False at a limit.
  bool fresh_compute(const Termination& limit, long long& expansions, long long& generated,
                     const Stopwatch& clock);
  /// Queues the open cells (finite rhs, infinite g) a fresh search left in its lists.
  void hand_over();
  /// Whether more than `limit` cells of layer 0 differ from the map the search last saw.
  bool changes_exceed(const std::uint8_t* layer0, size_t limit) const;

  // heap with positions, for Fig. 4's U.Update and U.Remove
  void heap_insert(int cell, Key k);
  void heap_update(int cell, Key k);
  void heap_remove(int cell);
  void sift_up(size_t i);
  void sift_down(size_t i);

  // The map the search stands on.
  const Grid* grid_ = nullptr;
  int width_ = 0, height_ = 0, cells_ = 0, dirs_ = 4;
  Connectivity conn_ = Connectivity::four;
  std::vector<std::uint8_t> static_;  // the grid's static cells when the search began
  std::vector<std::uint8_t> map_;     // layer 0 as last seen (static and dynamic)
  int offset_[8] = {};
  moves::RowOf row_of_;  // row of a cell index without a division
  bool active_ = false;

  int start_ = -1, goal_ = -1, last_ = -1;
  double km_ = 0.0;
  struct Node {  // per cell, side by side: a search reads both
    double g, rhs;
  };
  std::vector<Node> nodes_;
  std::vector<int> touched_;         // cells whose rhs became finite since the last restart
  bool touched_all_ = false;         // touched_ overflowed: the next restart resets everything
  std::vector<Entry> heap_;
  std::vector<int> pos_;             // index in heap_, -1 when not queued
  std::vector<std::uint32_t> seen_;  // path extraction stamps
  std::vector<std::uint8_t> next_;   // per cell: the move of a fresh search that set its rhs
  std::uint32_t seen_gen_ = 0;
  long long restarts_ = 0;
  double restart_fraction_;
  bool fresh_ = false;                    // restart() ran, no search since
  std::vector<int> level_, next_level_;  // fresh_compute's two lists
  bool open_in_lists_ = false;            // they hold open cells not yet queued
};

}  // namespace foresight::planners
