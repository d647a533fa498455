// The commands on recorded trials and figures: replay, report, render, plot (cli/commands.hpp).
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
  const std::string dir = dir_argument(vm);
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
  (void)dir_argument(vm);  // said before a missing --out, as every command on a directory does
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
  const std::string dir = dir_argument(vm);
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


}  // namespace foresight::experiments::cli
