// The foresight command line (DESIGN.md §4).
#include <unistd.h>

#include <algorithm>
#include <sstream>
#include <cmath>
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

namespace {

// More worker threads than this is a typing error, not a machine.
constexpr int kMaxJobs = 4096;

const char* kUsage =
    "usage: foresight COMMAND ...\n"
    "  run EXP.json --out DIR [--profile NAME] [--trials N] [--jobs N] [--set /pointer=value]...\n"
    "      [--shard K/N] [--force | --resume] [--record N]\n"
    "  replay DIR --trial T [--config C] [--method LABEL]\n"
    "  report DIR\n"
    "  plot DIR (--list | --figure NAME --out F.pdf|F.svg|F.png [--size WxH] [--dpi N])\n"
    "  render DIR --trial T [--config C] [--methods A,B] --out FIG.pdf|FIG.svg|FIG.png\n"
    "      [--size WxH] [--dpi N] [--ticks A:B]\n"
    "  validate EXP.json [--profile NAME] [--trials N] [--set /pointer=value]...\n"
    "  merge OUT.db IN.db... [--force]     combine shards (docs/distributed.md)\n"
    "  summary DIR                         (re)write DIR/summary.json and summary.md from DIR/results.db\n"
    "  export DIR [--csv FILE] [--csv-calls FILE] [--ompl OUTDIR]   (docs/analysis.md)\n"
    "  baseline check BASELINE.json DIR...   (exit 1 when a metric left its interval)\n"
    "  baseline update BASELINE.json DIR...\n"
    "  list [--json | --markdown]\n"
    "  track --estimator NAME --measurements FILE.csv [--set k=v]... [--predict K] [--dt S]\n"
    "        [--sensor X,Y]\n"
    "  plan --map FILE --start X,Y --goal X,Y [--planner NAME] [--set k=v]... [--json]\n"
    "  scen FILE.scen [--map FILE] [--planner NAME] [--set k=v]... [--json]\n"
    "  completion bash|zsh                 a shell completion script (docs/experiments.md)\n"
    "  --version                           the version, as every results header records it\n"
    "Any command: --plugin LIB.so (repeatable) loads a plugin library first; an experiment\n"
    "file's \"plugins\" list does the same (docs/plugins.md).\n"
    "Run 'foresight COMMAND --help' for a command's options.\n";

/// A message as one line: control characters from the input (a JSON key
/// with "\n", a CR in a CSV cell) are escaped, so stderr keeps one line per error.
std::string one_line(const std::string& message) {
  const std::string m = valid_utf8(message);  // invalid UTF-8 from a file or an argument as U+FFFD
  std::string out;
  for (const char c : m) {
    if (static_cast<unsigned char>(c) >= 0x20 && c != 0x7f) {
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    }
  }
  return out;
}

struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

po::variables_map parse(const std::vector<std::string>& args, const po::options_description& opts,
                        const po::positional_options_description& pos) {
  return parse_options(args, opts, pos);
}

// Through a temporary file renamed at the end, removed on error and on SIGTERM (core/input.hpp).
void write_file_atomic(const fs::path& path, const std::string& text) { write_output_file(path.string(), text); }

po::options_description list_options() {
  po::options_description opts("foresight list");
  opts.add_options()("help,h", "this help")("json", "machine-readable output")(
      "markdown", "the experiment-file reference of docs/experiments.md");
  return opts;
}

int cmd_list(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = list_options();
  auto vm = parse(args, opts, {});
  if (vm.count("help")) {
    print_help(std::cout, opts, {});
    return 0;
  }
  if (vm.count("json")) std::cout << list_json(plugins).dump(2) << "\n";
  else if (vm.count("markdown")) std::cout << reference_markdown(plugins);
  else std::cout << list_text(plugins);
  return 0;
}

void experiment_options(po::options_description& opts) {
  opts.add_options()("help,h", "this help")("experiment", po::value<std::string>(),
                                            "experiment file (JSON)")(
      "profile", po::value<std::string>(), "apply the file's profiles/NAME first (e.g. ci)")(
      "trials", po::value<int>(), "trials per configuration (overrides the file)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a value: /json/pointer=value (repeatable)");
}

Overrides overrides_of(const po::variables_map& vm) {
  Overrides ov;
  if (vm.count("trials")) {
    ov.trials = vm["trials"].as<int>();
    if (ov.trials < 1) throw InputError("--trials", "expected a positive number of trials");
  }
  if (vm.count("set")) ov.sets = vm["set"].as<std::vector<std::string>>();
  if (vm.count("profile")) ov.profile = vm["profile"].as<std::string>();
  return ov;
}

const std::string& experiment_file(const po::variables_map& vm) {
  if (!vm.count("experiment")) throw Usage("missing the experiment file");
  return vm["experiment"].as<std::string>();
}

ExperimentSpec load(const po::variables_map& vm, const Plugins& plugins) {
  ExperimentSpec spec = load_experiment(experiment_file(vm), overrides_of(vm), plugins);
  check_runnable(spec, plugins);
  return spec;
}

// Parses a command whose one positional argument is the experiment file;
// false when it printed its help.
bool parse_experiment_command(const std::vector<std::string>& args,
                              const po::options_description& opts, po::variables_map& vm) {
  po::positional_options_description pos;
  pos.add("experiment", 1);
  vm = parse(args, opts, pos);
  if (!vm.count("help")) return true;
  print_help(std::cout, opts, pos);
  return false;
}

// The studies that are not planning experiments, by their "kind".
struct Study {
  std::optional<TrackingSpec> tracking;
  std::optional<PedestrianSpec> pedestrians;
  bool any() const { return tracking || pedestrians; }
};

Study load_study(const po::variables_map& vm, const Plugins& plugins) {
  const std::string& file = experiment_file(vm);
  json doc = read_json_file(file);
  Study st;
  if (!is_tracking(doc) && !is_pedestrians(doc)) return st;
  const Overrides ov = overrides_of(vm);
  if (!ov.profile.empty())
    throw InputError("--profile " + ov.profile, "profiles apply to planning experiments, not to this study");
  for (const auto& s : ov.sets) apply_set(doc, s);
  if (is_tracking(doc)) st.tracking.emplace(load_tracking(file, doc, ov.trials, plugins));
  else st.pedestrians.emplace(load_pedestrians(file, doc, plugins));
  return st;
}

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

po::options_description dir_options(const char* caption) {
  po::options_description opts(caption);
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory");
  return opts;
}

int cmd_summary(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = dir_options("foresight summary");
  po::positional_options_description pos;
  pos.add("dir", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    print_help(std::cout, opts, pos);
    return 0;
  }
  if (!vm.count("dir")) throw Usage("missing the results directory");
  const fs::path dir = vm["dir"].as<std::string>();
  const std::string db = (dir / "results.db").string();
  if (!fs::is_regular_file(db)) throw InputError(db, "no results database");
  const ExperimentSpec spec = load_recorded_experiment(db, plugins);
  const auto [summary, md] = summary_of(spec, db);
  write_file_atomic(dir / "summary.json", summary.dump(2) + "\n");
  write_file_atomic(dir / "summary.md", md);
  std::cout << md;
  const json& c = summary["completeness"];
  if (!c["complete"].get<bool>()) {
    std::cerr << "foresight: " << db << ": " << c["rows_present"] << " of " << c["rows_expected"]
              << " rows; missing:";
    for (const auto& t : c["first_missing"]) std::cerr << " [" << t.get<std::string>() << "]";
    if (c["trials_missing"].get<long long>() > static_cast<long long>(c["first_missing"].size()))
      std::cerr << " ...";
    std::cerr << "\n";
  }
  return 0;
}

po::options_description export_options() {
  po::options_description opts("foresight export");
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory")(
      "csv", po::value<std::string>(), "one CSV row per trial and method, typed columns (docs/analysis.md)")(
      "csv-calls", po::value<std::string>(), "one CSV row per planning call (planning experiments)")(
      "ompl", po::value<std::string>(), "a directory of OMPL benchmark logs, one per configuration")(
      "force", "write into a FIFO, device or through a symbolic link (/dev/stdout)");
  return opts;
}

