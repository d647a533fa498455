// The foresight command line (docs/experiments.md): the dispatcher, what every
// command shares (cli/commands.hpp), `list` and `completion`. The commands
// themselves are grouped in run_commands.cpp (validate, run, merge),
// results_commands.cpp (summary, export, baseline), trial_commands.cpp
// (replay, report, render, plot), study_commands.cpp (track) and tools.cpp
// (plan, scen).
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

bool parse_positional_command(const std::vector<std::string>& args, const po::options_description& opts,
                              const char* positional, po::variables_map& vm) {
  po::positional_options_description pos;
  pos.add(positional, 1);
  vm = parse(args, opts, pos);
  if (!vm.count("help")) return true;
  print_help(std::cout, opts, pos);
  return false;
}

bool parse_experiment_command(const std::vector<std::string>& args,
                              const po::options_description& opts, po::variables_map& vm) {
  return parse_positional_command(args, opts, "experiment", vm);
}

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


po::options_description dir_options(const char* caption) {
  po::options_description opts(caption);
  opts.add_options()("help,h", "this help")("dir", po::value<std::string>(), "results directory");
  return opts;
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

bool parse_dir_command(const std::vector<std::string>& args, const po::options_description& opts,
                       po::variables_map& vm) {
  return parse_positional_command(args, opts, "dir", vm);
}

const std::string& dir_argument(const po::variables_map& vm) {
  if (!vm.count("dir")) throw Usage("missing the results directory");
  return vm["dir"].as<std::string>();
}

RecordedTrial recorded_trial(const po::variables_map& vm, const Plugins& plugins) {
  RecordedTrial rt;
  rt.db = results_db(dir_argument(vm));
  rt.spec = load_recorded_experiment(rt.db, plugins);
  rt.config = config_index(vm, rt.spec);
  rt.trial = trial_index(vm, rt.spec);
  return rt;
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
// read: every --plugin LIB (removed from args); for run and validate, the
// "plugins" of the experiment file among the arguments; for summary, replay
// and render (which rebuild the recorded experiment), the libraries the
// results directory was made with (recorded with their SHA-256; a file that
// changed since is said once on stderr).
void load_requested_plugins(const std::string& cmd, std::vector<std::string>& args, Plugins& plugins) {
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
  const bool experiment = cmd == "run" || cmd == "validate";
  const bool results = cmd == "summary" || cmd == "replay" || cmd == "render";
  if (!experiment && !results) return;
  std::error_code ec;
  for (const auto& a : args) {
    if (a.empty() || a[0] == '-') continue;
    if (experiment && a.size() > 5 && a.compare(a.size() - 5, 5, ".json") == 0 && fs::is_regular_file(a, ec)) {
      const json doc = read_json_file(a);
      for (size_t i = 0; const auto& lib : plugin_paths(doc, a))
        load_plugin_library(lib, plugins, at_pointer(a, "/plugins/" + std::to_string(i++)));
      return;
    }
    if (results && fs::is_regular_file(fs::path(a) / "results.db", ec)) {
      std::vector<LoadedLibrary> recorded;
      try {
        recorded = recorded_plugins((fs::path(a) / "results.db").string());
      } catch (const std::exception&) {
        return;  // a damaged or foreign database: the command's own checks say what is wrong
      }
      for (const auto& rec : recorded) {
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


}  // namespace foresight::experiments::cli

namespace foresight::experiments {

using namespace cli;

int run_command_line(int argc, char** argv, Plugins& plugins) {
  install_cleanup_handlers();  // temporary files go with SIGTERM and SIGINT
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  try {
    if (argc < 2) throw Usage("missing a command");
    const std::string cmd = argv[1];
    std::vector<std::string> args(argv + 2, argv + argc);
    load_requested_plugins(cmd, args, plugins);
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
