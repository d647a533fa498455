// D* Lite repair against A* from scratch, and SIPP against space-time A*
// (docs/performance.md, "Grid planners over time").
//
// BM_DStarLiteRepair, BM_AStarAfterChange: a 200 x 200 grid, each cell
//   static with probability 0.2 (about the paper's 8000), 4-connected, from
//   (1,1) to (198,198); the first seed from kSeed whose map is solvable.
//   kMaps risk maps are cycled: the base map, then the base with one cell of
//   the base's A* path blocked (cells spread along the path, so the change
//   lies on the current path and forces a repair), the base again, and so
//   on: consecutive maps differ by one cell. D* Lite keeps its search over
//   the cycle (each solve() compares layer 0 with the map it last saw and
//   repairs); A* searches each map from scratch. Counters: expansions per
//   query, restarts of D* Lite (1: every change was repaired), cost.
// BM_DStarLiteAfresh: the same cycle with restart_fraction 0, so that every
//   call searches afresh (a backward A* from the goal, as the snapshot
//   trials of experiments/examples/dstar_lite.json mostly do): its cost per
//   query against BM_AStarAfterChange's.
// BM_DStarLiteOverAStarSnapshot: dstar_lite.json's snapshot configuration
//   replayed: 8 worlds, each tick's snapshot map of a last_observation
//   estimate, the robot stepping along A*'s path until it arrives (at most
//   400 ticks); each iteration plans the next frame with both planners, the
//   order alternating, each call timed. Counters: dstar_us, astar_us (mean
//   per call), ratio (of the sums), median_ratio (of the medians per call),
//   expansions per call of each, found, frames, restarts per call.
// BM_SpaceTimeAStar/H, BM_Sipp/H: the paper's 200x200 configuration (8000
//   static cells, 2000 axis_bounce obstacles, speeds 0.2..1), built through
//   the plugin registry as planning_step_bench does; a UKF is warmed up for
//   20 ticks and kFrames forecasts of consecutive ticks are turned into
//   `timed` risk maps (horizon H, gate 0.95, beyond "snapshot"); each
//   iteration plans from (1,1) to (198,198) on the next map. Counters, from
//   one pass over the kFrames maps: expansions (per query), found (share of
//   queries with a path), cost_sum (sum of the costs, length + 1 per tick
//   waited, over the queries with a path; equal for both planners),
//   arrival_sum (sum of arrival ticks - t0; may differ between equal-cost
//   paths), generated (successors pushed, per query).
// BM_SpaceTimeAStarReach/H, BM_SippReach/H: the same, with the maps built
//   within the robot's reach from (1,1) (RiskMap::set_reach), as a trial
//   builds them for these planners; the same answers, since a search from
//   the reach's origin reads only what the reach keeps exact.
// BM_SippOverSpaceTimeAStarReach/H: both of the above on the same map in
//   every iteration (the order alternating), each call timed; counters
//   sipp_us and sta_us (per query), ratio (SIPP's time over space-time
//   A*'s) and median_ratio, ratios taken within one process.
// BM_WaitCorridorSpaceTimeAStar/T/C, BM_WaitCorridorSipp/T/C: a wait-heavy
//   query (wait_corridor below): a 16 x 16 room opening into a corridor of
//   48 cells whose 25th cell is crossed by traffic (blocked) during ticks
//   0 .. T-1, from the room's corner (0,0) to the corridor's end;
//   C-connected (4 or 8), wait_cost 1, T + 2 timed layers. Every plan waits
//   about T ticks, so space-time A* expands about (cells before the gate) x
//   T states; SIPP expands each (cell, interval) about once 4-connected
//   (every tick costs 1), a few times 8-connected (arrivals by diagonals
//   cost more per tick and are not dominated). Counters: expansions, cost.
#include <benchmark/benchmark.h>

#include <numeric>
#include <optional>
#include <string>

#include <boost/random/bernoulli_distribution.hpp>

#include "core/random.hpp"
#include "core/timer.hpp"
#include "experiments/rows.hpp"
#include "experiments/spec/plugins.hpp"
#include "planners/astar.hpp"
#include "planners/dstar_lite.hpp"
#include "planners/risk_models.hpp"
#include "planners/sipp.hpp"
#include "planners/spacetime_astar.hpp"
#include "worlds/world.hpp"

