// Running an experiment: trials on a thread pool, each row recorded as it
// finishes, results gathered in a fixed order so that the summary does not
// depend on --jobs.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "experiments/spec/plugins.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/episode/trial.hpp"

namespace foresight::experiments {

/// Called after each finished trial with (done, total).
using ProgressFn = std::function<void(long long done, long long total)>;

/// Calls task(i) for i = 0..total-1 on `jobs` threads, then progress(done, total)
/// after each; the first exception stops the pool and is rethrown.
void parallel_for(long long total, int jobs, const std::function<void(long long)>& task,
                  const ProgressFn& progress);

/// Runs every (configuration, trial, method) of `spec` on `jobs` threads.
/// Results come back ordered by (configuration, trial, method). Trials
/// 0 .. record_trials - 1 of every configuration also store their episodes
/// (every method) in `recorder`.
std::vector<TrialResult> run_experiment(const Plugins& plugins, const ExperimentSpec& spec,
                                        int jobs, Recorder* recorder, const ProgressFn& progress,
                                        int record_trials = 0);

/// A share of an experiment's (configuration, trial) units: unit
/// u = configuration * trials + trial belongs to shard k of n (1-based)
/// when u mod n = k - 1. Every method of a unit is in the same shard, so
/// comparisons stay paired within a shard's database.
struct Shard {
  int k = 1, n = 1;
  bool whole() const { return n == 1; }
  bool owns(long long unit) const { return unit % n == k - 1; }
  std::string text() const { return whole() ? "" : std::to_string(k) + "/" + std::to_string(n); }
};
/// Parses "K/N" (1 <= K <= N); throws InputError at `where`.
Shard parse_shard(const std::string& text, const std::string& where);

/// Runs the rows of `shard` that `done` (sorted, from read_recorded_run) lacks,
/// recording each as it finishes (and the episodes of trials below
/// record_trials); keeps no results. Returns the number run.
long long run_missing(const Plugins& plugins, const ExperimentSpec& spec, int jobs, const Shard& shard,
                      const std::vector<RecordedRun::Key>& done, Recorder& recorder,
                      const ProgressFn& progress, int record_trials = 0);

/// Progress on stderr: a bar when stderr is a terminal, plain lines every
/// few seconds otherwise.
class ProgressReporter {
 public:
  /// `unit`: what `done` and `total` count ("runs": one method on one trial).
  explicit ProgressReporter(bool terminal, std::string unit = "runs");
  void operator()(long long done, long long total);

 private:
  bool terminal_;
  std::string unit_;
  double start_ = 0, last_ = -1e9;
  // The rate: an exponential moving average of rows per second over the
  // intervals between reports (time constant kTau), so the estimate follows
  // the current pace instead of the slow first rows.
  double rate_ = 0, rate_t_ = 0;
  long long rate_done_ = 0;
};

/// `foresight list` output: text, JSON, or the Markdown reference of docs/experiments.md.
std::string list_text(const Plugins& plugins);
json list_json(const Plugins& plugins);
std::string reference_markdown(const Plugins& plugins);

}  // namespace foresight::experiments