int cmd_export(const std::vector<std::string>& args) {
  const po::options_description opts = export_options();
  po::positional_options_description pos;
  pos.add("dir", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    print_help(std::cout, opts, pos);
    return 0;
  }
  if (!vm.count("dir")) throw Usage("missing the results directory");
  if (!vm.count("csv") && !vm.count("csv-calls") && !vm.count("ompl"))
    throw Usage("export needs --csv FILE, --csv-calls FILE or --ompl OUTDIR");
  const std::string db = (fs::path(vm["dir"].as<std::string>()) / "results.db").string();
  if (!fs::is_regular_file(db)) throw InputError(db, "no results database");
  // Refuse what makes no sense before writing anything.
  const std::string kind = results_kind(db);
  if (kind != "planning" && vm.count("ompl"))
    throw InputError(db, "holds a " + kind + " study, which has no planner runs: --ompl is for planning experiments "
                         "(use --csv)");
  if (kind != "planning" && vm.count("csv-calls"))
    throw InputError(db, "holds a " + kind + " study, which makes no planning calls: --csv-calls is for planning "
                         "experiments (use --csv)");
  if (vm.count("csv")) export_tidy_csv(db, vm["csv"].as<std::string>(), vm.count("force") != 0);
  if (vm.count("csv-calls")) export_calls_csv(db, vm["csv-calls"].as<std::string>(), vm.count("force") != 0);
  if (vm.count("ompl"))
    for (const auto& f : export_ompl(db, vm["ompl"].as<std::string>())) std::cout << f << "\n";
  return 0;
}

