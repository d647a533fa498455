#include "planners/astar.hpp"

#include <algorithm>
#include <cstdlib>

namespace foresight::planners {

const char* status_name(PlanStatus s) {
  switch (s) {
    case PlanStatus::found: return "found";
    case PlanStatus::no_path: return "no_path";
    case PlanStatus::invalid_start: return "invalid_start";
    case PlanStatus::invalid_goal: return "invalid_goal";
    case PlanStatus::limit_reached: return "limit_reached";
  }
  return "?";
}

namespace {

// Moves by direction code: 0 right, 1 down, 2 left, 3 up, then the diagonals.
constexpr int kDx[8] = {1, 0, -1, 0, 1, -1, -1, 1};
constexpr int kDy[8] = {0, 1, 0, -1, 1, 1, -1, -1};

constexpr std::uint64_t kLow32 = 0xFFFFFFFFull;

constexpr size_t kArity = 4;  // of the 8-connected heap

// 4-connected open entry: g << 32 | ~index; ascending order = (g, -index).
inline std::uint64_t key4(std::uint32_t g, int index) {
  return (static_cast<std::uint64_t>(g) << 32) | (~static_cast<std::uint32_t>(index));
}

}  // namespace

void AStar::clear() {
  cost_search_.clear();
  nodes4_.clear();
  level_.clear();
  next_.clear();
  table_.clear();
  chunks_.clear();
  heap_.clear();
  stack_.clear();
  pool_.clear();
  used_ = heap_size_ = 0;
  width_ = cells_ = tiles_w_ = tiles_h_ = 0;
  box_x1_ = box_y1_ = -1;
  box_x0_ = box_y0_ = box_w_ = 0;
  box_off_ = 0;
  generation_ = 0;
}

std::uint32_t AStar::next_generation() {
  if (generation_ >= kMaxGeneration) {  // stamps would become ambiguous: clear once
    for (auto& t : nodes4_) t = 0;
    generation_ = 0;
  }
  return ++generation_;
}

void AStar::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                  PlanResult& out) {
  if (risk.has_cost()) return cost_search_.solve(req, risk, limit, out);  // planners/cost_astar.hpp
  Stopwatch clock;
  const Grid& grid = risk.grid();
  auto finish = [&](PlanStatus s) {
    out.status = s;
    out.stats.time_ms = clock.elapsed_ms();
  };
  if (const auto s = screen_request(req, grid, out)) return finish(*s);

  if (grid.width() != width_ || grid.size() != cells_) {  // new size: forget all memory
    width_ = grid.width();
    cells_ = grid.size();
    nodes4_.clear();
    level_.clear();
    next_.clear();  // the 8-connected blocks leave the table at the next solve8()
    generation_ = 0;
    row_of_ = RowOf::of(width_, cells_);
  }
  finish(grid.connectivity() == Connectivity::eight ? solve8(req, risk, limit, clock, out)
                                                    : solve4(req, risk, limit, clock, out));
}

