// Moves on the grid shared by the time-aware and incremental planners
// (space-time A*, SIPP, D* Lite): the neighbour table, the corner rule,
// the heuristics and the timed searches' open list (docs/planners.md).
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "core/grid.hpp"

namespace foresight::planners::moves {

// Direction codes: 0 right, 1 down, 2 left, 3 up, then the diagonals.
inline constexpr int kDx[8] = {1, 0, -1, 0, 1, -1, -1, 1};
inline constexpr int kDy[8] = {0, 1, 0, -1, 1, 1, -1, -1};

/// Number of move directions: 4 or 8.
inline int count(const Grid& g) { return g.connectivity() == Connectivity::eight ? 8 : 4; }

/// Whether move m from (x, y) stays on the grid and, for a diagonal, cuts no
/// corner: both orthogonal neighbours free of static cells (as A* does).
/// The target cell's own occupancy is not checked here.
inline bool geometric(const Grid& g, int x, int y, int m) {
  const int nx = x + kDx[m], ny = y + kDy[m];
  if (!g.in_bounds(nx, ny)) return false;
  if (m < 4) return true;
  return !g.blocked(g.index(nx, y)) && !g.blocked(g.index(x, ny));
}

/// floor(index / width) for 0 <= index < cells, exact: (index * magic) >>
/// shift, a multiplication instead of a division (Granlund & Montgomery,
/// "Division by Invariant Integers using Multiplication", PLDI 1994).
struct RowOf {
  std::uint64_t magic = 1;
  int shift = 0;
  /// The smallest shift with cells * width <= 2^shift, and magic =
  /// floor(2^shift / width) + 1: for every index < cells, index * magic /
  /// 2^shift exceeds index / width by less than 1 / width, so its floor is
  /// the row (and the product fits in 64 bits).
  static RowOf of(int width, int cells) {
    const auto w = static_cast<std::uint64_t>(width), n = static_cast<std::uint64_t>(cells);
    int shift = 0;
    while ((std::uint64_t{1} << shift) < n * w) ++shift;
    return {(std::uint64_t{1} << shift) / w + 1, shift};
  }
  int operator()(int index) const {
    return static_cast<int>((static_cast<std::uint64_t>(index) * magic) >> shift);
  }
};

/// Length of move m: 1 straight, sqrt 2 diagonal.
inline double length(int m) { return m < 4 ? 1.0 : kSqrt2; }

/// Fewest moves (ticks) between two cells: Manhattan (4) or Chebyshev (8).
inline int ticks(Cell a, Cell b, Connectivity c) {
  const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  return c == Connectivity::eight ? std::max(dx, dy) : dx + dy;
}

/// Shortest length between two cells on an empty grid: Manhattan (4) or octile (8).
inline double distance(Cell a, Cell b, Connectivity c) {
  const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  if (c != Connectivity::eight) return dx + dy;
  const int lo = std::min(dx, dy), hi = std::max(dx, dy);
  return (hi - lo) + kSqrt2 * lo;
}

/// Lower bound on the cost (length + wait_cost per tick waited) from a cell
/// at `d` = distance() from the goal when at least `r` more ticks must pass
/// before the goal may be entered: every tick costs at least w1 =
/// min(wait_cost, 1), so cost >= max(d, d + w1 (r - d)). Consistent: d obeys
/// the triangle inequality and one tick (a move of length >= 1 or a wait)
/// lowers w1 r + (1 - w1) d by at most its own cost.
inline double timed_bound(double d, int r, double w1) {
  return r > d ? d + w1 * (r - d) : d;
}

/// An open-list entry of the timed searches (space-time A*, SIPP): smaller
/// f first, then larger g, then the smaller node id.
struct Entry {
  double f;
  double g;
  std::uint32_t node;
};
/// Heap order for std::push_heap / pop_heap (a min-heap on (f, -g, node)); a
/// function object, so that the heap's calls are inlined (a function
/// pointer was not: 13 % of SIPP's profile).
struct Later {
  bool operator()(const Entry& a, const Entry& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    return a.node > b.node;
  }
};
inline constexpr Later later{};

/// The open list of the timed searches: a binary heap in `later` order, with
/// one entry held beside it, the best pushed since the last pop. pop() takes
/// the held entry when it comes before the heap's top, with no heap
/// operation; otherwise it pushes it and pops the heap. Either way the pops
/// come out in exactly the order of the heap alone (ties cannot arise: node
/// ids differ), so a search's expansions do not change. It pays where a
/// search runs along a line of equal f with growing g, taking the child it
/// just made (ties to the larger g): that child skips the heap. Capacity is
/// kept by clear().
class OpenList {
 public:
  void clear() {
    heap_.clear();
    held_ = false;
  }
  bool empty() const { return !held_ && heap_.empty(); }
  void push(const Entry& e) {
    if (!held_) {
      best_ = e;
      held_ = true;
    } else if (later(best_, e)) {  // e comes first: hold it instead
      heap_.push_back(best_);
      std::push_heap(heap_.begin(), heap_.end(), later);
      best_ = e;
    } else {
      heap_.push_back(e);
      std::push_heap(heap_.begin(), heap_.end(), later);
    }
  }
  Entry pop() {
    if (held_) {
      held_ = false;
      if (heap_.empty() || later(heap_.front(), best_)) return best_;
      heap_.push_back(best_);
      std::push_heap(heap_.begin(), heap_.end(), later);
    }
    std::pop_heap(heap_.begin(), heap_.end(), later);
    const Entry e = heap_.back();
    heap_.pop_back();
    return e;
  }

 private:
  std::vector<Entry> heap_;
  Entry best_{};
  bool held_ = false;
};

}  // namespace foresight::planners::moves