po::options_description track_options() {
  po::options_description opts("foresight track");
  opts.add_options()("help,h", "this help")("estimator,e", po::value<std::string>(),
                                            "filter: kf, ekf, ukf, aukf or pf")(
      "measurements,m", po::value<std::string>(), "CSV with t,id,x,y or t,id,range,bearing")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "estimator parameter key=value (repeatable)")(
      "predict", po::value<int>()->default_value(0), "predicted positions per row, K")(
      "dt", po::value<double>()->default_value(0.0),
      "prediction step, s (default: each id's last sampling interval)")(
      "sensor", po::value<std::string>(), "sensor position X,Y for range and bearing");
  return opts;
}

int cmd_track(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = track_options();
  const po::variables_map vm = parse(args, opts, {});
  if (vm.count("help")) {
    print_help(std::cout, opts, {});
    return 0;
  }
  TrackOptions o;
  if (!vm.count("estimator")) throw Usage("missing --estimator NAME");
  if (!vm.count("measurements")) throw Usage("missing --measurements FILE.csv");
  o.estimator = vm["estimator"].as<std::string>();
  o.measurements = vm["measurements"].as<std::string>();
  if (vm.count("set")) o.sets = vm["set"].as<std::vector<std::string>>();
  o.predict = vm["predict"].as<int>();
  o.dt = vm["dt"].as<double>();
  if (vm.count("sensor")) {
    const std::string s = vm["sensor"].as<std::string>();
    double x = 0, y = 0;
    char extra = 0;
    if (std::sscanf(s.c_str(), "%lf,%lf%c", &x, &y, &extra) != 2 || !std::isfinite(x) ||
        !std::isfinite(y))
      throw InputError("--sensor", "expected X,Y, got '" + s + "'");
    o.has_sensor = true;
    o.sensor = Vec2(x, y);
  }
  run_track(o, plugins, std::cout, std::cerr);
  return 0;
}

// foresight baseline check|update BASELINE.json DIR...
po::options_description baseline_options() {
  po::options_description opts("foresight baseline");
  opts.add_options()("help,h", "this help")("action", po::value<std::string>(), "check or update")(
      "baseline", po::value<std::string>(), "baseline file (JSON)")(
      "dirs", po::value<std::vector<std::string>>(), "results directories");
  return opts;
}

