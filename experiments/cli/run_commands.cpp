// The commands that run experiments: validate, run, merge (cli/commands.hpp).
#include "experiments/cli/commands.hpp"

#include <unistd.h>

#include <algorithm>
#include <sstream>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>
#include <tuple>

#include <boost/program_options.hpp>

#include "core/cleanup.hpp"
#include "core/error.hpp"
#include "core/escape.hpp"
#include "core/input.hpp"
#include "core/lock.hpp"
#include "experiments/analysis/baseline.hpp"
#include "experiments/episode/episode.hpp"
#include "experiments/results/episode_store.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/report/report.hpp"
#include "experiments/results/results_io.hpp"
#include "experiments/run/run.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/analysis/summary.hpp"
#include "experiments/studies/track.hpp"
#include "experiments/studies/pedestrians.hpp"
#include "experiments/studies/tracking.hpp"
#include "experiments/cli/tools.hpp"
#include "experiments/cli/command_line.hpp"
#include "experiments/spec/plugin_loader.hpp"
#include "experiments/results/integrity.hpp"
#include "experiments/cli/completion.hpp"
#include "experiments/version.hpp"
#include "experiments/cli/options.hpp"
#include "experiments/report/figure.hpp"
#include "experiments/report/figures.hpp"
#include "experiments/results/tidy.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;
using namespace foresight;
using namespace foresight::experiments;

