// The command that runs one estimator on a measurement file: track (cli/commands.hpp).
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

po::options_description track_options() {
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

}  // namespace foresight::experiments::cli
