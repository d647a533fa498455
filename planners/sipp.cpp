#include "planners/sipp.hpp"

#include <algorithm>

#include "core/timer.hpp"

namespace foresight::planners {

void Sipp::clear() {
  stamp_.clear();
  first_.clear();
  count_.clear();
  pool_.clear();
  open_.clear();
  generation_ = 0;
}

std::pair<int, int> Sipp::intervals(int cell, int start) {
  const auto c = static_cast<size_t>(cell);
  if (stamp_[c] == generation_) return {first_[c], count_[c]};
  const int first = static_cast<int>(pool_.size());
  const int last = static_cast<int>(layers_.size()) - 1;
  int lo = -1;  // start of the current free run, -1 outside one
  for (int k = 0; k <= last; ++k) {
    const bool free = !layers_[static_cast<size_t>(k)][c] || (k == 0 && cell == start);
    if (free && lo < 0) lo = k;
    if (!free && lo >= 0) {
      pool_.push_back({cell, lo, k - 1, -1, -1, false});
      lo = -1;
    }
  }
  if (lo >= 0) pool_.push_back({cell, lo, kForever, -1, -1, false});
  stamp_[c] = generation_;
  first_[c] = first;
  count_[c] = static_cast<int>(pool_.size()) - first;
  return {first, count_[c]};
}

void Sipp::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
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
  if (stamp_.size() != static_cast<size_t>(n)) {
    stamp_.assign(static_cast<size_t>(n), 0);
    first_.assign(static_cast<size_t>(n), 0);
    count_.assign(static_cast<size_t>(n), 0);
    generation_ = 0;
  }
  if (++generation_ == 0) {  // wrapped: clear the stamps once
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    generation_ = 1;
  }
  pool_.clear();
  open_.clear();
  layers_.resize(static_cast<size_t>(risk.layers()));
  for (int k = 0; k < risk.layers(); ++k) layers_[static_cast<size_t>(k)] = risk.layer(k);
  const int start = grid.index(req.start), goal = grid.index(req.goal);

  // The goal is reached only in its unbounded safe interval.
  const auto [gfirst, gcount] = intervals(goal, start);
  if (gcount == 0 || pool_[static_cast<size_t>(gfirst + gcount - 1)].hi != kForever)
    return finish(PlanStatus::no_path);
  const Connectivity conn = grid.connectivity();
  const int dirs = moves::count(grid);
  // f = g + h, h the fewest moves. (Raising f to goal_lo, as space-time A*
  // does, would make states of different g tie in f; the tie-break towards
  // the larger g would then close an interval at a later arrival than its
  // earliest.)
  auto f_of = [&](int cell, int g) { return g + moves::ticks(grid.cell(cell), req.goal, conn); };
  auto push = [&](int id) {
    const State& s = pool_[static_cast<size_t>(id)];
    open_.push_back(
        {moves::key(static_cast<std::uint32_t>(f_of(s.cell, s.g)), static_cast<std::uint32_t>(s.g)),
         static_cast<std::uint32_t>(id)});
    std::push_heap(open_.begin(), open_.end(), moves::later);
  };

  const int s0 = intervals(start, start).first;  // its first interval starts at 0
  pool_[static_cast<size_t>(s0)].g = 0;
  push(s0);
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
    const int id = static_cast<int>(e.node);
    const auto g = static_cast<int>(~static_cast<std::uint32_t>(e.key));
    {
      const State& cur = pool_[static_cast<size_t>(id)];
      if (cur.closed || cur.g != g) continue;  // stale
      if (cur.cell == goal && cur.hi == kForever) {
        // Walk back: a state is held from its arrival tick g until the tick
        // before its successor's arrival (waits), entered by one move.
        out.path.resize(static_cast<size_t>(g) + 1);
        int k = g;
        for (int s = id;;) {
          const State& st = pool_[static_cast<size_t>(s)];
          const Cell c = grid.cell(st.cell);
          for (; k >= st.g; --k) out.path[static_cast<size_t>(k)] = {c, req.t0 + k};
          if (st.parent < 0) break;
          out.cost += move_cost(grid.cell(pool_[static_cast<size_t>(st.parent)].cell), c);
          s = st.parent;
        }
        return done(PlanStatus::found);
      }
    }
    if (limit.max_expansions > 0 && expansions >= limit.max_expansions)
      return done(PlanStatus::limit_reached);
    if (limit.max_time_ms > 0.0 && (expansions & 1023) == 0 &&
        clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    pool_[static_cast<size_t>(id)].closed = true;
    ++expansions;

    const State cur = pool_[static_cast<size_t>(id)];  // a copy: intervals() may grow the pool
    const int a = cur.cell, x = a % w, y = a / w;
    for (int m = 0; m < dirs; ++m) {
      if (!moves::geometric(grid, x, y, m)) continue;
      const int b = a + moves::kDy[m] * w + moves::kDx[m];
      if (grid.blocked(b)) continue;
      const auto [first, count] = intervals(b, start);
      for (int j = first; j < first + count; ++j) {
        State& nb = pool_[static_cast<size_t>(j)];
        const int t = std::max(g + 1, nb.lo);  // earliest arrival in this interval
        if (t > cur.hi + 1) break;             // later intervals start later still
        if (t > nb.hi) continue;
        // Leaving at the last safe tick of a: the swap rule may forbid it.
        if (t == cur.hi + 1 && risk.blocked(a, t) && risk.blocked(b, t - 1)) continue;
        if (nb.closed || (nb.g >= 0 && nb.g <= t)) continue;
        nb.g = t;
        nb.parent = id;
        push(j);
        ++generated;
      }
    }
  }
  done(PlanStatus::no_path);
}

}  // namespace foresight::planners