PlanStatus AStar::solve4(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                         const Stopwatch& clock, PlanResult& out) {
  const Grid& grid = risk.grid();
  const int w = grid.width(), hgt = grid.height(), n = grid.size();
  if (nodes4_.size() != static_cast<size_t>(n)) {
    nodes4_.assign(static_cast<size_t>(n), 0);
    level_.assign(static_cast<size_t>(n), 0);
    next_.assign(static_cast<size_t>(n), 0);
  }
  const std::uint32_t gen = next_generation();
  const std::uint64_t open = static_cast<std::uint64_t>(gen << 4) << 32;  // tag of an open node, g = 0
  Node4* const nodes = nodes4_.data();
  std::uint64_t* level = level_.data();
  std::uint64_t* next = next_.data();
  size_t nl = 0, nn = 0;  // entries in level and next

  const int gx = req.goal.x, gy = req.goal.y;
  const int s = grid.index(req.start), goal = grid.index(req.goal);
  nodes[s] = open;
  level[nl++] = key4(0, s);
  const RowOf row_of = row_of_;
  const long long max_exp = limit.max_expansions;
  const bool timed_limit = limit.max_time_ms > 0.0;
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus st) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    return st;
  };

  for (;;) {
    if (nl == 0) {  // f = F exhausted: F + 2 becomes the level
      if (nn == 0) return done(PlanStatus::no_path);
      std::sort(next, next + nn);
      std::swap(level, next);
      nl = nn;
      nn = 0;
    }
    const std::uint64_t e = level[--nl];
    const int i = static_cast<int>(~static_cast<std::uint32_t>(e));
    const auto g = static_cast<std::uint32_t>(e >> 32);
    const Node4 cur = nodes[i];
    if (((cur >> 32) & kClosed) || static_cast<std::uint32_t>(cur) != g) continue;  // stale
    if (i == goal) {
      out.path.resize(static_cast<size_t>(g) + 1);
      int ci = goal, cx = gx, cy = gy;
      for (auto k = static_cast<int>(g);; --k) {
        out.path[static_cast<size_t>(k)] = {{cx, cy}, req.t0 + k};
        if (k == 0) break;
        const auto d = static_cast<int>((nodes[ci] >> 32) & 7);
        cx -= kDx[d];
        cy -= kDy[d];
        ci -= kDy[d] * w + kDx[d];
      }
      out.cost = static_cast<double>(g);
      return done(PlanStatus::found);
    }
    if (max_exp > 0 && expansions >= max_exp) return done(PlanStatus::limit_reached);
    if (timed_limit && (expansions & 1023) == 0 && clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    nodes[i] = cur | (static_cast<std::uint64_t>(kClosed) << 32);
    ++expansions;

    const int y = row_of(i), x = i - y * w;
    const std::uint32_t ng = g + 1;
    const int depth = static_cast<int>(ng);
    const std::uint64_t gkey = static_cast<std::uint64_t>(ng) << 32;
    // A successor towards the goal on its axis keeps f (goes to the level),
    // one away from it has f + 2 (goes to next).
    auto relax = [&](int ni, std::uint64_t dir, bool toward) {
      if (risk.blocked(ni, depth)) return;
      const Node4 nb = nodes[ni];
      if ((nb >> 36) == gen && (((nb >> 32) & kClosed) || static_cast<std::uint32_t>(nb) <= ng))
        return;
      nodes[ni] = open | (dir << 32) | ng;
      const std::uint64_t k = gkey | (~static_cast<std::uint32_t>(ni));
      if (toward) level[nl++] = k;
      else next[nn++] = k;
      ++generated;
    };
    // Decreasing index order, so the level stays sorted.
    if (y + 1 < hgt) relax(i + w, 1, y < gy);
    if (x + 1 < w) relax(i + 1, 0, x < gx);
    if (x > 0) relax(i - 1, 2, x > gx);
    if (y > 0) relax(i - w, 3, y > gy);
  }
}

void AStar::heap_push(const Entry8& e) {
  if (heap_size_ == heap_.size()) heap_.push_back(e);  // grows with the search
  Entry8* const h = heap_.data();
  size_t i = heap_size_++;
  while (i > 0) {
    const size_t parent = (i - 1) / kArity;
    if (!before(e, h[parent])) break;
    h[i] = h[parent];
    i = parent;
  }
  h[i] = e;
}

void AStar::sift_down(size_t i, const Entry8& e) {
  Entry8* const h = heap_.data();
  const size_t n = heap_size_;
  for (;;) {
    const size_t first = kArity * i + 1;
    if (first >= n) break;
    size_t c = first;
    if (first + kArity <= n) {  // all four children: the smallest without branches
      static_assert(kArity == 4);
      const size_t a = first + before(h[first + 1], h[first]);
      const size_t b = first + 2 + before(h[first + 3], h[first + 2]);
      c = a ^ ((a ^ b) & (size_t{0} - before(h[b], h[a])));
    } else {
      for (size_t k = first + 1; k < n; ++k)
        if (before(h[k], h[c])) c = k;
    }
    if (!before(h[c], e)) break;
    h[i] = h[c];
    i = c;
  }
  h[i] = e;
}