namespace {

using namespace foresight;
using namespace foresight::planners;

constexpr int kSize = 200;
constexpr int kMaps = 32;
constexpr std::uint64_t kSeed = 20260105;
const Cell kStart{1, 1}, kGoal{198, 198};

struct ChangeSet {
  Grid grid;
  std::vector<RiskMap> maps;  // base, base + cell 1, base, base + cell 2, ...
};

const ChangeSet& change_set() {
  static const ChangeSet set = [] {
    ChangeSet s;
    AStar a;
    RiskMap r;
    PlanResult res;
    for (std::uint64_t seed = kSeed;; ++seed) {
      Grid g(kSize, kSize);
      Rng rng = make_rng(seed);
      boost::random::bernoulli_distribution<double> blocked(0.2);
      for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), blocked(rng));
      g.set_blocked(kStart, false);
      g.set_blocked(kGoal, false);
      r.reset(g, 1);
      a.solve({kStart, kGoal, 0}, r, {}, res);
      if (res.status == PlanStatus::found) {
        s.grid = g;
        break;
      }
    }
    s.maps.resize(kMaps);
    for (int k = 0; k < kMaps; ++k) {
      s.maps[static_cast<size_t>(k)].reset(s.grid, 1);
      if (k % 2 == 1) {  // a cell of the base path, spread from 5 % to 95 % of it
        const size_t at =
            res.path.size() * static_cast<size_t>(5 + 90 * (k / 2) / (kMaps / 2)) / 100;
        s.maps[static_cast<size_t>(k)].block(s.grid.index(res.path[at].cell), 0);
      }
    }
    return s;
  }();
  return set;
}

template <class P>
void after_change(benchmark::State& state, P& planner) {
  const ChangeSet& s = change_set();
  PlanResult res;
  planner.solve({kStart, kGoal, 0}, s.maps[0], {}, res);  // the first, full search
  long long expansions = 0;
  size_t k = 1;
  for (auto _ : state) {
    planner.solve({kStart, kGoal, 0}, s.maps[k], {}, res);
    benchmark::DoNotOptimize(res.path.data());
    expansions += res.stats.expansions;
    k = (k + 1) % s.maps.size();
  }
  state.counters["expansions"] =
      benchmark::Counter(static_cast<double>(expansions), benchmark::Counter::kAvgIterations);
  state.counters["cost"] = res.cost;
}

void BM_DStarLiteRepair(benchmark::State& state) {
  DStarLite d;
  after_change(state, d);
  state.counters["restarts"] = static_cast<double>(d.restarts());
}
BENCHMARK(BM_DStarLiteRepair)->Unit(benchmark::kMicrosecond);

void BM_AStarAfterChange(benchmark::State& state) {
  AStar a;
  after_change(state, a);
}
BENCHMARK(BM_AStarAfterChange)->Unit(benchmark::kMicrosecond);

void BM_DStarLiteAfresh(benchmark::State& state) {
  DStarLite d(0.0);  // every change restarts: the fresh search and its per-call setup
  after_change(state, d);
  state.counters["restarts"] = static_cast<double>(d.restarts());
}
BENCHMARK(BM_DStarLiteAfresh)->Unit(benchmark::kMicrosecond);

// ---- paired timing: two planners on the same queries ----------------------

// Plans each query with both planners, the order alternating between
// queries, and times every call (Stopwatch), so that their ratio
// comes from one process and one stretch of time (timings vary between
// processes by 15-30 % on a shared machine, which two separate benchmarks
// cannot cancel).
class Paired {
 public:
  /// Plans `req` on `map` with a and b; the last result stays in result().
  void solve(Planner& a, Planner& b, const PlanRequest& req, const RiskMap& map) {
    if (a_first_) {
      time(a, req, map, a_);
      time(b, req, map, b_);
    } else {
      time(b, req, map, b_);
      time(a, req, map, a_);
    }
    a_first_ = !a_first_;
  }
  /// Counters <a>_us and <b>_us (mean per call), ratio (a's total over b's)
  /// and median_ratio (a's median call over b's).
  void report(benchmark::State& state, const std::string& a, const std::string& b) const {
    state.counters[a + "_us"] = sum(a_.us) / static_cast<double>(a_.us.size());
    state.counters[b + "_us"] = sum(b_.us) / static_cast<double>(b_.us.size());
    state.counters["ratio"] = sum(a_.us) / sum(b_.us);
    std::vector<float> a_us = a_.us, b_us = b_.us;  // experiments::median reorders
    state.counters["median_ratio"] = experiments::median(a_us) / experiments::median(b_us);
  }
  /// Expansions per call of a and of b.
  double a_expansions() const { return per_call(a_); }
  double b_expansions() const { return per_call(b_); }
  const PlanResult& result() const { return res_; }

