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

inline double octile(int dx, int dy) {
  const int lo = std::min(dx, dy), hi = std::max(dx, dy);
  return (hi - lo) + kSqrt2 * lo;
}

}  // namespace

void AStar::clear() {
  cost_search_.clear();
  nodes4_.clear();
  level_.clear();
  next_.clear();
  nodes8_.clear();
  heap_.clear();
  heap_size_ = 0;
  width_ = cells_ = 0;
  generation_ = 0;
}

std::uint32_t AStar::next_generation() {
  if (generation_ >= kMaxGeneration) {  // stamps would become ambiguous: clear once
    for (auto& t : nodes4_) t = 0;
    for (auto& nd : nodes8_) nd.info = 0;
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
    next_.clear();
    nodes8_.clear();
    heap_.clear();
    generation_ = 0;
    // Smallest shift with cells * width <= 2^shift; then for every index <
    // cells, index * magic / 2^shift exceeds index / width by less than
    // 1 / width, so its floor is the row (and the product fits in 64 bits).
    const auto w = static_cast<std::uint64_t>(width_), n = static_cast<std::uint64_t>(cells_);
    int shift = 0;
    while ((std::uint64_t{1} << shift) < n * w) ++shift;
    row_of_ = {(std::uint64_t{1} << shift) / w + 1, shift};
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
    const size_t end = std::min(first + kArity, n);
    for (size_t k = first + 1; k < end; ++k)
      if (before(h[k], h[c])) c = k;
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

void AStar::purge(std::uint32_t gen) {
  // Keeps the live entries (open cell, entry's g is the cell's g): at most one
  // per open cell. Live entries have distinct keys, so the order in which
  // they are popped does not depend on the heap's shape.
  Entry8* const h = heap_.data();
  const size_t cap = heap_.size();
  auto live = [&](const Entry8& e) { return this->live(e, gen); };
  size_t k = 0;
  for (size_t j = 0; j < heap_size_; ++j)
    if (live(h[j])) h[k++] = h[j];
  heap_size_ = k;
  for (size_t j = k / kArity + 1; j-- > 0;) sift_down(j, Entry8(h[j]));  // Floyd's heapify
  // The stack, bottom (h[cap - 1]) to top, compacted towards the bottom in order.
  size_t top = cap;
  for (size_t j = cap; j-- > cap - stack_size_;)
    if (live(h[j])) h[--top] = h[j];
  stack_size_ = cap - top;
}

bool AStar::live(const Entry8& e, std::uint32_t gen) const {
  const Node8& nd = nodes8_[static_cast<size_t>(e.index)];
  const auto tag = static_cast<std::uint32_t>(nd.info >> 32);
  return (tag >> 4) == gen && !(tag & kClosed) && nd.g == e.g;
}

void AStar::purge_lists(std::uint32_t gen) {
  auto set_next = [](Listed8& l, std::uint32_t next) { l.link = (l.link & ~kLow32) | next; };
  for (auto& head : head_) {
    std::uint32_t prev = kNil;
    for (std::uint32_t slot = head; slot != kNil;) {
      Listed8& l = pool_[slot];
      const auto next = static_cast<std::uint32_t>(l.link);
      if (live({l.f, l.g, l.link >> 32}, gen)) {
        prev = slot;
      } else {
        if (prev == kNil) head = next;
        else set_next(pool_[prev], next);
        set_next(l, free_);
        free_ = slot;
        --listed_;
      }
      slot = next;
    }
  }
}

PlanStatus AStar::solve8(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                         const Stopwatch& clock, PlanResult& out) {
  const Grid& grid = risk.grid();
  const int w = grid.width(), hgt = grid.height(), n = grid.size();
  if (nodes8_.size() != static_cast<size_t>(n)) {
    nodes8_.assign(static_cast<size_t>(n), Node8{0.0, 0});
    heap_.assign(2 * static_cast<size_t>(n) + 1, Entry8{0.0, 0.0, 0});
    pool_.assign(static_cast<size_t>(n) + 1, Listed8{0.0, 0.0, 0});
  }
  const std::uint32_t gen = next_generation();
  const std::uint64_t open = static_cast<std::uint64_t>(gen << 4) << 32;
  Node8* const nodes = nodes8_.data();
  Entry8* const buf = heap_.data();
  const size_t cap = heap_.size();
  heap_size_ = stack_size_ = 0;
  for (auto& head : head_) head = kNil;
  free_ = kNil;
  bump_ = 0;
  listed_ = 0;
  Listed8* const pool = pool_.data();
  auto key_of = [](double f) { return static_cast<std::int64_t>(f * kKeyScale); };

  const int gx = req.goal.x, gy = req.goal.y;
  const int s = grid.index(req.start), goal = grid.index(req.goal);
  const std::uint8_t* stat = grid.data().data();
  nodes[s] = Node8{0.0, open};
  // The open list: a 4-ary heap in buf[0, heap_size_) and a stack sorted in
  // pop order in buf[cap - stack_size_, cap), top at buf[cap - stack_size_].
  // An entry goes onto the stack when it comes before the stack's top, which
  // keeps it sorted, else into the heap; a pop takes the better of the top
  // and the heap's root, so the order is exactly one heap's. Along ties in f
  // the node expanded next is usually the last one pushed and never enters
  // the heap.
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
  auto push = [&](const Entry8& en) {
    if (stack_size_ == 0 || before(en, buf[cap - stack_size_])) {
      if (heap_size_ + stack_size_ == cap) purge(gen);
      buf[cap - ++stack_size_] = en;
      return;
    }
    const std::int64_t key = key_of(en.f);
    if (key <= cur_) {
      if (heap_size_ + stack_size_ == cap) purge(gen);
      heap_push(en);
      return;
    }
    std::uint32_t slot = free_;
    if (slot == kNil && bump_ == pool_.size()) purge_lists(gen), slot = free_;
    if (slot != kNil) free_ = static_cast<std::uint32_t>(pool[slot].link);
    else slot = bump_++;
    std::uint32_t& head = head_[key & (kBuckets - 1)];
    pool[slot] = {en.f, en.g, en.index << 32 | head};
    head = slot;
    ++listed_;
  };
  // Moves the next non-empty list's live entries into the (empty) heap.
  auto refill = [&]() {
    while (heap_size_ == 0 && listed_ > 0) {
      std::uint32_t& head = head_[++cur_ & (kBuckets - 1)];
      for (std::uint32_t slot = head; slot != kNil;) {
        Listed8& l = pool[slot];
        const auto next = static_cast<std::uint32_t>(l.link);
        const Entry8 en{l.f, l.g, l.link >> 32};
        if (live(en, gen)) heap_push(en);
        l.link = (l.link & ~kLow32) | free_;
        free_ = slot;
        --listed_;
        slot = next;
      }
      head = kNil;
    }
  };
  const double f0 = octile(std::abs(req.start.x - gx), std::abs(req.start.y - gy));
  cur_ = key_of(f0);
  push({f0, 0.0, static_cast<std::uint64_t>(s)});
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
    if (heap_size_ == 0) refill();
    if (stack_size_ == 0 && heap_size_ == 0) break;
    Entry8 e;
    if (stack_size_ > 0 && (heap_size_ == 0 || before(buf[cap - stack_size_], buf[0]))) {
      e = buf[cap - stack_size_--];
      // Heap and lists empty: the popped key may exceed cur_; move cur_ up to it.
      if (heap_size_ == 0) cur_ = std::max(cur_, key_of(e.f));
    } else {
      e = heap_pop();
    }
    const int i = static_cast<int>(e.index);
    Node8& cur = nodes[i];
    if (((cur.info >> 32) & kClosed) || e.g > cur.g) continue;  // stale
    if (i == goal) {
      const auto depth = static_cast<int>(cur.info & kLow32);
      out.path.resize(static_cast<size_t>(depth) + 1);
      int ci = goal, cx = gx, cy = gy;
      for (int k = depth;; --k) {
        out.path[static_cast<size_t>(k)] = {{cx, cy}, req.t0 + k};
        if (k == 0) break;
        const auto d = static_cast<int>((nodes[ci].info >> 32) & 7);
        cx -= kDx[d];
        cy -= kDy[d];
        ci -= kDy[d] * w + kDx[d];
      }
      out.cost = cur.g;
      return done(PlanStatus::found);
    }
    if (max_exp > 0 && expansions >= max_exp) return done(PlanStatus::limit_reached);
    if (timed_limit && (expansions & 1023) == 0 && clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    cur.info |= static_cast<std::uint64_t>(kClosed) << 32;
    ++expansions;

    const int y = row_of(i), x = i - y * w;
    const auto ndepth = (cur.info & kLow32) + 1;
    const int depth = static_cast<int>(ndepth);
    const bool right = x + 1 < w, left = x > 0, down = y + 1 < hgt, up = y > 0;
    auto relax = [&](int m, double step) {
      const int nx = x + kDx[m], ny = y + kDy[m];
      const int ni = i + kDy[m] * w + kDx[m];
      if (risk.blocked(ni, depth)) return;
      Node8& nb = nodes[ni];
      const double g = e.g + step;
      const auto tag = static_cast<std::uint32_t>(nb.info >> 32);
      if ((tag >> 4) == gen && ((tag & kClosed) || g >= nb.g)) return;
      nb = Node8{g, open | (static_cast<std::uint64_t>(m) << 32) | ndepth};
      push({g + octile(std::abs(nx - gx), std::abs(ny - gy)), g, static_cast<std::uint64_t>(ni)});
      ++generated;
    };
    if (right) relax(0, 1.0);
    if (down) relax(1, 1.0);
    if (left) relax(2, 1.0);
    if (up) relax(3, 1.0);
    // Diagonals: both orthogonal neighbours free of static cells.
    if (right && down && !stat[i + 1] && !stat[i + w]) relax(4, kSqrt2);
    if (left && down && !stat[i - 1] && !stat[i + w]) relax(5, kSqrt2);
    if (left && up && !stat[i - 1] && !stat[i - w]) relax(6, kSqrt2);
    if (right && up && !stat[i + 1] && !stat[i - w]) relax(7, kSqrt2);
  }
  return done(PlanStatus::no_path);
}

}  // namespace foresight::planners
