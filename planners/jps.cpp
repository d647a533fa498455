#include "planners/jps.hpp"

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <utility>

namespace foresight::planners {

namespace {

constexpr int kFar = INT_MAX;  // "the goal is not on this line"
constexpr std::uint32_t kMaxGeneration = (1u << 27);
constexpr int kDx[8] = {1, 0, -1, 0, 1, -1, -1, 1};  // by direction code
constexpr int kDy[8] = {0, 1, 0, -1, 1, 1, -1, -1};

// Direction code of a move (as moves::kDx/kDy): 0 right, 1 down, 2 left, 3 up, then diagonals.
inline int code(int dx, int dy) {
  if (dy == 0) return dx > 0 ? 0 : 2;
  if (dx == 0) return dy > 0 ? 1 : 3;
  if (dy > 0) return dx > 0 ? 4 : 5;
  return dx < 0 ? 6 : 7;
}

inline int sign(int v) { return (v > 0) - (v < 0); }

inline double octile(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  const int lo = std::min(dx, dy), hi = std::max(dx, dy);
  return (hi - lo) + kSqrt2 * lo;
}

struct Later {  // heap order: smaller f, then larger g, then smaller index first
  template <class E>
  bool operator()(const E& a, const E& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    return a.index > b.index;
  }
};

}  // namespace

void Jps::Bits::reset(int width, int height) {
  w = width;
  h = height;
  stride = ((width + 64) >> 6) + 2;
  words.assign(static_cast<size_t>(stride) * static_cast<size_t>(height + 2), ~std::uint64_t{0});
}

void Jps::clear() {
  astar4_.clear();
  revision_ = 0;
  width_ = height_ = 0;
  for (auto& b : bits_) b = Bits{};
  tables_ok_ = false;
  dist_.clear();
  nodes_.clear();
  heap_.clear();
  generation_ = 0;
}

void Jps::pack(const RiskMap& risk) {
  const Grid& grid = risk.grid();
  const int w = grid.width(), h = grid.height();
  if (risk.revision() == revision_ && w == width_ && h == height_) return;
  const bool same_size = w == width_ && h == height_;
  std::vector<std::uint64_t> before;
  if (tables_ok_ && same_size) before.swap(bits_[0].words);
  bits_[0].reset(w, h);
  bits_[1].reset(w, h);
  bits_[2].reset(h, w);
  bits_[3].reset(h, w);
  const std::uint8_t* layer = risk.layer(0);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* row = layer + static_cast<size_t>(y) * static_cast<size_t>(w);
    for (int x = 0; x < w; ++x) {
      if (row[x]) continue;
      bits_[0].clear_bit(x, y);
      bits_[1].clear_bit(w - 1 - x, y);
      bits_[2].clear_bit(y, x);
      bits_[3].clear_bit(h - 1 - y, x);
    }
  }
  if (!same_size || before != bits_[0].words) tables_ok_ = false;
  revision_ = risk.revision();
  width_ = w;
  height_ = h;
}

void Jps::prepare(const RiskMap& risk) {
  if (risk.grid().connectivity() != Connectivity::eight) return;
  pack(risk);
  if (plus_ && !tables_ok_) build_tables();
}

// Inlined into the diagonal scan, which calls it twice a step (GCC kept it
// a call: 2-6 % of the queries' time on AR0011SR and Berlin_1_256).
[[gnu::always_inline]] inline int Jps::jump_east(const Bits& b, int x, int y, int goal_x) {
  const std::uint64_t* r = b.row(y);
  const std::uint64_t* u = r - b.stride;
  const std::uint64_t* d = r + b.stride;
  // Whole words from the one holding column x (bit = column + 64); the
  // columns up to x are masked off in the first. A forced neighbour is a
  // column free above (below) whose predecessor is blocked there: the
  // predecessor of a word's bit 0 is the previous word's bit 63 (cu, cd).
  const auto first = static_cast<unsigned>(x + 64);
  size_t k = first >> 6;
  const unsigned s = first & 63;
  std::uint64_t mask = (~std::uint64_t{0} << s) << 1;  // the columns after x (none when s is 63)
  std::uint64_t cu = 0, cd = 0;
  for (;; ++k) {
    const std::uint64_t bw = r[k], uw = u[k], dw = d[k];
    const std::uint64_t events = (bw | (((uw << 1) | cu) & ~uw) | (((dw << 1) | cd) & ~dw)) & mask;
    const int base = static_cast<int>(k * 64) - 64;  // the column of bit 0
    if (events) {
      const int j = __builtin_ctzll(events);
      const int col = base + j;
      if ((bw >> j) & 1) return goal_x < col ? goal_x : -1;  // a wall: dead end
      return goal_x <= col ? goal_x : col;                   // a forced neighbour
    }
    if (goal_x <= base + 63) return goal_x;
    cu = uw >> 63;
    cd = dw >> 63;
    mask = ~std::uint64_t{0};
  }
}