 private:
  struct Side {
    std::vector<float> us;  // per call
    long long expansions = 0;
  };
  void time(Planner& p, const PlanRequest& req, const RiskMap& map, Side& side) {
    const Stopwatch clock;
    p.solve(req, map, {}, res_);
    benchmark::DoNotOptimize(res_.path.data());
    side.us.push_back(static_cast<float>(clock.elapsed_ms() * 1000.0));
    side.expansions += res_.stats.expansions;
  }
  static double per_call(const Side& s) {
    return static_cast<double>(s.expansions) / static_cast<double>(s.us.size());
  }
  static double sum(const std::vector<float>& v) { return std::accumulate(v.begin(), v.end(), 0.0); }
  Side a_, b_;
  PlanResult res_;
  bool a_first_ = true;
};

// ---- D* Lite against A* on the snapshot maps of replayed episodes ----------

// dstar_lite.json's world (100 x 100, 2800 static cells, 200 axis_bounce
// obstacles), a last_observation estimate of noisy measurements, and the
// snapshot risk of each tick; the robot moves one step along A*'s path a
// tick (waits when it finds none), as in a trial. kEpisodes worlds of
// kTicks ticks each (fewer when the robot arrives); the frames are fixed, so
// both planners see the same queries in the same order.
struct Episode {
  std::optional<worlds::World> world;  // the maps point at its grid
  std::vector<Forecast> forecasts;     // and at these
  std::vector<RiskMap> maps;
  std::vector<Cell> robot;  // the query's start at each frame
  Cell goal;
};

const std::vector<Episode>& snapshot_episodes() {
  constexpr int kEpisodes = 8, kTicks = 400;
  static const std::vector<Episode> episodes = [] {
    std::vector<Episode> all(kEpisodes);
    experiments::Plugins plugins;
    experiments::register_builtin(plugins);
    const json w = resolve_plugin("world", json::parse(R"({
      "type": "random_grid", "width": 100, "height": 100, "static_obstacles": 2800,
      "connectivity": 4, "require_path": true,
      "dynamic_obstacles": {"type": "axis_bounce", "count": 200, "speed_min": 0.2,
                            "speed_max": 1.0, "bounce_on_static": false}
    })"),
                                  Location{}, plugins.lookup());
    const json sensor_spec{{"type", "gaussian_position"}, {"noise_std", 0.3}};
    const json sj = resolve_plugin("sensor", sensor_spec, Location{}, plugins.lookup());
    const SnapshotRisk model;
    std::vector<Measurement> z;
    AStar a;
    PlanResult res;
    for (int ep = 0; ep < kEpisodes; ++ep) {
      Episode& e = all[static_cast<size_t>(ep)];
      Rng world_rng = make_rng(derive_seed(kSeed, 0, ep, "world"));
      Rng sensor_rng = make_rng(derive_seed(kSeed, 0, ep, "sensor"));
      e.world.emplace(plugins.worlds.make(w)->generate(world_rng));
      auto sensor = plugins.sensors.make(sj);
      const auto est = plugins.estimators.make(
          resolve_plugin("estimator", "last_observation", Location{}, plugins.lookup()));
      est->reset({100, 100, static_cast<int>(e.world->obstacles().size()), 1.0, 0.3});
      e.forecasts.reserve(kTicks);  // no reallocation: the maps keep pointers
      e.maps.reserve(kTicks);
      Cell robot = e.world->start();
      e.goal = e.world->goal();
      for (int t = 0; t < kTicks && robot != e.goal; ++t) {
        sensor->measure(*e.world, robot, sensor_rng, z);
        est->step(t, z, nullptr);
        est->forecast(0, e.forecasts.emplace_back());
        e.maps.emplace_back();
        model.build(e.world->grid(), e.forecasts.back(), e.maps.back());
        e.robot.push_back(robot);
        a.solve({robot, e.goal, 0}, e.maps.back(), {}, res);
        if (res.status == PlanStatus::found && res.path.size() > 1) robot = res.path[1].cell;
        e.world->step();
      }
    }
    return all;
  }();
  return episodes;
}

