// One planning step of the paper's largest configuration (docs/performance.md).
//
// World: random_grid 200 x 200, 8000 static cells, 2000 axis_bounce
// obstacles (speeds 0.2..1 cells/tick), 4-connected, start (1,1), goal
// (198,198); gaussian_position sensor, noise 0.3 cells. Built through the
// plugin registry from JSON, as an experiment file would, with a fixed seed.
//
// A step is what experiments/episode/trial.cpp does each tick before moving the
// robot: estimator step with the tick's 2000 measurements, forecast over
// the risk model's horizon H, risk-map build, one A* query from (1,1) to
// (198,198). The world is advanced and measured each iteration with the
// timer paused (BM_WorldAndSensor times that part alone), so the filters
// see moving data. The robot stays at (1,1): every query is the full
// corner-to-corner search. Those benchmarks run a fixed kSteps ticks, so
// every run (and repetition) times the same ticks.
//
//   BM_StepUkfArrival/H      ukf + arrival_time(H) + astar  (UKF-A*)
//   BM_StepLastObsSnapshot   last_observation + snapshot + astar  (A*)
//   BM_UkfStep, BM_UkfForecast/H, BM_ArrivalRiskBuild/H/1, BM_AStarArrival/H,
//   BM_LastObsStep, BM_LastObsForecast, BM_SnapshotRiskBuild, BM_AStarSnapshot:
//     the parts alone. Builds and plans cycle through kFrames forecasts or
//     risk maps recorded at consecutive ticks, so they average over
//     situations rather than repeat one. BM_ArrivalRiskBuild/H/0 is the
//     same build without swap_guard, for comparison.
//   BM_StepUkfChance/H, BM_StepUkfRiskCost/H: the UKF tick with the
//     probability layers (chance, epsilon 0.05; risk_cost, lambda 10) and
//     A* (CostAStar for risk_cost); BM_ChanceRiskBuild/H,
//     BM_RiskCostBuild/H: those builds alone (blocked_1/H count the chance
//     constraint's blocked share); BM_PlanRisk/H/planner: space-time A*,
//     SIPP and risk_bounded on the risk_cost maps, and risk_bounded
//     (bound 0.05) on them.
//   Reach (RiskMap::set_reach, what a trial does for the grid searches):
//     BM_StepUkfArrivalReach/H, BM_StepUkfChanceReach/H are the two UKF
//     ticks with the layers built within the robot's reach at (1,1); the
//     builds' last argument `reach` is 0 (whole layers), 1 (a robot at
//     (1,1)) or 2 (a robot at the centre, (100,100): the most obstacles in
//     reach).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <vector>

#include "core/forecast.hpp"
#include "core/random.hpp"
#include "estimators/simple.hpp"
#include "experiments/spec/plugins.hpp"
#include "planners/astar.hpp"
#include "planners/risk_bounded.hpp"
#include "planners/sipp.hpp"
#include "planners/spacetime_astar.hpp"
#include "planners/risk_models.hpp"
#include "worlds/world.hpp"

namespace {

using namespace foresight;
using namespace foresight::planners;
using estimators::EstimatorSetup;

constexpr int kWarmup = 20;  // ticks of filtering before anything is timed
constexpr int kFrames = 16;  // recorded forecasts / risk maps cycled through
constexpr int kSteps = 200;  // ticks timed by the benchmarks that advance the world
constexpr std::uint64_t kSeed = 20260102;
const Cell kStart{1, 1}, kGoal{198, 198};

json world_spec() {
  return json::parse(R"({
    "type": "random_grid", "width": 200, "height": 200, "static_obstacles": 8000,
    "connectivity": 4,
    "dynamic_obstacles": {"type": "axis_bounce", "count": 2000, "speed_min": 0.2, "speed_max": 1.0}
  })");
}

