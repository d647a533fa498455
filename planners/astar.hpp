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
// (8-connected, the g of that order is rounded to single precision: exact for
// paths of fewer than 1200 straight and 1200 diagonal moves, where distinct g
// differ by more than a float's resolution; beyond, two entries with equal f
// and g within that resolution go by index.)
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
// 8-connected costs, exact: a path of a straight and b diagonal moves has
// g = a + b sqrt 2, kept as the integer pair (a, b); the heuristic (octile)
// is the pair (hi - lo, lo) of the axis distances, so f is a pair too. Every
// comparison is on value(a, b) = double(a) + double(b) * sqrt 2, one rounding
// from the same integers: equal pairs give equal doubles, and two different
// pairs differ by at least 1 / (2 sqrt 2 max(|b|)) (|2 q^2 - p^2| >= 1), far
// above that rounding for paths of fewer than about 10^7 moves, so the order
// is the exact one. Ties in f are therefore exact ties (summing 1 and sqrt 2
// along a path in double precision made equal costs differ in the last bits).
// With exact consistent costs a closed cell can never be improved, and the
// arrival depth is a + b.
//
// 8-connected open list: a 4-ary heap plus a stack kept sorted in pop order.
// A pushed entry goes onto the stack when it comes before the stack's top,
// else into the heap; a pop takes the better of the top and the heap's root,
// so the order is exactly that of one priority queue. Along ties in f the
// node expanded next is mostly the one just pushed, which then never enters
// the heap. An entry is 16 bytes (f; g as a float and the cell's index in
// one word), and the order is one 128-bit integer comparison. Deletion is
// lazy: a cell's entry superseded by a cheaper one has a larger f, so the
// cheaper one is popped first and expands the cell; the superseded one then
// finds the cell's closed bit set and is skipped. Behind the heap sits a
// bucket queue keyed on floor(f * kKeyScale): an entry for the heap with a
// key above the heap's key waits unsorted in its key's list, and a list
// moves into the heap when the heap runs dry. The key is monotone in f, so
// this keeps the exact (f, g, index) order; the heap holds one bucket
// instead of the whole frontier.
//
// 8-connected memory grows with the search, not with the map: the grid is cut
// into 8 x 8 tiles, and a tile gets a block (64 g pairs and 64 parent
// directions, 584 bytes) from a pool the first time this search writes one
// of its cells. A table of one pointer per tile finds the block (null: none
// yet); it covers only the search's bounding box of tiles with a margin of
// one tile (every cell a move can reach), 1/8 byte per cell of that box. It
// starts as the 9 x 9 tiles around the start; a block taken where the margin
// would leave the box widens the box (at least doubling it on that side, so
// a search re-lays its blocks O(log) times). Every move looks its target up
// in the table, with no branch on the tile's rim and no bounds check. The
// table holds only the current search's blocks: a new search nulls the
// entries of the last one's, so nothing is cleared per map cell between
// calls (a new block fills its 64 g with "unseen" and clears its 64
// directions and closed bits). The pool, the table and the open lists keep
// their size for the next call. memory() reports the bytes and the cells the
// last 8-connected search touched.
//
// Risk cost: a RiskMap with a cost (RiskMap::has_cost(), the risk_cost
// model) is searched by CostAStar instead (planners/cost_astar.hpp: the
// same 2-D search with length + risk.cost(cell, depth) per move).
//
// 4-connected memory: one flat node array indexed by cell, each node tagged
// with a generation stamp (no clearing between calls), holding g, a closed
// bit and the direction of the move from its parent (the parent is index -
// offset[direction]); 24 bytes per map cell with the two lists. Row and
// column come from a multiply-shift reciprocal of the width instead of a
// division. Once the memory has grown to a search's size, solve() allocates
// nothing (the result's path reuses its capacity).
#pragma once

