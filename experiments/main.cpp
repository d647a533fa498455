// The foresight command line (DESIGN.md §4).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include <boost/program_options.hpp>

#include "core/error.hpp"
#include "experiments/plugins.hpp"
#include "experiments/recorder.hpp"
#include "experiments/run.hpp"
#include "experiments/spec.hpp"
#include "experiments/summary.hpp"
#include "experiments/track.hpp"
#include "experiments/episode.hpp"
#include "experiments/pedestrians.hpp"
#include "experiments/report.hpp"
#include "experiments/tracking.hpp"
#include "experiments/tools.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;
using namespace foresight;
using namespace foresight::experiments;

namespace {

const char* kUsage =
    "usage: foresight COMMAND ...\n"
    "  run EXP.json --out DIR [--trials N] [--jobs N] [--set /pointer=value]... [--force] [--record N]\n"
    "  replay DIR --trial T [--config C] [--method LABEL]\n"
    "  report DIR\n"
    "  render DIR --trial T [--config C] [--methods A,B] --out FIG.svg|FIG.png\n"
    "  validate EXP.json [--trials N] [--set /pointer=value]...\n"
    "  list [--json | --markdown]\n"
    "  track --estimator NAME --measurements FILE.csv [--set k=v]... [--predict K] [--dt S]\n"
    "        [--sensor X,Y]\n"
    "  plan --map FILE --start X,Y --goal X,Y [--planner NAME] [--set k=v]... [--json]\n"
    "  scen FILE.scen [--map FILE] [--planner NAME] [--set k=v]... [--json]\n"
    "Run 'foresight COMMAND --help' for a command's options.\n";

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
    for (const auto& p : problems) std::cerr << "foresight: " << p << "\n";
    return 2;
  }
  const ExperimentSpec spec = load(vm, plugins);
  const long long runs = static_cast<long long>(spec.configs.size()) * spec.trials *
                         static_cast<long long>(spec.methods.size());
  std::cout << spec.file << ": ok: " << spec.configs.size() << " configuration(s) x "
            << spec.methods.size() << " method(s) x " << spec.trials << " trial(s) = " << runs
            << " runs\n";
  for (const auto& c : spec.configs) std::cout << "  [" << c.index << "] " << c.label << "\n";
  return 0;
}

int cmd_run(const std::vector<std::string>& args, const Plugins& plugins, const std::string& command) {
  po::options_description opts("foresight run");
  experiment_options(opts);
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  opts.add_options()("out,o", po::value<std::string>(), "results directory")(
      "jobs,j", po::value<int>()->default_value(cores), "worker threads")(
      "force", "overwrite an existing results database")("quiet,q", "no progress output")(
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

  // Check the output before writing anything.
  const fs::path out = vm["out"].as<std::string>();
  const fs::path db = out / "results.db";
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw InputError(out.string(), "--out exists and is not a directory");
  if (fs::exists(db, ec) && !vm.count("force"))
    throw InputError(db.string(), "a results database is already there; pass --force to overwrite it");
  if (!fs::exists(out, ec)) {
    fs::create_directories(out, ec);
    if (ec) throw InputError(out.string(), "cannot create the results directory: " + ec.message());
  }
  if (::access(out.c_str(), W_OK) != 0)
    throw InputError(out.string(), "the results directory is not writable");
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
    std::vector<TrialResult> results;
    {
      Recorder recorder(db.string(), spec, command);
      results = run_experiment(plugins, spec, jobs, &recorder, progress, record);
    }
    summary = summarize(spec, results);
    md = summary_markdown(spec, summary);
  }
  write_file_atomic(out / "summary.json", summary.dump(2) + "\n");
  write_file_atomic(out / "summary.md", md);
  std::cout << md;
  return 0;
}

int cmd_track(const std::vector<std::string>& args, const Plugins& plugins) {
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

int cmd_replay(const std::vector<std::string>& args, const Plugins& plugins) {
  po::options_description opts("foresight replay");
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory")(
      "trial", po::value<int>(), "trial index")("config", po::value<std::string>(), "configuration index or label (0)")(
      "method", po::value<std::string>(), "one method's label (default: every method)");
  po::positional_options_description pos;
  pos.add("dir", 1);
  const po::variables_map vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  if (!vm.count("dir")) throw Usage("missing the results directory");
  const std::string db = results_db(vm["dir"].as<std::string>());
  const ExperimentSpec spec = load_recorded_experiment(db, plugins);
  const int config = config_index(vm, spec), trial = trial_index(vm, spec);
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
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory")(
      "trial", po::value<int>(), "trial index")("config", po::value<std::string>(), "configuration index or label (0)")(
      "methods", po::value<std::string>(), "comma-separated method labels (default: every method)")(
      "out,o", po::value<std::string>(), "FIG.svg or FIG.png");
  po::positional_options_description pos;
  pos.add("dir", 1);
  const po::variables_map vm = parse(args, opts, pos);
  if (vm.count("help")) {
    std::cout << opts;
    return 0;
  }
  if (!vm.count("dir")) throw Usage("missing the results directory");
  if (!vm.count("out")) throw Usage("missing --out FIG.svg|FIG.png");
  const std::string out = vm["out"].as<std::string>();
  const std::string ext = fs::path(out).extension().string();
  if (ext != ".svg" && ext != ".png") throw InputError(out, "expected a file name ending in .svg or .png");
  const std::string db = results_db(vm["dir"].as<std::string>());
  const ExperimentSpec spec = load_recorded_experiment(db, plugins);
  const int config = config_index(vm, spec), trial = trial_index(vm, spec);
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
    if (cmd == "list") return cmd_list(args, plugins);
    if (cmd == "track") return cmd_track(args, plugins);
    if (cmd == "plan") return cmd_plan(args, plugins);
    if (cmd == "scen") return cmd_scen(args, plugins);
    if (cmd == "replay") return cmd_replay(args, plugins);
    if (cmd == "report") return cmd_report(args);
    if (cmd == "render") return cmd_render(args, plugins);
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
      std::cout << kUsage;
      return 0;
    }
    throw Usage("unknown command '" + cmd + "'");
  } catch (const Usage& e) {
    std::cerr << "foresight: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const InputError& e) {
    std::cerr << "foresight: " << e.what() << "\n";
    return 2;
  } catch (const po::error& e) {
    std::cerr << "foresight: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "foresight: internal error: " << e.what() << "\n";
    return 1;
  }
}
