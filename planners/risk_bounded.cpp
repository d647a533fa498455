#include "planners/risk_bounded.hpp"

#include <algorithm>
#include <cmath>

#include "core/timer.hpp"
#include "planners/risk_models.hpp"

namespace foresight::planners {

void RiskBounded::clear() {
  heads_.clear();
  labels_.clear();
  open_.clear();
  generation_ = 0;
}

void RiskBounded::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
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
  if (states > kMaxStates) return finish(PlanStatus::limit_reached);
  if (heads_.size() < states) heads_.resize(states, Head{0, -1});
  if (generation_ >= 0xFFFFFFF0u) {
    for (auto& h : heads_) h.stamp = 0;
    generation_ = 0;
  }
  const std::uint32_t gen = ++generation_;
  labels_.clear();
  open_.clear();

  const int goal = grid.index(req.goal), start = grid.index(req.start);
  const int goal_from = free_from(risk, goal);
  if (goal_from > std::max(last, 1)) return finish(PlanStatus::no_path);
  const Connectivity conn = grid.connectivity();
  const int dirs = moves::count(grid);
  const double w1 = std::min(wait_cost_, 1.0);
  const bool product = form_ == Form::product;
  const double budget = product ? -std::log1p(-std::min(bound_, 1.0)) : bound_;
  constexpr double kEps = 1e-9, kRiskEps = 1e-12;
  auto step_risk = [&](int cell, int layer) {
    const double p = risk.probability(cell, layer);
    if (!product) return p;
    return p >= 1.0 ? INFINITY : -std::log1p(-p);
  };
  auto h_of = [&](int cell, int layer) {
    const int r = layer < last ? goal_from - layer : 0;
    return moves::timed_bound(moves::distance(grid.cell(cell), req.goal, conn), r, w1);
  };
  // Heap order: smaller f, then larger g, then smaller r, then the older label.
  auto later = [](const Entry& a, const Entry& b) {
    if (a.f != b.f) return a.f > b.f;
    if (a.g != b.g) return a.g < b.g;
    if (a.r != b.r) return a.r > b.r;
    return a.label > b.label;
  };
  // Adds (g, r) at `state` unless dominated; unlinks the open labels it dominates.
  auto insert = [&](std::uint32_t state, double g, double r, int parent) {
    Head& hd = heads_[state];
    if (hd.stamp != gen) hd = {gen, -1};
    for (int l = hd.first; l >= 0; l = labels_[static_cast<size_t>(l)].next) {
      const Label& o = labels_[static_cast<size_t>(l)];
      if (o.g <= g + kEps && o.r <= r + kRiskEps) return false;
    }
    for (int* link = &hd.first; *link >= 0;) {
      Label& o = labels_[static_cast<size_t>(*link)];
      if (!o.closed && g <= o.g + kEps && r <= o.r + kRiskEps) {
        o.dead = true;
        *link = o.next;
      } else {
        link = &o.next;
      }
    }
    labels_.push_back({state, parent, hd.first, false, false, g, r});
    hd.first = static_cast<int>(labels_.size()) - 1;
    return true;
  };

  insert(static_cast<std::uint32_t>(start), 0.0, 0.0, -1);
  open_.push_back({h_of(start, 0), 0.0, 0.0, 0});
  long long expansions = 0, generated = 0;
  auto done = [&](PlanStatus s) {
    out.stats.expansions = expansions;
    out.stats.generated = generated;
    finish(s);
  };

  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), later);
    const Entry e = open_.back();
    open_.pop_back();
    const Label cur = labels_[static_cast<size_t>(e.label)];  // a copy: insert grows the pool
    if (cur.closed || cur.dead) continue;
    const int layer = static_cast<int>(cur.state / static_cast<std::uint32_t>(n));
    const int a = static_cast<int>(cur.state - static_cast<std::uint32_t>(layer * n));
    if (a == goal && (layer >= goal_from || layer == last)) {
      int ticks = 0;
      for (int l = e.label; labels_[static_cast<size_t>(l)].parent >= 0; l = labels_[static_cast<size_t>(l)].parent)
        ++ticks;
      out.path.resize(static_cast<size_t>(ticks) + 1);
      int l = e.label;
      for (int k = ticks; k >= 0; --k, l = labels_[static_cast<size_t>(l)].parent)
        out.path[static_cast<size_t>(k)] = {
            grid.cell(static_cast<int>(labels_[static_cast<size_t>(l)].state % static_cast<std::uint32_t>(n))),
            req.t0 + k};
      out.cost = cur.g;
      out.risk = product ? -std::expm1(-cur.r) : cur.r;
      return done(PlanStatus::found);
    }
    if (limit.max_expansions > 0 && expansions >= limit.max_expansions)
      return done(PlanStatus::limit_reached);
    if (limit.max_time_ms > 0.0 && (expansions & 1023) == 0 && clock.elapsed_ms() > limit.max_time_ms)
      return done(PlanStatus::limit_reached);
    if (labels_.size() > kMaxLabels) return done(PlanStatus::limit_reached);
    labels_[static_cast<size_t>(e.label)].closed = true;
    ++expansions;

    const int x = a % w, y = a / w;
    const int next_layer = std::min(layer + 1, last);
    auto relax = [&](int b, double step) {
      if (!move_allowed(risk, a, b, layer)) return;
      const double r = cur.r + step_risk(b, next_layer);
      if (!(r <= budget + kRiskEps)) return;
      const double g = cur.g + step + risk.cost(b, next_layer);
      const auto id = static_cast<std::uint32_t>(next_layer * n + b);
      if (!insert(id, g, r, e.label)) return;
      open_.push_back({g + h_of(b, next_layer), g, r, static_cast<int>(labels_.size()) - 1});
      std::push_heap(open_.begin(), open_.end(), later);
      ++generated;
    };
    for (int m = 0; m < dirs; ++m)
      if (moves::geometric(grid, x, y, m) && !grid.blocked(a + moves::kDy[m] * w + moves::kDx[m]))
        relax(a + moves::kDy[m] * w + moves::kDx[m], moves::length(m));
    if (layer < last) relax(a, wait_cost_);
  }
  done(PlanStatus::no_path);
}

}  // namespace foresight::planners