int cmd_baseline(const std::vector<std::string>& args) {
  const po::options_description opts = baseline_options();
  po::positional_options_description pos;
  pos.add("action", 1).add("baseline", 1).add("dirs", -1);
  const po::variables_map vm = parse(args, opts, pos);
  if (vm.count("help")) {
    print_help(std::cout, opts, pos);
    return 0;
  }
  if (!vm.count("action")) throw Usage("baseline: missing check or update");
  const std::string action = vm["action"].as<std::string>();
  if (action != "check" && action != "update")
    throw Usage("baseline: expected check or update, got '" + action + "'");
  if (!vm.count("baseline")) throw Usage("baseline: missing BASELINE.json");
  if (!vm.count("dirs")) throw Usage("baseline: missing a results directory");
  const std::string file = vm["baseline"].as<std::string>();
  std::vector<json> summaries;
  std::vector<std::string> wheres;
  for (const auto& d : vm["dirs"].as<std::vector<std::string>>()) {
    summaries.push_back(read_run_summary(d));
    wheres.push_back((fs::path(d) / "summary.json").string());
  }
  std::error_code ec;
  if (action == "update") {
    const json old = fs::exists(file, ec) ? read_baseline(file) : json();
    write_file_atomic(file, update_baseline(old, summaries).dump(1) + "\n");
    std::cout << file << ": " << summaries.size() << " experiment(s) written\n";
    return 0;
  }
  const json baseline = read_baseline(file);
  long long checked = 0;
  std::vector<std::string> failures;
  for (size_t i = 0; i < summaries.size(); ++i) {
    for (const auto& x : baseline["experiments"])
      if (x["experiment"] == summaries[i]["experiment"] && x.value("digest", "") != summaries[i].value("digest", ""))
        std::cout << wheres[i] << ": note: the experiment's digest differs from the baseline's "
                  << "(its resolved configuration changed)\n";
    auto f = check_against_baseline(baseline, summaries[i], wheres[i], checked);
    failures.insert(failures.end(), f.begin(), f.end());
  }
  for (const auto& f : failures) std::cerr << "foresight: baseline: " << f << "\n";
  if (!failures.empty()) {
    std::cerr << "foresight: baseline: " << failures.size() << " difference(s) from " << file
              << "; if they are intended, run 'foresight baseline update " << file << " DIR...'\n";
    return 1;
  }
  std::cout << file << ": ok: " << summaries.size() << " run(s), " << checked
            << " metrics inside their baseline intervals\n";
  return 0;
}

// The results database of a results directory, which must exist.
std::string results_db(const std::string& dir) {
  const fs::path db = fs::path(dir) / "results.db";
  std::error_code ec;
  if (!fs::is_regular_file(db, ec)) throw InputError(db.string(), "no results database there");
  return db.string();
}

// --config: an index or a configuration label.
int config_index(const po::variables_map& vm, const ExperimentSpec& spec) {
  if (!vm.count("config")) return 0;
  const std::string c = vm["config"].as<std::string>();
  for (const auto& cfg : spec.configs)
    if (cfg.label == c || std::to_string(cfg.index) == c) return cfg.index;
  throw InputError("--config", "no configuration '" + c + "' (expected 0.." +
                                   std::to_string(spec.configs.size() - 1) + " or a label)");
}

int trial_index(const po::variables_map& vm, const ExperimentSpec& spec) {
  if (!vm.count("trial")) throw Usage("missing --trial T");
  const int t = vm["trial"].as<int>();
  if (t < 0 || t >= spec.trials)
    throw InputError("--trial", "expected 0.." + std::to_string(spec.trials - 1) + ", got " + std::to_string(t));
  return t;
}

int method_index(const ExperimentSpec& spec, const std::string& label, const char* option) {
  for (size_t m = 0; m < spec.methods.size(); ++m)
    if (spec.methods[m] == label) return static_cast<int>(m);
  std::string known;
  for (const auto& m : spec.methods) known += (known.empty() ? "" : ", ") + m;
  throw InputError(option, "no method '" + label + "' (the methods: " + known + ")");
}

std::string result_text(const TrialResult& r) {
  return (r.success ? std::string("success") : r.failure) + ", " + std::to_string(r.ticks) + " ticks, path length " +
         fixed(r.path_length, 2);
}

// The options replay and render share: DIR, --trial, --config.
void trial_options(po::options_description& opts) {
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory")(
      "trial", po::value<int>(), "trial index")("config", po::value<std::string>(), "configuration index or label (0)");
}

// Parses a command whose one positional argument is a results directory;
// false when it printed its help.
bool parse_dir_command(const std::vector<std::string>& args, const po::options_description& opts,
                       po::variables_map& vm) {
  po::positional_options_description pos;
  pos.add("dir", 1);
  vm = parse(args, opts, pos);
  if (!vm.count("help")) return true;
  print_help(std::cout, opts, pos);
  return false;
}

