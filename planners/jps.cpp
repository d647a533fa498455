#include "planners/jps.hpp"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <new>
#include <utility>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace foresight::planners {

namespace {

constexpr std::uint32_t kMaxGeneration = (1u << 27);
constexpr int kDx[8] = {1, 0, -1, 0, 1, -1, -1, 1};  // by direction code
constexpr int kDy[8] = {0, 1, 0, -1, 1, 1, -1, -1};

// Direction code of a unit move (dx, dy in -1, 0, 1; as moves::kDx/kDy):
// 0 right, 1 down, 2 left, 3 up, then diagonals.
constexpr int kCode[9] = {6, 3, 7, 2, 2, 0, 5, 1, 4};
inline int code(int dx, int dy) { return kCode[(dy + 1) * 3 + dx + 1]; }

inline int sign(int v) { return (v > 0) - (v < 0); }

inline double octile(int dx, int dy) {
  dx = std::abs(dx);
  dy = std::abs(dy);
  const int lo = std::min(dx, dy), hi = std::max(dx, dy);
  return (hi - lo) + kSqrt2 * lo;
}

// a before b in the open list: smaller f, then larger g (to float
// precision), then smaller index.
template <class E>
inline bool before(const E& a, const E& b) {
  if (a.f != b.f) return a.f < b.f;
  if (a.g != b.g) return a.g > b.g;
  return a.index < b.index;
}

// A 4-ary min-heap in a vector (half the levels of a binary heap, the four
// children of a node in one or two cache lines).
template <class E>
void heap_push(std::vector<E>& h, const E& e) {
  size_t i = h.size();
  h.push_back(e);
  E* const a = h.data();
  while (i > 0) {
    const size_t p = (i - 1) / 4;
    if (!before(e, a[p])) break;
    a[i] = a[p];
    i = p;
  }
  a[i] = e;
}

template <class E>
E heap_pop(std::vector<E>& h) {
  E* const a = h.data();
  const E top = a[0];
  const E last = h.back();
  h.pop_back();
  const size_t n = h.size();
  if (n == 0) return top;
  size_t i = 0;
  for (;;) {
    const size_t c = 4 * i + 1;
    if (c >= n) break;
    size_t m = c;
    const size_t end = std::min(c + 4, n);
    for (size_t k = c + 1; k < end; ++k)
      if (before(a[k], a[m])) m = k;
    if (!before(a[m], last)) break;
    a[i] = a[m];
    i = m;
  }
  a[i] = last;
  return top;
}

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
  nodes_.reset();
  node_count_ = 0;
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

void Jps::FreeNodes::operator()(Node* p) const { std::free(p); }

void Jps::size_nodes() {
  const size_t n = static_cast<size_t>(width_) * static_cast<size_t>(height_);
  if (node_count_ == n) return;
  nodes_.reset();
  node_count_ = 0;
  if (n == 0) return;
  // Stamp 0 is no generation: zeroed memory is a fresh node array.
  constexpr size_t kHuge = size_t{2} << 20;
  const size_t need = n * sizeof(Node);
  void* p = nullptr;
  if (need >= kHuge / 4) {  // from 512 KB: one 2 MB page for it
    const size_t bytes = (need + kHuge - 1) / kHuge * kHuge;
    p = std::aligned_alloc(kHuge, bytes);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (p != nullptr) madvise(p, bytes, MADV_HUGEPAGE);  // advice only: else 4 KB pages
#endif
    if (p != nullptr) std::memset(p, 0, need);
  } else {
    p = std::calloc(n, sizeof(Node));
  }
  if (p == nullptr) throw std::bad_alloc();
  nodes_.reset(static_cast<Node*>(p));
  node_count_ = n;
  generation_ = 0;
}

namespace {

// 64 bits of a bit grid's row from byte `byte` on: bit j is the row's bit
// 8 * byte + j (the grid's words being little-endian).
static_assert(std::endian::native == std::endian::little, "the bit grids are read bytewise");
inline std::uint64_t load(const unsigned char* row, size_t byte) {
  std::uint64_t v;
  std::memcpy(&v, row + byte, sizeof v);
  return v;
}

// Steps east from column x of a bit-grid row (stride: its words per row) to
// the first jump point, 0 when a wall comes first. Each block is an
// unaligned load of 64 bits from the byte holding column x on, so the
// first decides at least 56 columns after x and each further one 56 more,
// the predecessor of every column in it being in the block too. With B, U,
// D the blocked bits of the row and the rows above and below, a forced
// neighbour is a column free above (below) whose predecessor is blocked
// there, (U << 1) & ~U | (D << 1) & ~D; the first event decides.
[[gnu::always_inline]] inline int jump_row(const std::uint64_t* r, int stride, int x) {
  const auto* row = reinterpret_cast<const unsigned char*>(r);
  const auto bytes = static_cast<std::ptrdiff_t>(stride) * 8;
  const auto p = static_cast<unsigned>(x + 64);
  size_t byte = p >> 3;
  std::uint64_t mask = ~std::uint64_t{0} << ((p & 7) + 1);  // the columns after x
  for (;;) {
    const std::uint64_t bw = load(row, byte), uw = load(row - bytes, byte),
                        dw = load(row + bytes, byte);
    const std::uint64_t events = (bw | ((uw << 1) & ~uw) | ((dw << 1) & ~dw)) & mask;
    if (events) {
      const int j = __builtin_ctzll(events);
      if ((bw >> j) & 1) return 0;  // a wall: dead end
      return static_cast<int>(byte * 8) + j - 64 - x;
    }
    byte += 7;
    mask = ~std::uint64_t{0} << 8;
  }
}

// Whether columns x + 1 ... x + n of a bit-grid row are free.
inline bool clear_run(const std::uint64_t* r, int x, int n) {
  const auto* row = reinterpret_cast<const unsigned char*>(r);
  const auto p = static_cast<unsigned>(x + 64);
  size_t byte = p >> 3;
  int first = static_cast<int>(p & 7) + 1;  // bit of column x + 1 in the block
  for (;;) {
    const std::uint64_t walls = load(row, byte) >> first;
    const int span = 64 - first;  // columns decided by this block
    if (walls) return __builtin_ctzll(walls) >= n;
    if (n <= span) return true;
    n -= span;
    byte += 8;
    first = 0;
  }
}

}  // namespace

int Jps::jump_straight(int x, int y, int dx, int dy) const {
  if (dy == 0) {
    if (dx > 0) return jump_row(bits_[0].row(y), bits_[0].stride, x);
    return jump_row(bits_[1].row(y), bits_[1].stride, width_ - 1 - x);
  }
  if (dy > 0) return jump_row(bits_[2].row(x), bits_[2].stride, y);
  return jump_row(bits_[3].row(x), bits_[3].stride, height_ - 1 - y);
}

// Every per-step quantity follows the diagonal without multiplication: the
// rows of y and y + DY in bits_[0] (for the step's three cells), the row
// and column of the horizontal scan in the east or the mirrored grid, and
// those of the vertical scan in the transposed (and mirrored) grid.
template <int DX, int DY>
Jps::DiagonalStop Jps::jump_diagonal(int x, int y) const {
  const Bits& b = bits_[0];
  const Bits& hb = bits_[DX > 0 ? 0 : 1];
  const Bits& vb = bits_[DY > 0 ? 2 : 3];
  const std::ptrdiff_t down = DY * static_cast<std::ptrdiff_t>(b.stride);
  const std::ptrdiff_t across = DX * static_cast<std::ptrdiff_t>(vb.stride);
  const std::uint64_t* row = b.row(y);
  const std::uint64_t* hrow = hb.row(y);
  const std::uint64_t* vrow = vb.row(x);
  int hx = DX > 0 ? x : width_ - 1 - x;
  int vy = DY > 0 ? y : height_ - 1 - y;
  for (int steps = 1;; ++steps) {
    const std::uint64_t* const next = row + down;
    if (Bits::diagonal_blocked(row, next, x, DX)) return {0, 0, 0};
    row = next;
    x += DX;
    hrow += down;
    vrow += across;
    ++hx;
    ++vy;
    const int h = jump_row(hrow, hb.stride, hx), v = jump_row(vrow, vb.stride, vy);
    if (h | v) return {steps, h, v};
  }
}

bool Jps::clear_ray(int x, int y, int gx, int gy) const {
  const Bits& b = bits_[0];
  const int dx = sign(gx - x), dy = sign(gy - y);
  if (dx != 0 && dy != 0) {
    const std::ptrdiff_t down = dy * static_cast<std::ptrdiff_t>(b.stride);
    const std::uint64_t* row = b.row(y);
    for (int m = std::min(std::abs(gx - x), std::abs(gy - y)); m > 0; --m) {
      const std::uint64_t* const next = row + down;
      if (Bits::diagonal_blocked(row, next, x, dx)) return false;
      row = next;
      x += dx;
      y += dy;
    }
  }
  return clear_line(x, y, gx, gy);
}

bool Jps::clear_line(int x, int y, int gx, int gy) const {
  if (y == gy) {
    if (x == gx) return true;
    if (gx > x) return clear_run(bits_[0].row(y), x, gx - x);
    return clear_run(bits_[1].row(y), width_ - 1 - x, x - gx);
  }
  if (gy > y) return clear_run(bits_[2].row(x), y, gy - y);
  return clear_run(bits_[3].row(x), height_ - 1 - y, y - gy);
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
  size_nodes();
  if (++generation_ >= kMaxGeneration) {
    for (size_t i = 0; i < node_count_; ++i) nodes_[i].stamp = 0;
    generation_ = 1;
  }
  const std::uint32_t gen = generation_;
  Node* const nodes = nodes_.get();
  heap_.clear();
  const int gx = req.goal.x, gy = req.goal.y;
  const int start = req.start.y * w + req.start.x, goal = gy * w + gx;
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    return s;
  };
  const std::int16_t* const dist = dist_.data();
  auto push = [&](int index, int x, int y, double g, int parent, std::uint32_t dir) {
    Node& nd = nodes[index];
    if ((nd.stamp >> 4) == gen && ((nd.stamp & 1) || g >= nd.g)) return;
    nd = Node{g, gen << 4 | dir << 1, parent};
    if (plus_) __builtin_prefetch(dist + static_cast<size_t>(index) * 8);  // read when it is expanded
    heap_push(heap_, Open{g + octile(gx - x, gy - y), static_cast<float>(g), index});
    ++generated;
  };
  // JPS+: steps to the jump point straight ahead of (x, y) in direction
  // code c, 0 when there is none.
  auto table = [&](int x, int y, int c) -> int {
    return dist[(static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)) * 8 +
                 static_cast<size_t>(c)];
  };
  // JPS+: clear_ray() with the diagonal part from the tables (a free
  // diagonal run is the entry's distance, to a jump point or a wall).
  auto ray_plus = [&](int x, int y) {
    const int dx = sign(gx - x), dy = sign(gy - y);
    if (dx != 0 && dy != 0) {
      const int dir = code(dx, dy);
      for (int m = std::min(std::abs(gx - x), std::abs(gy - y)); m > 0;) {
        const int d = table(x, y, dir), run = d > 0 ? d : -d;
        const int step = std::min(run, m);
        if (step < m && d <= 0) return false;
        x += step * dx;
        y += step * dy;
        m -= step;
      }
    }
    return clear_line(x, y, gx, gy);
  };
  push(start, req.start.x, req.start.y, 0.0, -1, 0);
  const long long max_exp = limit.max_expansions;
  const bool timed_limit = limit.max_time_ms > 0.0;
  while (!heap_.empty()) {
    const Open e = heap_pop(heap_);
    Node& cur = nodes[e.index];
    // Stale: an index's entries differ only in g, so its least g comes first.
    if (cur.stamp & 1) continue;
    const double g = cur.g;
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
      // Each leg between jump points: its diagonal steps first, then its
      // straight ones (a straight or diagonal jump, or a straight jump point
      // generated from a diagonal one).
      PathStep* o = out.path.data();
      int t = req.t0, cx = req.start.x, cy = req.start.y;
      *o++ = {{cx, cy}, t++};
      for (size_t c = corners_.size() - 1; c-- > 0;) {
        const int i = corners_[c], x = i % w, y = i / w;
        const int sx = sign(x - cx), sy = sign(y - cy), ax = std::abs(x - cx), ay = std::abs(y - cy);
        const int diagonal = std::min(ax, ay);
        for (int m = 0; m < diagonal; ++m) {
          cx += sx;
          cy += sy;
          *o++ = {{cx, cy}, t++};
        }
        const int rx = ax > ay ? sx : 0, ry = ay > ax ? sy : 0;
        for (int m = std::max(ax, ay) - diagonal; m > 0; --m) {
          cx += rx;
          cy += ry;
          *o++ = {{cx, cy}, t++};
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
    // The directions to search from here, in a fixed order: all eight from
    // the start; else the natural and forced successors of the move in.
    int succ[8], count = 0;
    unsigned dirs = 0;
    auto add = [&](int dx, int dy) {
      const int c = code(dx, dy);
      succ[count++] = c;
      dirs |= 1u << c;
    };
    const Bits& b = bits_[0];
    if (cur.parent < 0) {
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0) add(dx, dy);
    } else {
      const auto dir = static_cast<size_t>((cur.stamp >> 1) & 7);  // of the move into this node
      const int dx = kDx[dir], dy = kDy[dir];
      if (dx != 0 && dy != 0) {
        add(dx, 0);
        add(0, dy);
        add(dx, dy);
      } else if (dy == 0) {
        add(dx, 0);
        for (int s : {-1, 1})
          if (b.blocked(x - dx, y + s) && !b.blocked(x, y + s)) {
            add(0, s);
            add(dx, s);
          }
      } else {
        add(0, dy);
        for (int s : {-1, 1})
          if (b.blocked(x + s, y - dy) && !b.blocked(x + s, y)) {
            add(s, 0);
            add(s, dy);
          }
      }
    }
    // The goal in the direction of a successor (its octant's diagonal when
    // not on a line), with the taut path to it free, is the one successor
    // needed: it costs g + h, the least of any path through here (Warthog's
    // JPS does the same). The jumps ignore the goal: one that would reach it
    // follows this same path from some expanded node.
    if (const int c = code(sign(gx - x), sign(gy - y)); ((dirs >> c) & 1) && (plus_ ? ray_plus(x, y) : clear_ray(x, y, gx, gy))) {
      push(goal, gx, gy, g + octile(gx - x, gy - y), e.index, static_cast<std::uint32_t>(c));
      continue;
    }
    // Intercardinal pruning (header): the diagonal jump points are not put
    // on the open list; the straight jump points found from each are
    // generated at once, as successors of this node at their octile
    // distance, and the scan goes on along the diagonal. The next diagonal
    // stop comes from the tables (JPS+) or from jump_diagonal.
    auto scan_plus = [&](int dx, int dy) {
      const int dir = code(dx, dy), ch = code(dx, 0), cv = code(0, dy);
      int cx = x, cy = y, k = 0;  // k diagonal steps from (x, y)
      for (;;) {
        const int d = table(cx, cy, dir);
        if (d <= 0) return;
        k += d;
        cx += d * dx;
        cy += d * dy;
        const double gk = g + kSqrt2 * k;
        const int h = table(cx, cy, ch), v = table(cx, cy, cv);
        if (h > 0) push(cy * w + cx + h * dx, cx + h * dx, cy, gk + h, e.index, static_cast<std::uint32_t>(ch));
        if (v > 0) push((cy + v * dy) * w + cx, cx, cy + v * dy, gk + v, e.index, static_cast<std::uint32_t>(cv));
      }
    };
    auto scan_online = [&](int dx, int dy) {
      int cx = x, cy = y, k = 0;
      for (;;) {
        DiagonalStop s{};
        switch (code(dx, dy)) {
          case 4: s = jump_diagonal<1, 1>(cx, cy); break;
          case 5: s = jump_diagonal<-1, 1>(cx, cy); break;
          case 6: s = jump_diagonal<-1, -1>(cx, cy); break;
          default: s = jump_diagonal<1, -1>(cx, cy); break;
        }
        if (s.steps == 0) return;
        k += s.steps;
        cx += s.steps * dx;
        cy += s.steps * dy;
        const double gk = g + kSqrt2 * k;
        if (s.h > 0) push(cy * w + cx + s.h * dx, cx + s.h * dx, cy, gk + s.h, e.index, static_cast<std::uint32_t>(code(dx, 0)));
        if (s.v > 0) push((cy + s.v * dy) * w + cx, cx, cy + s.v * dy, gk + s.v, e.index, static_cast<std::uint32_t>(code(0, dy)));
      }
    };
    for (int i = 0; i < count; ++i) {
      const int c = succ[i], dx = kDx[c], dy = kDy[c];
      if (dx != 0 && dy != 0) {
        if (plus_)
          scan_plus(dx, dy);
        else
          scan_online(dx, dy);
        continue;
      }
      const int steps = plus_ ? table(x, y, c) : jump_straight(x, y, dx, dy);
      if (steps <= 0) continue;
      push(e.index + steps * (dy * w + dx), x + steps * dx, y + steps * dy, g + steps, e.index,
           static_cast<std::uint32_t>(c));
    }
  }
  return done(PlanStatus::no_path);
}

}  // namespace foresight::planners