#include <bit>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/timer.hpp"
#include "planners/cost_astar.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class AStar final : public Planner {
 public:
  AStar() = default;
  PlannerCapabilities capabilities() const override {
    return {.timed = true, .reads_within_reach = true};
  }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;

 private:
  // The closed bit above the 3 bits of the direction from the parent (0..7),
  // in both layouts: 4-connected tag = generation << 4 | closed << 3 |
  // direction; 8-connected Block::dir = closed << 3 | direction.
  static constexpr std::uint32_t kClosed = 8;
  static constexpr std::uint32_t kMaxGeneration = (1u << 28) - 1;

  // 4-connected nodes and entries are 64-bit words, no int fields: a store
  // through an int may alias the RiskMap's int members, which would make the
  // compiler reload them after every store of the inner loop.
  // 4-connected: tag << 32 | g, g being the number of moves (the arrival depth).
  using Node4 = std::uint64_t;
  // An 8-connected open entry, 16 bytes: f, and one word holding g in single
  // precision (for the order of ties in f only) and the cell's index.
  struct Entry8 {
    double f;
    std::uint64_t tie;  // ~bits(float(g)) << 32 | index: ascending = g descending, then index
    std::uint32_t index() const { return static_cast<std::uint32_t>(tie); }
  };
  static std::uint64_t tie_of(double g, std::uint32_t index) {
    return std::uint64_t{~std::bit_cast<std::uint32_t>(static_cast<float>(g))} << 32 | index;
  }
  static bool before(const Entry8& a, const Entry8& b) {  // a is popped first
    // Nonnegative doubles and floats order as their bit patterns: (f, tie) is
    // one 128-bit integer key, compared without branches (ties in f are
    // common and their outcome unpredictable) and without NaN checks.
    __extension__ using Key = unsigned __int128;
    return (Key{std::bit_cast<std::uint64_t>(a.f)} << 64 | a.tie) <
           (Key{std::bit_cast<std::uint64_t>(b.f)} << 64 | b.tie);
  }

  using RowOf = moves::RowOf;  // row of an index without a division

 public:
  /// What the last 8-connected search held: `bytes` of search memory (node
  /// blocks, open lists and the tile table, by capacity), `cells` it reached
  /// (g written at least once), `blocks` it used, `map_cells` of the grid.
  struct Memory {
    size_t bytes = 0;
    size_t table_bytes = 0;  // of which the tile table (1/8 byte per cell of its largest box)
    size_t cells = 0;
    size_t blocks = 0;
    size_t map_cells = 0;
  };
  Memory memory() const;

 private:
  // An 8-connected block: the 8 x 8 cells of one tile, row-major.
  static constexpr int kTileBits = 3;
  static constexpr int kTile = 1 << kTileBits;
  static constexpr int kBlockCells = kTile * kTile;
  static constexpr std::uint64_t kUnseen = ~std::uint64_t{0};  // g of a cell not reached yet
  struct Block {
    std::uint64_t g[kBlockCells];   // straight << 32 | diagonal moves; kUnseen
    std::uint8_t dir[kBlockCells];  // direction of the move from the parent, | kClosed if expanded
    int tx, ty;                     // the tile it holds
  };
  static constexpr size_t kChunkBlocks = 32;  // blocks allocated at a time
  static constexpr int kStartBox = 4;  // tiles on each side of the start's in a new box
  /// A fresh block for tile (tx, ty), widening the box first when the tile's
  /// margin leaves it.
  Block* take_block(int tx, int ty);
  /// Re-lays the table over the box [x0, x1] x [y0, y1] of tiles.
  void set_box(int x0, int y0, int x1, int y1);
  /// Writes the current search's blocks into the table, or nulls their entries.
  void lay_blocks(bool present);
  Block* block(size_t k) const { return &chunks_[k / kChunkBlocks][k % kChunkBlocks]; }

  std::uint32_t next_generation();
  PlanStatus solve4(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                    const Stopwatch& clock, PlanResult& out);
  PlanStatus solve8(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                    const Stopwatch& clock, PlanResult& out);
  void heap_push(const Entry8& e);
  Entry8 heap_pop();
  void sift_down(size_t i, const Entry8& e);  // places e at or below slot i

  // 8-connected bucket lists: entry of a singly linked list (pool slot).
  struct Listed8 {
    Entry8 entry;
    std::uint32_t next;  // slot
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
  int tiles_w_ = 0, tiles_h_ = 0;  // tiles of the map
  // The box of tiles the table covers: tile (tx, ty) at table_[ty * box_w_ +
  // tx - box_off_]; null where the tile has no block of the current search.
  int box_x0_ = 0, box_y0_ = 0, box_x1_ = -1, box_y1_ = -1, box_w_ = 0;
  std::ptrdiff_t box_off_ = 0;  // box_y0_ * box_w_ + box_x0_
  std::vector<Block*> table_;
  std::vector<std::unique_ptr<Block[]>> chunks_;  // the block pool, kChunkBlocks each
  size_t used_ = 0;  // blocks taken by the current search
  std::vector<Entry8> heap_;   // 8-connected open list: the heap
  std::vector<Entry8> stack_;  // and the stack, top at the back
  size_t heap_size_ = 0;
  std::vector<Listed8> pool_;  // bucket list entries; free slots chained from free_
  std::uint32_t free_ = kNil;
  std::uint32_t head_[kBuckets] = {};
  std::int64_t cur_ = 0;  // key of the heap's bucket: floor(f * kKeyScale)
  size_t listed_ = 0;  // entries in the bucket lists
  CostAStar cost_search_;  // maps with a risk cost
};

}  // namespace foresight::planners