// One trial of a results directory: its database, experiment and indices.
struct RecordedTrial {
  std::string db;
  ExperimentSpec spec;
  int config = 0, trial = 0;
};

RecordedTrial recorded_trial(const po::variables_map& vm, const Plugins& plugins) {
  if (!vm.count("dir")) throw Usage("missing the results directory");
  RecordedTrial rt;
  rt.db = results_db(vm["dir"].as<std::string>());
  rt.spec = load_recorded_experiment(rt.db, plugins);
  rt.config = config_index(vm, rt.spec);
  rt.trial = trial_index(vm, rt.spec);
  return rt;
}

po::options_description replay_options() {
  po::options_description opts("foresight replay");
  trial_options(opts);
  opts.add_options()("method", po::value<std::string>(), "one method's label (default: every method)");
  return opts;
}

int cmd_replay(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = replay_options();
  po::variables_map vm;
  if (!parse_dir_command(args, opts, vm)) return 0;
  const RecordedTrial rt = recorded_trial(vm, plugins);
  const std::string& db = rt.db;
  const ExperimentSpec& spec = rt.spec;
  const int config = rt.config, trial = rt.trial;
  std::vector<int> methods;
  if (vm.count("method")) methods.push_back(method_index(spec, vm["method"].as<std::string>(), "--method"));
  else
    for (size_t m = 0; m < spec.methods.size(); ++m) methods.push_back(static_cast<int>(m));
  const auto rows = read_trials(db);
  const auto stored = list_episodes(db);
  bool all_match = true;
  for (int m : methods) {
    EpisodeTrace trace;
    const TrialResult r = run_trial(plugins, spec, config, trial, m, &trace);
    std::cout << spec.methods[static_cast<size_t>(m)] << ": " << result_text(r);
    const TrialResult* rec = nullptr;
    for (const auto& row : rows)
      if (row.config == config && row.trial == trial && row.method == m) rec = &row;
    if (!rec) {
      std::cout << "; no recorded row to compare with";
    } else if (rec->success == r.success && rec->failure == r.failure && rec->ticks == r.ticks &&
               std::fabs(rec->path_length - r.path_length) < 1e-9) {
      std::cout << "; equals the recorded row";
    } else {
      all_match = false;
      std::cout << "; DIFFERS from the recorded row (" << result_text(*rec) << ")";
    }
    const bool have = std::any_of(stored.begin(), stored.end(), [&](const EpisodeKey& k) {
      return k.config == config && k.trial == trial && k.method == m;
    });
    if (!have) {
      store_episode(db, {config, trial, m}, episode_text(trace, r));
      std::cout << "; episode recorded";
    } else {
      std::cout << "; episode already recorded";
    }
    std::cout << "\n";
  }
  if (!all_match) {
    std::cerr << "foresight: replay: the re-run differs from the recorded result (not deterministic?)\n";
    return 1;
  }
  return 0;
}

int cmd_report(const std::vector<std::string>& args) {
  const po::options_description opts = dir_options("foresight report");
  po::positional_options_description pos;
  pos.add("dir", 1);
  const po::variables_map vm = parse(args, opts, pos);
  if (vm.count("help")) {
    print_help(std::cout, opts, pos);
    return 0;
  }
  if (!vm.count("dir")) throw Usage("missing the results directory");
  const std::string dir = vm["dir"].as<std::string>();
  ReportInfo info;
  const std::string html = make_report(dir, ReportOptions{}, &info);
  const fs::path out = fs::path(dir) / "report.html";
  write_file_atomic(out, html);
  std::cout << "wrote " << out.string() << " (" << info.bytes << " bytes, " << info.episodes_inlined
            << " episode(s) inlined";
  if (info.episodes_left_out) std::cout << ", " << info.episodes_left_out << " left out";
  std::cout << ")\n";
  return 0;
}

po::options_description render_options() {
  po::options_description opts("foresight render");
  trial_options(opts);
  opts.add_options()("methods", po::value<std::string>(), "comma-separated method labels (default: every method)")(
      "out,o", po::value<std::string>(), "FIG.pdf, FIG.svg or FIG.png")(
      "size", po::value<std::string>(), "WxH with an optional unit px, in, cm, mm, pt (default: the paper's layout)")(
      "dpi", po::value<std::string>()->default_value("96"), "PNG resolution, dots per inch")(
      "ticks", po::value<std::string>(), "the window of ticks A:B drawn (A: for the rest; default: all)")(
      "snapshots", po::value<int>()->default_value(4), "ticks of the window at which obstacles and robots are drawn");
  return opts;
}

