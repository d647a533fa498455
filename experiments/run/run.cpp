#include "experiments/run/run.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>

#include "core/error.hpp"
#include "core/input.hpp"
#include "experiments/episode/episode.hpp"

namespace foresight::experiments {

void parallel_for(long long total, int jobs, const std::function<void(long long)>& task,
                  const ProgressFn& progress) {
  std::atomic<long long> next{0}, done{0};
  std::mutex progress_mutex;
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&]() {
    for (;;) {
      const long long i = next.fetch_add(1);
      if (i >= total) return;
      {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (error) return;
      }
      try {
        task(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        return;
      }
      const long long d = done.fetch_add(1) + 1;
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(d, total);
      }
    }
  };
  jobs = std::max(1, jobs);
  if (jobs == 1) {
    worker();
  } else {
    // The system may refuse threads (a pids cgroup, an address-space limit):
    // run on those it gave, with one warning, or on this thread alone.
    std::vector<std::thread> pool;
    for (int j = 0; j < jobs; ++j) {
      try {
        pool.emplace_back(worker);
      } catch (const std::system_error&) {
        std::fprintf(stderr, "foresight: warning: --jobs %d: the system gave %zu thread(s); running on %zu\n", jobs,
                     pool.size(), std::max<size_t>(1, pool.size()));
        break;
      }
    }
    if (pool.empty()) worker();
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

namespace {
// One trial, its row (and, for trials below record_trials, its episode) stored in `recorder`.
TrialResult run_recorded(const Plugins& plugins, const ExperimentSpec& spec, int config, int trial,
                         int method, Recorder* recorder, int record_trials) {
  if (recorder && trial < record_trials) {
    EpisodeTrace trace;
    TrialResult r = run_trial(plugins, spec, config, trial, method, &trace);
    recorder->add_episode(config, trial, method, episode_text(trace, r));
    recorder->add(r);
    return r;
  }
  TrialResult r = run_trial(plugins, spec, config, trial, method);
  if (recorder) recorder->add(r);
  return r;
}
}  // namespace

std::vector<TrialResult> run_experiment(const Plugins& plugins, const ExperimentSpec& spec,
                                        int jobs, Recorder* recorder, const ProgressFn& progress,
                                        int record_trials) {
  const long long methods = static_cast<long long>(spec.methods.size());
  const long long per_config = static_cast<long long>(spec.trials) * methods;
  const long long total = per_config * static_cast<long long>(spec.configs.size());
  std::vector<TrialResult> results(static_cast<size_t>(total));
  parallel_for(
      total, jobs,
      [&](long long i) {
        const int config = static_cast<int>(i / per_config);
        const long long rest = i % per_config;
        const int trial = static_cast<int>(rest / methods);
        const int method = static_cast<int>(rest % methods);
        TrialResult& r = results[static_cast<size_t>(i)];
        r = run_recorded(plugins, spec, config, trial, method, recorder, record_trials);
      },
      progress);
  return results;
}

Shard parse_shard(const std::string& text, const std::string& where) {
  // Digits only, K and N within 32 bits (sscanf's %d wrapped 4294967297 to 1).
  Shard s;
  const auto slash = text.find('/');
  auto number = [](const std::string& t, int& out) {
    if (t.empty() || t.size() > 10 || t.find_first_not_of("0123456789") != std::string::npos) return false;
    const unsigned long long v = std::stoull(t);
    if (v > 2147483647ull) return false;
    out = static_cast<int>(v);
    return true;
  };
  if (slash == std::string::npos || !number(text.substr(0, slash), s.k) || !number(text.substr(slash + 1), s.n) ||
      s.n < 1 || s.k < 1 || s.k > s.n)
    throw InputError(where, "expected K/N with 1 <= K <= N <= 2147483647, got '" + excerpt(text, 40) + "'");
  return s;
}

long long run_missing(const Plugins& plugins, const ExperimentSpec& spec, int jobs, const Shard& shard,
                      const std::vector<RecordedRun::Key>& done, Recorder& recorder,
                      const ProgressFn& progress, int record_trials) {
  const int methods = static_cast<int>(spec.methods.size());
  std::vector<RecordedRun::Key> todo;
  const long long units = static_cast<long long>(spec.configs.size()) * spec.trials;
  for (long long u = 0; u < units; ++u) {
    if (!shard.owns(u)) continue;
    for (int m = 0; m < methods; ++m) {
      const RecordedRun::Key key{static_cast<int>(u / spec.trials), static_cast<int>(u % spec.trials), m};
      if (!std::binary_search(done.begin(), done.end(), key)) todo.push_back(key);
    }
  }
  parallel_for(
      static_cast<long long>(todo.size()), jobs,
      [&](long long i) {
        const auto& k = todo[static_cast<size_t>(i)];
        run_recorded(plugins, spec, k.config, k.trial, k.method, &recorder, record_trials);
      },
      progress);
  return static_cast<long long>(todo.size());
}

namespace {
double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
std::string duration_text(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char b[32];
  const long long t = static_cast<long long>(s + 0.5);
  if (t >= 3600) std::snprintf(b, sizeof b, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(b, sizeof b, "%lldm%02llds", t / 60, t % 60);
  else std::snprintf(b, sizeof b, "%llds", t);
  return b;
}
}  // namespace

ProgressReporter::ProgressReporter(bool terminal, std::string unit)
    : terminal_(terminal), unit_(std::move(unit)), start_(now_s()), rate_t_(start_) {}

void ProgressReporter::operator()(long long done, long long total) {
  constexpr double kTau = 5.0;  // seconds
  const double t = now_s();
  const bool last = done == total;
  // The moving average takes every completed row, reported or not.
  if (done > rate_done_ && t > rate_t_) {
    const double inst = static_cast<double>(done - rate_done_) / (t - rate_t_);
    const double w = rate_ > 0 ? 1 - std::exp(-(t - rate_t_) / kTau) : 1.0;
    rate_ = w * inst + (1 - w) * rate_;
    rate_done_ = done;
    rate_t_ = t;
  }
  if (!last && t - last_ < (terminal_ ? 0.1 : 5.0)) return;
  last_ = t;
  // No estimate before a second has passed and a row is done: the first rows say little.
  const bool estimate = rate_ > 0 && t - start_ >= 1.0;
  const std::string left = last ? "done" : estimate ? "about " + duration_text(static_cast<double>(total - done) / rate_) + " left"
                                                    : "estimating";
  if (terminal_) {
    const int width = 30;
    const int fill = total ? static_cast<int>(width * done / total) : width;
    std::string bar(static_cast<size_t>(fill), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r[%s] %lld/%lld %s  %.1f/s  %s   ", bar.c_str(), done, total, unit_.c_str(), rate_,
                 left.c_str());
    if (last) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "progress: %lld/%lld %s, %.1f/s, %s\n", done, total, unit_.c_str(), rate_, left.c_str());
  }
  std::fflush(stderr);
}

namespace {
std::string default_text(const ParamSpec& p) {
  if (p.type == ParamType::plugin) return p.default_value.value("type", "");
  if (p.default_value.is_null()) return "(computed)";
  return p.default_value.is_string() ? "\"" + p.default_value.get<std::string>() + "\"" : p.default_value.dump();
}

json spec_json(const ParamSpec& p) {
  json j = {{"name", p.name}, {"type", type_name(p.type)}, {"default", p.default_value}, {"doc", p.doc}};
  if (p.type == ParamType::integer || p.type == ParamType::number) {
    if (std::isfinite(p.min)) j["min"] = p.min;
    if (std::isfinite(p.max)) j["max"] = p.max;
  }
  if (!p.choices.empty()) j["choices"] = p.choices;
  if (!p.kind.empty()) j["kind"] = p.kind;
  return j;
}

std::string params_table(const ParamSpecs& ps) {
  if (ps.empty()) return "No parameters.\n";
  std::string md = "| key | type | default | allowed | meaning |\n|---|---|---|---|---|\n";
  for (const auto& p : ps)
    md += "| `" + p.name + "` | " + type_name(p.type) + " | " + default_text(p) + " | " +
          p.range_text() + " | " + p.doc + " |\n";
  return md;
}
}  // namespace

std::string list_text(const Plugins& plugins) {
  std::string out;
  for (const auto* t : plugins.tables()) {
    out += t->kind() + ":\n";
    for (const auto* p : t->plugins()) {
      out += "  " + p->name + " - " + p->doc + "\n";
      for (const auto& s : p->params)
        out += "      " + s.name + " (" + type_name(s.type) + ", default " + default_text(s) +
               (s.range_text().empty() ? "" : ", " + s.range_text()) + "): " + s.doc + "\n";
    }
  }
  return out;
}

json list_json(const Plugins& plugins) {
  json out = json::object();
  for (const auto* t : plugins.tables()) {
    json list = json::array();
    for (const auto* p : t->plugins()) {
      json params = json::array();
      for (const auto& s : p->params) params.push_back(spec_json(s));
      list.push_back({{"name", p->name}, {"doc", p->doc}, {"params", params}});
    }
    out[t->kind()] = list;
  }
  return out;
}

std::string reference_markdown(const Plugins& plugins) {
  std::string md;
  md += "### Top level\n\n" + params_table(experiment_params());
  md += "| `episode` | object | {} | see below | how a trial ends and how hard the planner may work |\n";
  md += "| `methods` | list | (required) | non-empty | the methods compared in every trial |\n";
  md += "| `variants` | list | none | {label, set: {pointer: value}} | named partial overrides, one configuration axis |\n";
  md += "| `zip` | object | none | pointer: list | JSON pointers whose lists move together; `label` names them |\n";
  md += "| `sweep` | object | none | pointer: list | Cartesian product over JSON pointers |\n";
  md += "| `tables` | list | none | see below | comparison tables printed after the run |\n";
  md += "| `profiles` | object | none | name: profile | named variants chosen with `--profile NAME` |\n\n";
  md += "### `episode`\n\n" + params_table(episode_params()) + "\n";
  md += "### A method (an entry of `methods`)\n\n" + params_table(method_params()) + "\n";
  md += "### A profile (an entry of `profiles`)\n\n" + params_table(profile_params()) +
        "| `set` | object | {} | pointer: value | values set before the command line's `--set` |\n\n";
  for (const auto* t : plugins.tables()) {
    md += "### Plugins of kind `" + t->kind() + "`\n\n";
    for (const auto* p : t->plugins())
      md += "#### `" + p->name + "`\n\n" + p->doc + ".\n\n" + params_table(p->params) + "\n";
  }
  return md;
}

}  // namespace foresight::experiments
