#include "experiments/episode/trace.hpp"

#include <cmath>

namespace foresight::experiments {

void trace_begin(EpisodeTrace& trace, const worlds::World& world, int horizon) {
  const Grid& grid = world.grid();
  trace = EpisodeTrace{};
  trace.width = grid.width();
  trace.height = grid.height();
  trace.start = world.start();
  trace.goal = world.goal();
  trace.horizon = horizon;
  for (int c = 0; c < grid.size(); ++c)
    if (grid.blocked(c)) trace.statics.push_back(c);
}

void trace_tick(EpisodeTrace& trace, int tick, Cell robot, const worlds::World& world,
                const std::vector<Measurement>& z, const Forecast& forecast,
                const planners::RiskMap& risk_map, bool replanned, const planners::PlanResult& plan,
                const std::vector<planners::PathStep>& current, size_t at) {
  TraceTick& t = trace.ticks.emplace_back();
  t.tick = tick;
  t.robot = robot;
  for (const auto& o : world.obstacles()) {
    t.truth.push_back(static_cast<float>(o.p.x()));
    t.truth.push_back(static_cast<float>(o.p.y()));
  }
  for (const auto& m : z) {
    const Vec2 p = measured_position(m);  // range and bearing drawn where they point
    t.measured.push_back(static_cast<float>(m.id));
    t.measured.push_back(static_cast<float>(p.x()));
    t.measured.push_back(static_cast<float>(p.y()));
  }
  for (int i = 0; i < forecast.count(); ++i) {
    if (!forecast.valid(i)) {
      t.estimate.insert(t.estimate.end(), 5, std::nanf(""));
      continue;
    }
    const Vec2& m = forecast.mean(0, i);
    const Mat2& c = forecast.cov(0, i);
    for (double v : {m.x(), m.y(), c(0, 0), c(0, 1), c(1, 1)}) t.estimate.push_back(static_cast<float>(v));
  }
  const Grid& grid = world.grid();
  for (int cell = 0; cell < grid.size(); ++cell) {
    if (grid.blocked(cell)) continue;
    for (int k = 0; k < risk_map.layers(); ++k)
      if (risk_map.blocked(cell, k)) {
        t.blocked.push_back(cell);
        t.blocked.push_back(k);
        break;
      }
  }
  t.replanned = replanned;
  if (replanned) {
    t.status = planners::status_name(plan.status);
    for (size_t i = at; i < current.size(); ++i) t.plan.push_back(current[i].cell);
  }
}

void trace_end(EpisodeTrace& trace, int ticks, Cell robot, const worlds::World& world) {
  trace.last.tick = ticks;
  trace.last.robot = robot;
  for (const auto& o : world.obstacles()) {
    trace.last.truth.push_back(static_cast<float>(o.p.x()));
    trace.last.truth.push_back(static_cast<float>(o.p.y()));
  }
}

}  // namespace foresight::experiments
