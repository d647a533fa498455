// `foresight scen` throughput on the MovingAI benchmark maps of data/movingai
// (docs/performance.md, "MovingAI scenarios").
//
// BM_ScenAStar/0 : bg512/AR0011SR.map.scen, 1280 queries (old format)
// BM_ScenAStar/1 : room/8room_000.map.scen, 1940 queries
// BM_ScenAStar/2 : street/Berlin_1_256.map.scen, 910 queries
// BM_ScenPlanner/M/P : map M as above, planner P = 0 astar, 1 jps, 2 jps_plus
//   (JPS+'s tables are built by prepare() before the timing)
// BM_JpsPlusPrepare/M : JPS+'s pre-computation alone (packing layer 0 and
//   the jump tables), the figure reported apart from its queries
// One iteration runs every query of the file with A* through the registry,
// 8-connected, no corner cutting, one planner instance (search memory
// reused), as `foresight scen` does; the files are read once, outside the
// timing. The data is $FORESIGHT_DATA/movingai when set, else the
// repository's data/movingai (whose subfolders hold the three maps); the
// benchmark is skipped with an error when a file is absent.
//
// Counters: queries_per_s and expansions_per_s (rates over CPU time),
// expansions (per pass), mismatches (against the files' optimal lengths).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "experiments/spec/plugins.hpp"
#include "experiments/cli/tools.hpp"
#include "worlds/map_file.hpp"

namespace {

using namespace foresight;

std::filesystem::path movingai() {
  if (const char* d = std::getenv("FORESIGHT_DATA")) return std::filesystem::path(d) / "movingai";
  return std::filesystem::path(FORESIGHT_SOURCE_DIR) / "data" / "movingai";
}

const char* const kFiles[] = {"bg512/AR0011SR.map.scen", "room/8room_000.map.scen",
                              "street/Berlin_1_256.map.scen"};
const char* const kPlanners[] = {"astar", "jps", "jps_plus"};

// Runs every query of file `file` with `planner` once per iteration.
void run_scen(benchmark::State& state, int file, const char* planner_name) {
  const std::string scen = (movingai() / kFiles[file]).string();
  if (!std::filesystem::exists(scen)) {
    state.SkipWithError(("scenario file not found: " + scen).c_str());
    return;
  }
  const worlds::Scenario sc = worlds::read_scenario(scen);
  const Grid grid = worlds::read_movingai_map(
      worlds::find_scenario_map(scen, sc.queries.front().map), Connectivity::eight);
  experiments::Plugins plugins;
  experiments::register_builtin(plugins);
  auto planner = plugins.planners.make(experiments::planner_spec(plugins, planner_name, {}));
  planners::RiskMap risk;
  risk.reset(grid, 1);
  planner->prepare(risk);
  planners::PlanResult res;
  long long expansions = 0, queries = 0, mismatches = 0;
  for (auto _ : state) {
    for (const auto& q : sc.queries) {
      planner->solve({q.start, q.goal, 0}, risk, {}, res);
      benchmark::DoNotOptimize(res.path.data());
      expansions += res.stats.expansions;
      ++queries;
      if (res.status != planners::PlanStatus::found || std::abs(res.cost - q.optimal) > q.tolerance)
        ++mismatches;
    }
  }
  state.counters["queries_per_s"] =
      benchmark::Counter(static_cast<double>(queries), benchmark::Counter::kIsRate);
  state.counters["expansions_per_s"] =
      benchmark::Counter(static_cast<double>(expansions), benchmark::Counter::kIsRate);
  state.counters["expansions"] =
      benchmark::Counter(static_cast<double>(expansions), benchmark::Counter::kAvgIterations);
  state.counters["mismatches"] = static_cast<double>(mismatches);
}

void BM_ScenAStar(benchmark::State& state) { run_scen(state, static_cast<int>(state.range(0)), "astar"); }

void BM_ScenPlanner(benchmark::State& state) {
  run_scen(state, static_cast<int>(state.range(0)), kPlanners[state.range(1)]);
}
BENCHMARK(BM_ScenPlanner)
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2}})
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);

void BM_JpsPlusPrepare(benchmark::State& state) {
  const std::string scen = (movingai() / kFiles[state.range(0)]).string();
  if (!std::filesystem::exists(scen)) {
    state.SkipWithError(("scenario file not found: " + scen).c_str());
    return;
  }
  const worlds::Scenario sc = worlds::read_scenario(scen);
  const Grid grid = worlds::read_movingai_map(
      worlds::find_scenario_map(scen, sc.queries.front().map), Connectivity::eight);
  experiments::Plugins plugins;
  experiments::register_builtin(plugins);
  planners::RiskMap risk;
  for (auto _ : state) {
    state.PauseTiming();
    auto planner = plugins.planners.make(experiments::planner_spec(plugins, "jps_plus", {}));
    risk.reset(grid, 1);
    state.ResumeTiming();
    planner->prepare(risk);
  }
}
BENCHMARK(BM_JpsPlusPrepare)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

BENCHMARK(BM_ScenAStar)->Arg(0)->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
