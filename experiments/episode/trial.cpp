#include "experiments/episode/trial.hpp"

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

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

namespace {

// One trial of one method, tick by tick: the pieces of the pipeline it owns
// and the state that carries from one tick to the next. run_trial below is
// its whole use: setup(), then tick() until it says the trial ended.
class TrialRun {
 public:
  TrialRun(const Plugins& plugins, const ExperimentSpec& spec, int config, int trial, int method,
           EpisodeTrace* trace)
      : spec_(spec),
        cfg_(spec.configs[static_cast<size_t>(config)]),
        ms_(cfg_.methods[static_cast<size_t>(method)]),
        ep_(cfg_.episode),
        plugins_(plugins),
        trace_(trace),
        limit_{ep_.expansion_limit, ep_.time_limit_ms},
        on_no_path_(no_path_move(ep_.on_no_path)),
        metrics_(res_) {
    res_.config = config;
    res_.trial = trial;
    res_.method = method;
  }

  /// Streams, plugins, the world and the estimator's reset; false for a
  /// world the generator cannot make (failure "invalid_world").
  bool setup() {
    // Streams keyed by the configuration's world (and sensor), not its index (spec.hpp).
    const std::uint64_t utrial = static_cast<std::uint64_t>(res_.trial);
    res_.seed = derive_seed(spec_.seed, cfg_.world_key, utrial, "world");
    Rng world_rng = make_rng(res_.seed);
    sensor_rng_ = make_rng(derive_seed(spec_.seed, cfg_.stream_key, utrial, "sensor"));
    auto generator = plugins_.worlds.make(cfg_.world);
    sensor_ = plugins_.sensors.make(cfg_.sensor);
    estimator_ = plugins_.estimators.make(ms_.estimator);
    risk_ = plugins_.risks.make(ms_.risk);
    planner_ = plugins_.planners.make(ms_.planner);
    planner_->seed(derive_seed(spec_.seed, cfg_.stream_key, utrial, "planner"));
    policy_ = plugins_.policies.make(ms_.replan);
    try {
      world_.emplace(generator->generate(world_rng));
    } catch (const InputError&) {
      res_.failure = "invalid_world";
      return false;
    }
    const Grid& grid = world_->grid();
    const int n = static_cast<int>(world_->obstacles().size());
    estimator_->reset({grid.width(), grid.height(), n, 1.0, sensor_->noise_std(),
                       derive_seed(spec_.seed, cfg_.stream_key, utrial, "estimator"), sensor_->model(grid)});
    needs_truth_ = estimator_->capabilities().needs_truth;
    horizon_ = risk_->horizon();
    // The layers need be exact only within the robot's reach when the planner
    // reads nothing else (and no trace draws them whole).
    within_reach_ = planner_->capabilities().reads_within_reach && trace_ == nullptr;
    executor_.emplace(*world_);
    robot_ = world_->start();
    goal_ = world_->goal();
    if (trace_) trace_begin(*trace_, *world_, horizon_);
    return true;
  }

  /// One tick; false when the trial ended (success, timeout, no_path, collision).
  bool tick(int tick) {
    if (robot_ == goal_) return end(true, "", tick);
    if (tick >= ep_.max_ticks) return end(false, "timeout", tick);
    sense_and_estimate(tick);
    // 3. Risk.
    Stopwatch risk_clock;
    if (within_reach_) risk_map_.set_reach(robot_);
    risk_->build(world_->grid(), forecast_, risk_map_);
    res_.risk_time_ms += risk_clock.elapsed_ms();
    // 4. Plan (not while warming up: the robot only observes).
    const bool warming = tick < ep_.warmup_ticks;
    const bool replanned = !warming && policy_->should_replan(current_, at_, risk_map_);
    if (replanned) plan(tick);
    if (trace_) trace_tick(*trace_, tick, robot_, *world_, z_, forecast_, risk_map_, replanned, plan_, current_, at_);
    // 5. Choose the next cell: the plan's, else the fallback's.
    Cell next = robot_;
    const size_t trail_before = trail_.size();
    if (at_ + 1 < current_.size()) {
      next = current_[at_ + 1].cell;
      ++at_;
      no_path_run_ = 0;
    } else {
      current_.clear();
      at_ = 0;
      if (!warming && ++no_path_run_ > ep_.max_no_path_ticks) return end(false, "no_path", tick);
      next = fallback_move(on_no_path_, risk_map_, robot_, trail_);
      if (!warming) ++res_.fallback_ticks;
    }
    // A retreat shortened the trail; any other move lengthens it.
    if (!(next == robot_) && trail_.size() >= trail_before) trail_.push_back(robot_);
    // 6. Move, against the truth.
    const int hits = executor_->step(robot_, next);
    metrics_.moved(robot_, next);
    robot_ = next;
    if (hits > 0) {
      ++res_.collisions;
      if (!ep_.continue_after_collision) return end(false, "collision", tick + 1);
    }
    return true;
  }

