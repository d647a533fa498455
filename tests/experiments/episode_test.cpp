// The episode's parts (experiments/episode/): the on_no_path fallback, the
// calibration check against the truth, and the episode readings of failure.
#include <gtest/gtest.h>

#include <fstream>

#include <Eigen/Cholesky>
#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "cli.hpp"
#include "core/random.hpp"
#include "experiments/episode/calibration.hpp"
#include "experiments/episode/episode.hpp"
#include "experiments/episode/fallback.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/analysis/statistics.hpp"
#include "experiments/episode/trial.hpp"
#include "planners/grid_moves.hpp"

using namespace foresight;
using namespace foresight::experiments;
using foresight::testing::fresh_dir;

namespace {

ExperimentSpec load_text(const std::string& text, const Plugins& plugins) {
  const auto file = fresh_dir("episode") / "exp.json";
  std::ofstream(file) << text;
  return load_experiment(file.string(), {}, plugins);
}

const Plugins& builtin() {
  static const Plugins* p = [] {
    auto* q = new Plugins;  // kept for the process (Plugins cannot be copied or moved)
    register_builtin(*q);
    return q;
  }();
  return *p;
}

}  // namespace

// On random grids with random blocked layers and random trails, no fallback
// ever leaves the grid, enters a static cell, cuts a corner or jumps.
TEST(Fallback, NeverEntersAStaticCell) {
  Rng rng = make_rng(12);
  int moved = 0, retreated = 0;
  for (int round = 0; round < 2000; ++round) {
    const int w = 3 + static_cast<int>(rng() % 6), h = 3 + static_cast<int>(rng() % 6);
    Grid grid(w, h, rng() % 2 ? Connectivity::four : Connectivity::eight);
    boost::random::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < grid.size(); ++i) grid.set_blocked(grid.cell(i), u(rng) < 0.4);
    Cell robot{static_cast<int>(rng() % w), static_cast<int>(rng() % h)};
    grid.set_blocked(robot, false);
    planners::RiskMap risk;
    risk.reset(grid, 3);
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < grid.size(); ++i)
        if (u(rng) < 0.5) risk.block(i, k);
    // A trail of random cells, some free, some not, some far away.
    std::vector<Cell> trail;
    for (int i = 0; i < 4; ++i) trail.push_back({static_cast<int>(rng() % w), static_cast<int>(rng() % h)});
    for (const NoPathMove how : {NoPathMove::stay, NoPathMove::least_risk, NoPathMove::retreat}) {
      std::vector<Cell> t = trail;
      const Cell next = fallback_move(how, risk, robot, t);
      ASSERT_TRUE(grid.in_bounds(next));
      ASSERT_FALSE(grid.blocked(next)) << "round " << round;
      const int dx = std::abs(next.x - robot.x), dy = std::abs(next.y - robot.y);
      ASSERT_LE(std::max(dx, dy), 1);
      if (grid.connectivity() == Connectivity::four) {
        ASSERT_LE(dx + dy, 1);
      }
      if (dx == 1 && dy == 1) {
        ASSERT_FALSE(grid.blocked(Cell{next.x, robot.y}));
        ASSERT_FALSE(grid.blocked(Cell{robot.x, next.y}));
      }
      if (how == NoPathMove::stay) {
        ASSERT_EQ(next, robot);
      }
      if (how == NoPathMove::least_risk && !(next == robot)) {
        ++moved;
        // It moved only to a cell free at the next tick, away from a blocked one.
        ASSERT_TRUE(risk.blocked(grid.index(robot), 1));
        ASSERT_FALSE(risk.blocked(grid.index(next), 1));
      }
      if (how == NoPathMove::retreat && t.size() < trail.size()) {
        ++retreated;
        ASSERT_EQ(next, trail[t.size()]);
        ASSERT_FALSE(risk.blocked(grid.index(next), 1));
      }
    }
  }
  EXPECT_GT(moved, 100);
  EXPECT_GT(retreated, 50);
}