AStar::Entry8 AStar::heap_pop() {
  const Entry8 top = heap_[0];
  if (--heap_size_ > 0) sift_down(0, Entry8(heap_[heap_size_]));
  return top;
}

void AStar::lay_blocks(bool present) {
  for (size_t k = 0; k < used_; ++k) {
    Block* const b = block(k);
    table_[static_cast<size_t>(b->ty * box_w_ + b->tx - box_off_)] = present ? b : nullptr;
  }
}

void AStar::set_box(int x0, int y0, int x1, int y1) {
  lay_blocks(false);
  box_x0_ = x0, box_y0_ = y0, box_x1_ = x1, box_y1_ = y1;
  box_w_ = x1 - x0 + 1;
  box_off_ = static_cast<std::ptrdiff_t>(y0) * box_w_ + x0;
  const auto cells = static_cast<size_t>(box_w_) * static_cast<size_t>(y1 - y0 + 1);
  if (table_.size() < cells) {
    table_.reserve(cells);  // exactly: the box grows geometrically already
    table_.resize(cells, nullptr);
  }
  lay_blocks(true);
}

AStar::Block* AStar::take_block(int tx, int ty) {
  // The tile's margin, on the map, must lie in the box: each side that must
  // grow grows by at least the box's size along it.
  const int x0 = std::max(tx - 1, 0), x1 = std::min(tx + 1, tiles_w_ - 1);
  const int y0 = std::max(ty - 1, 0), y1 = std::min(ty + 1, tiles_h_ - 1);
  if (x0 < box_x0_ || x1 > box_x1_ || y0 < box_y0_ || y1 > box_y1_) {
    const int bw = box_w_, bh = box_y1_ - box_y0_ + 1;
    set_box(x0 < box_x0_ ? std::max(std::min(x0, box_x0_ - bw), 0) : box_x0_,
            y0 < box_y0_ ? std::max(std::min(y0, box_y0_ - bh), 0) : box_y0_,
            x1 > box_x1_ ? std::min(std::max(x1, box_x1_ + bw), tiles_w_ - 1) : box_x1_,
            y1 > box_y1_ ? std::min(std::max(y1, box_y1_ + bh), tiles_h_ - 1) : box_y1_);
  }
  if (used_ == chunks_.size() * kChunkBlocks)
    chunks_.push_back(std::make_unique<Block[]>(kChunkBlocks));
  Block* const b = block(used_);
  ++used_;
  std::fill(std::begin(b->g), std::end(b->g), kUnseen);
  std::fill(std::begin(b->dir), std::end(b->dir), std::uint8_t{0});  // not closed
  b->tx = tx;
  b->ty = ty;
  table_[static_cast<size_t>(ty * box_w_ + tx - box_off_)] = b;
  return b;
}

AStar::Memory AStar::memory() const {
  Memory m;
  m.blocks = used_;
  m.map_cells = static_cast<size_t>(cells_);
  m.table_bytes = table_.capacity() * sizeof(Block*);
  m.bytes = chunks_.size() * kChunkBlocks * sizeof(Block) + m.table_bytes +
            (heap_.capacity() + stack_.capacity()) * sizeof(Entry8) +
            pool_.capacity() * sizeof(Listed8);
  for (size_t k = 0; k < used_; ++k)  // the blocks of the last search
    for (const auto g : block(k)->g) m.cells += g != kUnseen;
  return m;
}

namespace {

// Cost of a move count pair (straight << 32 | diagonal): one rounding of exact integers.
// (Signed conversions: both are below 2^32, and an unsigned 64-bit one costs a branch.)
inline double value(std::uint64_t a, std::uint64_t b) {
  return static_cast<double>(static_cast<std::int64_t>(a)) +
         static_cast<double>(static_cast<std::int64_t>(b)) * kSqrt2;
}
inline double value(std::uint64_t pair) { return value(pair >> 32, pair & kLow32); }

}  // namespace

