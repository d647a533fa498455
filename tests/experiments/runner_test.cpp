// The episode runner's rules, with plugins registered from this file: a new
// plugin needs no edit of core/ (nor of any folder).
#include <gtest/gtest.h>

#include <fstream>

#include "cli.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/run/run.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/episode/trial.hpp"

using namespace foresight;
using namespace foresight::experiments;
using foresight::testing::fresh_dir;

namespace {

// A 1-row corridor of `length` cells; start at x = 1, goal at the far end.
class Corridor final : public worlds::WorldGenerator {
 public:
  Corridor(int length, std::shared_ptr<const worlds::ObstacleMotion> m) : length_(length), m_(std::move(m)) {}
  worlds::World generate(Rng& rng) const override {
    Grid g(length_, 1);
    std::vector<worlds::Obstacle> obs;
    m_->place(g, {1, 0}, {length_ - 1, 0}, rng, obs);
    return worlds::World(std::move(g), {1, 0}, {length_ - 1, 0}, m_, std::move(obs));
  }

 private:
  int length_;
  std::shared_ptr<const worlds::ObstacleMotion> m_;
};

// One obstacle at x = `at`, moving along x at `speed` cells per tick, no walls hit in the test.
class Scripted final : public worlds::ObstacleMotion {
 public:
  Scripted(double at, double speed) : at_(at), speed_(speed) {}
  int count() const override { return 1; }
  void place(const Grid&, Cell, Cell, Rng&, std::vector<worlds::Obstacle>& out) const override {
    out = {{Vec2(at_, 0), Vec2(speed_, 0)}};
  }
  void step(const Grid&, std::vector<worlds::Obstacle>& o) const override {
    for (auto& x : o) x.p += x.v;
  }

 private:
  double at_, speed_;
};

// Sees nothing: every track is invalid, so the planner ignores the obstacles.
class Blind final : public estimators::Estimator {
 public:
  void reset(const estimators::EstimatorSetup& s) override { n_ = s.count; }
  void step(int, std::span<const Measurement>, const TruthWindow*) override {}
  void forecast(int h, Forecast& out) const override {
    out.reset(0, n_, h);
    for (int i = 0; i < n_; ++i) out.set_valid(i, false);
  }

 private:
  int n_ = 0;
};

class Runner : public ::testing::Test {
 protected:
  Runner() {
    register_builtin(plugins);
    plugins.motions.add("scripted", "one obstacle on a line",
                        {param::number("at", 5, -100, 100, "start x"),
                         param::number("speed", -1, -1, 1, "cells per tick")},
                        [](const Params& p) { return std::make_unique<Scripted>(p.number("at"), p.number("speed")); });
    plugins.worlds.add("corridor", "a one-row corridor",
                       {param::integer("length", 10, 2, 100, "cells"),
                        param::plugin("dynamic_obstacles", "motion", "scripted", "the obstacle")},
                       [this](const Params& p) {
                         std::shared_ptr<const worlds::ObstacleMotion> m =
                             plugins.motions.make(p.at("dynamic_obstacles"));
                         return std::make_unique<Corridor>(int(p.integer("length")), m);
                       });
    plugins.estimators.add("blind", "sees nothing", {},
                           [](const Params&) { return std::make_unique<Blind>(); });
  }

  ExperimentSpec load(const std::string& text) {
    const auto dir = fresh_dir("runner");
    const auto file = dir / "exp.json";
    std::ofstream(file) << text;
    return load_experiment(file.string(), {}, plugins);
  }

  TrialResult run(double at, double speed, const std::string& method, int length = 10) {
    // These cases were written for a robot that stays put without a plan (the
    // fallbacks have their own tests in episode_test.cpp).
    const std::string text = R"({"trials": 1, "sensor": {"noise_std": 0.0}, "episode": {"on_no_path": "stay"},
      "world": {"type": "corridor", "length": )" + std::to_string(length) +
                             R"(, "dynamic_obstacles": {"type": "scripted", "at": )" + std::to_string(at) +
                             R"(, "speed": )" + std::to_string(speed) + R"(}},
      "methods": [)" + method + "]}";
    const ExperimentSpec spec = load(text);
    check_runnable(spec, plugins);
    return run_trial(plugins, spec, 0, 0, 0);
  }

  Plugins plugins;
};

