// The run pool (experiments/run/run.hpp, parallel_for) apart from the trials
// it runs: its cost per task, and how far two workers can scale on this
// machine for work that shares nothing, work that shares the caches and
// memory, and the paper's own trials (docs/performance.md, "Parallel runs").
//   BM_PoolDispatch/J   20 000 empty tasks on J workers: the pool's own cost
//                       per task (an atomic counter, the error check's lock,
//                       the progress callback's lock), real time per task
//   BM_PoolCompute/J    64 tasks of a fixed integer loop (about 0.4 ms, no
//                       memory traffic): two workers' best case
//   BM_PoolMemory/J     64 tasks that each sweep a 4 MiB buffer of their own
//                       16 times (beyond the 1 MiB L2; the 32 MiB L3 and the
//                       memory bus are shared by the two CPUs)
//   BM_PoolPaperTrials/J  experiments/paper/paper.json, 2 trials of every
//                       configuration and method (24 trials) through
//                       run_experiment, as `foresight run --jobs J` without
//                       the database
//   BM_RecorderAdd      one trial row into a results database (a transaction
//                       per row, WAL, synchronous NORMAL), as every trial ends
// Counters: task_us (real time per task) and, for J = 2, compare with J = 1.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdint>
#include <string>
#include <filesystem>
#include <vector>

#include "experiments/results/recorder.hpp"
#include "experiments/run/run.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/spec/spec.hpp"

using namespace foresight;
using namespace foresight::experiments;

namespace {

// task_us: microseconds of real time per task.
void per_task_counter(benchmark::State& state, long long tasks) {
  state.counters["task_us"] = benchmark::Counter(static_cast<double>(tasks) * state.iterations() * 1e-6,
                                                 benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_PoolDispatch(benchmark::State& state) {
  const int jobs = static_cast<int>(state.range(0));
  constexpr long long kTasks = 20000;
  std::atomic<long long> sum{0};
  long long calls = 0;
  const ProgressFn progress = [&](long long, long long) { ++calls; };  // under the pool's lock
  for (auto _ : state) {
    parallel_for(kTasks, jobs, [&](long long i) { sum.fetch_add(i, std::memory_order_relaxed); }, progress);
  }
  benchmark::DoNotOptimize(sum.load());
  per_task_counter(state, kTasks);
  state.counters["progress_calls"] = static_cast<double>(calls) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_PoolDispatch)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// xorshift64 steps: ALU only, a dependency chain the compiler cannot fold.
std::uint64_t spin(std::uint64_t x, int steps) {
  for (int i = 0; i < steps; ++i) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
  }
  return x;
}

void BM_PoolCompute(benchmark::State& state) {
  const int jobs = static_cast<int>(state.range(0));
  constexpr long long kTasks = 64;
  std::vector<std::uint64_t> out(kTasks);
  for (auto _ : state) {
    parallel_for(kTasks, jobs, [&](long long i) { out[size_t(i)] = spin(std::uint64_t(i) + 1, 400000); }, {});
    benchmark::DoNotOptimize(out.data());
  }
  per_task_counter(state, kTasks);
}
BENCHMARK(BM_PoolCompute)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_PoolMemory(benchmark::State& state) {
  const int jobs = static_cast<int>(state.range(0));
  constexpr long long kTasks = 64;
  constexpr size_t kWords = (4u << 20) / sizeof(std::uint64_t);
  // A buffer per task (256 MiB in all, beyond the L3 too), filled before the timing.
  std::vector<std::vector<std::uint64_t>> buffers(kTasks, std::vector<std::uint64_t>(kWords, 1));
  std::vector<std::uint64_t> out(kTasks);
  for (auto _ : state) {
    parallel_for(
        kTasks, jobs,
        [&](long long i) {
          std::vector<std::uint64_t>& b = buffers[size_t(i)];
          std::uint64_t s = std::uint64_t(i);
          for (int pass = 0; pass < 16; ++pass)
            for (size_t k = 0; k < kWords; k += 8) {  // one word per 64-byte line, written back
              s += b[k];
              b[k] = s;
            }
          out[size_t(i)] = s;
        },
        {});
    benchmark::DoNotOptimize(out.data());
  }
  per_task_counter(state, kTasks);
}
BENCHMARK(BM_PoolMemory)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

const Plugins& plugins() {
  static const Plugins* p = [] {
    auto* q = new Plugins;
    register_builtin(*q);
    return q;
  }();
  return *p;
}

void BM_PoolPaperTrials(benchmark::State& state) {
  const int jobs = static_cast<int>(state.range(0));
  Overrides o;
  o.trials = 2;
  const ExperimentSpec spec =
      load_experiment(std::string(FORESIGHT_SOURCE_DIR) + "/experiments/paper/paper.json", o, plugins());
  const long long tasks = static_cast<long long>(spec.configs.size() * spec.methods.size()) * spec.trials;
  for (auto _ : state) {
    auto results = run_experiment(plugins(), spec, jobs, nullptr, {}, 0);
    benchmark::DoNotOptimize(results.data());
  }
  per_task_counter(state, tasks);
  state.counters["trials"] = static_cast<double>(tasks);
}
BENCHMARK(BM_PoolPaperTrials)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_RecorderAdd(benchmark::State& state) {
  Overrides o;
  o.trials = 1;
  const ExperimentSpec spec =
      load_experiment(std::string(FORESIGHT_SOURCE_DIR) + "/experiments/paper/paper.json", o, plugins());
  const auto dir = std::filesystem::temp_directory_path() / "foresight-bench-recorder";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    Recorder rec((dir / "results.db").string(), spec, "bench");
    TrialResult r;
    r.success = true;
    r.ticks = 120;
    r.path_length = 140.5;
    r.plans = 120;
    r.plan_times_ms.assign(120, 0.05f);
    int n = 0;
    for (auto _ : state) {
      r.config = 0;
      r.method = 0;
      r.trial = n++;  // a new key per row
      rec.add(r);
    }
  }
  std::filesystem::remove_all(dir);
  state.counters["row_us"] = benchmark::Counter(static_cast<double>(state.iterations()) * 1e-6,
                                                benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RecorderAdd)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace
