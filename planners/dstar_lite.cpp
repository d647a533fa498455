#include "planners/dstar_lite.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "planners/grid_moves.hpp"

namespace foresight::planners {

void DStarLite::clear() {
  active_ = false;
  grid_ = nullptr;
  nodes_.clear();
  touched_.clear();
  heap_.clear();
  pos_.clear();
  static_.clear();
  map_.clear();
  seen_.clear();
  next_.clear();
  seen_gen_ = 0;
  open_in_lists_ = false;
}

double DStarLite::heuristic(int a, int b) const {
  return moves::distance({a % width_, a / width_}, {b % width_, b / width_}, conn_);
}

namespace {
// Keys snapped to multiples of 2^-24: sums of 1 and sqrt 2 taken in different
// orders (octile h, km) differ in their last bits, and such noise would
// order keys that tie exactly (the k2 tie-break then fails and stale cells
// are left in the queue). Snapping makes them tie again; 8-connected only,
// 4-connected costs are small integers and exact.
inline double snap(double v) { return std::nearbyint(v * 16777216.0) * (1.0 / 16777216.0); }
}  // namespace

DStarLite::Key DStarLite::key_of(int s) const {
  const double m = std::min(nodes_[static_cast<size_t>(s)].g, nodes_[static_cast<size_t>(s)].rhs);
  if (dirs_ == 4) return {m + heuristic(start_, s) + km_, m};
  return {snap(m + heuristic(start_, s) + km_), snap(m)};
}

double DStarLite::best_successor(int s, int* arg) const {
  const int x = s % width_, y = s / width_;
  double best = kInf;
  int at = -1;
  for (int m = 0; m < dirs_; ++m) {
    if (!geometric(x, y, m)) continue;
    const int v = s + offset_[m];
    const double c = cost(v, m) + nodes_[static_cast<size_t>(v)].g;
    if (c < best) {
      best = c;
      at = v;
    }
  }
  if (arg) *arg = at;
  return best;
}

// ---- priority queue with positions --------------------------------------

void DStarLite::sift_up(size_t i) {
  const Entry e = heap_[i];
  while (i > 0) {
    const size_t p = (i - 1) / 2;
    if (!before(e, heap_[p])) break;
    heap_[i] = heap_[p];
    pos_[static_cast<size_t>(heap_[i].cell)] = static_cast<int>(i);
    i = p;
  }
  heap_[i] = e;
  pos_[static_cast<size_t>(e.cell)] = static_cast<int>(i);
}

void DStarLite::sift_down(size_t i) {
  const Entry e = heap_[i];
  const size_t n = heap_.size();
  for (;;) {
    size_t c = 2 * i + 1;
    if (c >= n) break;
    if (c + 1 < n && before(heap_[c + 1], heap_[c])) ++c;
    if (!before(heap_[c], e)) break;
    heap_[i] = heap_[c];
    pos_[static_cast<size_t>(heap_[i].cell)] = static_cast<int>(i);
    i = c;
  }
  heap_[i] = e;
  pos_[static_cast<size_t>(e.cell)] = static_cast<int>(i);
}

void DStarLite::heap_insert(int cell, Key k) {
  heap_.push_back({k, cell});
  sift_up(heap_.size() - 1);
}

void DStarLite::heap_update(int cell, Key k) {
  const auto i = static_cast<size_t>(pos_[static_cast<size_t>(cell)]);
  const bool up = less(k, heap_[i].key);
  heap_[i].key = k;
  if (up)
    sift_up(i);
  else
    sift_down(i);
}

void DStarLite::heap_remove(int cell) {
  const auto i = static_cast<size_t>(pos_[static_cast<size_t>(cell)]);
  pos_[static_cast<size_t>(cell)] = -1;
  const Entry last = heap_.back();
  heap_.pop_back();
  if (i == heap_.size()) return;
  heap_[i] = last;
  pos_[static_cast<size_t>(last.cell)] = static_cast<int>(i);
  if (i > 0 && before(last, heap_[(i - 1) / 2]))
    sift_up(i);
  else
    sift_down(i);
}

// ---- D* Lite, Fig. 4 ---------------------------------------------------------

void DStarLite::update_vertex(int u) {
  const auto i = static_cast<size_t>(u);
  const bool queued = pos_[i] >= 0;
  if (nodes_[i].g != nodes_[i].rhs) {
    if (queued)
      heap_update(u, key_of(u));
    else
      heap_insert(u, key_of(u));
  } else if (queued) {
    heap_remove(u);
  }
}

void DStarLite::restart(const Grid& grid, const std::uint8_t* layer0, Cell start, Cell goal, bool same_static) {
  grid_ = &grid;
  width_ = grid.width();
  height_ = grid.height();
  cells_ = grid.size();
  conn_ = grid.connectivity();
  dirs_ = moves::count(grid);
  for (int m = 0; m < 8; ++m) offset_[m] = moves::kDy[m] * width_ + moves::kDx[m];
  row_of_ = moves::RowOf::of(width_, cells_);
  const auto n = static_cast<size_t>(cells_);
  if (!same_static) static_.assign(grid.data().begin(), grid.data().end());
  map_.assign(layer0, layer0 + n);
  if (nodes_.size() == n && !touched_all_) {
    // Only the cells whose rhs was made finite since the last restart differ
    // from the initial state (g follows rhs, and a cell is queued only when
    // g != rhs): reset those, not the whole grid.
    for (const int c : touched_) {
      const auto i = static_cast<size_t>(c);
      nodes_[i].g = nodes_[i].rhs = kInf;
      pos_[i] = -1;
    }
  } else {
    nodes_.assign(n, Node{kInf, kInf});
    pos_.assign(n, -1);
  }
  touched_.clear();
  touched_all_ = false;
  heap_.clear();
  if (seen_.size() != n) {
    seen_.assign(n, 0);
    seen_gen_ = 0;
  }
  if (next_.size() != n) next_.assign(n, 0);
  start_ = last_ = grid.index(start);
  goal_ = grid.index(goal);
  km_ = 0.0;
  nodes_[static_cast<size_t>(goal_)].rhs = 0.0;
  touched_.push_back(goal_);
  heap_insert(goal_, key_of(goal_));
  active_ = true;
  fresh_ = true;
  open_in_lists_ = false;
  ++restarts_;
}

bool DStarLite::changes_exceed(const std::uint8_t* layer0, size_t limit) const {
  const auto n = static_cast<size_t>(cells_);
  const std::uint8_t* const seen = map_.data();
  // Blocks of 512 cells, counted by a loop the compiler vectorises; the
  // limit is checked after each block.
  size_t changed = 0, i = 0;
  for (; i + 512 <= n; i += 512) {
    for (size_t k = i; k < i + 512; k += 128) {
      std::uint8_t block = 0;  // at most 128: byte lanes suffice
      for (size_t j = k; j < k + 128; ++j)
        block = static_cast<std::uint8_t>(block + (seen[j] != layer0[j]));
      changed += block;
    }
    if (changed > limit) return true;
  }
  for (; i < n; ++i) changed += seen[i] != layer0[i];
  return changed > limit;
}

bool DStarLite::fresh_compute(const Termination& limit, long long& expansions,
                              long long& generated, const Stopwatch& clock) {
  fresh_ = false;
  heap_remove(goal_);  // restart() queued it; the lists take over
  level_.clear();
  next_level_.clear();
  level_.push_back(goal_);
  open_in_lists_ = true;
  const int sx = start_ % width_, sy = start_ / width_;
  const long long max_exp = limit.max_expansions;
  const bool timed_limit = limit.max_time_ms > 0.0;
  for (;;) {
    if (level_.empty()) {
      if (next_level_.empty()) break;
      std::swap(level_, next_level_);
    }
    const int u = level_.back();
    const auto ui = static_cast<size_t>(u);
    if (nodes_[ui].g != kInf) {  // settled through a better entry
      level_.pop_back();
      continue;
    }
    if ((max_exp > 0 && expansions >= max_exp) ||
        (timed_limit && (expansions & 255) == 0 && clock.elapsed_ms() > limit.max_time_ms)) {
      hand_over();
      return false;
    }
    level_.pop_back();
    ++expansions;
    nodes_[ui].g = nodes_[ui].rhs;
    if (u == start_) break;
    if (map_[ui]) continue;  // edges into a blocked cell cost infinity
    const int uy = row_of_(u), ux = u - uy * width_;
    const int hu = std::abs(ux - sx) + std::abs(uy - sy);
    const double c = nodes_[ui].g + 1.0;
    for (int m = 0; m < 4; ++m) {
      const int px = ux - moves::kDx[m], py = uy - moves::kDy[m];
      if (px < 0 || py < 0 || px >= width_ || py >= height_) continue;
      const int s = u - offset_[m];
      const auto si = static_cast<size_t>(s);
      if (s == goal_ || nodes_[si].g != kInf || !(c < nodes_[si].rhs)) continue;
      if (nodes_[si].rhs == kInf) touched_.push_back(s);
      nodes_[si].rhs = c;
      next_[si] = static_cast<std::uint8_t>(m);  // s's best move so far: to u
      // f stays (h one less: towards the start) or grows by 2.
      (std::abs(px - sx) + std::abs(py - sy) < hu ? level_ : next_level_).push_back(s);
      ++generated;
    }
  }
  return true;  // the open cells stay in the lists until a repair needs them (hand_over)
}

void DStarLite::hand_over() {
  if (!open_in_lists_) return;
  open_in_lists_ = false;
  for (const auto* list : {&level_, &next_level_})
    for (const int c : *list) {
      const auto i = static_cast<size_t>(c);
      if (nodes_[i].g == kInf && nodes_[i].rhs < kInf && pos_[i] < 0) heap_insert(c, key_of(c));
    }
}

void DStarLite::apply_changes(const std::uint8_t* layer0) {
  const auto n = static_cast<size_t>(cells_);
  std::uint8_t* const seen = map_.data();
  for (size_t w = 0; w < n; w += 8) {
    const size_t len = std::min<size_t>(8, n - w);
    std::uint64_t a = 0, b = 0;
    std::memcpy(&a, seen + w, len);
    std::memcpy(&b, layer0 + w, len);
    if (a == b) continue;
    for (size_t i = w; i < w + len; ++i) {
      if (seen[i] == layer0[i]) continue;
      seen[i] = layer0[i];
      // Edges u -> v into v changed (Fig. 4, lines 29-36); the ones out of v did not.
      const int v = static_cast<int>(i), vx = v % width_, vy = v / width_;
      const bool now_blocked = layer0[i] != 0;
      for (int m = 0; m < dirs_; ++m) {
        // u = v - offset[m] moves in direction m into v.
        const int ux = vx - moves::kDx[m], uy = vy - moves::kDy[m];
        if (ux < 0 || uy < 0 || ux >= width_ || uy >= height_ || !geometric(ux, uy, m)) continue;
        const int u = v - offset_[m];
        if (u == goal_) continue;
        auto& r = nodes_[static_cast<size_t>(u)].rhs;
        const double len = moves::length(m), was = r;
        if (!now_blocked) {  // c_old = inf > c_new
          r = std::min(r, len + nodes_[i].g);
        } else if (r == len + nodes_[i].g) {  // rhs(u) came through v
          r = best_successor(u, nullptr);
        }
        if (was == kInf && r < kInf) touched_.push_back(u);
        update_vertex(u);
      }
    }
  }
}

bool DStarLite::compute(const Termination& limit, long long& expansions, long long& generated,
                        const Stopwatch& clock) {
  const auto st = static_cast<size_t>(start_);
  while (!heap_.empty() && (less(heap_[0].key, key_of(start_)) || nodes_[st].rhs > nodes_[st].g)) {
    if (limit.max_expansions > 0 && expansions >= limit.max_expansions) return false;
    if (limit.max_time_ms > 0.0 && (expansions & 255) == 0 &&
        clock.elapsed_ms() > limit.max_time_ms)
      return false;
    const int u = heap_[0].cell;
    const auto ui = static_cast<size_t>(u);
    const Key k_old = heap_[0].key, k_new = key_of(u);
    if (less(k_old, k_new)) {
      heap_update(u, k_new);
      continue;
    }
    ++expansions;
    const int ux = u % width_, uy = u / width_;
    if (nodes_[ui].g > nodes_[ui].rhs) {  // overconsistent: settle it
      nodes_[ui].g = nodes_[ui].rhs;
      heap_remove(u);
      if (map_[ui]) continue;  // edges into a blocked cell cost infinity
      for (int m = 0; m < dirs_; ++m) {
        const int sx = ux - moves::kDx[m], sy = uy - moves::kDy[m];
        if (sx < 0 || sy < 0 || sx >= width_ || sy >= height_ || !geometric(sx, sy, m)) continue;
        const int s = u - offset_[m];
        if (s == goal_) continue;
        auto& r = nodes_[static_cast<size_t>(s)].rhs;
        const double c = moves::length(m) + nodes_[ui].g;
        if (c < r) {
          if (r == kInf) touched_.push_back(s);
          r = c;
        }
        const bool queued = pos_[static_cast<size_t>(s)] >= 0;
        update_vertex(s);
        generated += !queued && pos_[static_cast<size_t>(s)] >= 0;
      }
    } else {  // underconsistent: raise it and repair the cells that relied on it
      const double g_old = nodes_[ui].g;
      nodes_[ui].g = kInf;
      if (!map_[ui]) {
        for (int m = 0; m < dirs_; ++m) {
          const int sx = ux - moves::kDx[m], sy = uy - moves::kDy[m];
          if (sx < 0 || sy < 0 || sx >= width_ || sy >= height_ || !geometric(sx, sy, m)) continue;
          const int s = u - offset_[m];
          if (s == goal_) continue;
          auto& r = nodes_[static_cast<size_t>(s)].rhs;
          // r was finite (g_old is), so s is listed in touched_ already.
          if (r == moves::length(m) + g_old) r = best_successor(s, nullptr);
          update_vertex(s);
        }
      }
      update_vertex(u);
    }
  }
  return true;
}

void DStarLite::follow_moves(const PlanRequest& req, PlanResult& out) {
  out.path.clear();
  int s = start_, x = req.start.x, y = req.start.y;
  out.path.push_back({req.start, req.t0});
  while (s != goal_) {  // g falls by 1 a step: at most rhs(start) steps
    const int m = next_[static_cast<size_t>(s)];
    s += offset_[m];
    x += moves::kDx[m];
    y += moves::kDy[m];
    out.path.push_back({{x, y}, req.t0 + static_cast<int>(out.path.size())});
  }
  out.cost = static_cast<double>(out.path.size() - 1);
}

bool DStarLite::extract(const PlanRequest& req, PlanResult& out) {
  out.path.clear();
  out.cost = 0.0;
  if (++seen_gen_ == 0) {
    std::fill(seen_.begin(), seen_.end(), 0u);
    seen_gen_ = 1;
  }
  int s = start_, x = req.start.x, y = req.start.y;  // s's coordinates follow the moves
  seen_[static_cast<size_t>(s)] = seen_gen_;
  out.path.push_back({req.start, req.t0});
  const Cell goal{goal_ % width_, goal_ / width_};
  while (s != goal_) {
    if (static_cast<int>(out.path.size()) > cells_) return false;
    double best = kInf, best_h = kInf;
    int at = -1, dir = -1;
    for (int m = 0; m < dirs_; ++m) {
      if (!geometric(x, y, m)) continue;
      const int v = s + offset_[m];
      const double c = cost(v, m) + nodes_[static_cast<size_t>(v)].g;
      if (!(c <= best)) continue;
      const double h = moves::distance({x + moves::kDx[m], y + moves::kDy[m]}, goal, conn_);
      if (c < best || h < best_h || (h == best_h && v < at)) {
        best = c;
        best_h = h;
        at = v;
        dir = m;
      }
    }
    if (at < 0 || best == kInf || seen_[static_cast<size_t>(at)] == seen_gen_) return false;
    seen_[static_cast<size_t>(at)] = seen_gen_;
    out.cost += moves::length(dir);
    x += moves::kDx[dir];
    y += moves::kDy[dir];
    out.path.push_back({{x, y}, req.t0 + static_cast<int>(out.path.size())});
    s = at;
  }
  // The path must cost what the search says the start is worth.
  const double want = nodes_[static_cast<size_t>(start_)].rhs;
  return std::abs(out.cost - want) <= 1e-9 * (1.0 + want);
}

void DStarLite::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                      PlanResult& out) {
  Stopwatch clock;
  out.path.clear();
  out.cost = 0.0;
  out.stats = {};
  const Grid& grid = risk.grid();
  auto finish = [&](PlanStatus s) {
    out.status = s;
    if (s != PlanStatus::found) {
      out.path.clear();
      out.cost = 0.0;
    }
    out.stats.time_ms = clock.elapsed_ms();
  };
  if (!grid.in_bounds(req.start) || grid.blocked(req.start))
    return finish(PlanStatus::invalid_start);
  if (!grid.in_bounds(req.goal) || grid.blocked(req.goal)) return finish(PlanStatus::invalid_goal);
  const std::uint8_t* layer0 = risk.layer(0);
  const bool same = active_ && grid_ == &grid && width_ == grid.width() &&
                    height_ == grid.height() && conn_ == grid.connectivity() &&
                    goal_ == grid.index(req.goal) &&
                    std::memcmp(static_.data(), grid.data().data(), static_.size()) == 0;
  if (!same || changes_exceed(layer0, static_cast<size_t>(restart_fraction_ * static_cast<double>(cells_)))) {
    restart(grid, layer0, req.start, req.goal, same);
  } else {
    start_ = grid.index(req.start);
    if (start_ != last_) {
      km_ += heuristic(last_, start_);
      last_ = start_;
    }
    apply_changes(layer0);
  }
  if (req.start == req.goal) {
    out.path.push_back({req.start, req.t0});
    return finish(PlanStatus::found);
  }
  long long& expansions = out.stats.expansions;
  long long& generated = out.stats.generated;
  if (touched_.size() > static_cast<size_t>(cells_)) {
    // Repairs without a restart listed cells again and again: the next
    // restart resets the whole grid instead (and the list stays short).
    touched_.clear();
    touched_all_ = true;
  }
  for (int attempt = 0; attempt < 2; ++attempt) {
    // A fresh search that settled the start leaves its g exact along the
    // path, and the queue holding every inconsistent cell: Fig. 4's loop
    // would only go on to expand the open cells whose keys tie with the
    // start's at a smaller k2 (many, with Manhattan ties). That work is left
    // to the next call's repair, which takes the queue as it is (as after a
    // limit), and is never done when the next call restarts.
    bool settled = false;
    if (fresh_ && dirs_ == 4) {
      if (!fresh_compute(limit, expansions, generated, clock)) return finish(PlanStatus::limit_reached);
      const auto si = static_cast<size_t>(start_);
      settled = nodes_[si].rhs < kInf && nodes_[si].g == nodes_[si].rhs;
    }
    fresh_ = false;
    if (!settled) hand_over();  // a repair, or a fresh search that did not reach the start
    if (!settled && !compute(limit, expansions, generated, clock)) return finish(PlanStatus::limit_reached);
    if (nodes_[static_cast<size_t>(start_)].rhs == kInf) return finish(PlanStatus::no_path);
    if (settled) {  // the fresh search's own moves, 1 each, lead from the start to the goal
      follow_moves(req, out);
      return finish(PlanStatus::found);
    }
    if (extract(req, out)) return finish(PlanStatus::found);
    restart(grid, layer0, req.start, req.goal, true);  // extraction failed: search afresh once
  }
  finish(PlanStatus::no_path);
}

}  // namespace foresight::planners