TEST_F(Runner, SwapIsACollision) {
  // Robot 1 -> 2 while the obstacle goes 2 -> 1.
  const auto r = run(2, -1, R"({"label": "blind", "estimator": "blind"})");
  EXPECT_EQ(r.failure, "collision");
  EXPECT_EQ(r.ticks, 1);
}

TEST_F(Runner, SameCellIsACollision) {
  // Robot 1 -> 2 while the obstacle goes 3 -> 2.
  const auto r = run(3, -1, R"({"label": "blind", "estimator": "blind"})");
  EXPECT_EQ(r.failure, "collision");
  EXPECT_EQ(r.ticks, 1);
}

TEST_F(Runner, WaitingRobotIsHitWhenItCannotEscape) {
  // The snapshot blocks the obstacle's cell, the only way: no path, the robot
  // waits at x = 1, and the obstacle (8 - k at tick k) reaches it at tick 7.
  const auto r = run(8, -1, R"({"label": "A*", "estimator": "last_observation", "risk": "snapshot"})");
  EXPECT_EQ(r.failure, "collision");
  EXPECT_EQ(r.ticks, 7);
  EXPECT_EQ(r.plans, 7);
  EXPECT_DOUBLE_EQ(r.path_length, 0.0);
}

TEST_F(Runner, NoPathForTooLongFails) {
  // An obstacle moving away slowly keeps blocking the corridor's far end.
  const auto r = run(5, 0.0, R"({"label": "A*", "estimator": "last_observation", "risk": "snapshot"})");
  EXPECT_EQ(r.failure, "no_path");
  EXPECT_EQ(r.ticks, 10);  // ticks 0..10 without a path: the 11th exceeds max_no_path_ticks = 10
}

TEST_F(Runner, OracleFollowsAnObstacleMovingAway) {
  // Obstacle at 3 moving +1 ahead of the robot at 1 in a 40-cell corridor:
  // knowing the truth, the robot walks straight to x = 39 (38 moves, 38 ticks).
  const auto r = run(3, 1, R"({"label": "oracle", "estimator": "oracle", "risk": {"type": "arrival_time", "horizon": 3}})", 40);
  EXPECT_TRUE(r.success) << r.failure;
  EXPECT_EQ(r.failure, "");
  EXPECT_DOUBLE_EQ(r.path_length, 38.0);
  EXPECT_EQ(r.ticks, 38);
  EXPECT_LT(r.tracking_rmse, 1e-12);
}

TEST_F(Runner, UkfLearnsTheVelocityThenFollows) {
  // The UKF starts with velocity 0 +/- v0, so its first gates cover the
  // corridor and the robot waits; once the velocity is learnt it follows.
  const auto r = run(3, 1, R"({"label": "UKF-A*", "estimator": "ukf", "risk": {"type": "arrival_time", "horizon": 3}})", 40);
  EXPECT_TRUE(r.success) << r.failure;
  EXPECT_DOUBLE_EQ(r.path_length, 38.0);
  EXPECT_GT(r.ticks, 38);
  EXPECT_LT(r.tracking_rmse, 0.5);
}

TEST_F(Runner, TimeoutWhenTicksRunOut) {
  const std::string text = R"({"trials": 1, "episode": {"max_ticks": 3},
    "world": {"type": "corridor", "length": 10, "dynamic_obstacles": {"at": -50, "speed": 0}},
    "methods": [{"label": "A*"}]})";
  const ExperimentSpec spec = load(text);
  const auto r = run_trial(plugins, spec, 0, 0, 0);
  EXPECT_EQ(r.failure, "timeout");
  EXPECT_EQ(r.ticks, 3);
  EXPECT_DOUBLE_EQ(r.path_length, 3.0);
}