json chance_spec(int horizon) { return {{"horizon", horizon}, {"epsilon", 0.05}, {"truncation", 1e-4}, {"extent", 0.0}, {"beyond", "free"}, {"beyond_ticks", 10}}; }
json cost_spec(int horizon) {
  return {{"horizon", horizon}, {"lambda", 10.0}, {"form", "log"}, {"truncation", 1e-4},
          {"extent", 0.0}, {"beyond", "free"}, {"beyond_ticks", 10}};
}

json arrival_spec(int horizon, bool swap_guard = true) {
  return {{"horizon", horizon},
          {"gate_probability", 0.95},
          {"max_radius", 10},
          {"swap_guard", swap_guard},
          {"beyond", "free"}};
}

// The truth and the sensor of the benchmark, advanced one tick at a time.
class Sim {
 public:
  Sim() : sensor_rng_(make_rng(derive_seed(kSeed, 0, 0, "sensor"))) {
    experiments::register_builtin(plugins_);
    const json w = resolve_plugin("world", world_spec(), Location{}, plugins_.lookup());
    const json s = resolve_plugin("sensor", json{{"type", "gaussian_position"}, {"noise_std", 0.3}},
                                  Location{}, plugins_.lookup());
    Rng world_rng = make_rng(derive_seed(kSeed, 0, 0, "world"));
    world_.emplace(plugins_.worlds.make(w)->generate(world_rng));
    sensor_ = plugins_.sensors.make(s);
    measure();
  }
  const Grid& grid() const { return world_->grid(); }
  int count() const { return static_cast<int>(world_->obstacles().size()); }
  EstimatorSetup setup() const { return {grid().width(), grid().height(), count(), 1.0, 0.3}; }
  int tick() const { return world_->tick(); }
  const std::vector<Measurement>& z() const { return z_; }
  void advance() {
    world_->step();
    measure();
  }

 private:
  void measure() { sensor_->measure(*world_, kStart, sensor_rng_, z_); }
  experiments::Plugins plugins_;
  std::optional<worlds::World> world_;
  std::unique_ptr<worlds::Sensor> sensor_;
  Rng sensor_rng_;
  std::vector<Measurement> z_;
};

// Note: benchmark 1.7's DoNotOptimize(T&) (constraint "+m,r") can corrupt a
// double lvalue under GCC -O2; these benchmarks only pass it pointer values.

// Runs `est` over kWarmup ticks of `sim` (the first tick initialises every track).
void warm_up(Sim& sim, estimators::Estimator& est) {
  est.reset(sim.setup());
  for (int k = 0; k < kWarmup; ++k) {
    est.step(sim.tick(), sim.z(), nullptr);
    sim.advance();
  }
}

void plan_counters(benchmark::State& state, long long expansions, long long found) {
  state.counters["expansions"] =
      benchmark::Counter(static_cast<double>(expansions), benchmark::Counter::kAvgIterations);
  state.counters["found"] =
      benchmark::Counter(static_cast<double>(found), benchmark::Counter::kAvgIterations);
}

// The registered `ukf` with its defaults (the paper's UKF-A* estimator).
std::unique_ptr<estimators::Estimator> default_ukf() {
  static experiments::Plugins plugins;
  if (plugins.estimators.plugins().empty()) experiments::register_builtin(plugins);
  return plugins.estimators.make(
      resolve_plugin("estimator", "ukf", Location{"bench", ""}, plugins.lookup()));
}

// ---- whole steps ---------------------------------------------------------

template <class Est, class Risk>
void whole_step(benchmark::State& state, Est& est, const Risk& risk_model, int horizon,
                bool reach = false) {
  Sim sim;
  warm_up(sim, est);
  Forecast forecast;
  RiskMap risk;
  if (reach) risk.set_reach(kStart);  // the robot stays there (header)
  AStar astar;
  PlanResult plan;
  long long expansions = 0, found = 0;
  for (auto _ : state) {
    est.step(sim.tick(), sim.z(), nullptr);
    est.forecast(horizon, forecast);
    risk_model.build(sim.grid(), forecast, risk);
    astar.solve({kStart, kGoal, sim.tick()}, risk, {}, plan);
    expansions += plan.stats.expansions;
    found += plan.status == PlanStatus::found;
    state.PauseTiming();
    sim.advance();
    state.ResumeTiming();
  }
  plan_counters(state, expansions, found);
}

