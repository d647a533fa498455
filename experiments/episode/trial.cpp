#include "experiments/episode/trial.hpp"

#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "core/forecast.hpp"
#include "core/random.hpp"
#include "core/timer.hpp"
#include "experiments/episode/episode.hpp"
#include "experiments/episode/calibration.hpp"
#include "experiments/episode/executor.hpp"
#include "experiments/episode/fallback.hpp"
#include "experiments/episode/metrics.hpp"
#include "experiments/episode/trace.hpp"

namespace foresight::experiments {

TrialResult run_trial(const Plugins& plugins, const ExperimentSpec& spec, int config, int trial,
                      int method, EpisodeTrace* trace) {
  const ConfigSpec& cfg = spec.configs[static_cast<size_t>(config)];
  const MethodSpec& ms = cfg.methods[static_cast<size_t>(method)];
  const EpisodeSpec& ep = cfg.episode;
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
  if (trace) trace_begin(*trace, world, horizon);

  std::vector<Measurement> z;
  TruthWindow truth, future;
  Forecast forecast;
  planners::RiskMap risk_map;
  planners::PlanResult plan;
  std::vector<planners::PathStep> current;  // the plan being followed
  size_t at = 0;                            // index of the robot's cell in `current`
  std::vector<Cell> trail;                  // the cells the robot left, oldest first (retreat)
  const planners::Termination limit{ep.expansion_limit, ep.time_limit_ms};
  const NoPathMove on_no_path = no_path_move(ep.on_no_path);
  Executor executor(world);
  TrialMetrics metrics(res);

  Cell robot = world.start();
  const Cell goal = world.goal();
  int no_path_run = 0;
  int next_check = 0;  // the first tick whose plan the calibration check may take

  for (int tick = 0;; ++tick) {
    if (robot == goal) {
      res.success = true;
      res.ticks = tick;
      break;
    }
    if (tick >= ep.max_ticks) {
      res.failure = "timeout";
      res.ticks = tick;
      break;
    }
    // 1-2. Sense and estimate.
    sensor->measure(world, robot, sensor_rng, z);
    if (needs_truth) world.truth_window(horizon, truth);
    Stopwatch filter_clock;
    estimator->step(tick, z, needs_truth ? &truth : nullptr);
    res.filter_time_ms += filter_clock.elapsed_ms();
    Stopwatch forecast_clock;
    estimator->forecast(horizon, forecast);
    res.forecast_time_ms += forecast_clock.elapsed_ms();
    metrics.tracking(forecast, world);
    // 3. Risk.
    Stopwatch risk_clock;
    risk->build(grid, forecast, risk_map);
    res.risk_time_ms += risk_clock.elapsed_ms();
    // 4. Plan (not while warming up: the robot only observes).
    const bool warming = tick < ep.warmup_ticks;
    const bool replanned = !warming && policy->should_replan(current, at, risk_map);
    if (replanned) {
      planner->solve({robot, goal, tick}, risk_map, limit, plan);
      metrics.planned(plan);
      if (plan.status == planners::PlanStatus::found) {
        current.assign(plan.path.begin(), plan.path.end());
        if (horizon > 0 && tick >= next_check) {
          world.truth_window(horizon, future);
          ++res.risk_checks;
          if (plan_collides(current, future)) ++res.risk_check_hits;
          const double predicted = plan_risk(current, risk_map, tick, horizon);
          if (std::isfinite(predicted))
            res.risk_check_predicted = (std::isnan(res.risk_check_predicted) ? 0.0 : res.risk_check_predicted) + predicted;
          next_check = tick + horizon + 1;
        }
      } else {
        current.clear();
      }
      at = 0;
    }
    if (trace) trace_tick(*trace, tick, robot, world, z, forecast, risk_map, replanned, plan, current, at);
    // 5. Choose the next cell: the plan's, else the fallback's.
    Cell next = robot;
    const size_t trail_before = trail.size();
    if (at + 1 < current.size()) {
      next = current[at + 1].cell;
      ++at;
      no_path_run = 0;
    } else {
      current.clear();
      at = 0;
      if (!warming && ++no_path_run > ep.max_no_path_ticks) {
        res.failure = "no_path";
        res.ticks = tick;
        break;
      }
      next = fallback_move(on_no_path, risk_map, robot, trail);
      if (!warming) ++res.fallback_ticks;
    }
    // A retreat shortened the trail; any other move lengthens it.
    if (!(next == robot) && trail.size() >= trail_before) trail.push_back(robot);
    // 6. Move, against the truth.
    const int hits = executor.step(robot, next);
    metrics.moved(robot, next);
    robot = next;
    if (hits > 0) {
      ++res.collisions;
      if (!ep.continue_after_collision) {
        res.failure = "collision";
        res.ticks = tick + 1;
        break;
      }
    }
  }
  if (trace) trace_end(*trace, res.ticks, robot, world);
  metrics.finish(executor.min_clearance(), estimator->status());
  return res;
}

}  // namespace foresight::experiments