TEST_F(Runner, PluginsFromATestFileRunInAnExperiment) {
  const ExperimentSpec spec = load(R"({"trials": 3, "world": {"type": "corridor"},
    "methods": [{"label": "blind", "estimator": "blind"}, {"label": "A*"}]})");
  const auto results = run_experiment(plugins, spec, 2, nullptr, {});
  ASSERT_EQ(results.size(), 6u);
  for (size_t i = 0; i < results.size(); ++i) {
    EXPECT_EQ(results[i].trial, static_cast<int>(i / 2));
    EXPECT_EQ(results[i].method, static_cast<int>(i % 2));
  }
}

TEST_F(Runner, MethodsOfATrialShareTheWorld) {
  // Paired comparison: same seeds for every method of a trial.
  const ExperimentSpec spec = load(R"({"trials": 2, "world": {"width": 20, "height": 20, "static_obstacles": 40,
    "dynamic_obstacles": {"count": 10}}, "methods": [{"label": "a"}, {"label": "b", "estimator": "ukf"}]})");
  const auto a0 = run_trial(plugins, spec, 0, 0, 0), b0 = run_trial(plugins, spec, 0, 0, 1);
  const auto a1 = run_trial(plugins, spec, 0, 1, 0);
  EXPECT_EQ(a0.seed, b0.seed);
  EXPECT_NE(a0.seed, a1.seed);
  // And a trial is a pure function of its seeds.
  const auto again = run_trial(plugins, spec, 0, 0, 1);
  EXPECT_EQ(again.ticks, b0.ticks);
  EXPECT_EQ(again.path_length, b0.path_length);
  EXPECT_EQ(again.tracking_rmse, b0.tracking_rmse);
  EXPECT_EQ(again.expansions_total, b0.expansions_total);
}

TEST_F(Runner, ZipAndSweepExpandInOrder) {
  const ExperimentSpec spec = load(R"({"trials": 1, "methods": [{"label": "a"}],
    "zip": {"label": ["small", "large"], "/world/width": [10, 30], "/world/height": [10, 30]},
    "sweep": {"/world/static_obstacles": [0, 5], "/world/dynamic_obstacles/count": [1, 2, 3]}})");
  ASSERT_EQ(spec.configs.size(), 12u);
  // Sweep axes in the order of their pointers (JSON objects are sorted), the last fastest.
  EXPECT_EQ(spec.configs[0].label, "small, count=1, static_obstacles=0");
  EXPECT_EQ(spec.configs[1].label, "small, count=1, static_obstacles=5");
  EXPECT_EQ(spec.configs[2].label, "small, count=2, static_obstacles=0");
  EXPECT_EQ(spec.configs[11].label, "large, count=3, static_obstacles=5");
  EXPECT_EQ(spec.configs[11].world["width"], 30);
  EXPECT_EQ(spec.configs[11].world["dynamic_obstacles"]["count"], 3);
  EXPECT_EQ(spec.configs[11].episode.max_ticks, 4 * (30 + 30));
}

