#include "greedy.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>

namespace lab {

namespace fp = foresight::planners;
using foresight::Cell;

void Greedy::clear() {
  parent_.clear();
  depth_.clear();
  seen_.clear();
  open_.clear();
  stamp_ = 0;
}

void Greedy::solve(const fp::PlanRequest& req, const fp::RiskMap& risk, const fp::Termination& limit,
                   fp::PlanResult& out) {
  const auto started = std::chrono::steady_clock::now();
  auto elapsed_ms = [&] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  };
  const foresight::Grid& g = risk.grid();
  if (const auto done = fp::screen_request(req, g, out)) {
    out.status = *done;
    out.stats.time_ms = elapsed_ms();
    return;
  }
  const auto n = static_cast<size_t>(g.size());
  if (seen_.size() != n) {
    parent_.assign(n, -1);
    depth_.assign(n, 0);
    seen_.assign(n, 0);
    stamp_ = 0;
  }
  if (++stamp_ == 0) {  // the stamp wrapped: forget every old mark
    std::fill(seen_.begin(), seen_.end(), 0);
    stamp_ = 1;
  }
  const bool eight = g.connectivity() == foresight::Connectivity::eight;
  auto h = [&](Cell c) {
    const double dx = std::abs(c.x - req.goal.x), dy = std::abs(c.y - req.goal.y);
    return eight ? std::max(dx, dy) + (foresight::kSqrt2 - 1.0) * std::min(dx, dy) : dx + dy;
  };
  open_.clear();
  std::uint64_t order = 0;
  const int start = g.index(req.start), goal = g.index(req.goal);
  seen_[static_cast<size_t>(start)] = stamp_;
  parent_[static_cast<size_t>(start)] = -1;
  depth_[static_cast<size_t>(start)] = 0;
  open_.push_back({h(req.start), order++, start});
  out.status = fp::PlanStatus::no_path;
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  const int moves = eight ? 8 : 4;
  while (!open_.empty()) {
    if ((limit.max_expansions > 0 && out.stats.expansions >= limit.max_expansions) ||
        (limit.max_time_ms > 0 && elapsed_ms() > limit.max_time_ms)) {
      out.status = fp::PlanStatus::limit_reached;
      break;
    }
    std::pop_heap(open_.begin(), open_.end());
    const int cur = open_.back().cell;
    open_.pop_back();
    ++out.stats.expansions;
    if (cur == goal) {
      out.status = fp::PlanStatus::found;
      break;
    }
    const Cell c = g.cell(cur);
    const int d = depth_[static_cast<size_t>(cur)] + 1;
    for (int m = 0; m < moves; ++m) {
      const Cell s{c.x + kDx[m], c.y + kDy[m]};
      if (!g.in_bounds(s)) continue;
      // No corner cutting: a diagonal step needs both side cells free.
      if (m >= 4 && (g.blocked(Cell{s.x, c.y}) || g.blocked(Cell{c.x, s.y}))) continue;
      const int si = g.index(s);
      if (seen_[static_cast<size_t>(si)] == stamp_ || risk.blocked(si, d)) continue;
      seen_[static_cast<size_t>(si)] = stamp_;
      parent_[static_cast<size_t>(si)] = cur;
      depth_[static_cast<size_t>(si)] = d;
      open_.push_back({h(s), order++, si});
      std::push_heap(open_.begin(), open_.end());
      ++out.stats.generated;
    }
  }
  if (out.status == fp::PlanStatus::found) {
    for (int i = goal; i != -1; i = parent_[static_cast<size_t>(i)])
      out.path.push_back({g.cell(i), req.t0 + depth_[static_cast<size_t>(i)]});
    std::reverse(out.path.begin(), out.path.end());
    for (size_t i = 1; i < out.path.size(); ++i) out.cost += foresight::move_cost(out.path[i - 1].cell, out.path[i].cell);
  }
  out.stats.time_ms = elapsed_ms();
}

}  // namespace lab
