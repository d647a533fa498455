#include "planners/astar.hpp"

#include <algorithm>
#include <cmath>

#include "core/timer.hpp"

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

void AStar::clear() {
  nodes_.clear();
  heap_.clear();
  generation_ = 0;
}

void AStar::push(const Entry& e) {
  size_t i = heap_.size();
  heap_.push_back(e);
  while (i > 0) {
    const size_t parent = (i - 1) / 2;
    if (!before(e, heap_[parent])) break;
    heap_[i] = heap_[parent];
    i = parent;
  }
  heap_[i] = e;
}

AStar::Entry AStar::pop() {
  const Entry top = heap_.front();
  const Entry last = heap_.back();
  heap_.pop_back();
  const size_t n = heap_.size();
  if (n == 0) return top;
  size_t i = 0;
  for (;;) {
    size_t c = 2 * i + 1;
    if (c >= n) break;
    if (c + 1 < n && before(heap_[c + 1], heap_[c])) ++c;
    if (!before(heap_[c], last)) break;
    heap_[i] = heap_[c];
    i = c;
  }
  heap_[i] = last;
  return top;
}

void AStar::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                  PlanResult& out) {
  Stopwatch clock;
  out.path.clear();
  out.cost = 0.0;
  out.stats = {};
  const Grid& grid = risk.grid();
  auto finish = [&](PlanStatus s) {
    out.status = s;
    out.stats.time_ms = clock.elapsed_ms();
  };
  if (!grid.in_bounds(req.start) || grid.blocked(req.start)) return finish(PlanStatus::invalid_start);
  if (!grid.in_bounds(req.goal) || grid.blocked(req.goal)) return finish(PlanStatus::invalid_goal);

  const int w = grid.width();
  const int n = grid.size();
  if (static_cast<int>(nodes_.size()) != n) {
    nodes_.assign(static_cast<size_t>(n), Node{0.0, -1, 0, 0, 0});
    generation_ = 0;
  }
  if (++generation_ == 0) {  // wrapped: stamps are ambiguous, clear once
    for (auto& nd : nodes_) nd.seen = nd.closed = 0;
    generation_ = 1;
  }
  const std::uint32_t gen = generation_;
  heap_.clear();

  const bool eight = grid.connectivity() == Connectivity::eight;
  const int gx = req.goal.x, gy = req.goal.y;
  auto heuristic = [&](int x, int y) {
    const int dx = std::abs(x - gx), dy = std::abs(y - gy);
    if (!eight) return static_cast<double>(dx + dy);
    const int lo = std::min(dx, dy), hi = std::max(dx, dy);
    return (hi - lo) + kSqrt2 * lo;
  };
  static constexpr int kDx[8] = {1, 0, -1, 0, 1, -1, -1, 1};
  static constexpr int kDy[8] = {0, 1, 0, -1, 1, 1, -1, -1};
  const int moves = eight ? 8 : 4;
  const std::uint8_t* stat = grid.data().data();

  const int s = grid.index(req.start), goal = grid.index(req.goal);
  nodes_[static_cast<size_t>(s)] = Node{0.0, -1, 0, gen, 0};
  push({heuristic(req.start.x, req.start.y), 0.0, s});
  const long long max_exp = limit.max_expansions;
  const bool timed_limit = limit.max_time_ms > 0.0;

  while (!heap_.empty()) {
    const Entry e = pop();
    Node& cur = nodes_[static_cast<size_t>(e.index)];
    if (cur.closed == gen || e.g > cur.g) continue;  // stale entry
    if (e.index == goal) {
      // Reconstruct.
      for (int i = goal; i != -1; i = nodes_[static_cast<size_t>(i)].parent)
        out.path.push_back({grid.cell(i), req.t0 + nodes_[static_cast<size_t>(i)].depth});
      std::reverse(out.path.begin(), out.path.end());
      out.cost = cur.g;
      return finish(PlanStatus::found);
    }
    if (max_exp > 0 && out.stats.expansions >= max_exp) return finish(PlanStatus::limit_reached);
    if (timed_limit && (out.stats.expansions & 1023) == 0 && clock.elapsed_ms() > limit.max_time_ms)
      return finish(PlanStatus::limit_reached);
    cur.closed = gen;
    ++out.stats.expansions;
    const int x = e.index % w, y = e.index / w;
    const int depth = cur.depth + 1;
    for (int m = 0; m < moves; ++m) {
      const int nx = x + kDx[m], ny = y + kDy[m];
      if (!grid.in_bounds(nx, ny)) continue;
      const int ni = ny * w + nx;
      double step = 1.0;
      if (m >= 4) {  // diagonal: both orthogonal neighbours free of static cells
        if (stat[y * w + nx] || stat[ny * w + x]) continue;
        step = kSqrt2;
      }
      if (risk.blocked(ni, depth)) continue;
      Node& nb = nodes_[static_cast<size_t>(ni)];
      const double g = e.g + step;
      if (nb.seen == gen && (nb.closed == gen || g >= nb.g)) continue;
      nb = Node{g, e.index, depth, gen, 0};
      push({g + heuristic(nx, ny), g, ni});
      ++out.stats.generated;
    }
  }
  finish(PlanStatus::no_path);
}

}  // namespace foresight::planners