[[gnu::always_inline]] inline int Jps::jump_straight(int x, int y, int dx, int dy, int gx, int gy) const {
  const int w = width_, h = height_;
  if (dy == 0) {
    if (dx > 0) {
      const int c = jump_east(bits_[0], x, y, gy == y && gx > x ? gx : kFar);
      return c < 0 ? 0 : c - x;
    }
    const int xm = w - 1 - x;
    const int c = jump_east(bits_[1], xm, y, gy == y && gx < x ? w - 1 - gx : kFar);
    return c < 0 ? 0 : c - xm;
  }
  if (dy > 0) {
    const int c = jump_east(bits_[2], y, x, gx == x && gy > y ? gy : kFar);
    return c < 0 ? 0 : c - y;
  }
  const int ym = h - 1 - y;
  const int c = jump_east(bits_[3], ym, x, gx == x && gy < y ? h - 1 - gy : kFar);
  return c < 0 ? 0 : c - ym;
}

int Jps::jump_diagonal(int x, int y, int dx, int dy, int gx, int gy) const {
  const Bits& b = bits_[0];
  // The step's three cells from the rows of y and y + dy, followed down the
  // diagonal (no multiplication per step), tested without branches.
  const std::ptrdiff_t down = dy * static_cast<std::ptrdiff_t>(b.stride);
  const std::uint64_t* row = b.row(y);
  for (int steps = 1;; ++steps) {
    const int nx = x + dx, ny = y + dy;
    const std::uint64_t* const next = row + down;
    if (Bits::bit(row, nx) | Bits::bit(next, x) | Bits::bit(next, nx)) return 0;
    row = next;
    x = nx;
    y = ny;
    if ((x == gx && y == gy) || jump_straight(x, y, dx, 0, gx, gy) > 0 ||
        jump_straight(x, y, 0, dy, gx, gy) > 0)
      return steps;
  }
}

void Jps::build_tables() {
  const int w = width_, h = height_;
  const Bits& b = bits_[0];
  dist_.assign(static_cast<size_t>(w) * static_cast<size_t>(h) * 8, 0);
  auto at = [&](int x, int y, int c) -> std::int16_t& {
    return dist_[(static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)) * 8 +
                 static_cast<size_t>(c)];
  };
  auto next = [](int dn) { return static_cast<std::int16_t>(dn > 0 ? dn + 1 : dn - 1); };
  // Straight: the entry of (x, y) follows from the cell ahead.
  for (int dx : {1, -1}) {
    const int c = code(dx, 0);
    for (int y = 0; y < h; ++y)
      for (int x = dx > 0 ? w - 1 : 0; dx > 0 ? x >= 0 : x < w; x -= dx) {
        const int nx = x + dx;
        if (b.blocked(nx, y)) continue;  // 0
        const bool forced = (b.blocked(nx - dx, y - 1) && !b.blocked(nx, y - 1)) ||
                            (b.blocked(nx - dx, y + 1) && !b.blocked(nx, y + 1));
        at(x, y, c) = forced ? std::int16_t{1} : next(at(nx, y, c));
      }
  }
  for (int dy : {1, -1}) {
    const int c = code(0, dy);
    for (int y = dy > 0 ? h - 1 : 0; dy > 0 ? y >= 0 : y < h; y -= dy)
      for (int x = 0; x < w; ++x) {
        const int ny = y + dy;
        if (b.blocked(x, ny)) continue;
        const bool forced = (b.blocked(x - 1, ny - dy) && !b.blocked(x - 1, ny)) ||
                            (b.blocked(x + 1, ny - dy) && !b.blocked(x + 1, ny));
        at(x, y, c) = forced ? std::int16_t{1} : next(at(x, ny, c));
      }
  }
  // Diagonal: the row ahead is done before this one.
  for (int dy : {1, -1})
    for (int dx : {1, -1}) {
      const int c = code(dx, dy), ch = code(dx, 0), cv = code(0, dy);
      for (int y = dy > 0 ? h - 1 : 0; dy > 0 ? y >= 0 : y < h; y -= dy)
        for (int x = 0; x < w; ++x) {
          const int nx = x + dx, ny = y + dy;
          if (b.blocked(nx, y) || b.blocked(x, ny) || b.blocked(nx, ny)) continue;
          at(x, y, c) = at(nx, ny, ch) > 0 || at(nx, ny, cv) > 0 ? std::int16_t{1}
                                                                 : next(at(nx, ny, c));
        }
    }
  tables_ok_ = true;
}

