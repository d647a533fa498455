// The foresight command line (DESIGN.md §4).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <thread>

#include <boost/program_options.hpp>

#include "core/error.hpp"
#include "experiments/plugins.hpp"
#include "experiments/recorder.hpp"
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
    "  run EXP.json --out DIR [--trials N] [--jobs N] [--set /pointer=value]... [--force]\n"
    "  validate EXP.json [--trials N] [--set /pointer=value]...\n"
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
    for (const auto& p : problems) std::cerr << "foresight: " << one_line(p) << "\n";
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
      "force", "overwrite an existing results database")("quiet,q", "no progress output");
  po::variables_map vm;
  if (!parse_experiment_command(args, opts, vm)) return 0;
  const Study study = load_study(vm, plugins);
  std::optional<ExperimentSpec> planning;
  if (!study.any()) planning.emplace(load(vm, plugins));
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
      results = run_experiment(plugins, spec, jobs, &recorder, progress);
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