// --size and --dpi of a figure command.
void figure_options(const po::variables_map& vm, FigureSize& size, double& dpi) {
  if (vm.count("size")) size = parse_size(vm["size"].as<std::string>(), "--size");
  dpi = parse_dpi(vm["dpi"].as<std::string>(), "--dpi");
}

int cmd_render(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = render_options();
  po::variables_map vm;
  if (!parse_dir_command(args, opts, vm)) return 0;
  if (!vm.count("dir")) throw Usage("missing the results directory");
  if (!vm.count("out")) throw Usage("missing --out FIG.pdf|FIG.svg|FIG.png");
  const std::string out = vm["out"].as<std::string>();
  if (figure_format(out).empty()) throw InputError(out, "expected a file name ending in .pdf, .svg or .png");
  FigureOptions fo;
  figure_options(vm, fo.size, fo.dpi);
  if (vm.count("ticks")) parse_ticks(vm["ticks"].as<std::string>(), "--ticks", fo);
  fo.snapshots = vm["snapshots"].as<int>();
  if (fo.snapshots < 0 || fo.snapshots > 50) throw InputError("--snapshots", "expected 0 to 50");
  const RecordedTrial rt = recorded_trial(vm, plugins);
  const std::string& db = rt.db;
  const ExperimentSpec& spec = rt.spec;
  const int config = rt.config, trial = rt.trial;
  std::vector<int> methods;
  if (vm.count("methods")) {
    std::stringstream ss(vm["methods"].as<std::string>());
    std::string label;
    while (std::getline(ss, label, ',')) methods.push_back(method_index(spec, label, "--methods"));
  } else {
    for (size_t m = 0; m < spec.methods.size(); ++m) methods.push_back(static_cast<int>(m));
  }
  std::vector<json> episodes;
  std::vector<std::string> labels;
  for (int m : methods) {
    auto e = load_episode(db, {config, trial, m});
    if (!e) {  // not recorded: re-run it
      EpisodeTrace trace;
      const TrialResult r = run_trial(plugins, spec, config, trial, m, &trace);
      e = episode_json(trace, r);
    }
    episodes.push_back(std::move(*e));
    labels.push_back(spec.methods[static_cast<size_t>(m)]);
  }
  write_figure(out, episodes, labels,
               spec.name + " · " + spec.configs[static_cast<size_t>(config)].label + " · trial " + std::to_string(trial),
               fo);
  std::cout << "wrote " << out << "\n";
  return 0;
}

po::options_description plot_options() {
  po::options_description opts("foresight plot");
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory")(
      "list", "list the figures (name, section, caption)")("figure,f", po::value<std::string>(), "the figure's name")(
      "out,o", po::value<std::string>(), "F.pdf, F.svg or F.png")(
      "size", po::value<std::string>(), "WxH with an optional unit px, in, cm, mm, pt (default: the report's)")(
      "dpi", po::value<std::string>()->default_value("96"), "PNG resolution, dots per inch");
  return opts;
}

// foresight plot DIR --figure NAME --out F.pdf: one of the report's figures alone.
int cmd_plot(const std::vector<std::string>& args) {
  const po::options_description opts = plot_options();
  po::variables_map vm;
  if (!parse_dir_command(args, opts, vm)) return 0;
  if (!vm.count("dir")) throw Usage("missing the results directory");
  const std::string dir = vm["dir"].as<std::string>();
  if (!vm.count("list") && !vm.count("figure")) throw Usage("plot needs --figure NAME (--list shows the names)");
  if (vm.count("figure") && !vm.count("out")) throw Usage("missing --out F.pdf|F.svg|F.png");
  FigureSize size;
  double dpi = 96;
  figure_options(vm, size, dpi);
  std::string out;
  if (vm.count("out")) {
    out = vm["out"].as<std::string>();
    if (figure_format(out).empty()) throw InputError(out, "expected a file name ending in .pdf, .svg or .png");
  }
  const auto figures = report_figures(dir);
  if (vm.count("list")) {
    for (const auto& f : figures) std::cout << f.name << "\t" << f.section << "\t" << f.caption << "\n";
    if (!vm.count("figure")) return 0;
  }
  const std::string name = vm["figure"].as<std::string>();
  std::vector<std::string> names;
  for (const auto& f : figures) {
    names.push_back(f.name);
    if (f.name != name) continue;
    write_drawing(out, size.width > 0 ? size : f.size, dpi, f.draw);
    std::cout << "wrote " << out << "\n";
    return 0;
  }
  const std::string hint = nearest(name, names);
  throw InputError("--figure", "no figure '" + name + "' in " + dir + (hint.empty() ? "" : " (did you mean '" + hint + "'?)") +
                                   "; 'foresight plot " + dir + " --list' lists them");
}