void Jps::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                PlanResult& out) {
  const Grid& grid = risk.grid();
  if (grid.connectivity() != Connectivity::eight) return astar4_.solve(req, risk, limit, out);
  Stopwatch clock;
  auto finish = [&](PlanStatus s) {
    out.status = s;
    out.stats.time_ms = clock.elapsed_ms();
  };
  if (const auto s = screen_request(req, grid, out)) return finish(*s);
  pack(risk);
  // A start on a dynamic cell: free its bit for this query (and jump online,
  // the tables being those of the map without it).
  const bool start_blocked = risk.blocked(grid.index(req.start), 0);
  auto flip_start = [&]() {
    const int x = req.start.x, y = req.start.y;
    bits_[0].flip(x, y);
    bits_[1].flip(width_ - 1 - x, y);
    bits_[2].flip(y, x);
    bits_[3].flip(height_ - 1 - y, x);
  };
  if (start_blocked) flip_start();
  // int16 distances: JPS+ only while every line fits.
  const bool use_tables = plus_ && !start_blocked && std::max(width_, height_) < 32000;
  if (use_tables && !tables_ok_) build_tables();
  const bool saved = plus_;
  plus_ = use_tables;
  const PlanStatus st = search(req, limit, clock, out);
  plus_ = saved;
  if (start_blocked) flip_start();
  finish(st);
}

