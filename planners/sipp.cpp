#include "planners/sipp.hpp"

#include <algorithm>
#include <utility>

#include "core/timer.hpp"

namespace foresight::planners {

void Sipp::clear() {
  slots_.clear();
  extra_.clear();
  cells_ = 0;
  labels_.clear();
  open_.clear();
  generation_ = 0;
}

void Sipp::compute_intervals(Slot& s, int cell, int x, int y) {
  s.stamp = generation_;
  if (one_byte_ && !near_.contains(x, y)) {
    const bool blocked_last = last_map_[static_cast<size_t>(cell)] != 0;
    s.first = {0, blocked_last ? last_layer_ - 1 : kForever, -1, 1, 0.0};
    return;
  }
  scan_layers(s, cell, x, y);
}

void Sipp::scan_layers(Slot& s, int cell, int x, int y) {
  const auto c = static_cast<size_t>(cell);
  const int last = last_layer_;
  // A layer whose dynamic box misses the cell equals the static grid there:
  // free (the search skips static cells) at cost 0.
  const bool costs = risk_->has_cost();
  int count = 0;
  s.more = cells_ + static_cast<int>(extra_.size());
  auto add = [&](int lo, int hi, double cost) {
    const State st{lo, hi, -1, 0, cost};
    if (count++ == 0)
      s.first = st;
    else
      extra_.push_back(st);
  };
  int lo = -1;  // start of the current free run of equal cost, -1 outside one
  double run_cost = 0.0;
  for (int k = 0; k <= last; ++k) {
    const auto kk = static_cast<size_t>(k);
    const bool inside = boxes_[kk].contains(x, y);
    const bool free = !inside || !layers_[kk][c] || (k == 0 && cell == start_);
    const double ck = costs && free && inside ? risk_->cost(cell, k) : 0.0;
    if (lo >= 0 && (!free || ck != run_cost)) {  // the run ends: blocked, or the cost changes
      add(lo, k - 1, run_cost);
      lo = -1;
    }
    if (free && lo < 0) {
      lo = k;
      run_cost = ck;
    }
  }
  if (lo >= 0) add(lo, kForever, run_cost);
  s.first.count = count;
}

bool Sipp::insert_among(int id, int cell, State& st, int t, double c, int parent,
                        double per_tick) {
  // Beyond the last layer the problem is static: times compare clamped.
  const int last = last_layer_;
  const int tc = std::min(t, last);
  auto dominates = [&](int t1, double c1, int t2, double c2) {
    return t1 <= t2 && c1 + per_tick * (t2 - t1) <= c2 + kEps;
  };
  // The newest label (st.head) was checked by insert().
  for (int l = labels_[static_cast<size_t>(st.head)].next; l >= 0; l = labels_[static_cast<size_t>(l)].next) {
    const Label& o = labels_[static_cast<size_t>(l)];
    if (dominates(std::min(o.t, last), o.c, tc, c)) return false;
  }
  // Unlink the open labels the new one dominates (closed ones stay: by
  // transitivity they still only prune what the new label would).
  for (int* link = &st.head; *link >= 0;) {
    Label& o = labels_[static_cast<size_t>(*link)];
    if (!(o.flags & kClosed) && dominates(tc, c, std::min(o.t, last), o.c)) {
      o.flags |= kDead;
      *link = o.next;
    } else {
      link = &o.next;
    }
  }
  labels_.push_back({id, cell, t, parent, st.head, 0, c});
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
  const int n = grid.size();
  if (cells_ != n) {
    slots_.assign(static_cast<size_t>(n), Slot{});
    cells_ = n;
    generation_ = 0;
  }
  row_of_ = moves::RowOf::of(grid.width(), n);
  if (++generation_ == 0) {  // wrapped: clear the stamps once
    for (Slot& sl : slots_) sl.stamp = 0;
    generation_ = 1;
  }
  extra_.clear();
  labels_.clear();
  open_.clear();
  risk_ = &risk;
  last_layer_ = risk.layers() - 1;
  one_byte_ = !risk.has_cost() && last_layer_ > 0;
  layers_.resize(static_cast<size_t>(risk.layers()));
  boxes_.resize(static_cast<size_t>(risk.layers()));
  near_ = {};
  last_map_ = risk.layer(last_layer_);
  for (int k = 0; k < risk.layers(); ++k) {
    layers_[static_cast<size_t>(k)] = risk.layer(k);
    const RiskMap::Box& b = boxes_[static_cast<size_t>(k)] = risk.dynamic_box(k);
    if (k + 1 < risk.layers() && !b.empty()) near_.add(b.x0, b.y0, b.x1, b.y1);
  }
  const int start = start_ = grid.index(req.start), goal = grid.index(req.goal);

  // The goal is reached only from the first tick (>= 1) of its last free
  // run, from which it stays free (its unbounded safe interval, which the
  // risk cost may split into several intervals of constant cost).
  const Slot& gs = slot(goal, req.goal.x, req.goal.y);
  const int goal_count = gs.first.count;
  if (goal_count == 0 || state(interval_id(gs, goal, goal_count - 1)).hi != kForever)
    return finish(PlanStatus::no_path);
  int goal_lo = state(interval_id(gs, goal, goal_count - 1)).lo;
  for (int j = goal_count - 1; j > 0 && state(interval_id(gs, goal, j - 1)).hi + 1 == goal_lo; --j)
    goal_lo = state(interval_id(gs, goal, j - 1)).lo;
  goal_lo = std::max(goal_lo, 1);
  State& first = slot(start, req.start.x, req.start.y).first;  // the start's interval starts at 0
  insert(start, start, first, 0, 0.0, -1, wait_cost_ + first.cost);
  const bool eight = grid.connectivity() == Connectivity::eight;
  PlanStatus status;
  if (risk.has_cost())
    status = eight ? search<8, true>(req, risk, limit, clock, goal, goal_lo, out)
                   : search<4, true>(req, risk, limit, clock, goal, goal_lo, out);
  else
    status = eight ? search<8, false>(req, risk, limit, clock, goal, goal_lo, out)
                   : search<4, false>(req, risk, limit, clock, goal, goal_lo, out);
  finish(status);
}

template <int kDirs, bool kCost>
PlanStatus Sipp::search(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                        const Stopwatch& clock, int goal, int goal_lo, PlanResult& out) {
  const Grid& grid = risk.grid();
  const int w = grid.width(), h = grid.height();
  constexpr Connectivity conn = kDirs == 8 ? Connectivity::eight : Connectivity::four;
  const double wait = wait_cost_, w1 = std::min(wait, 1.0);
  // Pushes the newest label, (t, c) at cell (cx, cy).
  auto push = [&](int cx, int cy, int t, double c) {
    const double hv = moves::timed_bound(moves::distance({cx, cy}, req.goal, conn), goal_lo - t, w1);
    open_.push({c + hv, c, static_cast<std::uint32_t>(labels_.size() - 1)});
  };
  push(req.start.x, req.start.y, 0, 0.0);
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    return s;
  };