// A robot whose cell will be taken at the next tick steps aside; `stay` is run over.
TEST(Fallback, LeastRiskStepsAside) {
  Grid grid(3, 1);
  planners::RiskMap risk;
  risk.reset(grid, 2);
  risk.block(grid.index(Cell{1, 0}), 1);
  std::vector<Cell> trail;
  EXPECT_EQ(fallback_move(NoPathMove::stay, risk, {1, 0}, trail), (Cell{1, 0}));
  EXPECT_EQ(fallback_move(NoPathMove::least_risk, risk, {1, 0}, trail), (Cell{2, 0}));  // right first
  trail = {{0, 0}};
  EXPECT_EQ(fallback_move(NoPathMove::retreat, risk, {1, 0}, trail), (Cell{0, 0}));
  EXPECT_TRUE(trail.empty());
  risk.block(grid.index(Cell{2, 0}), 1);
  risk.block(grid.index(Cell{0, 0}), 1);
  EXPECT_EQ(fallback_move(NoPathMove::least_risk, risk, {1, 0}, trail), (Cell{1, 0}));  // nowhere better
}

// The fallback counts the swap: an obstacle in the cell to the right now,
// moving into the robot's cell, makes the move right a likely collision
// (p 0.2 of the cell next, plus the swap's 0.9); the robot goes left, into
// a cell of probability 0.3, rather than right (whose next-tick probability
// alone, 0.2, the old rule took) or stay (0.9). Without probability layers
// the planners' conflict rule decides.
TEST(Fallback, LeastRiskCountsTheSwap) {
  Grid grid(3, 1);
  planners::RiskMap risk;
  risk.reset(grid, 2);
  risk.enable_probability();
  auto set = [&](int x, int layer, double p) { risk.free_probability(layer)[grid.index(Cell{x, 0})] = static_cast<float>(1.0 - p); };
  set(2, 0, 1.0);  // the obstacle, now on the right
  set(1, 1, 0.9);  // next in the robot's cell
  set(0, 1, 0.3);
  set(2, 1, 0.2);  // and the right cell may be taken next too
  std::vector<Cell> trail;
  EXPECT_NEAR(move_risk(risk, grid.index(Cell{1, 0}), grid.index(Cell{2, 0})), 0.2 + 0.9, 1e-6);
  EXPECT_NEAR(move_risk(risk, grid.index(Cell{1, 0}), grid.index(Cell{1, 0})), 0.9, 1e-6);
  EXPECT_NEAR(move_risk(risk, grid.index(Cell{1, 0}), grid.index(Cell{0, 0})), 0.3, 1e-6);
  EXPECT_EQ(fallback_move(NoPathMove::least_risk, risk, {1, 0}, trail), (Cell{0, 0}));
  trail = {{2, 0}};  // the retreat refuses the swap too
  EXPECT_EQ(fallback_move(NoPathMove::retreat, risk, {1, 0}, trail), (Cell{0, 0}));
  planners::RiskMap gates;
  gates.reset(grid, 2);
  gates.block(grid.index(Cell{2, 0}), 0);
  gates.block(grid.index(Cell{1, 0}), 1);
  gates.block(grid.index(Cell{0, 0}), 1);
  // Right is a swap, left is taken: nothing is free, and the wait comes first.
  EXPECT_EQ(fallback_move(NoPathMove::least_risk, gates, {1, 0}, trail), (Cell{1, 0}));
  gates.reset(grid, 2);
  gates.block(grid.index(Cell{2, 0}), 0);
  gates.block(grid.index(Cell{1, 0}), 1);
  EXPECT_EQ(fallback_move(NoPathMove::least_risk, gates, {1, 0}, trail), (Cell{0, 0}));
}

