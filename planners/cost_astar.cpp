#include "planners/cost_astar.hpp"

#include <algorithm>

#include "core/timer.hpp"

namespace foresight::planners {

void CostAStar::clear() {
  nodes_.clear();
  open_.clear();
  generation_ = 0;
}

void CostAStar::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                      PlanResult& out) {
  Stopwatch clock;
  const Grid& grid = risk.grid();
  auto finish = [&](PlanStatus s) {
    out.status = s;
    out.stats.time_ms = clock.elapsed_ms();
  };
  if (const auto s = screen_request(req, grid, out)) return finish(*s);
  const int n = grid.size(), w = grid.width();
  if (nodes_.size() != static_cast<size_t>(n)) {
    nodes_.assign(static_cast<size_t>(n), Node{0.0, 0, 0, 0});
    generation_ = 0;
  }
  if (generation_ >= (1u << 30)) {
    for (auto& nd : nodes_) nd.stamp = 0;
    generation_ = 0;
  }
  const std::uint32_t open_tag = ++generation_ << 1, closed_tag = open_tag | 1;
  const Connectivity conn = grid.connectivity();
  const int dirs = moves::count(grid);
  const int start = grid.index(req.start), goal = grid.index(req.goal);
  Node* const nodes = nodes_.data();
  open_.clear();
  nodes[start] = {0.0, open_tag, static_cast<std::uint32_t>(start), 0};
  open_.push({moves::distance(req.start, req.goal, conn), 0.0, static_cast<std::uint32_t>(start)});
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    finish(s);
  };
  while (!open_.empty()) {
    const moves::Entry e = open_.pop();
    Node& cur = nodes[e.node];
    if (cur.stamp == closed_tag || cur.g != e.g) continue;  // stale
    const int a = static_cast<int>(e.node);
    if (a == goal) {
      out.path.resize(static_cast<size_t>(cur.depth) + 1);
      int id = a;
      for (int k = cur.depth; k >= 0; --k, id = static_cast<int>(nodes[id].parent))
        out.path[static_cast<size_t>(k)] = {grid.cell(id), req.t0 + k};
      out.cost = cur.g;
      return done(PlanStatus::found);
    }
    if (limit.max_expansions > 0 && expansions >= limit.max_expansions)
      return done(PlanStatus::limit_reached);
    if (limit.max_time_ms > 0.0 && (expansions & 1023) == 0 && clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    cur.stamp = closed_tag;
    ++expansions;
    const int x = a % w, y = a / w, depth = cur.depth + 1;
    for (int m = 0; m < dirs; ++m) {
      if (!moves::geometric(grid, x, y, m)) continue;
      const int b = a + moves::kDy[m] * w + moves::kDx[m];
      if (risk.blocked(b, depth)) continue;
      const double g = e.g + moves::length(m) + risk.cost(b, depth);
      Node& nb = nodes[b];
      if (nb.stamp == closed_tag || (nb.stamp == open_tag && nb.g <= g)) continue;
      nb = {g, open_tag, static_cast<std::uint32_t>(a), depth};
      open_.push({g + moves::distance(grid.cell(b), req.goal, conn), g, static_cast<std::uint32_t>(b)});
      ++generated;
    }
  }
  done(PlanStatus::no_path);
}

}  // namespace foresight::planners