  /// The trace's end and the metrics that need the whole trial.
  TrialResult finish() {
    if (trace_) trace_end(*trace_, res_.ticks, robot_, *world_);
    metrics_.finish(executor_->min_clearance(), estimator_->status());
    return res_;
  }

  const TrialResult& result() const { return res_; }

 private:
  bool end(bool success, const char* failure, int ticks) {
    res_.success = success;
    if (!success) res_.failure = failure;
    res_.ticks = ticks;
    return false;
  }

  // 1-2. Sense and estimate.
  void sense_and_estimate(int tick) {
    sensor_->measure(*world_, robot_, sensor_rng_, z_);
    if (needs_truth_) world_->truth_window(horizon_, truth_);
    Stopwatch filter_clock;
    estimator_->step(tick, z_, needs_truth_ ? &truth_ : nullptr);
    res_.filter_time_ms += filter_clock.elapsed_ms();
    Stopwatch forecast_clock;
    estimator_->forecast(horizon_, forecast_);
    res_.forecast_time_ms += forecast_clock.elapsed_ms();
    metrics_.tracking(forecast_, *world_);
  }

  // 4. A new plan, and (once per horizon + 1 ticks) its check against the truth.
  void plan(int tick) {
    planner_->solve({robot_, goal_, tick}, risk_map_, limit_, plan_);
    metrics_.planned(plan_);
    at_ = 0;
    if (plan_.status != planners::PlanStatus::found) {
      current_.clear();
      return;
    }
    current_.assign(plan_.path.begin(), plan_.path.end());
    if (horizon_ > 0 && tick >= next_check_) {
      world_->truth_window(horizon_, future_);
      ++res_.risk_checks;
      if (plan_collides(current_, future_)) ++res_.risk_check_hits;
      const double predicted = plan_risk(current_, risk_map_, tick, horizon_);
      if (std::isfinite(predicted))
        res_.risk_check_predicted = (std::isnan(res_.risk_check_predicted) ? 0.0 : res_.risk_check_predicted) + predicted;
      next_check_ = tick + horizon_ + 1;
    }
  }

  const ExperimentSpec& spec_;
  const ConfigSpec& cfg_;
  const MethodSpec& ms_;
  const EpisodeSpec& ep_;
  const Plugins& plugins_;
  EpisodeTrace* trace_;
  TrialResult res_;
  Rng sensor_rng_;
  std::unique_ptr<worlds::Sensor> sensor_;
  std::unique_ptr<estimators::Estimator> estimator_;
  std::unique_ptr<planners::RiskModel> risk_;
  std::unique_ptr<planners::Planner> planner_;
  std::unique_ptr<planners::ReplanPolicy> policy_;
  std::optional<worlds::World> world_;
  std::optional<Executor> executor_;
  bool needs_truth_ = false;
  bool within_reach_ = false;
  int horizon_ = 0;

  std::vector<Measurement> z_;
  TruthWindow truth_, future_;
  Forecast forecast_;
  planners::RiskMap risk_map_;
  planners::PlanResult plan_;
  std::vector<planners::PathStep> current_;  // the plan being followed
  size_t at_ = 0;                            // index of the robot's cell in `current_`
  std::vector<Cell> trail_;                  // the cells the robot left, oldest first (retreat)
  const planners::Termination limit_;
  const NoPathMove on_no_path_;
  TrialMetrics metrics_;
  Cell robot_{0, 0}, goal_{0, 0};
  int no_path_run_ = 0;
  int next_check_ = 0;  // the first tick whose plan the calibration check may take
};

}  // namespace

TrialResult run_trial(const Plugins& plugins, const ExperimentSpec& spec, int config, int trial,
                      int method, EpisodeTrace* trace) {
  TrialRun run(plugins, spec, config, trial, method, trace);
  if (!run.setup()) return run.result();
  for (int tick = 0; run.tick(tick); ++tick) {
  }
  return run.finish();
}

}  // namespace foresight::experiments
