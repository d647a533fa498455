// A* throughput (docs/performance.md).
//
// BM_AStarRandom/4, /8 : a 1000 x 1000 grid with 20 % random static cells
//   (each cell blocked with probability 0.2, Boost.Random on a seeded
//   mt19937_64), corner (0,0) to corner (999,999), one RiskMap layer. The
//   first seed from kSeed on whose map A* finds a path is used, so the query
//   is solvable and the same on every run.
// BM_AStarOpen/4, /8   : the same query on an empty 1000 x 1000 grid; with
//   ties broken towards larger g only the cells of one optimal path are
//   expanded (1998 expansions 4-connected, 999 8-connected).
//
// Counters: expansions_per_s (rate over CPU time), expansions and generated
// (per query), cost (path length); 8-connected also search_bytes (the
// planner's search memory after the query, AStar::memory(), tile table
// included), touched (cells whose g was written) and bytes_per_touched.
#include <benchmark/benchmark.h>

#include <boost/random/bernoulli_distribution.hpp>

#include "core/random.hpp"
#include "planners/astar.hpp"

namespace {

using namespace foresight;
using namespace foresight::planners;

constexpr int kSize = 1000;
constexpr std::uint64_t kSeed = 20260101;

Grid random_map(std::uint64_t seed, double density) {
  Grid g(kSize, kSize);
  Rng rng = make_rng(seed);
  boost::random::bernoulli_distribution<double> blocked(density);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) g.set_blocked({x, y}, blocked(rng));
  g.set_blocked({0, 0}, false);
  g.set_blocked({kSize - 1, kSize - 1}, false);
  return g;
}

// The map of BM_AStarRandom: built once, the first seed whose map is solvable
// 4-connected (then it is 8-connected too).
const Grid& solvable_random_map() {
  static const Grid map = [] {
    AStar a;
    RiskMap r;
    PlanResult res;
    for (std::uint64_t s = kSeed;; ++s) {
      Grid g = random_map(s, 0.2);
      r.reset(g, 1);
      a.solve({{0, 0}, {kSize - 1, kSize - 1}, 0}, r, {}, res);
      if (res.status == PlanStatus::found) return g;
    }
  }();
  return map;
}

void run_queries(benchmark::State& state, Grid grid) {
  grid.set_connectivity(state.range(0) == 8 ? Connectivity::eight : Connectivity::four);
  RiskMap risk;
  risk.reset(grid, 1);
  AStar astar;
  PlanResult res;
  const PlanRequest req{{0, 0}, {kSize - 1, kSize - 1}, 0};
  astar.solve(req, risk, {}, res);  // sizes the search memory
  if (res.status != PlanStatus::found) {
    state.SkipWithError("no path");
    return;
  }
  long long expansions = 0, generated = 0;
  for (auto _ : state) {
    astar.solve(req, risk, {}, res);
    // A pointer value: benchmark 1.7's DoNotOptimize(T&) (constraint "+m,r") can
    // corrupt a double lvalue under GCC -O2 (it did here: res.cost read back garbage).
    benchmark::DoNotOptimize(res.path.data());
    expansions += res.stats.expansions;
    generated += res.stats.generated;
  }
  const auto e = static_cast<double>(expansions);
  state.counters["expansions_per_s"] = benchmark::Counter(e, benchmark::Counter::kIsRate);
  state.counters["expansions"] = benchmark::Counter(e, benchmark::Counter::kAvgIterations);
  state.counters["generated"] =
      benchmark::Counter(static_cast<double>(generated), benchmark::Counter::kAvgIterations);
  state.counters["cost"] = res.cost;
  if (state.range(0) == 8) {
    const AStar::Memory m = astar.memory();
    state.counters["search_bytes"] = static_cast<double>(m.bytes);
    state.counters["touched"] = static_cast<double>(m.cells);
    state.counters["bytes_per_touched"] = static_cast<double>(m.bytes) / static_cast<double>(m.cells);
  }
}

void BM_AStarRandom(benchmark::State& state) { run_queries(state, solvable_random_map()); }
BENCHMARK(BM_AStarRandom)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond);

void BM_AStarOpen(benchmark::State& state) { run_queries(state, Grid(kSize, kSize)); }
BENCHMARK(BM_AStarOpen)->Arg(4)->Arg(8)->Unit(benchmark::kMicrosecond);

}  // namespace
