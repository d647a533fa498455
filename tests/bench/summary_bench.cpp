// The cost of a run's summary (bootstrap intervals, paired tests) on large
// synthetic results: configs x methods x trials rows with varied outcomes.
#include <benchmark/benchmark.h>

#include <boost/random/uniform_real_distribution.hpp>

#include "core/random.hpp"
#include "experiments/analysis/summary.hpp"

using namespace foresight;
using namespace foresight::experiments;

namespace {

void BM_Summarize(benchmark::State& state) {
  const int configs = static_cast<int>(state.range(0)), methods = static_cast<int>(state.range(1)),
            trials = static_cast<int>(state.range(2));
  ExperimentSpec spec;
  spec.name = "bench";
  spec.seed = 1;
  spec.trials = trials;
  for (int m = 0; m < methods; ++m) spec.methods.push_back("m" + std::to_string(m));
  for (int c = 0; c < configs; ++c) {
    ConfigSpec cfg;
    cfg.index = c;
    cfg.label = "c" + std::to_string(c);
    spec.configs.push_back(cfg);
  }
  Rng rng = make_rng(7);
  boost::random::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<TrialResult> results;
  for (int c = 0; c < configs; ++c)
    for (int t = 0; t < trials; ++t)
      for (int m = 0; m < methods; ++m) {
        TrialResult r;
        r.config = c, r.trial = t, r.method = m;
        r.success = u(rng) > 0.1 + 0.05 * m;
        r.failure = r.success ? "" : "collision";
        r.ticks = 100 + static_cast<int>(50 * u(rng));
        r.path_length = r.success ? 98 + std::floor(10 * u(rng)) : 0;
        r.plans = r.ticks;
        r.planning_time_ms_total = r.plans * (0.1 + 0.05 * u(rng));
        r.expansions_total = r.plans * 300;
        r.tracking_rmse = 0.2 + 0.1 * u(rng);
        r.min_clearance = 1;
        r.plan_times_ms.assign(static_cast<size_t>(r.plans), 0.12f);
        results.push_back(r);
      }
  for (auto _ : state) benchmark::DoNotOptimize(summarize(spec, results));
  state.counters["rows"] = static_cast<double>(results.size());
}

}  // namespace

// 10 000 rows (5 configurations x 4 methods x 500 trials), and 10 000 trials of 4 methods.
BENCHMARK(BM_Summarize)->Args({5, 4, 500})->Args({10, 4, 1000})->Unit(benchmark::kMillisecond);
