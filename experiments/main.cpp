// The foresight command line (DESIGN.md §4).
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

#include "core/error.hpp"
#include "experiments/baseline.hpp"
#include "experiments/episode.hpp"
#include "experiments/plugins.hpp"
#include "experiments/recorder.hpp"
#include "experiments/report.hpp"
#include "experiments/results_io.hpp"
#include "experiments/run.hpp"
#include "experiments/spec.hpp"
#include "experiments/summary.hpp"
#include "experiments/track.hpp"
#include "experiments/pedestrians.hpp"
#include "experiments/tracking.hpp"
#include "experiments/tools.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;
using namespace foresight;
using namespace foresight::experiments;

namespace {

const char* kUsage =
    "usage: foresight COMMAND ...\n"
    "  run EXP.json --out DIR [--profile NAME] [--trials N] [--jobs N] [--set /pointer=value]...\n"
    "      [--shard K/N] [--force | --resume] [--record N]\n"
    "  replay DIR --trial T [--config C] [--method LABEL]\n"
    "  report DIR\n"
    "  render DIR --trial T [--config C] [--methods A,B] --out FIG.svg|FIG.png\n"
    "  validate EXP.json [--profile NAME] [--trials N] [--set /pointer=value]...\n"
    "  merge OUT.db IN.db... [--force]     combine shards (docs/distributed.md)\n"
    "  summary DIR                         (re)write DIR/summary.json and summary.md from DIR/results.db\n"
    "  export DIR (--csv FILE | --ompl OUTDIR)\n"
    "  baseline check BASELINE.json DIR...   (exit 1 when a metric left its interval)\n"
    "  baseline update BASELINE.json DIR...\n"
    "  list [--json | --markdown]\n"
    "  track --estimator NAME --measurements FILE.csv [--set k=v]... [--predict K] [--dt S]\n"
    "        [--sensor X,Y]\n"
    "  plan --map FILE --start X,Y --goal X,Y [--planner NAME] [--set k=v]... [--json]\n"
    "  scen FILE.scen [--map FILE] [--planner NAME] [--set k=v]... [--json]\n"
    "Run 'foresight COMMAND --help' for a command's options.\n";

/// A message as one line: control characters from the input (a JSON key
/// with "\n", a CR in a CSV cell) are escaped, so stderr keeps one line per error.
std::string one_line(const std::string& m) {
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
  po::variables_map vm;
  po::store(po::command_line_parser(args).options(opts).positional(pos).run(), vm);
  po::notify(vm);
  return vm;
}

void write_file_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out) throw InputError(tmp.string(), "cannot write");
  }
  fs::rename(tmp, path);
}