void BM_StepUkfArrival(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  const auto ukf_ptr = default_ukf();
  estimators::Estimator& ukf = *ukf_ptr;
  const ArrivalTimeRisk risk(Params(arrival_spec(h)));
  whole_step(state, ukf, risk, h);
}
BENCHMARK(BM_StepUkfArrival)->Arg(5)->Arg(10)->Iterations(kSteps)->Unit(benchmark::kMillisecond);

void BM_StepUkfArrivalReach(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  const auto ukf_ptr = default_ukf();
  const ArrivalTimeRisk risk(Params(arrival_spec(h)));
  whole_step(state, *ukf_ptr, risk, h, true);
}
BENCHMARK(BM_StepUkfArrivalReach)->Arg(5)->Iterations(kSteps)->Unit(benchmark::kMillisecond);

void BM_StepUkfChance(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  const auto ukf_ptr = default_ukf();
  const ProbabilityRisk risk(Params(chance_spec(h)), ProbabilityRisk::Use::chance);
  whole_step(state, *ukf_ptr, risk, h);
}
BENCHMARK(BM_StepUkfChance)->Arg(5)->Arg(10)->Iterations(kSteps)->Unit(benchmark::kMillisecond);

void BM_StepUkfChanceReach(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  const auto ukf_ptr = default_ukf();
  const ProbabilityRisk risk(Params(chance_spec(h)), ProbabilityRisk::Use::chance);
  whole_step(state, *ukf_ptr, risk, h, true);
}
BENCHMARK(BM_StepUkfChanceReach)->Arg(5)->Arg(10)->Iterations(kSteps)->Unit(benchmark::kMillisecond);

void BM_StepUkfRiskCost(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  const auto ukf_ptr = default_ukf();
  const ProbabilityRisk risk(Params(cost_spec(h)), ProbabilityRisk::Use::cost);
  whole_step(state, *ukf_ptr, risk, h);
}
BENCHMARK(BM_StepUkfRiskCost)->Arg(5)->Arg(10)->Iterations(kSteps)->Unit(benchmark::kMillisecond);

void BM_StepLastObsSnapshot(benchmark::State& state) {
  estimators::LastObservation last;
  const SnapshotRisk risk;
  whole_step(state, last, risk, 0);
}
BENCHMARK(BM_StepLastObsSnapshot)->Iterations(kSteps)->Unit(benchmark::kMillisecond);

// ---- parts ----------------------------------------------------------------

void BM_WorldAndSensor(benchmark::State& state) {
  Sim sim;
  for (auto _ : state) {
    sim.advance();
    benchmark::DoNotOptimize(sim.z().data());
  }
}
BENCHMARK(BM_WorldAndSensor)->Unit(benchmark::kMicrosecond);

template <class Est>
void estimator_step(benchmark::State& state, Est& est) {
  Sim sim;
  warm_up(sim, est);
  for (auto _ : state) {
    est.step(sim.tick(), sim.z(), nullptr);
    state.PauseTiming();
    sim.advance();
    state.ResumeTiming();
  }
}

void BM_UkfStep(benchmark::State& state) {
  const auto ukf_ptr = default_ukf();
  estimators::Estimator& ukf = *ukf_ptr;
  estimator_step(state, ukf);
}
BENCHMARK(BM_UkfStep)->Iterations(kSteps)->Unit(benchmark::kMicrosecond);

void BM_LastObsStep(benchmark::State& state) {
  estimators::LastObservation last;
  estimator_step(state, last);
}
BENCHMARK(BM_LastObsStep)->Iterations(kSteps)->Unit(benchmark::kMicrosecond);

