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

namespace {

// First tick >= 1 from which `cell` is free in every layer (L + 1 if never):
// the goal can be reached and kept from then on.
int free_from(const RiskMap& risk, int cell) {
  const int last = std::max(risk.layers() - 1, 1);
  if (risk.blocked(cell, last)) return last + 1;
  int k = last;
  while (k > 1 && !risk.blocked(cell, k - 1)) --k;
  return k;
}

}  // namespace

void SpaceTimeAStar::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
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
  if (!grid.in_bounds(req.start) || grid.blocked(req.start))
    return finish(PlanStatus::invalid_start);
  if (!grid.in_bounds(req.goal) || grid.blocked(req.goal)) return finish(PlanStatus::invalid_goal);
  if (req.start == req.goal) {
    out.path.push_back({req.start, req.t0});
    return finish(PlanStatus::found);
  }
  const int n = grid.size(), w = grid.width();
  const int last = risk.layers() - 1;
  const size_t states = static_cast<size_t>(n) * static_cast<size_t>(last + 1);
  // State ids are 32-bit and a node is 12 bytes: past kMaxStates (about
  // 800 MB) the search is refused as over its limit rather than allocated.
  if (states > kMaxStates) return finish(PlanStatus::limit_reached);
  if (n != cells_) {
    nodes_.assign(states, Node{0, 0, 0});
    cells_ = n;
    generation_ = 0;
  } else if (nodes_.size() < states) {
    nodes_.resize(states, Node{0, 0, 0});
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
  auto f_of = [&](int cell, std::uint32_t g) {
    const auto h = static_cast<std::uint32_t>(moves::ticks(grid.cell(cell), req.goal, conn));
    return std::max<std::uint32_t>(g + h, static_cast<std::uint32_t>(goal_from));
  };

  Node* const nodes = nodes_.data();
  open_.clear();
  nodes[start] = {open_tag, 0, static_cast<std::uint32_t>(start)};
  open_.push_back({moves::key(f_of(start, 0), 0), static_cast<std::uint32_t>(start)});
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    finish(s);
  };

  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), moves::later);
    const moves::Entry e = open_.back();
    open_.pop_back();
    Node& cur = nodes[e.node];
    const std::uint32_t g = ~static_cast<std::uint32_t>(e.key);
    if (cur.stamp == closed_tag || cur.g != g) continue;  // stale
    const int layer = static_cast<int>(e.node / static_cast<std::uint32_t>(n));
    const int a = static_cast<int>(e.node - static_cast<std::uint32_t>(layer * n));
    if (a == goal && static_cast<int>(g) >= goal_from) {
      out.path.resize(static_cast<size_t>(g) + 1);
      std::uint32_t id = e.node;
      Cell prev{};
      for (auto k = static_cast<int>(g);; --k) {
        const Cell c = grid.cell(static_cast<int>(id % static_cast<std::uint32_t>(n)));
        out.path[static_cast<size_t>(k)] = {c, req.t0 + k};
        if (k < static_cast<int>(g) && !(c == prev)) out.cost += move_cost(c, prev);
        prev = c;
        if (k == 0) break;
        id = nodes[id].parent;
      }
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
    const std::uint32_t ng = g + 1;
    auto relax = [&](int b) {
      if (!move_allowed(risk, a, b, layer)) return;
      const std::uint32_t id = static_cast<std::uint32_t>(next_layer * n + b);
      Node& nb = nodes[id];
      if (nb.stamp == closed_tag || (nb.stamp == open_tag && nb.g <= ng)) return;
      nb = {open_tag, ng, e.node};
      open_.push_back({moves::key(f_of(b, ng), ng), id});
      std::push_heap(open_.begin(), open_.end(), moves::later);
      ++generated;
    };
    for (int m = 0; m < dirs; ++m)
      if (moves::geometric(grid, x, y, m) && !grid.blocked(a + moves::kDy[m] * w + moves::kDx[m]))
        relax(a + moves::kDy[m] * w + moves::kDx[m]);
    if (layer < last) relax(a);  // wait; beyond the last layer a wait changes nothing
  }
  done(PlanStatus::no_path);
}

}  // namespace foresight::planners
