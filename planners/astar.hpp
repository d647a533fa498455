// A* on the grid (Hart, Nilsson & Raphael, IEEE Trans. SSC 4(2), 1968;
// doi:10.1109/TSSC.1968.300136), the paper's planner (§2.1).
//
// 4- or 8-connected as the grid says; a diagonal move never cuts a corner
// (both orthogonal neighbours must be free of static cells). Heuristic:
// Manhattan distance (4-connected) or octile distance (8-connected), both
// consistent, so the first expansion of the goal is optimal on a static
// map (its cost equals Dijkstra's). Open entries are popped in the order
// (f ascending, g descending, cell index ascending): ties in f go to the
// deeper node, then to the smaller index, so the search is deterministic.
//
// Time: a successor reached after d moves is rejected when the RiskMap's
// layer d blocks it (risk.blocked(index, d), per successor); with one layer
// (snapshot, swept) this is plain A* on a static map, with arrival-time
// layers it is the paper's prediction-aware A* (a 2-D search that checks
// each cell at its arrival tick; not optimal in space-time, which is what
// space-time A* is for). Closed cells are never reopened.
//
// 4-connected open list (integer costs; a two-bucket form of Dial's bucket
// queue, Commun. ACM 12(11), 1969): every move costs 1 and changes the
// Manhattan distance h by +-1, so a successor of a node with f = F has
// f = F (a move towards the goal on that axis) or F + 2 (away). Since the
// popped f never decreases, all open entries have f = F or F + 2, F being
// the current minimum: two lists suffice. `level` holds f = F sorted by
// (g, -index) with the next entry to pop at the back; the successors it
// receives have g = g_popped + 1, above every entry left, and are appended
// in decreasing index order, which keeps it sorted (O(1) push and pop).
// `next` collects f = F + 2 unsorted; when `level` runs dry F += 2 and
// `next` is sorted once and becomes `level`. An entry is one 64-bit key
// (g << 32 | ~index). Each list holds each cell at most once (a second
// entry at the same f would need a smaller g, i.e. a smaller f), so each
// is sized at one entry per cell.
//
// 8-connected open list (costs 1 and sqrt 2, in double precision): a 4-ary
// heap plus a stack kept sorted in pop order, sharing one buffer of 2
// entries per cell. A pushed entry goes onto the stack when it comes before
// the stack's top, else into the heap; a pop takes the better of the top
// and the heap's root, so the order is exactly that of one priority queue.
// Along ties in f the node expanded next is mostly the one just pushed,
// which then never enters the heap. Deletion is lazy: entries superseded by
// a better g or a closed cell are skipped on pop, and all dropped at once
// (heap rebuilt, stack compacted in order) when the buffer is full; live
// entries are at most one per open cell, so the buffer never overflows.
// Behind the heap sits a bucket queue keyed on floor(f * kKeyScale): an
// entry for the heap with a key above the heap's key waits unsorted in its
// key's list (linked through a pool of n + 1 slots, purged when full), and
// a list moves into the heap when the heap runs dry. The key is monotone in
// f, so this keeps the exact (f, g, index) order; the heap holds one bucket
// instead of the whole frontier.
//
// Risk cost: a RiskMap with a cost (RiskMap::has_cost(), the risk_cost
// model) is searched by CostAStar instead (planners/cost_astar.hpp: the
// same 2-D search with length + risk.cost(cell, depth) per move).
//
// Memory: one flat node array per connectivity indexed by cell, each node
// tagged with a generation stamp (no clearing between calls), holding g, a
// closed bit and the direction of the move from its parent (the parent is
// index - offset[direction]). Row and column come from a multiply-shift
// reciprocal of the width instead of a division. After the first call on a
// grid of a given size and connectivity, solve() allocates nothing (the
// result's path reuses its capacity).
#pragma once

#include <cstdint>
#include <vector>

#include "core/timer.hpp"
#include "planners/cost_astar.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class AStar final : public Planner {
 public:
  PlannerCapabilities capabilities() const override { return {.timed = true}; }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

 private:
  // tag = generation << 4 | closed << 3 | direction from the parent (0..7).
  static constexpr std::uint32_t kClosed = 8;
  static constexpr std::uint32_t kMaxGeneration = (1u << 28) - 1;

  // Nodes and entries are 64-bit words and doubles, no int fields: a store
  // through an int may alias the RiskMap's int members, which would make the
  // compiler reload them after every store of the inner loop.
  // 4-connected: tag << 32 | g, g being the number of moves (the arrival depth).
  using Node4 = std::uint64_t;
  struct Node8 {
    double g;
    std::uint64_t info;  // tag << 32 | depth (moves from the start)
  };
  struct Entry8 {
    double f;
    double g;
    std::uint64_t index;
  };
  static bool before(const Entry8& a, const Entry8& b) {  // a is popped first
    // Bitwise, not short-circuit: ties in f are common and their outcome is
    // unpredictable, so this avoids branches (and their mispredictions).
    const bool gt = (a.g > b.g) | ((a.g == b.g) & (a.index < b.index));
    return (a.f < b.f) | ((a.f == b.f) & gt);
  }

  /// floor(index / width) for 0 <= index < cells, exact: (index * magic) >> shift.
  struct RowOf {
    std::uint64_t magic = 1;
    int shift = 0;
    int operator()(int index) const {
      return static_cast<int>((static_cast<std::uint64_t>(index) * magic) >> shift);
    }
  };

  std::uint32_t next_generation();
  PlanStatus solve4(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                    const Stopwatch& clock, PlanResult& out);
  PlanStatus solve8(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                    const Stopwatch& clock, PlanResult& out);
  void heap_push(const Entry8& e);
  Entry8 heap_pop();
  void sift_down(size_t i, const Entry8& e);  // places e at or below slot i
  void purge(std::uint32_t gen);  // drops superseded entries from heap and stack
  bool live(const Entry8& e, std::uint32_t gen) const;  // open cell, entry's g is the cell's g
  void purge_lists(std::uint32_t gen);  // drops superseded entries from the bucket lists

  // 8-connected bucket lists: entry of a singly linked list (pool slot).
  struct Listed8 {
    double f;
    double g;
    std::uint64_t link;  // index << 32 | next slot
  };
  static constexpr std::uint32_t kNil = 0xFFFFFFFFu;
  static constexpr double kKeyScale = 64.0;  // buckets per unit of f
  static constexpr std::int64_t kBuckets = 256;  // > 2 sqrt 2 * kKeyScale + 2, power of 2

  int width_ = 0;
  int cells_ = 0;
  RowOf row_of_;
  std::uint32_t generation_ = 0;
  std::vector<Node4> nodes4_;
  std::vector<std::uint64_t> level_, next_;  // 4-connected open lists
  std::vector<Node8> nodes8_;
  std::vector<Entry8> heap_;  // 8-connected open list: heap at the front, stack at the back
  size_t heap_size_ = 0, stack_size_ = 0;
  std::vector<Listed8> pool_;  // bucket list entries; free slots chained from free_
  std::uint32_t free_ = kNil, bump_ = 0;
  std::uint32_t head_[kBuckets] = {};
  std::int64_t cur_ = 0;  // key of the heap's bucket: floor(f * kKeyScale)
  size_t listed_ = 0;  // entries in the bucket lists
  CostAStar cost_search_;  // maps with a risk cost
};

}  // namespace foresight::planners