template <class Est>
void estimator_forecast(benchmark::State& state, Est& est, int horizon) {
  Sim sim;
  warm_up(sim, est);
  Forecast forecast;
  for (auto _ : state) {
    est.forecast(horizon, forecast);
    benchmark::DoNotOptimize(&forecast.mean(0, 0));
  }
}

void BM_UkfForecast(benchmark::State& state) {
  const auto ukf_ptr = default_ukf();
  estimators::Estimator& ukf = *ukf_ptr;
  estimator_forecast(state, ukf, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_UkfForecast)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

void BM_LastObsForecast(benchmark::State& state) {
  estimators::LastObservation last;
  estimator_forecast(state, last, 0);
}
BENCHMARK(BM_LastObsForecast)->Unit(benchmark::kMicrosecond);

// kFrames forecasts of consecutive ticks (each after its estimator step).
template <class Est>
std::vector<Forecast> record_forecasts(Sim& sim, Est& est, int horizon) {
  warm_up(sim, est);
  std::vector<Forecast> out(kFrames);
  for (auto& f : out) {
    est.step(sim.tick(), sim.z(), nullptr);
    est.forecast(horizon, f);
    sim.advance();
  }
  return out;
}

// Counters: the share of the statically free cells that the first forecast's
// map blocks in layer 1 (blocked_1) and in the last forecast layer
// (blocked_H; layer 0 for an untimed map).
// `reach`: 0 whole layers, 1 a robot at kStart, 2 a robot at the centre.
template <class Risk>
void risk_build(benchmark::State& state, const std::vector<Forecast>& forecasts, const Grid& grid,
                const Risk& model, int reach = 0) {
  RiskMap risk;
  if (reach == 1) risk.set_reach(kStart);
  if (reach == 2) risk.set_reach({grid.width() / 2, grid.height() / 2});
  size_t k = 0;
  for (auto _ : state) {
    model.build(grid, forecasts[k], risk);
    benchmark::DoNotOptimize(&risk);
    k = (k + 1) % forecasts.size();
  }
  model.build(grid, forecasts[0], risk);
  const double free_cells = grid.size() - grid.count_blocked();
  const int last = std::min(model.horizon(), risk.layers() - 1);
  state.counters["blocked_1"] = risk.dynamic_blocked(std::min(1, risk.layers() - 1)) / free_cells;
  state.counters["blocked_H"] = risk.dynamic_blocked(last) / free_cells;
}

// Arguments: H, swap_guard (0/1; the step benchmarks use 1), reach.
void BM_ArrivalRiskBuild(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  Sim sim;
  const auto ukf_ptr = default_ukf();
  estimators::Estimator& ukf = *ukf_ptr;
  const auto forecasts = record_forecasts(sim, ukf, h);
  risk_build(state, forecasts, sim.grid(),
             ArrivalTimeRisk(Params(arrival_spec(h, state.range(1) != 0))),
             static_cast<int>(state.range(2)));
}
BENCHMARK(BM_ArrivalRiskBuild)
    ->Args({5, 1, 0})
    ->Args({10, 1, 0})
    ->Args({5, 0, 0})
    ->Args({10, 0, 0})
    ->Args({5, 1, 1})
    ->Args({5, 1, 2})
    ->Unit(benchmark::kMicrosecond);

void BM_ChanceRiskBuild(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  Sim sim;
  const auto ukf_ptr = default_ukf();
  const auto forecasts = record_forecasts(sim, *ukf_ptr, h);
  risk_build(state, forecasts, sim.grid(), ProbabilityRisk(Params(chance_spec(h)), ProbabilityRisk::Use::chance),
             static_cast<int>(state.range(1)));
}
// Arguments: H, reach.
BENCHMARK(BM_ChanceRiskBuild)
    ->Args({5, 0})
    ->Args({10, 0})
    ->Args({5, 1})
    ->Args({5, 2})
    ->Args({10, 2})
    ->Unit(benchmark::kMicrosecond);

void BM_RiskCostBuild(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  Sim sim;
  const auto ukf_ptr = default_ukf();
  const auto forecasts = record_forecasts(sim, *ukf_ptr, h);
  risk_build(state, forecasts, sim.grid(), ProbabilityRisk(Params(cost_spec(h)), ProbabilityRisk::Use::cost));
}
BENCHMARK(BM_RiskCostBuild)->Arg(5)->Unit(benchmark::kMicrosecond);

// Arguments: H, planner (0 space-time A*, 1 SIPP, 2 risk_bounded bound 0.05,
// 3 A* (CostAStar)), on risk_cost maps.
void BM_PlanRisk(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  Sim sim;
  const auto ukf_ptr = default_ukf();
  const auto forecasts = record_forecasts(sim, *ukf_ptr, h);
  const ProbabilityRisk model(Params(cost_spec(h)), ProbabilityRisk::Use::cost);
  std::vector<RiskMap> maps(forecasts.size());
  for (size_t k = 0; k < maps.size(); ++k) model.build(sim.grid(), forecasts[k], maps[k]);
  std::unique_ptr<Planner> planner;
  switch (state.range(1)) {
    case 0: planner = std::make_unique<SpaceTimeAStar>(); break;
    case 1: planner = std::make_unique<Sipp>(); break;
    case 2: planner = std::make_unique<RiskBounded>(0.05, RiskBounded::Form::boole); break;
    default: planner = std::make_unique<AStar>(); break;
  }
  PlanResult plan;
  long long expansions = 0, found = 0;
  size_t k = 0;
  for (auto _ : state) {
    planner->solve({kStart, kGoal, 0}, maps[k], {}, plan);
    expansions += plan.stats.expansions;
    found += plan.status == PlanStatus::found;
    k = (k + 1) % maps.size();
  }
  plan_counters(state, expansions, found);
}
BENCHMARK(BM_PlanRisk)->Args({5, 0})->Args({5, 1})->Args({5, 2})->Args({5, 3})->Unit(benchmark::kMillisecond);

void BM_SnapshotRiskBuild(benchmark::State& state) {
  Sim sim;
  estimators::LastObservation last;
  const auto forecasts = record_forecasts(sim, last, 0);
  risk_build(state, forecasts, sim.grid(), SnapshotRisk());
}
BENCHMARK(BM_SnapshotRiskBuild)->Unit(benchmark::kMicrosecond);

template <class Risk>
void plan_only(benchmark::State& state, const std::vector<Forecast>& forecasts, const Grid& grid,
               const Risk& model) {
  std::vector<RiskMap> maps(forecasts.size());
  for (size_t k = 0; k < maps.size(); ++k) model.build(grid, forecasts[k], maps[k]);
  AStar astar;
  PlanResult plan;
  long long expansions = 0, found = 0;
  size_t k = 0;
  for (auto _ : state) {
    astar.solve({kStart, kGoal, 0}, maps[k], {}, plan);
    expansions += plan.stats.expansions;
    found += plan.status == PlanStatus::found;
    k = (k + 1) % maps.size();
  }
  plan_counters(state, expansions, found);
}

void BM_AStarArrival(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  Sim sim;
  const auto ukf_ptr = default_ukf();
  estimators::Estimator& ukf = *ukf_ptr;
  const auto forecasts = record_forecasts(sim, ukf, h);
  plan_only(state, forecasts, sim.grid(), ArrivalTimeRisk(Params(arrival_spec(h))));
}
BENCHMARK(BM_AStarArrival)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

void BM_AStarSnapshot(benchmark::State& state) {
  Sim sim;
  estimators::LastObservation last;
  const auto forecasts = record_forecasts(sim, last, 0);
  plan_only(state, forecasts, sim.grid(), SnapshotRisk());
}
BENCHMARK(BM_AStarSnapshot)->Unit(benchmark::kMicrosecond);

}  // namespace