po::options_description completion_command_options() {
  po::options_description opts("foresight completion");
  opts.add_options()("help,h", "this help")("shell", po::value<std::string>(), "bash or zsh");
  return opts;
}

// The commands as shell completion sees them: the option tables above and the registry's names.
std::vector<CompletionCommand> completion_commands(const Plugins& plugins) {
  auto names = [](const PluginTable& t) {
    std::string w;
    for (const auto* p : t.plugins()) w += (w.empty() ? "" : " ") + p->name;
    return "words:" + w;
  };
  const ValueKind estimators = names(plugins.estimators), planners = names(plugins.planners);
  const std::map<std::string, ValueKind> values = {
      {"out", "dir"}, {"experiment", "file:json"}, {"csv", "file"}, {"csv-calls", "file"}, {"ompl", "dir"},
      {"measurements", "file:csv"}, {"map", "file"}, {"estimator", estimators}, {"planner", planners},
      {"connectivity", "words:4 8"}, {"shell", "words:bash zsh"}};
  std::map<std::string, ValueKind> figure_values = values;
  figure_values["out"] = "file";
  const std::vector<std::string> hidden = {"experiment", "dir", "files", "action", "baseline", "dirs", "scen", "shell"};
  struct Entry {
    const char* name;
    const char* summary;
    po::options_description opts;
    ValueKind positional;
    bool figure;
  };
  const std::vector<Entry> entries = {
      {"run", "run an experiment into a results directory", run_options(), "file:json", false},
      {"validate", "check an experiment file and count its runs", validate_options(), "file:json", false},
      {"replay", "re-run one recorded trial and compare", replay_options(), "dir", false},
      {"report", "write DIR/report.html", dir_options("foresight report"), "dir", false},
      {"plot", "write one of the report's figures", plot_options(), "dir", true},
      {"render", "write Figure 1 of one trial", render_options(), "dir", true},
      {"merge", "combine shards' databases", merge_options(), "file:db", false},
      {"summary", "rewrite DIR/summary.json and summary.md", dir_options("foresight summary"), "dir", false},
      {"export", "tidy CSV or OMPL logs of a results directory", export_options(), "dir", false},
      {"baseline", "check or update a baseline", baseline_options(), "words:check update", false},
      {"list", "the registered plugins and their parameters", list_options(), "", false},
      {"track", "run a filter over a measurement file", track_options(), "", false},
      {"plan", "plan on a map file", plan_options(), "", false},
      {"scen", "run a MovingAI scenario file", scen_options(), "file:scen", false},
      {"completion", "print a shell completion script", completion_command_options(), "words:bash zsh", false}};
  std::vector<CompletionCommand> out;
  for (const auto& e : entries)
    out.push_back({e.name, e.summary, completion_options(e.opts, e.figure ? figure_values : values, hidden), e.positional});
  return out;
}

int cmd_completion(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = completion_command_options();
  po::positional_options_description pos;
  pos.add("shell", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    print_help(std::cout, opts, pos);
    std::cout << "Install: foresight completion bash > ~/.local/share/bash-completion/completions/foresight\n"
                 "         foresight completion zsh > \"${fpath[1]}/_foresight\"\n";
    return 0;
  }
  if (!vm.count("shell")) throw Usage("completion needs a shell: bash or zsh");
  const std::string shell = vm["shell"].as<std::string>();
  if (shell == "bash") std::cout << bash_completion(completion_commands(plugins));
  else if (shell == "zsh") std::cout << zsh_completion(completion_commands(plugins));
  else throw Usage("completion: expected bash or zsh, got '" + shell + "'");
  return 0;
}

