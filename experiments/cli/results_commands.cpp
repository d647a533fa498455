// The commands on results databases: summary, export, baseline (cli/commands.hpp).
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

int cmd_summary(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = dir_options("foresight summary");
  po::variables_map vm;
  if (!parse_dir_command(args, opts, vm)) return 0;
  const fs::path dir = dir_argument(vm);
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
  po::variables_map vm;
  if (!parse_dir_command(args, opts, vm)) return 0;
  const std::string dir = dir_argument(vm);
  if (!vm.count("csv") && !vm.count("csv-calls") && !vm.count("ompl"))
    throw Usage("export needs --csv FILE, --csv-calls FILE or --ompl OUTDIR");
  const std::string db = (fs::path(dir) / "results.db").string();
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


}  // namespace foresight::experiments::cli