// The calibration check against a scripted truth: a plan meets an obstacle
// head-on (a swap), another waits for it to pass.
TEST(Calibration, PlanCollidesByTheExecutorsRule) {
  TruthWindow truth;
  truth.t0 = 10;
  truth.count = 1;
  truth.horizon = 3;
  truth.positions = {Vec2(3, 0), Vec2(2, 0), Vec2(1, 0), Vec2(0, 0)};  // moving left one cell a tick
  using planners::PathStep;
  const std::vector<PathStep> ahead = {{{0, 0}, 10}, {{1, 0}, 11}, {{2, 0}, 12}};
  EXPECT_TRUE(plan_collides(ahead, truth));  // 1 -> 2 while the obstacle goes 2 -> 1
  const std::vector<PathStep> down = {{{1, 1}, 10}, {{1, 1}, 11}, {{1, 1}, 12}};
  EXPECT_FALSE(plan_collides(down, truth));
  const std::vector<PathStep> into = {{{1, 1}, 10}, {{1, 0}, 11}};
  EXPECT_FALSE(plan_collides(into, truth));  // (1, 0) at tick 11: the obstacle is at 2
  const std::vector<PathStep> late = {{{1, 1}, 10}, {{1, 1}, 11}, {{1, 0}, 12}};
  EXPECT_TRUE(plan_collides(late, truth));
  // The goal ends the trial: nothing after the plan's last step counts.
  const std::vector<PathStep> home = {{{0, 1}, 10}, {{0, 0}, 11}};
  EXPECT_FALSE(plan_collides(home, truth));
  EXPECT_EQ(cell_at(late, 9), (Cell{1, 1}));
  EXPECT_EQ(cell_at(late, 20), (Cell{1, 0}));
}

namespace {
const char* kDense = R"({"seed": 5, "trials": 12,
  "world": {"type": "random_grid", "width": 30, "height": 30, "static_obstacles": 150,
            "dynamic_obstacles": {"count": 60}},
  "sensor": {"noise_std": 0.3},
  "episode": EPISODE,
  "methods": [{"label": "A*", "estimator": "last_observation", "risk": "snapshot"}]})";

std::string with_episode(const std::string& episode) {
  std::string s = kDense;
  s.replace(s.find("EPISODE"), 7, episode);
  return s;
}
}  // namespace

// With on_collision "continue" a trial never fails by collision; each trial
// that "fail" ends by a collision at tick T runs the same ticks up to T and
// then counts that collision and goes on.
TEST(Episode, CollisionContinueCountsCollisions) {
  const ExperimentSpec fail = load_text(with_episode(R"({"on_no_path": "stay"})"), builtin());
  const ExperimentSpec cont =
      load_text(with_episode(R"({"on_no_path": "stay", "on_collision": "continue"})"), builtin());
  int collided = 0;
  long long counted = 0;
  for (int t = 0; t < fail.trials; ++t) {
    const TrialResult a = run_trial(builtin(), fail, 0, t, 0), b = run_trial(builtin(), cont, 0, t, 0);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_NE(b.failure, "collision");
    if (a.failure == "collision") {
      ++collided;
      EXPECT_EQ(a.collisions, 1);
      EXPECT_GE(b.collisions, 1);
      EXPECT_GE(b.ticks, a.ticks);
    } else {
      EXPECT_EQ(a.collisions, 0);
      EXPECT_EQ(b.collisions, 0);
      EXPECT_EQ(a.ticks, b.ticks);
    }
    counted += b.collisions;
  }
  EXPECT_GE(collided, 3);           // the world is dense enough to test anything
  EXPECT_GT(counted, collided);     // some trials collide more than once when they go on
}

// Warm-up ticks are counted: the robot observes, then plans.
TEST(Episode, WarmupDelaysTheFirstPlan) {
  const ExperimentSpec none = load_text(with_episode(R"({"on_collision": "continue"})"), builtin());
  const ExperimentSpec warm =
      load_text(with_episode(R"({"on_collision": "continue", "warmup_ticks": 7})"), builtin());
  for (int t = 0; t < 3; ++t) {
    const TrialResult a = run_trial(builtin(), none, 0, t, 0), b = run_trial(builtin(), warm, 0, t, 0);
    if (!a.success || !b.success) continue;
    EXPECT_GE(b.ticks, 7 + static_cast<int>(planners::moves::ticks({1, 1}, {28, 28}, Connectivity::four)));
    EXPECT_EQ(b.plans + 7, b.ticks);  // every tick after the warm-up plans once (every_tick)
  }
}