// Loads the plugin libraries a command asks for, before its arguments are
// read: every --plugin LIB (removed from args), the "plugins" of the
// experiment file among the arguments, and for a results directory the
// libraries its results were made with (recorded with their SHA-256; a file
// that changed since is said once on stderr).
void load_requested_plugins(std::vector<std::string>& args, Plugins& plugins) {
  std::vector<std::string> rest;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--plugin") {
      if (i + 1 >= args.size()) throw Usage("--plugin needs the path of a plugin library");
      load_plugin_library(args[++i], plugins, "--plugin");
    } else if (args[i].rfind("--plugin=", 0) == 0) {
      load_plugin_library(args[i].substr(9), plugins, "--plugin");
    } else {
      rest.push_back(args[i]);
    }
  }
  args = std::move(rest);
  std::error_code ec;
  for (const auto& a : args) {
    if (a.empty() || a[0] == '-') continue;
    if (a.size() > 5 && a.compare(a.size() - 5, 5, ".json") == 0 && fs::is_regular_file(a, ec)) {
      const json doc = read_json_file(a);
      for (size_t i = 0; const auto& lib : plugin_paths(doc, a))
        load_plugin_library(lib, plugins, at_pointer(a, "/plugins/" + std::to_string(i++)));
      return;
    }
    if (fs::is_regular_file(fs::path(a) / "results.db", ec)) {
      for (const auto& rec : recorded_plugins((fs::path(a) / "results.db").string())) {
        load_plugin_library(rec.path, plugins, (fs::path(a) / "results.db").string() + ": plugins");
        for (const auto& l : plugins.loaded)
          if (l.path == rec.path && l.sha256 != rec.sha256)
            std::cerr << "foresight: warning: " << rec.path << " changed since " << a
                      << " was made (sha256 " << rec.sha256.substr(0, 12) << "..., now " << l.sha256.substr(0, 12)
                      << "...)\n";
      }
      return;
    }
  }
}

}  // namespace

namespace foresight::experiments {

int run_command_line(int argc, char** argv, Plugins& plugins) {
  install_cleanup_handlers();  // temporary files go with SIGTERM and SIGINT
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  try {
    if (argc < 2) throw Usage("missing a command");
    const std::string cmd = argv[1];
    std::vector<std::string> args(argv + 2, argv + argc);
    load_requested_plugins(args, plugins);
    if (cmd == "run") return cmd_run(args, plugins, command);
    if (cmd == "validate") return cmd_validate(args, plugins);
    if (cmd == "merge") return cmd_merge(args);
    if (cmd == "summary") return cmd_summary(args, plugins);
    if (cmd == "export") return cmd_export(args);
    if (cmd == "replay") return cmd_replay(args, plugins);
    if (cmd == "report") return cmd_report(args);
    if (cmd == "render") return cmd_render(args, plugins);
    if (cmd == "plot") return cmd_plot(args);
    if (cmd == "completion") return cmd_completion(args, plugins);
    if (cmd == "list") return cmd_list(args, plugins);
    if (cmd == "track") return cmd_track(args, plugins);
    if (cmd == "baseline") return cmd_baseline(args);
    if (cmd == "plan") return cmd_plan(args, plugins);
    if (cmd == "scen") return cmd_scen(args, plugins);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    if (cmd == "--version" || cmd == "version") {  // also recorded in every results header
      std::cout << "foresight " << version_string() << "\n";
      return 0;
    }
    const std::vector<std::string> commands = {"run", "validate", "merge", "summary", "export", "replay", "report",
                                               "render", "plot", "list", "track", "baseline", "plan", "scen",
                                               "completion"};
    const std::string hint = nearest(cmd, commands);
    throw Usage("unknown command '" + cmd + "'" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
  } catch (const Usage& e) {
    std::cerr << "foresight: " << one_line(e.what()) << " (foresight --help lists the commands)\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "foresight: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const po::error& e) {
    std::cerr << "foresight: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "foresight: internal error: " << one_line(e.what()) << "\n";
    return 1;
  }
}

}  // namespace foresight::experiments
