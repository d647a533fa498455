#include "planners/spacetime_astar.hpp"

#include <algorithm>

#include "core/timer.hpp"
#include "planners/risk_models.hpp"

namespace foresight::planners {

void SpaceTimeAStar::clear() {
  nodes_.clear();
  open_.clear();
  generation_ = 0;
  cells_ = 0;
}

void SpaceTimeAStar::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                           PlanResult& out) {
  Stopwatch clock;
  const Grid& grid = risk.grid();
  auto finish = [&](PlanStatus s) {
    out.status = s;
    out.stats.time_ms = clock.elapsed_ms();
  };
  if (const auto s = screen_request(req, grid, out)) return finish(*s);
  const int n = grid.size(), w = grid.width();
  const int last = risk.layers() - 1;
  const size_t states = static_cast<size_t>(n) * static_cast<size_t>(last + 1);
  // State ids are 32-bit and a node is 16 bytes: past kMaxStates (about
  // 1 GB) the search is refused as over its limit rather than allocated.
  if (states > kMaxStates) return finish(PlanStatus::limit_reached);
  if (n != cells_) {
    nodes_.assign(states, Node{0, 0, 0.0});
    cells_ = n;
    generation_ = 0;
  } else if (nodes_.size() < states) {
    nodes_.resize(states, Node{0, 0, 0.0});
  }
  if (generation_ >= (1u << 30)) {  // stamps would wrap: clear once
    for (auto& nd : nodes_) nd.stamp = 0;
    generation_ = 0;
  }
  const std::uint32_t open_tag = ++generation_ << 1, closed_tag = open_tag | 1;

  const int goal = grid.index(req.goal), start = grid.index(req.start);
  const int goal_from = free_from(risk, goal);
  if (goal_from > std::max(last, 1)) return finish(PlanStatus::no_path);  // blocked for good
  const Connectivity conn = grid.connectivity();
  const int dirs = moves::count(grid);
  const double wait = wait_cost_, w1 = std::min(wait_cost_, 1.0);
  // In the last layer the tick is >= goal_from already: no wait is needed.
  auto f_of = [&](int cell, int layer, double g) {
    const int r = layer < last ? goal_from - layer : 0;
    return g + moves::timed_bound(moves::distance(grid.cell(cell), req.goal, conn), r, w1);
  };

  Node* const nodes = nodes_.data();
  open_.clear();
  nodes[start] = {open_tag, static_cast<std::uint32_t>(start), 0.0};
  open_.push({f_of(start, 0, 0.0), 0.0, static_cast<std::uint32_t>(start)});
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    finish(s);
  };

  while (!open_.empty()) {
    const moves::Entry e = open_.pop();
    Node& cur = nodes[e.node];
    const double g = e.g;
    if (cur.stamp == closed_tag || cur.g != g) continue;  // stale
    const int layer = static_cast<int>(e.node / static_cast<std::uint32_t>(n));
    const int a = static_cast<int>(e.node - static_cast<std::uint32_t>(layer * n));
    // In the last layer the tick is >= max(last, 1) >= goal_from (goal != start).
    if (a == goal && (layer >= goal_from || layer == last)) {
      // The tick is the number of steps back to the start (its own parent).
      int ticks = 0;
      for (std::uint32_t id = e.node; nodes[id].parent != id; id = nodes[id].parent) ++ticks;
      out.path.resize(static_cast<size_t>(ticks) + 1);
      std::uint32_t id = e.node;
      for (int k = ticks; k >= 0; --k, id = nodes[id].parent)
        out.path[static_cast<size_t>(k)] = {
            grid.cell(static_cast<int>(id % static_cast<std::uint32_t>(n))), req.t0 + k};
      out.cost = g;
      return done(PlanStatus::found);
    }
    if (limit.max_expansions > 0 && expansions >= limit.max_expansions)
      return done(PlanStatus::limit_reached);
    if (limit.max_time_ms > 0.0 && (expansions & 1023) == 0 &&
        clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    cur.stamp = closed_tag;
    ++expansions;

    const int x = a % w, y = a / w;
    const int next_layer = std::min(layer + 1, last);
    auto relax = [&](int b, double step) {
      if (!move_allowed(risk, a, b, layer)) return;
      const std::uint32_t id = static_cast<std::uint32_t>(next_layer * n + b);
      Node& nb = nodes[id];
      const double ng = g + step + risk.cost(b, next_layer);  // risk cost of the arrival tick
      if (nb.stamp == closed_tag || (nb.stamp == open_tag && nb.g <= ng)) return;
      nb = {open_tag, e.node, ng};
      open_.push({f_of(b, next_layer, ng), ng, id});
      ++generated;
    };
    for (int m = 0; m < dirs; ++m)
      if (moves::geometric(grid, x, y, m) && !grid.blocked(a + moves::kDy[m] * w + moves::kDx[m]))
        relax(a + moves::kDy[m] * w + moves::kDx[m], moves::length(m));
    if (layer < last) relax(a, wait);  // wait; beyond the last layer a wait changes nothing
  }
  done(PlanStatus::no_path);
}

}  // namespace foresight::planners
