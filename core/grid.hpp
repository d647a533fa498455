// Cells, moves and the static occupancy grid (docs/architecture.md).
//
// Cell (x, y): x is the column 0..W-1, y the row 0..H-1, (0, 0) top-left as
// in MovingAI files. A continuous position p lies in cell
// (round(p.x), round(p.y)): cell centres are the integers. Cells are stored
// row-major in flat arrays, index = y * W + x.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace foresight {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

struct Cell {
  int x = 0;
  int y = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

/// The cell that contains a continuous position (round half up, as floor(p + 0.5)).
inline Cell cell_of(const Vec2& p) {
  return {static_cast<int>(std::floor(p.x() + 0.5)), static_cast<int>(std::floor(p.y() + 0.5))};
}

/// 4-connected: straight moves only. 8-connected: diagonals too, never cutting a corner.
enum class Connectivity : int { four = 4, eight = 8 };

inline constexpr double kSqrt2 = 1.4142135623730951;

/// The largest grid a world or map file may have: 2^24 cells (4096 x 4096).
/// The planners keep tens of bytes per cell and the timed risk models a
/// cell per obstacle and tick, so beyond this a run needs gigabytes
/// (docs/reliability.md); readers and world checks refuse it with a message.
inline constexpr long long kMaxCells = 1ll << 24;

/// A W x H grid of static obstacles, row-major, 1 = blocked.
class Grid {
 public:
  Grid() = default;
  Grid(int width, int height, Connectivity conn = Connectivity::four)
      : width_(width), height_(height), conn_(conn),
        blocked_(static_cast<size_t>(width) * static_cast<size_t>(height), 0) {}

  int width() const { return width_; }
  int height() const { return height_; }
  int size() const { return width_ * height_; }
  Connectivity connectivity() const { return conn_; }
  void set_connectivity(Connectivity c) { conn_ = c; }

  bool in_bounds(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  bool in_bounds(Cell c) const { return in_bounds(c.x, c.y); }
  int index(int x, int y) const { return y * width_ + x; }
  int index(Cell c) const { return index(c.x, c.y); }
  Cell cell(int index) const { return {index % width_, index / width_}; }

  bool blocked(int index) const { return blocked_[static_cast<size_t>(index)] != 0; }
  bool blocked(Cell c) const { return blocked(index(c)); }
  bool free(Cell c) const { return in_bounds(c) && !blocked(c); }
  void set_blocked(Cell c, bool b) { blocked_[static_cast<size_t>(index(c))] = b ? 1 : 0; }

  const std::vector<std::uint8_t>& data() const { return blocked_; }
  int count_blocked() const {
    int n = 0;
    for (auto b : blocked_) n += b;
    return n;
  }

 private:
  int width_ = 0;
  int height_ = 0;
  Connectivity conn_ = Connectivity::four;
  std::vector<std::uint8_t> blocked_;
};

/// Cost of a single move between neighbouring cells (1 straight, sqrt 2 diagonal).
inline double move_cost(Cell a, Cell b) { return (a.x != b.x && a.y != b.y) ? kSqrt2 : 1.0; }

}  // namespace foresight
