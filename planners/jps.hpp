// Jump point search on 8-connected grids without corner cutting (the
// MovingAI rule): JPS (Harabor & Grastien, "Online Graph Pruning for
// Pathfinding on Grid Maps", AAAI 2011) with block-based jumps ("Improving
// Jump Point Search", ICAPS 2014, §3), and JPS+ (ibid. §4: jump distances
// pre-computed per cell and direction for a map that does not change).
//
// Map: layer 0 of the RiskMap (static cells and whatever the risk model put
// there), read as walls; a diagonal move needs both orthogonal neighbours
// free of layer 0 (A* asks only the static cells there: with dynamic cells
// in layer 0, JPS never squeezes between them, so its path may be longer
// than A*'s; on a static map both are optimal and equal in cost). Untimed:
// the runner refuses timed risk models. The start may lie on a dynamic cell
// (left as in A*). On a 4-connected grid the planner is plain A* (there are
// no diagonal symmetries to prune in the same way).
//
// Pruning without corner cutting: a node reached by a straight move east
// from (x-1, y) has the natural successor east; (x, y-1) is forced (with
// north-east) when (x-1, y-1) is blocked and (x, y-1) free, and (x, y+1)
// likewise (with south-east); the other directions by symmetry. A node
// reached diagonally has the natural successors of its two components and
// the diagonal, and no forced ones (both cells beside the move are free).
// A straight jump stops at the first cell with a forced neighbour (a jump
// point) or before a wall (no successor); a diagonal jump stops at a cell
// from which one of its two straight jumps finds a jump point.
//
// The goal (as in Warthog's JPS): when the goal's direction from an
// expanded node (the diagonal of its octant when it is on no line) is one
// of the node's successor directions and the taut path to it, diagonally
// first and then straight, is free, the goal is the node's one successor:
// it costs g + h, the least of any path through the node. Jumps ignore the
// goal: a jump that would pass it follows that same path from some
// expanded node.
//
// Block-based jumps: layer 0 is packed into four bit grids, one per
// straight direction (as is, mirrored, transposed, transposed and mirrored),
// so every straight jump is an eastward scan of three rows: with B, U and D
// the blocked bits of the row and the rows above and below, the forced
// cells are (U << 1) & ~U | (D << 1) & ~D and the first wall is the lowest
// bit of B after the start. Each step is an unaligned 64-bit load from the
// byte holding the start (then 7 bytes on), so it decides at least 56
// columns by a count of trailing zeros with every column's predecessor in
// the same word. A blocked border (one word left and right, one row above
// and below) removes every bounds check. The diagonal jump follows the
// rows and columns of all four grids down the diagonal by pointer steps.
//
// JPS+: for each cell and each of the 8 directions, the signed distance to
// the next jump point (> 0) or to the last free cell before a wall (<= 0,
// its negation). A diagonal entry counts cells up to one whose straight
// component entries are positive. The goal is found as above, the
// diagonal part of its path read from the tables (a free run is an entry's
// distance). The tables (16 bytes per cell) are built by prepare() or by
// the first solve() on a new layer 0 (revision of the RiskMap), so a map
// that changes every tick pays for them every tick.
//
// Intercardinal pruning (ibid. §5, Warthog's jps2 and jps2+), in both: a
// diagonal jump point is not put on the open list; the straight jump points
// found from it are generated at once, as successors of the node being
// expanded at their octile distance (their path runs diagonally first,
// then straight), and the diagonal scan goes on from it.
//
// Search: A* over jump points, octile heuristic, a 4-ary heap of 16-byte
// entries ordered by (f, larger g to float precision, index), lazy
// deletion (a node's entries differ only in g, so its best pops first and
// later ones find it closed); per cell g, parent and a generation stamp
// (16 bytes), allocated by the first solve() on a grid of a new size and
// reused between calls. From 512 KB the array lies on 2 MB pages where
// Linux gives them (madvise): its first touch then takes 2 page faults on
// a 512 x 512 map instead of 1024 (9 ms on the VM of docs/performance.md).
// The path lists every cell between jump points (diagonally first, then
// straight), tick t0 + k at step k. Expansions count jump points taken
// from the open list.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "planners/astar.hpp"
#include "planners/planner.hpp"

