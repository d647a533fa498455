// Single-query tools of the command line (docs/experiments.md, docs/maps.md):
//
//   foresight plan --map FILE --start X,Y --goal X,Y [--planner NAME] [--set k=v]...
//                  [--connectivity 4|8] [--json]
//   foresight scen FILE.scen [--map FILE] [--planner NAME] [--set k=v]... [--json]
//
// `plan` runs one query on a map file (MovingAI .map, or ROS map_server
// .yaml/.yml) and prints the status, path cost, path, expansions and time.
// `scen` runs every query of a MovingAI scenario with 8-connectivity and no
// corner cutting (straight 1, diagonal sqrt 2) on a static map, and compares
// each cost with the file's optimal length within the tolerance of its
// printed precision (worlds/map_file.hpp, Scenario). Planners come from the
// registry by name, with default parameters unless --set says otherwise;
// one planner instance serves all queries, so search memory is reused.
#pragma once

#include <string>
#include <vector>

#include <boost/program_options/options_description.hpp>

#include "experiments/spec/plugins.hpp"

namespace foresight::experiments {

/// A map file by its extension: .yaml/.yml is ROS map_server, anything else MovingAI.
Grid read_map_file(const std::string& file, Connectivity conn);

/// A planner object {"type": NAME, ...} from a name and `k=v` settings
/// (a value is JSON, or a bare string), resolved against the registry.
json planner_spec(const Plugins& plugins, const std::string& name,
                  const std::vector<std::string>& sets);

struct ScenMismatch {
  int line = 0;
  Cell start, goal;
  double expected = 0.0, cost = 0.0;
  std::string status;
};

struct ScenReport {
  std::string scen, map, planner;
  int width = 0, height = 0;
  long long queries = 0;     // queries run
  long long mismatches = 0;  // not found, or |cost - optimal| > tolerance
  long long expansions = 0;
  double seconds = 0.0;             // wall clock of all solve() calls
  double prepare_seconds = 0.0;     // wall clock of Planner::prepare (JPS+'s tables), untimed above
  std::vector<ScenMismatch> first;  // the first few mismatches
};

/// Runs the queries of a scenario (every `every`-th one, starting with the
/// first) with `planner` (a resolved planner object). `map` overrides the
/// map found next to the scenario. Throws InputError for bad files, and
/// for a query naming another map than the first or sized unlike the map.
ScenReport run_scenario(const Plugins& plugins, const std::string& scen_file, const json& planner,
                        const std::string& map = {}, size_t every = 1);

/// The commands; `args` are the words after the command's name. They return
/// the exit status (scen: 1 when a query mismatches) and throw InputError or
/// boost::program_options errors for bad input.
int cmd_plan(const std::vector<std::string>& args, const Plugins& plugins);
/// Their option tables (for help and shell completion).
boost::program_options::options_description plan_options();
boost::program_options::options_description scen_options();
int cmd_scen(const std::vector<std::string>& args, const Plugins& plugins);

}  // namespace foresight::experiments