// Each iteration plans the next frame with both (Paired); the episodes
// follow one another (D* Lite restarts on a new world).
void BM_DStarLiteOverAStarSnapshot(benchmark::State& state) {
  const std::vector<Episode>& episodes = snapshot_episodes();
  DStarLite dstar;
  AStar astar;
  Paired paired;
  long long found = 0, calls = 0;
  size_t ep = 0, k = 0, frames = 0;
  for (const Episode& e : episodes) frames += e.maps.size();
  for (auto _ : state) {
    const Episode& e = episodes[ep];
    paired.solve(dstar, astar, {e.robot[k], e.goal, 0}, e.maps[k]);
    found += paired.result().status == PlanStatus::found;
    ++calls;
    if (++k == e.maps.size()) {  // the next episode: a new world
      k = 0;
      ep = (ep + 1) % episodes.size();
    }
  }
  paired.report(state, "dstar", "astar");
  state.counters["dstar_expansions"] = paired.a_expansions();
  state.counters["astar_expansions"] = paired.b_expansions();
  state.counters["found"] = static_cast<double>(found) / static_cast<double>(calls);
  state.counters["frames"] = static_cast<double>(frames);
  state.counters["restarts"] = static_cast<double>(dstar.restarts()) / static_cast<double>(calls);
}
BENCHMARK(BM_DStarLiteOverAStarSnapshot)->Unit(benchmark::kMicrosecond);

// ---- SIPP against space-time A* on the paper's 200x200 configuration --------

constexpr int kFrames = 16;

std::vector<RiskMap> timed_maps(int horizon, bool reach) {
  experiments::Plugins plugins;
  experiments::register_builtin(plugins);
  const json w = resolve_plugin("world", json::parse(R"({
    "type": "random_grid", "width": 200, "height": 200, "static_obstacles": 8000,
    "connectivity": 4,
    "dynamic_obstacles": {"type": "axis_bounce", "count": 2000, "speed_min": 0.2, "speed_max": 1.0}
  })"),
                                Location{}, plugins.lookup());
  const json sj = resolve_plugin("sensor", json{{"type", "gaussian_position"}, {"noise_std", 0.3}},
                                 Location{}, plugins.lookup());
  Rng world_rng = make_rng(derive_seed(kSeed, 0, 0, "world"));
  Rng sensor_rng = make_rng(derive_seed(kSeed, 0, 0, "sensor"));
  static std::optional<worlds::World> world;  // the maps point at its grid
  world.emplace(plugins.worlds.make(w)->generate(world_rng));
  auto sensor = plugins.sensors.make(sj);
  const auto ukf_ptr =
      plugins.estimators.make(resolve_plugin("estimator", "ukf", Location{}, plugins.lookup()));
  estimators::Estimator& ukf = *ukf_ptr;
  const int n = static_cast<int>(world->obstacles().size());
  ukf.reset({kSize, kSize, n, 1.0, 0.3});
  std::vector<Measurement> z;
  const TimedRisk model(Params(json{{"horizon", horizon},
                                    {"gate_probability", 0.95},
                                    {"max_radius", 10},
                                    {"beyond", "snapshot"}}));
  static std::vector<Forecast> forecasts;  // the maps keep a view of them
  forecasts.assign(kFrames, Forecast{});
  std::vector<RiskMap> maps(kFrames);
  for (int t = 0; t < 20 + kFrames; ++t) {
    sensor->measure(*world, kStart, sensor_rng, z);
    ukf.step(t, z, nullptr);
    if (t >= 20) {
      const auto k = static_cast<size_t>(t - 20);
      ukf.forecast(horizon, forecasts[k]);
      if (reach) maps[k].set_reach(kStart);  // as a trial does: the robot is at the query's start
      model.build(world->grid(), forecasts[k], maps[k]);
    }
    world->step();
  }
  return maps;
}