int cmd_list(const std::vector<std::string>& args, const Plugins& plugins) {
  po::options_description opts("foresight list");
  opts.add_options()("help,h", "this help")("json", "machine-readable output")(
      "markdown", "the experiment-file reference of docs/experiments.md");
  auto vm = parse(args, opts, {});
  if (vm.count("help")) {
    std::cout << opts;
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
  std::cout << opts;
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

int cmd_validate(const std::vector<std::string>& args, const Plugins& plugins) {
  po::options_description opts("foresight validate");
  experiment_options(opts);
  po::variables_map vm;
  if (!parse_experiment_command(args, opts, vm)) return 0;
  const Study st = load_study(vm, plugins);
  if (st.pedestrians) {
    std::cout << st.pedestrians->file << ": ok: pedestrians study, " << st.pedestrians->scenes.size()
              << " scene(s) x " << st.pedestrians->filters.size() << " filter(s) + the baseline\n";
    return 0;
  }
  if (const auto& study = st.tracking) {
    std::cout << study->file << ": ok: tracking study, " << study->scenarios.size()
              << " scenario(s) x " << study->filters.size() << " filter(s) x " << study->trials
              << " run(s)\n";
    for (const auto& sc : study->scenarios)
      for (size_t f = 0; f < sc.estimators.size(); ++f)
        if (sc.estimators[f].is_null())
          std::cout << "  not run: " << sc.label << " x " << study->filters[f] << ": "
                    << sc.not_applicable[f] << "\n";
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

int cmd_run(const std::vector<std::string>& args, const Plugins& plugins, const std::string& command) {
  po::options_description opts("foresight run");
  experiment_options(opts);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  opts.add_options()("out,o", po::value<std::string>(), "results directory")(
      "jobs,j", po::value<int>()->default_value(cores), "worker threads")(
      "force", "overwrite an existing results database")(
      "resume", "add the rows an existing results database lacks (after a crash)")(
      "shard", po::value<std::string>(), "run only share K of N of the trials (K/N, 1-based)")(
      "quiet,q", "no progress output")(
      "record", po::value<int>()->default_value(0),
      "store the per-tick episodes of the first N trials of every configuration (docs/report.md)");
  po::variables_map vm;
  if (!parse_experiment_command(args, opts, vm)) return 0;
  const int record = vm["record"].as<int>();
  if (record < 0) throw InputError("--record", "expected a number of trials >= 0");
  const Study study = load_study(vm, plugins);
  std::optional<ExperimentSpec> planning;
  if (!study.any()) planning.emplace(load(vm, plugins));
  else if (record > 0) throw InputError("--record", "episodes are recorded for planning experiments only, not studies");
  if (!vm.count("out")) throw Usage("missing --out DIR");
  const int jobs = vm["jobs"].as<int>();
  if (jobs < 1) throw InputError("--jobs", "expected at least 1 job");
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
  const bool append = resume && fs::exists(db, ec);
  RecordedRun recorded;
  if (append) {
    recorded = read_recorded_run(db.string());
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
  if (::access(out.c_str(), W_OK) != 0)
    throw InputError(out.string(), "the results directory is not writable");
  if (!append)
    for (const char* f : {"results.db", "results.db-wal", "results.db-shm", "summary.json", "summary.md"})
      fs::remove(out / f, ec);

  ProgressReporter reporter(::isatty(STDERR_FILENO) != 0);
  ProgressFn progress;
  if (!vm.count("quiet")) progress = [&](long long d, long long t) { reporter(d, t); };
  json summary;
  std::string md;
  if (study.tracking) {
    const auto runs = run_tracking_study(*study.tracking, jobs, db.string(), command, progress);
    summary = summarize_tracking(*study.tracking, runs);
    md = tracking_markdown(*study.tracking, summary);
  } else if (study.pedestrians) {
    const auto scores = run_pedestrians(*study.pedestrians, jobs, db.string(), command, progress);
    summary = summarize_pedestrians(*study.pedestrians, scores);
    md = pedestrians_markdown(*study.pedestrians, summary);
  } else {
    const ExperimentSpec& spec = *planning;
    {
      std::optional<Recorder> recorder;
      if (append) recorder.emplace(db.string(), Recorder::Append{});
      else recorder.emplace(db.string(), spec, command, shard.text());
      run_missing(plugins, spec, jobs, shard, recorded.rows, *recorder, progress, record);
    }
    // The summary of what the database holds (a shard's share, or a resumed run's whole).
    std::tie(summary, md) = summary_of(spec, db.string());
  }
  write_file_atomic(out / "summary.json", summary.dump(2) + "\n");
  write_file_atomic(out / "summary.md", md);
  std::cout << md;
  return 0;
}

int cmd_merge(const std::vector<std::string>& args) {
  po::options_description opts("foresight merge");
  opts.add_options()("help,h", "this help")("force", "overwrite OUT.db")(
      "files", po::value<std::vector<std::string>>(), "OUT.db IN.db...");
  po::positional_options_description pos;
  pos.add("files", -1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << "usage: foresight merge OUT.db IN.db... [--force]\n" << opts;
    return 0;
  }
  const auto files = vm.count("files") ? vm["files"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (files.size() < 2) throw Usage("merge needs OUT.db and at least one IN.db");
  merge_databases(files[0], {files.begin() + 1, files.end()}, vm.count("force") != 0);
  const RecordedRun run = read_recorded_run(files[0]);
  std::cout << files[0] << ": " << run.rows.size() << " rows from " << files.size() - 1 << " database(s)\n";
  return 0;
}

int cmd_summary(const std::vector<std::string>& args, const Plugins& plugins) {
  po::options_description opts("foresight summary");
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory");
  po::positional_options_description pos;
  pos.add("dir", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << "usage: foresight summary DIR\n" << opts;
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

int cmd_export(const std::vector<std::string>& args) {
  po::options_description opts("foresight export");
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory")(
      "csv", po::value<std::string>(), "one CSV row per trial and method (RFC 4180)")(
      "ompl", po::value<std::string>(), "a directory of OMPL benchmark logs, one per configuration");
  po::positional_options_description pos;
  pos.add("dir", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << "usage: foresight export DIR (--csv FILE | --ompl OUTDIR)\n" << opts;
    return 0;
  }
  if (!vm.count("dir")) throw Usage("missing the results directory");
  if (!vm.count("csv") && !vm.count("ompl")) throw Usage("export needs --csv FILE or --ompl OUTDIR");
  const std::string db = (fs::path(vm["dir"].as<std::string>()) / "results.db").string();
  if (!fs::is_regular_file(db)) throw InputError(db, "no results database");
  if (vm.count("csv")) export_csv(db, vm["csv"].as<std::string>());
  if (vm.count("ompl"))
    for (const auto& f : export_ompl(db, vm["ompl"].as<std::string>())) std::cout << f << "\n";
  return 0;
}

int cmd_track(const std::vector<std::string>& args, const Plugins& plugins) {
  po::options_description opts("foresight track");
  opts.add_options()("help,h", "this help")("estimator,e", po::value<std::string>(),
                                            "a registered estimator (foresight list): kf, ekf, ukf, imm, ...")(
      "measurements,m", po::value<std::string>(), "CSV with t,id,x,y or t,id,range,bearing")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "estimator parameter key=value (repeatable)")(
      "predict", po::value<int>()->default_value(0), "predicted positions per row, K")(
      "dt", po::value<double>()->default_value(0.0),
      "prediction step, s (default: each id's last sampling interval)")(
      "sensor", po::value<std::string>(), "sensor position X,Y for range and bearing")(
      "seed", po::value<std::uint64_t>()->default_value(1),
      "seed of the tracks' random streams (particle filters)");
  const po::variables_map vm = parse(args, opts, {});
  if (vm.count("help")) {
    std::cout << opts;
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
  o.seed = vm["seed"].as<std::uint64_t>();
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
int cmd_baseline(const std::vector<std::string>& args) {
  po::options_description opts("foresight baseline check|update BASELINE.json DIR...");
  opts.add_options()("help,h", "this help")("action", po::value<std::string>(), "check or update")(
      "baseline", po::value<std::string>(), "baseline file (JSON)")(
      "dirs", po::value<std::vector<std::string>>(), "results directories");
  po::positional_options_description pos;
  pos.add("action", 1).add("baseline", 1).add("dirs", -1);
  const po::variables_map vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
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
  std::cout << opts;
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

int cmd_replay(const std::vector<std::string>& args, const Plugins& plugins) {
  po::options_description opts("foresight replay");
  trial_options(opts);
  opts.add_options()("method", po::value<std::string>(), "one method's label (default: every method)");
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
  po::options_description opts("foresight report");
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory");
  po::positional_options_description pos;
  pos.add("dir", 1);
  const po::variables_map vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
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

int cmd_render(const std::vector<std::string>& args, const Plugins& plugins) {
  po::options_description opts("foresight render");
  trial_options(opts);
  opts.add_options()("methods", po::value<std::string>(), "comma-separated method labels (default: every method)")(
      "out,o", po::value<std::string>(), "FIG.svg or FIG.png");
  po::variables_map vm;
  if (!parse_dir_command(args, opts, vm)) return 0;
  if (!vm.count("dir")) throw Usage("missing the results directory");
  if (!vm.count("out")) throw Usage("missing --out FIG.svg|FIG.png");
  const std::string out = vm["out"].as<std::string>();
  const std::string ext = fs::path(out).extension().string();
  if (ext != ".svg" && ext != ".png") throw InputError(out, "expected a file name ending in .svg or .png");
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
               spec.name + " · " + spec.configs[static_cast<size_t>(config)].label + " · trial " + std::to_string(trial));
  std::cout << "wrote " << out << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  try {
    if (argc < 2) throw Usage("missing a command");
    const std::string cmd = argv[1];
    std::vector<std::string> args(argv + 2, argv + argc);
    Plugins plugins;
    register_builtin(plugins);
    if (cmd == "run") return cmd_run(args, plugins, command);
    if (cmd == "validate") return cmd_validate(args, plugins);
    if (cmd == "merge") return cmd_merge(args);
    if (cmd == "summary") return cmd_summary(args, plugins);
    if (cmd == "export") return cmd_export(args);
    if (cmd == "replay") return cmd_replay(args, plugins);
    if (cmd == "report") return cmd_report(args);
    if (cmd == "render") return cmd_render(args, plugins);
    if (cmd == "list") return cmd_list(args, plugins);
    if (cmd == "track") return cmd_track(args, plugins);
    if (cmd == "baseline") return cmd_baseline(args);
    if (cmd == "plan") return cmd_plan(args, plugins);
    if (cmd == "scen") return cmd_scen(args, plugins);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    throw Usage("unknown command '" + cmd + "'");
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
