// `foresight scen` throughput on the shared 512 x 512 MovingAI maps
// (docs/performance.md, "MovingAI scenarios").
//
// BM_ScenAStar/0 : bg512/AR0011SR.map.scen, 1280 queries (old format)
// BM_ScenAStar/1 : room/8room_000.map.scen, 1940 queries
// One iteration runs every query of the file with A* through the registry,
// 8-connected, no corner cutting, one planner instance (search memory
// reused), as `foresight scen` does; the files are read once, outside the
// timing. The data is $FORESIGHT_DATA/movingai, else ../shared/data/movingai
// next to the source tree; the benchmark is skipped with an error when absent.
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
  return std::filesystem::path(FORESIGHT_SOURCE_DIR).parent_path() / "shared" / "data" / "movingai";
}

void BM_ScenAStar(benchmark::State& state) {
  const char* files[] = {"bg512/AR0011SR.map.scen", "room/8room_000.map.scen"};
  const std::string scen = (movingai() / files[state.range(0)]).string();
  if (!std::filesystem::exists(scen)) {
    state.SkipWithError(("shared data not found: " + scen).c_str());
    return;
  }
  const worlds::Scenario sc = worlds::read_scenario(scen);
  const Grid grid = worlds::read_movingai_map(
      worlds::find_scenario_map(scen, sc.queries.front().map), Connectivity::eight);
  experiments::Plugins plugins;
  experiments::register_builtin(plugins);
  auto planner = plugins.planners.make(experiments::planner_spec(plugins, "astar", {}));
  planners::RiskMap risk;
  risk.reset(grid, 1);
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
BENCHMARK(BM_ScenAStar)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