// The livelock of issue 12: with obstacles that do not move, the oracle's
// forecast is the truth, so oracle A* and oracle SIPP must always arrive.
// Beyond the horizon the obstacles' cells stay blocked (arrival_time:
// beyond "last"; chance: beyond "last" for beyond_ticks ticks), so no plan
// runs through a cell the robot will find taken.
TEST(Episode, OracleNeverLivelocksAmongStillObstacles) {
  const std::string text = R"({"seed": 9, "trials": 30,
    "world": {"type": "random_grid", "width": 30, "height": 30, "static_obstacles": 90,
              "dynamic_obstacles": {"count": 25, "speed_min": 0.0, "speed_max": 0.0}},
    "sensor": {"noise_std": 0.01},
    "methods": [
      {"label": "oracle A*", "estimator": "oracle",
       "risk": {"type": "arrival_time", "horizon": 5, "beyond": "last"}, "planner": "astar"},
      {"label": "oracle SIPP", "estimator": "oracle",
       "risk": {"type": "chance", "horizon": 5, "beyond": "last", "beyond_ticks": 1000}, "planner": "sipp"}]})";
  const ExperimentSpec spec = load_text(text, builtin());
  for (int m = 0; m < 2; ++m)
    for (int t = 0; t < spec.trials; ++t) {
      const TrialResult r = run_trial(builtin(), spec, 0, t, m);
      EXPECT_TRUE(r.success) << spec.methods[static_cast<size_t>(m)] << " trial " << t << ": " << r.failure
                             << " at tick " << r.ticks;
    }
}

// The layers built only within the robot's reach (the planners that read
// nothing else, RiskMap::set_reach) change no trial: a traced trial, which
// builds every layer whole, ends alike in every column but the timings, for
// each planner that declares it, over the probability models and the gates,
// Gaussian and mixture (IMM) forecasts and the beyond-the-horizon options.
TEST(Episode, ReachLimitedLayersChangeNoTrial) {
  const std::string text = R"({"seed": 4, "trials": 3,
    "world": {"type": "random_grid", "width": 40, "height": 40, "static_obstacles": 300,
              "dynamic_obstacles": {"count": 120}},
    "sensor": {"noise_std": 0.3},
    "methods": [
      {"label": "chance A*", "estimator": "ukf", "risk": {"type": "chance", "horizon": 5}, "planner": "astar"},
      {"label": "chance ST-A*", "estimator": "kf",
       "risk": {"type": "chance", "horizon": 5, "beyond": "snapshot"}, "planner": "spacetime_astar"},
      {"label": "chance SIPP", "estimator": "imm",
       "risk": {"type": "chance", "horizon": 5, "beyond": "last", "beyond_ticks": 4}, "planner": "sipp"},
      {"label": "cost SIPP", "estimator": "ukf",
       "risk": {"type": "risk_cost", "horizon": 5, "beyond": "decay", "beyond_ticks": 3}, "planner": "sipp"},
      {"label": "bounded", "estimator": "ukf", "risk": {"type": "chance", "horizon": 5, "epsilon": 1.0},
       "planner": {"type": "risk_bounded", "bound": 0.05}},
      {"label": "oracle SIPP", "estimator": "oracle", "risk": {"type": "chance", "horizon": 5}, "planner": "sipp"},
      {"label": "UKF-A*", "estimator": "ukf", "risk": {"type": "arrival_time", "horizon": 5}, "planner": "astar"}]})";
  const ExperimentSpec spec = load_text(text, builtin());
  int collided = 0, succeeded = 0;
  for (size_t m = 0; m < spec.methods.size(); ++m)
    for (int t = 0; t < spec.trials; ++t) {
      EpisodeTrace trace;
      const TrialResult whole = run_trial(builtin(), spec, 0, t, static_cast<int>(m), &trace);
      const TrialResult near = run_trial(builtin(), spec, 0, t, static_cast<int>(m));
      const std::string at = spec.methods[m] + " trial " + std::to_string(t);
      EXPECT_EQ(whole.success, near.success) << at;
      EXPECT_EQ(whole.failure, near.failure) << at;
      EXPECT_EQ(whole.ticks, near.ticks) << at;
      EXPECT_EQ(whole.path_length, near.path_length) << at;
      EXPECT_EQ(whole.plans, near.plans) << at;
      EXPECT_EQ(whole.expansions_total, near.expansions_total) << at;
      EXPECT_EQ(whole.collisions, near.collisions) << at;
      EXPECT_EQ(whole.fallback_ticks, near.fallback_ticks) << at;
      EXPECT_EQ(whole.risk_checks, near.risk_checks) << at;
      EXPECT_EQ(whole.risk_check_hits, near.risk_check_hits) << at;
      if (std::isnan(whole.risk_check_predicted)) {
        EXPECT_TRUE(std::isnan(near.risk_check_predicted)) << at;
      } else {
        EXPECT_EQ(whole.risk_check_predicted, near.risk_check_predicted) << at;
      }
      EXPECT_EQ(whole.min_clearance, near.min_clearance) << at;
      collided += whole.collisions > 0;
      succeeded += whole.success;
    }
  EXPECT_GE(succeeded, 5);  // trials that reach the goal and trials that do not (10 of 21)
  EXPECT_GT(collided + (static_cast<int>(spec.methods.size()) * spec.trials - succeeded), 3);
}