PlanStatus Jps::search(const PlanRequest& req, const Termination& limit, const Stopwatch& clock,
                       PlanResult& out) {
  const int w = width_;
  const size_t n = static_cast<size_t>(w) * static_cast<size_t>(height_);
  if (nodes_.size() != n) {
    nodes_.assign(n, Node{0.0, 0, -1});
    generation_ = 0;
  }
  if (++generation_ >= kMaxGeneration) {
    for (auto& nd : nodes_) nd.stamp = 0;
    generation_ = 1;
  }
  const std::uint32_t gen = generation_;
  Node* const nodes = nodes_.data();
  heap_.clear();
  const int gx = req.goal.x, gy = req.goal.y;
  const int start = req.start.y * w + req.start.x, goal = gy * w + gx;
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    return s;
  };
  auto push = [&](int index, int x, int y, double g, int parent, std::uint32_t dir) {
    Node& nd = nodes[index];
    if ((nd.stamp >> 4) == gen && ((nd.stamp & 1) || g >= nd.g)) return;
    nd = Node{g, gen << 4 | dir << 1, parent};
    heap_.push_back({g + octile(gx - x, gy - y), g, index});
    std::push_heap(heap_.begin(), heap_.end(), Later{});
    ++generated;
  };
  // The successor of (x, y) in direction (dx, dy): the number of steps to
  // it, 0 when there is none.
  // The jump point (or the goal) straight ahead of (x, y) in direction
  // (dx, dy), as the number of steps to it; 0 when there is none.
  auto straight = [&](int x, int y, int dx, int dy) -> int {
    if (!plus_) return jump_straight(x, y, dx, dy, gx, gy);
    const int d = dist_[(static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)) * 8 +
                        static_cast<size_t>(code(dx, dy))];
    const int ahead = dy == 0 ? (gy == y ? (gx - x) * dx : 0) : (gx == x ? (gy - y) * dy : 0);
    if (ahead > 0 && ahead <= std::abs(d)) return ahead;  // the goal
    return d > 0 ? d : 0;
  };
  push(start, req.start.x, req.start.y, 0.0, -1, 0);
  const long long max_exp = limit.max_expansions;
  const bool timed_limit = limit.max_time_ms > 0.0;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), Later{});
    const Open e = heap_.back();
    heap_.pop_back();
    Node& cur = nodes[e.index];
    if ((cur.stamp & 1) || e.g > cur.g) continue;  // stale
    if (e.index == goal) {
      corners_.clear();
      size_t steps = 0;
      for (int i = goal; i >= 0; i = nodes[i].parent) {
        if (!corners_.empty()) {
          const int j = corners_.back();
          steps += static_cast<size_t>(std::max(std::abs(j % w - i % w), std::abs(j / w - i / w)));
        }
        corners_.push_back(i);
      }
      out.path.resize(steps + 1);
      size_t k = 0;
      for (size_t c = corners_.size(); c-- > 0;) {
        const int i = corners_[c];
        int x = i % w, y = i / w;
        if (c + 1 == corners_.size()) {
          out.path[k] = {{x, y}, req.t0 + static_cast<int>(k)};
          ++k;
          continue;
        }
        // Diagonally first, then straight: a straight or diagonal jump, or
        // (JPS+) a straight jump point generated from a diagonal one.
        const int p = corners_[c + 1];
        for (int cx = p % w, cy = p / w; cx != x || cy != y;) {
          cx += sign(x - cx);
          cy += sign(y - cy);
          out.path[k] = {{cx, cy}, req.t0 + static_cast<int>(k)};
          ++k;
        }
      }
      out.cost = cur.g;
      return done(PlanStatus::found);
    }
    if (max_exp > 0 && expansions >= max_exp) return done(PlanStatus::limit_reached);
    if (timed_limit && (expansions & 255) == 0 && clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    cur.stamp |= 1;
    ++expansions;
    const int x = e.index % w, y = e.index / w;
    // Intercardinal pruning (header): the diagonal jump points are not put
    // on the open list; the straight jump points (and the goal) found from
    // each are generated at once, as successors of this node at their
    // octile distance, and the scan goes on along the diagonal. The next
    // diagonal stop comes from the tables (JPS+; a goal in the quadrant ends
    // the scan at its target jump point, pushed as a diagonal node) or from
    // jump_diagonal, which stops where a straight jump finds a jump point or
    // the goal.
    auto scan_diagonal = [&](int dx, int dy) {
      const auto dir = static_cast<std::uint32_t>(code(dx, dy));
      int cx = x, cy = y, k = 0;  // k diagonal steps from (x, y)
      for (;;) {
        int d;
        if (plus_) {
          d = dist_[(static_cast<size_t>(cy) * static_cast<size_t>(w) + static_cast<size_t>(cx)) * 8 + dir];
          if ((gx - cx) * dx > 0 && (gy - cy) * dy > 0) {
            const int m = std::min(std::abs(gx - cx), std::abs(gy - cy));
            if (m <= std::abs(d)) {
              push(e.index + (k + m) * (dy * w + dx), cx + m * dx, cy + m * dy, e.g + kSqrt2 * (k + m), e.index, dir);
              return;
            }
          }
        } else {
          d = jump_diagonal(cx, cy, dx, dy, gx, gy);
        }
        if (d <= 0) return;
        k += d;
        cx += d * dx;
        cy += d * dy;
        if (cx == gx && cy == gy) {  // online only: JPS+ found it as a target above
          push(goal, cx, cy, e.g + kSqrt2 * k, e.index, dir);
          return;
        }
        for (const auto& [sx, sy] : {std::pair{dx, 0}, std::pair{0, dy}}) {
          const int steps = straight(cx, cy, sx, sy);
          if (steps == 0) continue;
          const int tx = cx + steps * sx, ty = cy + steps * sy;
          push(ty * w + tx, tx, ty, e.g + kSqrt2 * k + steps, e.index, static_cast<std::uint32_t>(code(sx, sy)));
        }
      }
    };
    auto go = [&](int dx, int dy) {
      if (dx != 0 && dy != 0) return scan_diagonal(dx, dy);
      const int steps = straight(x, y, dx, dy);
      if (steps == 0) return;
      push(e.index + steps * (dy * w + dx), x + steps * dx, y + steps * dy, e.g + steps, e.index,
           static_cast<std::uint32_t>(code(dx, dy)));
    };
    const Bits& b = bits_[0];
    if (cur.parent < 0) {
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0) go(dx, dy);
      continue;
    }
    const auto dir = static_cast<size_t>((cur.stamp >> 1) & 7);  // of the move into this node
    const int dx = kDx[dir], dy = kDy[dir];
    if (dx != 0 && dy != 0) {
      go(dx, 0);
      go(0, dy);
      go(dx, dy);
    } else if (dy == 0) {
      go(dx, 0);
      for (int s : {-1, 1})
        if (b.blocked(x - dx, y + s) && !b.blocked(x, y + s)) {
          go(0, s);
          go(dx, s);
        }
    } else {
      go(0, dy);
      for (int s : {-1, 1})
        if (b.blocked(x + s, y - dy) && !b.blocked(x + s, y)) {
          go(s, 0);
          go(s, dy);
        }
    }
  }
  return done(PlanStatus::no_path);
}

}  // namespace foresight::planners