TEST_F(Runner, TimedRiskNeedsATimedPlanner) {
  plugins.planners.add("flat", "an untimed planner", {}, [](const Params&) {
    struct Flat final : planners::Planner {
      planners::PlannerCapabilities capabilities() const override { return {}; }
      void solve(const planners::PlanRequest&, const planners::RiskMap&, const planners::Termination&,
                 planners::PlanResult& out) override {
        out.status = planners::PlanStatus::no_path;
      }
    };
    return std::make_unique<Flat>();
  });
  const ExperimentSpec spec = load(R"({"trials": 1, "methods": [{"label": "a", "planner": "flat", "risk": "arrival_time"}]})");
  try {
    check_runnable(spec, plugins);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/methods/0/planner: planner 'flat' cannot use the timed risk model"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(Runner, APlannerThatSearchesInTimeNeedsATimedRiskModel) {
  // Decided by the capability, whatever the plugin's name.
  plugins.planners.add("deep", "a planner that searches in time", {}, [](const Params&) {
    struct Deep final : planners::Planner {
      planners::PlannerCapabilities capabilities() const override {
        return {.timed = true, .needs_timed = true, .waits = true};
      }
      void solve(const planners::PlanRequest&, const planners::RiskMap&, const planners::Termination&,
                 planners::PlanResult& out) override {
        out.status = planners::PlanStatus::no_path;
      }
    };
    return std::make_unique<Deep>();
  });
  for (const char* risk : {"snapshot", "swept"}) {
    const ExperimentSpec spec = load(std::string(R"({"trials": 1, "methods": [{"label": "a", "planner": "deep", "risk": ")") +
                                     risk + R"("}]})");
    try {
      check_runnable(spec, plugins);
      ADD_FAILURE() << "accepted with " << risk;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("/methods/0/planner: planner 'deep' needs a timed risk model, '" +
                                           std::string(risk) + "' is not"),
                std::string::npos)
          << e.what();
    }
  }
  for (const char* risk : {"timed", "arrival_time"}) {
    const ExperimentSpec spec = load(std::string(R"({"trials": 1, "methods": [{"label": "a", "planner": "deep", "risk": ")") +
                                     risk + R"("}]})");
    EXPECT_NO_THROW(check_runnable(spec, plugins)) << risk;
  }
}

TEST_F(Runner, GridPlannersRunATrialToTheEnd) {
  // Each new planner with a risk model it accepts, through the real runner.
  for (const char* m : {R"({"label": "st", "planner": "spacetime_astar", "risk": {"type": "timed", "horizon": 4}})",
                        R"({"label": "sipp", "planner": "sipp", "risk": {"type": "timed", "horizon": 4}})",
                        R"({"label": "dstar", "planner": "dstar_lite", "risk": "snapshot"})"}) {
    const ExperimentSpec spec = load(std::string(R"({"trials": 1, "world": {"width": 20, "height": 20, "static_obstacles": 40,
      "dynamic_obstacles": {"count": 5}}, "methods": [)") + m + "]}");
    ASSERT_NO_THROW(check_runnable(spec, plugins)) << m;
    const TrialResult r = run_trial(plugins, spec, 0, 0, 0);
    EXPECT_GT(r.plans, 0) << m;
    EXPECT_TRUE(r.success || !r.failure.empty()) << m;
  }
}

}  // namespace

namespace {

// The OMPL planner is seeded from the trial (stream "planner"): a run gives
// the same trials on one job and on two.
TEST_F(Runner, OmplTrialsDoNotDependOnTheNumberOfJobs) {
  const ExperimentSpec spec = load(R"({"trials": 4, "world": {"width": 30, "height": 30, "static_obstacles": 60,
    "dynamic_obstacles": {"count": 8}},
    "methods": [{"label": "rrt", "planner": {"type": "ompl", "algorithm": "RRTConnect", "max_iterations": 3000}},
                {"label": "rrt-timed", "estimator": "ukf", "risk": {"type": "arrival_time", "horizon": 5},
                 "planner": {"type": "ompl", "timed": true, "algorithm": "RRT", "params": "goal_bias=0.3",
                             "max_iterations": 3000}}]})");
  check_runnable(spec, plugins);
  const auto one = run_experiment(plugins, spec, 1, nullptr, {});
  const auto two = run_experiment(plugins, spec, 2, nullptr, {});
  ASSERT_EQ(one.size(), 8u);
  ASSERT_EQ(two.size(), one.size());
  int plans = 0;
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].failure, two[i].failure) << i;
    EXPECT_EQ(one[i].ticks, two[i].ticks) << i;
    EXPECT_EQ(one[i].path_length, two[i].path_length) << i;
    EXPECT_EQ(one[i].expansions_total, two[i].expansions_total) << i;
    plans += static_cast<int>(one[i].plans);
  }
  EXPECT_GT(plans, 8);
}

}  // namespace