PlanStatus AStar::solve8(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                         const Stopwatch& clock, PlanResult& out) {
  const Grid& grid = risk.grid();
  const int w = grid.width(), hgt = grid.height();
  tiles_w_ = (w + kTile - 1) >> kTileBits;
  tiles_h_ = (hgt + kTile - 1) >> kTileBits;
  // A new box around the start; the last search's blocks leave the table.
  lay_blocks(false);
  used_ = 0;
  {
    const int tx = req.start.x >> kTileBits, ty = req.start.y >> kTileBits;
    set_box(std::max(tx - kStartBox, 0), std::max(ty - kStartBox, 0),
            std::min(tx + kStartBox, tiles_w_ - 1), std::min(ty + kStartBox, tiles_h_ - 1));
  }
  // Per tile of the box its block, or null. take_block() may widen the box
  // and move the table: the three are read again after it.
  Block** table = table_.data();
  int bw = box_w_;
  std::ptrdiff_t off = box_off_;
  auto tile_of = [&](int x, int y) {
    return static_cast<size_t>((y >> kTileBits) * bw + (x >> kTileBits) - off);
  };
  auto slot_of = [](int x, int y) { return ((y & (kTile - 1)) << kTileBits) | (x & (kTile - 1)); };
  auto new_block = [&](int x, int y) {
    Block* const b = take_block(x >> kTileBits, y >> kTileBits);
    table = table_.data();
    bw = box_w_;
    off = box_off_;
    return b;
  };

  heap_size_ = 0;
  stack_.clear();
  pool_.clear();
  for (auto& head : head_) head = kNil;
  free_ = kNil;
  listed_ = 0;
  auto key_of = [](double f) { return static_cast<std::int64_t>(f * kKeyScale); };

  const int gx = req.goal.x, gy = req.goal.y;
  const int s = grid.index(req.start), goal = grid.index(req.goal);
  // With every layer equal to the static grid, layer 0 serves for the
  // corners and for every arrival time (one array read, not two).
  const bool static_only = risk.static_only();
  const std::uint8_t* stat = static_only ? risk.layer(0) : grid.data().data();
  {
    Block* const b = new_block(req.start.x, req.start.y);
    b->g[slot_of(req.start.x, req.start.y)] = 0;
  }
  // The open list: a 4-ary heap in heap_[0, heap_size_) and a stack sorted
  // in pop order, top at the back of stack_. An entry goes onto the stack
  // when it comes before the stack's top, which keeps it sorted, else into
  // the heap; a pop takes the better of the top and the heap's root, so the
  // order is exactly one heap's. Along ties in f the node expanded next is
  // usually the last one pushed and never enters the heap.
  //
  // Behind the heap, a bucket queue (Dial's, as for 4 connections): an entry
  // for the heap whose key floor(f * kKeyScale) exceeds the heap's key cur_
  // waits instead in the linked list of its key (mod kBuckets), unsorted.
  // The key is monotone in f, so every listed entry comes after every heap
  // entry; when the heap runs dry, cur_ advances to the next non-empty list,
  // whose live entries move into the heap. A successor's f exceeds the popped
  // f by at most 2 sqrt 2 (consistent heuristic), and the popped entry's key
  // is at most cur_, so listed keys stay in (cur_, cur_ + kBuckets).
  // The heap thus holds one bucket (f within 1 / kKeyScale) and stays small.
  // Inlined into each of the eight moves below (GCC made it a call: about 3 %
  // of the scenario queries' time).
  auto push = [&](const Entry8& en) __attribute__((always_inline)) {
    if (stack_.empty() || before(en, stack_.back())) {
      stack_.push_back(en);
      return;
    }
    const std::int64_t key = key_of(en.f);
    if (key <= cur_) {
      heap_push(en);
      return;
    }
    std::uint32_t& head = head_[key & (kBuckets - 1)];
    const Listed8 l{en, head};
    std::uint32_t slot = free_;
    if (slot != kNil) {
      free_ = pool_[slot].next;
      pool_[slot] = l;
    } else {
      slot = static_cast<std::uint32_t>(pool_.size());
      pool_.push_back(l);
    }
    head = slot;
    ++listed_;
  };
  auto h_of = [&](int x, int y) {  // octile distance to the goal as (straight, diagonal)
    const int dx = std::abs(x - gx), dy = std::abs(y - gy);
    const int lo = std::min(dx, dy), hi = std::max(dx, dy);
    return (static_cast<std::uint64_t>(hi - lo) << 32) | static_cast<std::uint64_t>(lo);
  };
  // Whether an entry (whose cell has a block of this search) is its cell's
  // current one: the cell not expanded yet and the entry's f that of the
  // cell's g (a superseded entry's is above: g only decreases, and different
  // pairs give different values).
  auto live = [&](const Entry8& en) {
    const int index = static_cast<int>(en.index());
    const int y = row_of_(index), x = index - y * w;
    const Block* const b = table[tile_of(x, y)];
    const int slot = slot_of(x, y);
    // An expanded cell's entries are all spent or superseded.
    return !(b->dir[slot] & kClosed) && en.f == value(b->g[slot] + h_of(x, y));
  };
  // Moves the next non-empty list's live entries into the (empty) heap.
  auto refill = [&]() {
    while (heap_size_ == 0 && listed_ > 0) {
      std::uint32_t& head = head_[++cur_ & (kBuckets - 1)];
      for (std::uint32_t slot = head; slot != kNil;) {
        Listed8& l = pool_[slot];
        const std::uint32_t next = l.next;
        if (live(l.entry)) heap_push(l.entry);  // else superseded
        l.next = free_;
        free_ = slot;
        --listed_;
        slot = next;
      }
      head = kNil;
    }
  };
  const double f0 = value(h_of(req.start.x, req.start.y));
  cur_ = key_of(f0);
  push({f0, tie_of(0.0, static_cast<std::uint32_t>(s))});
  const RowOf row_of = row_of_;
  const long long max_exp = limit.max_expansions;
  const bool timed_limit = limit.max_time_ms > 0.0;
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus st) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    return st;
  };
  // Pair increments of a straight and a diagonal move.
  constexpr std::uint64_t kStraight = std::uint64_t{1} << 32, kDiagonal = 1;

  for (;;) {
    if (heap_size_ == 0) refill();
    if (stack_.empty() && heap_size_ == 0) break;
    Entry8 e;
    if (!stack_.empty() && (heap_size_ == 0 || before(stack_.back(), heap_[0]))) {
      e = stack_.back();
      stack_.pop_back();
      // Heap and lists empty: the popped key may exceed cur_; move cur_ up to it.
      if (heap_size_ == 0) cur_ = std::max(cur_, key_of(e.f));
    } else {
      e = heap_pop();
    }
    const int i = static_cast<int>(e.index());
    const int y = row_of(i), x = i - y * w;
    Block* const cb = table[tile_of(x, y)];  // an entry's cell has a block of this search
    const int cs = slot_of(x, y);
    const std::uint64_t gp = cb->g[cs];
    // Stale: the cell was reached more cheaply since, by an entry of smaller
    // f, which was popped first and expanded the cell.
    if (cb->dir[cs] & kClosed) continue;
    cb->dir[cs] |= kClosed;
    if (i == goal) {
      const auto depth = static_cast<int>((gp >> 32) + (gp & kLow32));
      out.path.resize(static_cast<size_t>(depth) + 1);
      int cx = gx, cy = gy;
      for (int k = depth;; --k) {
        out.path[static_cast<size_t>(k)] = {{cx, cy}, req.t0 + k};
        if (k == 0) break;
        const int d = table[tile_of(cx, cy)]->dir[slot_of(cx, cy)] & 7;
        cx -= kDx[d];
        cy -= kDy[d];
      }
      out.cost = value(gp);
      return done(PlanStatus::found);
    }
    if (max_exp > 0 && expansions >= max_exp) return done(PlanStatus::limit_reached);
    if (timed_limit && (expansions & 1023) == 0 && clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    ++expansions;

    const int depth = static_cast<int>((gp >> 32) + (gp & kLow32)) + 1;
    // The moves allowed, as a mask built without branches: on the grid, the
    // target free in the arrival layer, and for a diagonal both orthogonal
    // neighbours free of static cells. Reads off the grid go to cell i itself
    // (their bit is masked off anyway). Off the map's border (nearly every
    // expansion) the bounds are constants.
    const std::uint8_t* const layer = static_only ? stat : risk.layer(depth);
    auto allowed = [&]<bool kInterior, bool kStatic>() {
      const std::uint8_t* const layer_k = kStatic ? stat : layer;
      const bool right = kInterior || x + 1 < w, left = kInterior || x > 0;
      const bool down = kInterior || y + 1 < hgt, up = kInterior || y > 0;
      const int ir = right ? i + 1 : i, il = left ? i - 1 : i;
      const int id = down ? i + w : i, iu = up ? i - w : i;
      const unsigned sr = right & !stat[ir], sd = down & !stat[id], sl = left & !stat[il],
                     su = up & !stat[iu];
      const int idr = right && down ? i + w + 1 : i, idl = left && down ? i + w - 1 : i;
      const int iul = left && up ? i - w - 1 : i, iur = right && up ? i - w + 1 : i;
      return (right & !layer_k[ir]) | (down & !layer_k[id]) << 1 | (left & !layer_k[il]) << 2 |
             (up & !layer_k[iu]) << 3 | (sr & sd & !layer_k[idr]) << 4 |
             (sl & sd & !layer_k[idl]) << 5 | (sl & su & !layer_k[iul]) << 6 |
             (sr & su & !layer_k[iur]) << 7;
    };
    const bool interior = static_cast<unsigned>(x - 1) < static_cast<unsigned>(w - 2) &&
                          static_cast<unsigned>(y - 1) < static_cast<unsigned>(hgt - 2);
    const unsigned moves =
        static_only ? (interior ? allowed.template operator()<true, true>()
                                : allowed.template operator()<false, true>())
                    : (interior ? allowed.template operator()<true, false>()
                                : allowed.template operator()<false, false>());
    // The two g a successor can get, as pairs and values.
    const std::uint64_t ng_straight = gp + kStraight, ng_diagonal = gp + kDiagonal;
    const double g_straight = value(ng_straight), g_diagonal = value(ng_diagonal);
    // The moves in direction order, as the ties need, each with its offsets
    // as constants. Every move looks its target's block up in the table (a
    // cell inside its tile finds its own block there): no branch on the
    // tile's rim, which mispredicted often.
    auto relax = [&]<int m>() {
      if (!(moves & (1u << m))) return;
      constexpr int ddx = kDx[m], ddy = kDy[m];
      const int nx = x + ddx, ny = y + ddy;
      const std::uint64_t ng = m < 4 ? ng_straight : ng_diagonal;
      const double g = m < 4 ? g_straight : g_diagonal;
      const int slot = slot_of(nx, ny);
      Block* b = table[tile_of(nx, ny)];
      if (b == nullptr) b = new_block(nx, ny);  // a new block: the cell is unseen
      if (b->dir[slot] & kClosed) return;  // expanded: never improved (consistent costs)
      if (g >= value(b->g[slot])) return;  // equal pairs give equal values; kUnseen is above all
      b->g[slot] = ng;
      b->dir[slot] = static_cast<std::uint8_t>(m);
      push({value(ng + h_of(nx, ny)), tie_of(g, static_cast<std::uint32_t>(i + ddy * w + ddx))});
      ++generated;
    };
    relax.template operator()<0>();
    relax.template operator()<1>();
    relax.template operator()<2>();
    relax.template operator()<3>();
    relax.template operator()<4>();
    relax.template operator()<5>();
    relax.template operator()<6>();
    relax.template operator()<7>();
  }
  return done(PlanStatus::no_path);
}

}  // namespace foresight::planners