  while (!open_.empty()) {
    const int id = static_cast<int>(open_.pop().node);
    // Copies, field by field: insert() may grow the pool and slot() extra_;
    // and the label and its state were often written just before (the label
    // pushed last comes out first), so each field is read as it was stored:
    // a wider read of several narrower stores stalls.
    const Label& lr = labels_[static_cast<size_t>(id)];
    if (lr.flags != 0) continue;  // closed, or dominated while open
    const struct {
      int state, cell, t;
      double c;
    } cur{lr.state, lr.cell, lr.t, lr.c};
    const State& sr = state(cur.state);
    const struct {
      int hi;
      double cost;
    } here{sr.hi, sr.cost};
    if (cur.cell == goal && cur.t >= goal_lo) {
      // Walk back: a label's cell is held from its arrival tick until the
      // tick before its successor's arrival (waits), entered by one move.
      out.path.resize(static_cast<size_t>(cur.t) + 1);
      int k = cur.t;
      for (int l = id; l >= 0; l = labels_[static_cast<size_t>(l)].parent) {
        const Label& lb = labels_[static_cast<size_t>(l)];
        const Cell c = grid.cell(lb.cell);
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
    labels_[static_cast<size_t>(id)].flags = kClosed;
    ++expansions;

    const int a = cur.cell, y = row_of_(a), x = a - y * w;
    const double wait_here = kCost ? wait + here.cost : wait;
    // One move, direction m (moves::kDx, kDy), unrolled with constant offsets.
    auto move = [&]<int m>() {
      constexpr int dx = moves::kDx[m], dy = moves::kDy[m];
      const int bx = x + dx, by = y + dy;
      if ((dx > 0 && bx >= w) || (dx < 0 && x == 0) || (dy > 0 && by >= h) || (dy < 0 && y == 0)) return;
      const int b = a + dy * w + dx;
      if constexpr (m >= 4)  // a diagonal cuts no static corner
        if (grid.blocked(a + dx) || grid.blocked(a + dy * w)) return;
      if (grid.blocked(b)) return;
      constexpr double len = m < 4 ? 1.0 : kSqrt2;
      Slot& sb = slot(b, bx, by);
      for (int j = 0; j < sb.first.count; ++j) {
        // Interval j of b, state nid: the slot's first, then extra_'s
        // (insert() grows labels_ only).
        const int nid = interval_id(sb, b, j);
        State& nb = j == 0 ? sb.first : extra_[static_cast<size_t>(nid - cells_)];
        const int t0 = std::max(cur.t + 1, nb.lo);  // earliest arrival in this interval
        if (t0 > here.hi + 1) break;                // later intervals start later still
        if (t0 > nb.hi) continue;
        // Waiting in a costs wait_cost + here.cost a tick, in b wait_cost +
        // nb.cost: when a is the cheaper place to wait, every later arrival
        // in the window may be the better one (without risk costs both are
        // equal and only the earliest is kept). Beyond the last layer times
        // are equivalent, so the window stops there.
        const int t1 = kCost && here.cost < nb.cost
                           ? std::min({here.hi + 1, nb.hi, std::max(t0, last_layer_)})
                           : t0;
        for (int t = t0; t <= t1; ++t) {
          // Leaving at the last safe tick of a: the swap rule may forbid it
          // (a is free until here.hi, so it can only bite after).
          if (t > here.hi && risk.blocked(a, t) && risk.blocked(b, t - 1)) continue;
          double c = cur.c + wait_here * (t - 1 - cur.t) + len;
          if constexpr (kCost) c += nb.cost;
          if (!insert(nid, b, nb, t, c, id, kCost ? wait + nb.cost : wait)) continue;
          push(bx, by, t, c);
          ++generated;
        }
      }
    };
    [&]<int... m>(std::integer_sequence<int, m...>) {
      (move.template operator()<m>(), ...);
    }(std::make_integer_sequence<int, kDirs>{});
    // Waiting on in a into its next interval, when only the risk cost
    // changes between them (no blocked tick in between).
    if (kCost && here.hi != kForever) {
      const Slot& sa = slots_[static_cast<size_t>(a)];
      const int j = cur.state < cells_ ? 1 : cur.state - sa.more + 2;  // the next interval's index
      if (j < sa.first.count) {
        const int nid = interval_id(sa, a, j);
        State& next = state(nid);
        if (next.lo == here.hi + 1) {
          const int t = here.hi + 1;
          const double c = cur.c + wait_here * (t - 1 - cur.t) + wait + next.cost;
          if (insert(nid, a, next, t, c, id, wait + next.cost)) {
            push(x, y, t, c);
            ++generated;
          }
        }
      }
    }
  }
  return done(PlanStatus::no_path);
}

}  // namespace foresight::planners