// Calibration on seeded data: when the forecast is exact (the truth at each
// tick is drawn from the forecast's own Gaussians), the realised collision
// frequency of a plan matches its predicted risk: the Wilson interval of
// 4000 draws holds the exact probability 1 - prod(1 - p_k) of the plan's
// steps, which Boole's bound (plan_risk) does not undercut.
TEST(Calibration, ExactForecastRealisesItsPredictedRisk) {
  const int H = 4;
  Grid grid(9, 9);
  planners::RiskMap risk;
  risk.reset(grid, H + 1);
  risk.enable_probability();
  std::vector<Vec2> means;
  std::vector<Mat2> covs;
  for (int k = 0; k <= H; ++k) {
    means.push_back(Vec2(2.0 + 0.6 * k, 4.3));  // passes the robot's cell (4, 4) from the left
    Mat2 c;
    c << 0.3 + 0.1 * k, 0.05, 0.05, 0.2 + 0.05 * k;
    covs.push_back(c);
    risk.stamp_gaussian(means.back(), c, 0.0, 1e-9, k);
  }
  // The robot waits at (4, 4) for H ticks (a wait cannot swap), from tick 0.
  std::vector<planners::PathStep> plan;
  for (int k = 0; k <= H; ++k) plan.push_back({{4, 4}, k});
  const double boole = plan_risk(plan, risk, 0, H);
  double none = 1.0;
  for (int k = 1; k <= H; ++k) none *= 1.0 - risk.probability(grid.index(Cell{4, 4}), k);
  const double exact = 1.0 - none;
  ASSERT_GT(exact, 0.05);  // a risk worth measuring
  EXPECT_GE(boole, exact - 1e-12);
  Rng rng = make_rng(2024);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  TruthWindow truth;
  truth.t0 = 0;
  truth.count = 1;
  truth.horizon = H;
  truth.positions.resize(H + 1);
  const int draws = 4000;
  int hits = 0;
  for (int d = 0; d < draws; ++d) {
    for (int k = 0; k <= H; ++k) {
      const Eigen::LLT<Mat2> llt(covs[static_cast<size_t>(k)]);
      truth.positions[static_cast<size_t>(k)] = means[static_cast<size_t>(k)] +
                                                llt.matrixL() * foresight::draws<2>(n01, rng);
    }
    if (plan_collides(plan, truth)) ++hits;
  }
  const auto ci = wilson95(hits, draws);
  EXPECT_LE(ci.first, exact) << hits << " of " << draws;
  EXPECT_GE(ci.second, exact) << hits << " of " << draws;
}
