#include "planners/sipp.hpp"

#include <algorithm>

#include "core/timer.hpp"

namespace foresight::planners {

void Sipp::clear() {
  stamp_.clear();
  first_.clear();
  count_.clear();
  pool_.clear();
  labels_.clear();
  open_.clear();
  generation_ = 0;
}

std::pair<int, int> Sipp::intervals(int cell, int start) {
  const auto c = static_cast<size_t>(cell);
  if (stamp_[c] == generation_) return {first_[c], count_[c]};
  const int first = static_cast<int>(pool_.size());
  const int last = static_cast<int>(layers_.size()) - 1;
  int lo = -1;  // start of the current free run of equal cost, -1 outside one
  double run_cost = 0.0;
  for (int k = 0; k <= last; ++k) {
    const bool free = !layers_[static_cast<size_t>(k)][c] || (k == 0 && cell == start);
    const double ck = free ? risk_->cost(cell, k) : 0.0;
    if (lo >= 0 && (!free || ck != run_cost)) {  // the run ends: blocked, or the cost changes
      pool_.push_back({cell, lo, k - 1, -1, run_cost});
      lo = -1;
    }
    if (free && lo < 0) {
      lo = k;
      run_cost = ck;
    }
  }
  if (lo >= 0) pool_.push_back({cell, lo, kForever, -1, run_cost});
  stamp_[c] = generation_;
  first_[c] = first;
  count_[c] = static_cast<int>(pool_.size()) - first;
  return {first, count_[c]};
}

bool Sipp::insert(int state, int t, double c, int parent) {
  State& st = pool_[static_cast<size_t>(state)];
  // Beyond the last layer the problem is static: times compare clamped.
  const int last = static_cast<int>(layers_.size()) - 1;
  const int tc = std::min(t, last);
  const double per_tick = wait_cost_ + st.cost;  // waiting in this interval
  auto dominates = [&](int t1, double c1, int t2, double c2) {
    return t1 <= t2 && c1 + per_tick * (t2 - t1) <= c2 + kEps;
  };
  for (int l = st.head; l >= 0; l = labels_[static_cast<size_t>(l)].next) {
    const Label& o = labels_[static_cast<size_t>(l)];
    if (dominates(std::min(o.t, last), o.c, tc, c)) return false;
  }
  // Unlink the open labels the new one dominates (closed ones stay: by
  // transitivity they still only prune what the new label would).
  for (int* link = &st.head; *link >= 0;) {
    Label& o = labels_[static_cast<size_t>(*link)];
    if (!o.closed && dominates(tc, c, std::min(o.t, last), o.c)) {
      o.dead = true;
      *link = o.next;
    } else {
      link = &o.next;
    }
  }
  labels_.push_back({state, t, parent, st.head, c, false, false});
  st.head = static_cast<int>(labels_.size()) - 1;
  return true;
}

void Sipp::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                 PlanResult& out) {
  Stopwatch clock;
  const Grid& grid = risk.grid();
  auto finish = [&](PlanStatus s) {
    out.status = s;
    out.stats.time_ms = clock.elapsed_ms();
  };
  if (const auto s = screen_request(req, grid, out)) return finish(*s);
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
  labels_.clear();
  open_.clear();
  risk_ = &risk;
  layers_.resize(static_cast<size_t>(risk.layers()));
  for (int k = 0; k < risk.layers(); ++k) layers_[static_cast<size_t>(k)] = risk.layer(k);
  const int start = grid.index(req.start), goal = grid.index(req.goal);

  // The goal is reached only from the first tick (>= 1) of its last free
  // run, from which it stays free (its unbounded safe interval, which the
  // risk cost may split into several intervals of constant cost).
  const auto [gfirst, gcount] = intervals(goal, start);
  if (gcount == 0 || pool_[static_cast<size_t>(gfirst + gcount - 1)].hi != kForever)
    return finish(PlanStatus::no_path);
  int goal_lo = pool_[static_cast<size_t>(gfirst + gcount - 1)].lo;
  for (int j = gfirst + gcount - 1; j > gfirst && pool_[static_cast<size_t>(j - 1)].hi + 1 == goal_lo; --j)
    goal_lo = pool_[static_cast<size_t>(j - 1)].lo;
  goal_lo = std::max(goal_lo, 1);
  const int last_layer = risk.layers() - 1;
  const Connectivity conn = grid.connectivity();
  const int dirs = moves::count(grid);
  const double w1 = std::min(wait_cost_, 1.0);
  auto push = [&](int id) {
    const Label& l = labels_[static_cast<size_t>(id)];
    const int cell = pool_[static_cast<size_t>(l.state)].cell;
    const double h =
        moves::timed_bound(moves::distance(grid.cell(cell), req.goal, conn), goal_lo - l.t, w1);
    open_.push_back({l.c + h, l.c, static_cast<std::uint32_t>(id)});
    std::push_heap(open_.begin(), open_.end(), moves::later);
  };

  const int s0 = intervals(start, start).first;  // its first interval starts at 0
  insert(s0, 0, 0.0, -1);
  push(0);
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    finish(s);
  };

  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), moves::later);
    const int id = static_cast<int>(open_.back().node);
    open_.pop_back();
    const Label cur = labels_[static_cast<size_t>(id)];  // a copy: insert() may grow the pool
    if (cur.closed || cur.dead) continue;
    if (pool_[static_cast<size_t>(cur.state)].cell == goal && cur.t >= goal_lo) {
      // Walk back: a label's cell is held from its arrival tick until the
      // tick before its successor's arrival (waits), entered by one move.
      out.path.resize(static_cast<size_t>(cur.t) + 1);
      int k = cur.t;
      for (int l = id; l >= 0; l = labels_[static_cast<size_t>(l)].parent) {
        const Label& lb = labels_[static_cast<size_t>(l)];
        const Cell c = grid.cell(pool_[static_cast<size_t>(lb.state)].cell);
        for (; k >= lb.t; --k) out.path[static_cast<size_t>(k)] = {c, req.t0 + k};
      }
      out.cost = cur.c;
      return done(PlanStatus::found);
    }
    if (limit.max_expansions > 0 && expansions >= limit.max_expansions)
      return done(PlanStatus::limit_reached);
    if (limit.max_time_ms > 0.0 && (expansions & 1023) == 0 &&
        clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    labels_[static_cast<size_t>(id)].closed = true;
    ++expansions;

    const State here = pool_[static_cast<size_t>(cur.state)];  // a copy: intervals() may grow the pool
    const int a = here.cell, x = a % w, y = a / w;
    for (int m = 0; m < dirs; ++m) {
      if (!moves::geometric(grid, x, y, m)) continue;
      const int b = a + moves::kDy[m] * w + moves::kDx[m];
      if (grid.blocked(b)) continue;
      const double len = moves::length(m);
      const auto [first, count] = intervals(b, start);
      for (int j = first; j < first + count; ++j) {
        const State nb = pool_[static_cast<size_t>(j)];
        const int t0 = std::max(cur.t + 1, nb.lo);  // earliest arrival in this interval
        if (t0 > here.hi + 1) break;                // later intervals start later still
        if (t0 > nb.hi) continue;
        // Waiting in a costs wait_cost + here.cost a tick, in b wait_cost +
        // nb.cost: when a is the cheaper place to wait, every later arrival
        // in the window may be the better one (without risk costs both are
        // equal and only the earliest is kept). Beyond the last layer times
        // are equivalent, so the window stops there.
        const int t1 = here.cost < nb.cost
                           ? std::min({here.hi + 1, nb.hi, std::max(t0, last_layer)})
                           : t0;
        for (int t = t0; t <= t1; ++t) {
          // Leaving at the last safe tick of a: the swap rule may forbid it.
          if (risk.blocked(a, t) && risk.blocked(b, t - 1)) continue;
          const double c = cur.c + (wait_cost_ + here.cost) * (t - 1 - cur.t) + len + nb.cost;
          if (!insert(j, t, c, id)) continue;
          push(static_cast<int>(labels_.size()) - 1);
          ++generated;
        }
      }
    }
    // Waiting on in a into its next interval, when only the risk cost
    // changes between them (no blocked tick in between).
    if (here.hi != kForever) {
      const auto [first, count] = intervals(a, start);
      const int j = cur.state + 1;
      if (j < first + count && pool_[static_cast<size_t>(j)].lo == here.hi + 1) {
        const int t = here.hi + 1;
        const double c = cur.c + (wait_cost_ + here.cost) * (t - 1 - cur.t) + wait_cost_ +
                         pool_[static_cast<size_t>(j)].cost;
        if (insert(j, t, c, id)) {
          push(static_cast<int>(labels_.size()) - 1);
          ++generated;
        }
      }
    }
  }
  done(PlanStatus::no_path);
}

}  // namespace foresight::planners