namespace foresight::planners {

class Jps final : public Planner {
 public:
  /// `precomputed`: JPS+ (jump distances from tables) instead of online block jumps.
  explicit Jps(bool precomputed) : plus_(precomputed) {}
  PlannerCapabilities capabilities() const override { return {}; }
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;
  /// Packs layer 0 (and builds the JPS+ tables) now, so that solve() does not.
  void prepare(const RiskMap& risk) override;

 private:
  /// A bit grid, 1 = blocked, with a blocked border: bit (x + 64) of row y + 1.
  struct Bits {
    int w = 0, h = 0, stride = 0;  // stride: 64-bit words per row
    std::vector<std::uint64_t> words;
    void reset(int width, int height);
    void clear_bit(int x, int y) {
      const auto b = static_cast<size_t>(x + 64);
      words[static_cast<size_t>(y + 1) * static_cast<size_t>(stride) + (b >> 6)] &=
          ~(std::uint64_t{1} << (b & 63));
    }
    void flip(int x, int y) {
      const auto b = static_cast<size_t>(x + 64);
      words[static_cast<size_t>(y + 1) * static_cast<size_t>(stride) + (b >> 6)] ^=
          std::uint64_t{1} << (b & 63);
    }
    const std::uint64_t* row(int y) const {
      return words.data() + static_cast<size_t>(y + 1) * static_cast<size_t>(stride);
    }
    /// The bit of column x in a row (from row()), 0 or 1.
    static unsigned bit(const std::uint64_t* r, int x) {
      const auto b = static_cast<size_t>(x + 64);
      return static_cast<unsigned>(r[b >> 6] >> (b & 63)) & 1u;
    }
    bool blocked(int x, int y) const { return bit(row(y), x) != 0; }
    /// Whether the diagonal move from column x of row r to column x + dx of
    /// row next is barred: its target or either orthogonal neighbour
    /// blocked (tested without branches).
    static bool diagonal_blocked(const std::uint64_t* r, const std::uint64_t* next, int x, int dx) {
      return (bit(r, x + dx) | bit(next, x) | bit(next, x + dx)) != 0;
    }
  };
  struct Node {
    double g;
    std::uint32_t stamp;  // generation << 4 | direction code of the move in << 1 | closed
    std::int32_t parent;
  };
  struct Open {  // 16 bytes
    double f;
    float g;  // for the order among equal f only
    std::int32_t index;
  };

  void pack(const RiskMap& risk);  // the four bit grids from layer 0, when its revision changed
  void build_tables();
  void size_nodes();  // one node per cell of the packed grid, all unseen when new
  /// A stop of a diagonal jump: `steps` diagonal steps on (0: a wall came
  /// first), the straight jump points found there `h` and `v` steps away
  /// along the horizontal and vertical components (0: none).
  struct DiagonalStop {
    int steps, h, v;
  };
  /// The diagonal jump from (x, y) in direction (DX, DY): to the first cell
  /// whose straight jumps find a jump point.
  template <int DX, int DY>
  DiagonalStop jump_diagonal(int x, int y) const;
  /// Steps from (x, y) to the straight jump point in direction (dx, dy); 0: none.
  int jump_straight(int x, int y, int dx, int dy) const;
  /// Whether the taut path from (x, y) to (gx, gy), diagonally first and
  /// then straight, is free (no diagonal move between blocked cells).
  bool clear_ray(int x, int y, int gx, int gy) const;
  /// Whether the cells from (x, y) to (gx, gy) on one row or column are free.
  bool clear_line(int x, int y, int gx, int gy) const;
  PlanStatus search(const PlanRequest& req, const Termination& limit, const Stopwatch& clock,
                    PlanResult& out);

  bool plus_;
  AStar astar4_;  // the 4-connected case
  std::uint64_t revision_ = 0;  // of the layer 0 packed
  int width_ = 0, height_ = 0;
  Bits bits_[4];  // east: as is; west: mirrored; south: transposed; north: transposed, mirrored
  bool tables_ok_ = false;
  std::vector<std::int16_t> dist_;  // JPS+: 8 entries per cell (direction codes of moves::kDx)
  // One node per cell, in memory on huge pages where the system has them
  // (Linux, madvise): one fault per 2 MB instead of per 4 KB page.
  struct FreeNodes {
    void operator()(Node* p) const;
  };
  std::unique_ptr<Node[], FreeNodes> nodes_;
  size_t node_count_ = 0;
  std::vector<Open> heap_;
  std::uint32_t generation_ = 0;
  std::vector<int> corners_;  // path reconstruction scratch
};

}  // namespace foresight::planners
