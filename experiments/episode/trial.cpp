#include "experiments/episode/trial.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/error.hpp"
#include "core/forecast.hpp"
#include "core/random.hpp"
#include "core/timer.hpp"
#include "experiments/episode/episode.hpp"

namespace foresight::experiments {

namespace {
// One tick of a recorded episode: what the robot saw and did before moving.
void record_tick(EpisodeTrace& trace, int tick, Cell robot, const worlds::World& world,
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
}  // namespace

TrialResult run_trial(const Plugins& plugins, const ExperimentSpec& spec, int config, int trial,
                      int method, EpisodeTrace* trace) {
  const ConfigSpec& cfg = spec.configs[static_cast<size_t>(config)];
  const MethodSpec& ms = cfg.methods[static_cast<size_t>(method)];
  TrialResult res;
  res.config = config;
  res.trial = trial;
  res.method = method;
  // Streams keyed by the configuration's world (and sensor), not its index (spec.hpp).
  const std::uint64_t ucfg = cfg.stream_key, utrial = static_cast<std::uint64_t>(trial);
  res.seed = derive_seed(spec.seed, cfg.world_key, utrial, "world");
  Rng world_rng = make_rng(res.seed);
  Rng sensor_rng = make_rng(derive_seed(spec.seed, ucfg, utrial, "sensor"));

  auto generator = plugins.worlds.make(cfg.world);
  auto sensor = plugins.sensors.make(cfg.sensor);
  auto estimator = plugins.estimators.make(ms.estimator);
  auto risk = plugins.risks.make(ms.risk);
  auto planner = plugins.planners.make(ms.planner);
  planner->seed(derive_seed(spec.seed, ucfg, utrial, "planner"));
  auto policy = plugins.policies.make(ms.replan);

  std::optional<worlds::World> maybe_world;
  try {
    maybe_world.emplace(generator->generate(world_rng));
  } catch (const InputError&) {
    res.failure = "invalid_world";
    return res;
  }
  worlds::World& world = *maybe_world;
  const Grid& grid = world.grid();
  const int n = static_cast<int>(world.obstacles().size());
  estimator->reset({grid.width(), grid.height(), n, 1.0, sensor->noise_std(),
                    derive_seed(spec.seed, ucfg, utrial, "estimator"), sensor->model(grid)});
  const bool needs_truth = estimator->capabilities().needs_truth;
  const int horizon = risk->horizon();
  if (trace) {
    *trace = EpisodeTrace{};
    trace->width = grid.width();
    trace->height = grid.height();
    trace->start = world.start();
    trace->goal = world.goal();
    trace->horizon = horizon;
    for (int c = 0; c < grid.size(); ++c)
      if (grid.blocked(c)) trace->statics.push_back(c);
  }

  std::vector<Measurement> z;
  TruthWindow truth;
  Forecast forecast;
  planners::RiskMap risk_map;
  planners::PlanResult plan;
  std::vector<planners::PathStep> current;  // the plan being followed
  size_t at = 0;                            // index of the robot's cell in `current`
  std::vector<Cell> before(static_cast<size_t>(n));
  const planners::Termination limit{cfg.episode.expansion_limit, cfg.episode.time_limit_ms};

  Cell robot = world.start();
  const Cell goal = world.goal();
  int no_path_run = 0;
  double sq_err = 0.0;
  long long err_count = 0;
  double clearance = std::numeric_limits<double>::infinity();

  for (int tick = 0;; ++tick) {
    if (robot == goal) {
      res.success = true;
      res.ticks = tick;
      break;
    }
    if (tick >= cfg.episode.max_ticks) {
      res.failure = "timeout";
      res.ticks = tick;
      break;
    }
    // 1-2. Sense and estimate.
    sensor->measure(world, robot, sensor_rng, z);
    if (needs_truth) world.truth_window(horizon, truth);
    Stopwatch est_clock;
    estimator->step(tick, z, needs_truth ? &truth : nullptr);
    estimator->forecast(horizon, forecast);
    res.estimation_time_ms += est_clock.elapsed_ms();
    for (int i = 0; i < n; ++i) {
      if (!forecast.valid(i) || !world.obstacles()[static_cast<size_t>(i)].present) continue;
      sq_err += (forecast.mean(0, i) - world.obstacles()[static_cast<size_t>(i)].p).squaredNorm();
      ++err_count;
    }
    // 3. Risk.
    Stopwatch risk_clock;
    risk->build(grid, forecast, risk_map);
    res.risk_time_ms += risk_clock.elapsed_ms();
    // 4. Plan.
    const bool replanned = policy->should_replan(current, at, risk_map);
    if (replanned) {
      planner->solve({robot, goal, tick}, risk_map, limit, plan);
      ++res.plans;
      res.planning_time_ms_total += plan.stats.time_ms;
      res.plan_times_ms.push_back(static_cast<float>(plan.stats.time_ms));
      res.expansions_total += plan.stats.expansions;
      if (plan.status == planners::PlanStatus::found) {
        current.assign(plan.path.begin(), plan.path.end());
        at = 0;
      } else {
        current.clear();
        at = 0;
      }
    }
    if (trace) record_tick(*trace, tick, robot, world, z, forecast, risk_map, replanned, plan, current, at);
    // 5. Move.
    Cell next = robot;
    if (at + 1 < current.size()) {
      next = current[at + 1].cell;
      ++at;
      no_path_run = 0;
    } else {
      current.clear();
      at = 0;
      if (++no_path_run > cfg.episode.max_no_path_ticks) {
        res.failure = "no_path";
        res.ticks = tick;
        break;
      }
    }
    for (int i = 0; i < n; ++i) before[static_cast<size_t>(i)] = cell_of(world.obstacles()[static_cast<size_t>(i)].p);
    world.step();
    // 6. Collisions against the truth.
    bool hit = false;
    const Vec2 rp(next.x, next.y);
    for (int i = 0; i < n; ++i) {
      const auto& o = world.obstacles()[static_cast<size_t>(i)];
      if (!o.present) continue;  // a recorded pedestrian not in the scene (worlds/replay.hpp)
      const Vec2& p = o.p;
      const Cell d = cell_of(p);
      if (d == next || (d == robot && before[static_cast<size_t>(i)] == next)) hit = true;
      clearance = std::min(clearance, (p - rp).norm());
    }
    if (!(next == robot)) res.path_length += move_cost(robot, next);
    robot = next;
    if (hit) {
      res.failure = "collision";
      res.ticks = tick + 1;
      break;
    }
  }
  if (trace) {
    trace->last.tick = res.ticks;
    trace->last.robot = robot;
    for (const auto& o : world.obstacles()) {
      trace->last.truth.push_back(static_cast<float>(o.p.x()));
      trace->last.truth.push_back(static_cast<float>(o.p.y()));
    }
  }
  res.tracking_rmse = err_count ? std::sqrt(sq_err / static_cast<double>(err_count)) : 0.0;
  res.min_clearance = std::isfinite(clearance) ? clearance : std::numeric_limits<double>::quiet_NaN();
  const auto st = estimator->status();
  res.filter_faults = st.faults;
  res.measurements_rejected = st.rejected;
  std::vector<float> times = res.plan_times_ms;
  res.planning_time_ms_median = median(times);
  return res;
}

}  // namespace foresight::experiments