namespace foresight::experiments::cli {

po::options_description validate_options() {
  po::options_description opts("foresight validate");
  experiment_options(opts);
  return opts;
}

int cmd_validate(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = validate_options();
  po::variables_map vm;
  if (!parse_experiment_command(args, opts, vm)) return 0;
  const Study st = load_study(vm, plugins);
  if (st.pedestrians) {
    std::cout << st.pedestrians->file << ": ok: pedestrians study, " << st.pedestrians->scenes.size()
              << " scene(s) x " << st.pedestrians->filters.size() << " filter(s) + the baseline\n";
    return 0;
  }
  if (const auto& study = st.tracking) {
    // A listed filter that runs on no scenario at all is a problem of the file: exit 2. Pairs that
    // cannot run (the kf on a non-linear scenario) are listed; the study leaves them out by design.
    int never = 0;
    for (size_t f = 0; f < study->filters.size(); ++f) {
      std::string why;
      bool runs = false;
      for (const auto& sc : study->scenarios) {
        if (!sc.estimators[f].is_null()) runs = true;
        else if (why.empty()) why = sc.label + ": " + sc.not_applicable[f];
      }
      if (runs || study->scenarios.empty()) continue;
      std::cerr << "foresight: " << study->file << ": /filters/" << f << ": filter '" << study->filters[f]
                << "' cannot run on any scenario (" << one_line(why) << ")\n";
      ++never;
    }
    if (never) return 2;
    std::cout << study->file << ": ok: tracking study, " << study->scenarios.size() << " scenario(s) x "
              << study->filters.size() << " filter(s) x " << study->trials << " run(s)\n";
    for (const auto& sc : study->scenarios)
      for (size_t f = 0; f < sc.estimators.size(); ++f)
        if (sc.estimators[f].is_null())
          std::cout << "  not run: " << sc.label << " x " << study->filters[f] << ": " << sc.not_applicable[f] << "\n";
    return 0;
  }
  const auto problems = find_problems(experiment_file(vm), overrides_of(vm), plugins);
  if (!problems.empty()) {
    for (const auto& p : problems) std::cerr << "foresight: " << one_line(p) << "\n";
    return 2;
  }
  const ExperimentSpec spec = load(vm, plugins);
  const long long runs = static_cast<long long>(spec.configs.size()) * spec.trials *
                         static_cast<long long>(spec.methods.size());
  size_t variants = 0;
  for (size_t i = 0; i < spec.configs.size(); ++i)
    if (!spec.configs[i].variant.empty() &&
        (i == 0 || spec.configs[i].variant != spec.configs[i - 1].variant))
      ++variants;
  std::cout << spec.file << ": ok: " << spec.configs.size() << " configuration(s) x "
            << spec.methods.size() << " method(s) x " << spec.trials << " trial(s) = " << runs
            << " runs, in " << static_cast<long long>(spec.configs.size()) * spec.trials
            << " trials of every method";
  if (variants) std::cout << " (" << variants << " variant(s))";
  std::cout << "\n";
  for (const auto& c : spec.configs) std::cout << "  [" << c.index << "] " << c.label << "\n";
  return 0;
}

// summary.json and summary.md of the rows database `db` holds; a partial
// database (a shard, an interrupted run) says so in both.
std::pair<json, std::string> summary_of(const ExperimentSpec& spec, const std::string& db) {
  const RecordedRun run = read_recorded_run(db);
  json summary = summarize(spec, read_trials(db));
  std::string md = summary_markdown(spec, summary);
  const json c = completeness(spec, run);
  summary["completeness"] = c;
  if (!c["complete"].get<bool>())
    md = "> Partial results: " + std::to_string(c["rows_present"].get<long long>()) + " of " +
         std::to_string(c["rows_expected"].get<long long>()) + " rows; " +
         std::to_string(c["trials_missing"].get<long long>()) + " trial(s) missing" +
         (run.shard.empty() ? "" : " (shard " + run.shard + ")") + ".\n\n" + md;
  return {summary, md};
}

po::options_description run_options() {
  po::options_description opts("foresight run");
  experiment_options(opts);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  opts.add_options()("out,o", po::value<std::string>(), "results directory")(
      "jobs,j", po::value<int>()->default_value(cores), "worker threads")(
      "force", "overwrite an existing results database")(
      "resume", "add the rows an existing results database lacks (after a crash)")(
      "shard", po::value<std::string>(), "run only share K of N of the trials (K/N, 1-based)")(
      "quiet,q", "quiet: no progress and no tables (errors only)")(
      "record", po::value<int>()->default_value(0),
      "store the per-tick episodes of the first N trials of every configuration (docs/report.md)");
  return opts;
}

int cmd_run(const std::vector<std::string>& args, const Plugins& plugins, const std::string& command) {
  const po::options_description opts = run_options();
  po::variables_map vm;
  if (!parse_experiment_command(args, opts, vm)) return 0;
  const int record = vm["record"].as<int>();
  if (record < 0) throw InputError("--record", "expected a number of trials >= 0");
  Study study = load_study(vm, plugins);
  std::optional<ExperimentSpec> planning;
  if (!study.any()) planning.emplace(load(vm, plugins));
  else if (record > 0) throw InputError("--record", "episodes are recorded for planning experiments only, not studies");
  if (!vm.count("out")) throw Usage("missing --out DIR");
  if (vm["out"].as<std::string>().empty()) throw InputError("--out", "an empty path; expected a results directory");
  const int jobs = vm["jobs"].as<int>();
  if (jobs < 1) throw InputError("--jobs", "expected at least 1 job");
  if (jobs > kMaxJobs) throw InputError("--jobs", "expected at most " + std::to_string(kMaxJobs) + " jobs");
  const bool resume = vm.count("resume") != 0;
  if (resume && vm.count("force")) throw InputError("--resume", "--force and --resume exclude each other");
  Shard shard;
  if (vm.count("shard")) shard = parse_shard(vm["shard"].as<std::string>(), "--shard");
  if (study.any() && (resume || !shard.whole()))
    throw InputError(experiment_file(vm), "--shard and --resume are for planning experiments, not studies");

  // Check the output before writing anything.
  const fs::path out = vm["out"].as<std::string>();
  const fs::path db = out / "results.db";
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw InputError(out.string(), "--out exists and is not a directory");
  // One writer per results database: the lock first, before anything is read or removed.
  std::optional<WriterLock> lock;
  if (fs::is_directory(out, ec)) lock.emplace(db.string());
  // A run killed before its first transaction leaves a database without tables: nothing to resume.
  if (resume && fs::exists(db, ec) && is_empty_database(db.string()))
    for (const char* f : {"results.db", "results.db-wal", "results.db-shm"}) fs::remove(out / f, ec);
  const bool append = resume && fs::exists(db, ec);
  RecordedRun recorded;
  if (append) {
    recorded = read_recorded_run(db.string());  // intact first, then made under these versions
    check_versions(db.string());
    if (recorded.digest != planning->digest)
      throw InputError(db.string(), "was recorded for another experiment (digest " + recorded.digest +
                                        ", the experiment now resolves to " + planning->digest +
                                        "): its content changed; --force starts over");
    if (recorded.shard != shard.text())
      throw InputError(db.string(), "holds shard '" + recorded.shard + "', not '" + shard.text() + "'");
  }
  if (fs::exists(db, ec) && !vm.count("force") && !append)
    throw InputError(db.string(), "a results database is already there; pass --force to overwrite it"
                                  " or --resume to complete it");
  if (!fs::exists(out, ec)) {
    fs::create_directories(out, ec);
    if (ec) throw InputError(out.string(), "cannot create the results directory: " + ec.message());
  }
  if (!lock) lock.emplace(db.string());
  if (::access(out.c_str(), W_OK) != 0)
    throw InputError(out.string(), "the results directory is not writable");
  if (!append)
    for (const char* f : {"results.db", "results.db-wal", "results.db-shm", "summary.json", "summary.md"})
      fs::remove(out / f, ec);

  // What progress counts: a run is one method on one trial (planning) or one filter on one run of a
  // scenario (tracking); a pedestrian study scores (scene, filter) pairs.
  ProgressReporter reporter(::isatty(STDERR_FILENO) != 0, study.pedestrians ? "(scene, filter) pairs" : "runs");
  ProgressFn progress;
  if (!vm.count("quiet")) progress = [&](long long d, long long t) { reporter(d, t); };
  json summary;
  std::string md;
  if (study.tracking) {
    tune_tracking(*study.tracking, jobs);  // tuned scenarios' q, on held-apart runs
    const auto runs = run_tracking_study(*study.tracking, jobs, db.string(), command, progress);
    summary = summarize_tracking(*study.tracking, runs);
    md = tracking_markdown(*study.tracking, summary);
    record_plugins(db.string(), plugins.loaded);
  } else if (study.pedestrians) {
    const auto scores = run_pedestrians(*study.pedestrians, jobs, db.string(), command, progress);
    summary = summarize_pedestrians(*study.pedestrians, scores);
    md = pedestrians_markdown(*study.pedestrians, summary);
    record_plugins(db.string(), plugins.loaded);
  } else {
    const ExperimentSpec& spec = *planning;
    try {
      std::optional<Recorder> recorder;
      if (append) recorder.emplace(db.string(), Recorder::Append{});
      else recorder.emplace(db.string(), spec, command, shard.text());
      record_plugins(db.string(), plugins.loaded);  // refuses a resumed run whose plugin changed
      run_missing(plugins, spec, jobs, shard, recorded.rows, *recorder, progress, record);
    } catch (...) {
      // A run that fails before its first row leaves no database.
      if (!append && (!fs::exists(db, ec) || is_empty_database(db.string()) || count_result_rows(db.string()) == 0))
        for (const char* f : {"results.db", "results.db-wal", "results.db-shm", "results.db-journal"})
          fs::remove(out / f, ec);
      throw;
    }
    // The summary of what the database holds (a shard's share, or a resumed run's whole).
    std::tie(summary, md) = summary_of(spec, db.string());
  }
  write_file_atomic(out / "summary.json", summary.dump(2) + "\n");
  write_file_atomic(out / "summary.md", md);
  if (!vm.count("quiet")) std::cout << md;
  return 0;
}

po::options_description merge_options() {
  po::options_description opts("foresight merge");
  opts.add_options()("help,h", "this help")("force", "overwrite OUT.db")(
      "partial", "merge inputs whose shard is incomplete too (an interrupted run)")(
      "files", po::value<std::vector<std::string>>(), "OUT.db IN.db...");
  return opts;
}

int cmd_merge(const std::vector<std::string>& args) {
  const po::options_description opts = merge_options();
  po::positional_options_description pos;
  pos.add("files", -1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    print_help(std::cout, opts, pos);
    return 0;
  }
  const auto files = vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (files.size() < 2) throw Usage("merge needs OUT.db and at least one IN.db");
  MergeOptions mo;
  mo.force = vm.count("force") != 0;
  mo.partial = vm.count("partial") != 0;
  merge_databases(files[0], {files.begin() + 1, files.end()}, mo);
  const RecordedRun run = read_recorded_run(files[0]);
  std::cout << files[0] << ": " << run.rows.size() << " rows from " << files.size() - 1 << " database(s)\n";
  return 0;
}


}  // namespace foresight::experiments::cli