template <class P>
void timed_queries(benchmark::State& state, bool reach = false) {
  const auto maps = timed_maps(static_cast<int>(state.range(0)), reach);
  P planner;
  PlanResult res;
  size_t k = 0;
  for (auto _ : state) {
    planner.solve({kStart, kGoal, 0}, maps[k], {}, res);
    benchmark::DoNotOptimize(res.path.data());
    k = (k + 1) % maps.size();
  }
  // Counters from one untimed pass over the kFrames maps, so that both
  // planners report the same queries whatever their iteration counts.
  long long expansions = 0, generated = 0, found = 0, arrival = 0;
  double cost = 0.0;
  for (const auto& m : maps) {
    planner.solve({kStart, kGoal, 0}, m, {}, res);
    expansions += res.stats.expansions;
    generated += res.stats.generated;
    if (res.status == PlanStatus::found) {
      ++found;
      arrival += static_cast<long long>(res.path.size()) - 1;
      cost += res.cost;
    }
  }
  const auto n = static_cast<double>(maps.size());
  state.counters["expansions"] = static_cast<double>(expansions) / n;
  state.counters["generated"] = static_cast<double>(generated) / n;
  state.counters["found"] = static_cast<double>(found) / n;
  state.counters["arrival_sum"] = static_cast<double>(arrival);
  state.counters["cost_sum"] = cost;
}

void BM_SpaceTimeAStar(benchmark::State& state) { timed_queries<SpaceTimeAStar>(state); }
BENCHMARK(BM_SpaceTimeAStar)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

void BM_Sipp(benchmark::State& state) { timed_queries<Sipp>(state); }
BENCHMARK(BM_Sipp)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

void BM_SpaceTimeAStarReach(benchmark::State& state) { timed_queries<SpaceTimeAStar>(state, true); }
BENCHMARK(BM_SpaceTimeAStarReach)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

void BM_SippReach(benchmark::State& state) { timed_queries<Sipp>(state, true); }
BENCHMARK(BM_SippReach)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

// Both planners on the same query in every iteration (Paired).
void BM_SippOverSpaceTimeAStarReach(benchmark::State& state) {
  const auto maps = timed_maps(static_cast<int>(state.range(0)), true);
  Sipp sipp;
  SpaceTimeAStar sta;
  Paired paired;
  size_t k = 0;
  for (auto _ : state) {
    paired.solve(sipp, sta, {kStart, kGoal, 0}, maps[k]);
    k = (k + 1) % maps.size();
  }
  paired.report(state, "sipp", "sta");
}
BENCHMARK(BM_SippOverSpaceTimeAStarReach)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);


// ---- a wait-heavy query: a corridor crossed by traffic ----------------------

struct Corridor {
  Grid grid;
  RiskMap risk;
  Cell start{0, 0}, goal{63, 8};
};

// The room x, y in [0, 16), the corridor y = 8, x in [16, 64); its cell
// (40, 8) blocked at ticks 0 .. T - 1 (layers 0 .. T - 1), free from T on.
const Corridor& wait_corridor(int ticks, int connectivity) {
  static std::optional<Corridor> c;
  static int built = -1;
  if (built == ticks * 16 + connectivity) return *c;
  c.emplace();
  c->grid = Grid(64, 16, connectivity == 8 ? Connectivity::eight : Connectivity::four);
  for (int y = 0; y < 16; ++y)
    for (int x = 16; x < 64; ++x) c->grid.set_blocked({x, y}, y != 8);
  c->risk.reset(c->grid, ticks + 2);
  for (int k = 0; k < ticks; ++k) c->risk.block(c->grid.index({40, 8}), k);
  built = ticks * 16 + connectivity;
  return *c;
}

template <class P>
void wait_queries(benchmark::State& state) {
  const Corridor& c =
      wait_corridor(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  P planner(1.0);
  PlanResult res;
  for (auto _ : state) {
    planner.solve({c.start, c.goal, 0}, c.risk, {}, res);
    benchmark::DoNotOptimize(res.path.data());
  }
  state.counters["expansions"] = static_cast<double>(res.stats.expansions);
  state.counters["cost"] = res.status == PlanStatus::found ? res.cost : -1.0;
}

void BM_WaitCorridorSpaceTimeAStar(benchmark::State& state) { wait_queries<SpaceTimeAStar>(state); }
BENCHMARK(BM_WaitCorridorSpaceTimeAStar)->Args({1500, 4})->Args({1500, 8})->Unit(benchmark::kMillisecond);

void BM_WaitCorridorSipp(benchmark::State& state) { wait_queries<Sipp>(state); }
BENCHMARK(BM_WaitCorridorSipp)->Args({1500, 4})->Args({1500, 8})->Unit(benchmark::kMillisecond);

}  // namespace
