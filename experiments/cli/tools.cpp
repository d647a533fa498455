#include "experiments/cli/tools.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <boost/program_options.hpp>

#include "core/error.hpp"
#include "core/forecast.hpp"
#include "core/timer.hpp"
#include "worlds/map_file.hpp"
#include "experiments/cli/options.hpp"

namespace po = boost::program_options;
namespace fs = std::filesystem;

namespace foresight::experiments {

namespace {

constexpr size_t kMaxListed = 10;  // mismatches printed

Cell parse_cell(const std::string& text, const char* option) {
  int x = 0, y = 0;
  char c = 0;
  std::istringstream in(text);
  if (!(in >> x >> c >> y) || c != ',' || !(in >> std::ws).eof())
    throw InputError(option, "expected X,Y (two integers), got '" + text + "'");
  return {x, y};
}

std::string fmt(double v, int prec = 6) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

std::string cell_text(Cell c) {
  return "(" + std::to_string(c.x) + "," + std::to_string(c.y) + ")";
}

po::variables_map parse(const std::vector<std::string>& args, const po::options_description& opts,
                        const po::positional_options_description& pos) {
  return parse_options(args, opts, pos);
}

std::vector<std::string> sets_of(const po::variables_map& vm) {
  return vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
}

}  // namespace

Grid read_map_file(const std::string& file, Connectivity conn) {
  const std::string ext = fs::path(file).extension().string();
  if (ext == ".yaml" || ext == ".yml")
    return worlds::read_ros_map(file, worlds::Uncertain::blocked, conn).grid;
  return worlds::read_movingai_map(file, conn);
}

json planner_spec(const Plugins& plugins, const std::string& name,
                  const std::vector<std::string>& sets) {
  json obj = {{"type", name}};
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError("--set " + s, "expected key=value");
    const std::string key = s.substr(0, eq), text = s.substr(eq + 1);
    try {
      obj[key] = json::parse(text);
    } catch (const json::parse_error&) {
      obj[key] = text;
    }
  }
  return resolve_plugin("planner", obj, Location{"--planner", ""}, plugins.lookup());
}

ScenReport run_scenario(const Plugins& plugins, const std::string& scen_file,
                        const json& planner_json, const std::string& map_override, size_t every) {
  const worlds::Scenario sc = worlds::read_scenario(scen_file);
  ScenReport rep;
  rep.scen = scen_file;
  rep.planner = planner_json.at("type").get<std::string>();
  rep.map = map_override.empty() ? worlds::find_scenario_map(scen_file, sc.queries.front().map)
                                 : map_override;
  const Grid grid = worlds::read_movingai_map(rep.map, Connectivity::eight);
  rep.width = grid.width();
  rep.height = grid.height();
  for (const auto& q : sc.queries) {
    if (q.map != sc.queries.front().map)
      throw InputError(scen_file + ":" + std::to_string(q.line),
                       "the query names the map '" + q.map + "', the first query '" +
                           sc.queries.front().map + "'");
    if (q.width != grid.width() || q.height != grid.height())
      throw InputError(scen_file + ":" + std::to_string(q.line),
                       "the query's map is " + std::to_string(q.width) + "x" +
                           std::to_string(q.height) + ", " + rep.map + " is " +
                           std::to_string(grid.width()) + "x" + std::to_string(grid.height()));
  }
  auto planner = plugins.planners.make(planner_json);
  Forecast none;
  none.reset(0, 0, 0);
  planners::RiskMap risk;
  risk.reset(grid, 1, &none);
  {
    Stopwatch prep;
    planner->prepare(risk);
    rep.prepare_seconds = prep.elapsed_ms() / 1000.0;
  }
  planners::PlanResult res;
  const planners::Termination unlimited{};
  if (every == 0) every = 1;
  for (size_t k = 0; k < sc.queries.size(); k += every) {
    const auto& q = sc.queries[k];
    Stopwatch clock;
    planner->solve({q.start, q.goal, 0}, risk, unlimited, res);
    rep.seconds += clock.elapsed_ms() / 1000.0;
    ++rep.queries;
    rep.expansions += res.stats.expansions;
    const bool ok =
        res.status == planners::PlanStatus::found && std::abs(res.cost - q.optimal) <= q.tolerance;
    if (!ok) {
      ++rep.mismatches;
      if (rep.first.size() < kMaxListed)
        rep.first.push_back(
            {q.line, q.start, q.goal, q.optimal, res.cost, planners::status_name(res.status)});
    }
  }
  return rep;
}

po::options_description plan_options() {
  po::options_description opts("foresight plan");
  opts.add_options()("help,h", "this help")("map", po::value<std::string>(),
                                            "map file: MovingAI .map, or ROS map_server .yaml")(
      "start", po::value<std::string>(), "start cell X,Y (x column, y row from the top)")(
      "goal", po::value<std::string>(), "goal cell X,Y")(
      "planner", po::value<std::string>()->default_value("astar"), "a registered planner")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "planner parameter key=value (repeatable)")(
      "connectivity", po::value<int>()->default_value(8), "4 or 8 (diagonals never cut corners)")(
      "json", "machine-readable output");
  return opts;
}

int cmd_plan(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = plan_options();
  const auto vm = parse(args, opts, {});
  if (vm.count("help")) {
    print_help(std::cout, opts, {});
    return 0;
  }
  for (const char* k : {"map", "start", "goal"})
    if (!vm.count(k)) throw InputError("foresight plan", std::string("missing --") + k);
  const int conn = vm["connectivity"].as<int>();
  if (conn != 4 && conn != 8) throw InputError("--connectivity", "expected 4 or 8");
  const Cell start = parse_cell(vm["start"].as<std::string>(), "--start");
  const Cell goal = parse_cell(vm["goal"].as<std::string>(), "--goal");
  const json pj = planner_spec(plugins, vm["planner"].as<std::string>(), sets_of(vm));
  const std::string file = vm["map"].as<std::string>();
  const Grid grid = read_map_file(file, conn == 8 ? Connectivity::eight : Connectivity::four);
  const std::string size = std::to_string(grid.width()) + "x" + std::to_string(grid.height());
  if (!grid.in_bounds(start))
    throw InputError("--start", cell_text(start) + " is outside the " + size + " map");
  if (!grid.in_bounds(goal))
    throw InputError("--goal", cell_text(goal) + " is outside the " + size + " map");

  auto planner = plugins.planners.make(pj);
  Forecast none;
  none.reset(0, 0, 0);
  planners::RiskMap risk;
  risk.reset(grid, 1, &none);
  planners::PlanResult res;
  planner->solve({start, goal, 0}, risk, {}, res);
  const bool found = res.status == planners::PlanStatus::found;

  if (vm.count("json")) {
    json path = json::array();
    for (const auto& s : res.path) path.push_back({s.cell.x, s.cell.y});
    json out = {{"map", file},
                {"width", grid.width()},
                {"height", grid.height()},
                {"connectivity", conn},
                {"planner", pj},
                {"start", {start.x, start.y}},
                {"goal", {goal.x, goal.y}},
                {"status", planners::status_name(res.status)},
                {"cost", found ? json(res.cost) : json(nullptr)},
                {"path", path},
                {"expansions", res.stats.expansions},
                {"generated", res.stats.generated},
                {"time_ms", res.stats.time_ms}};
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << "map: " << file << " (" << size << ", " << conn << "-connected)\n"
            << "planner: " << pj.at("type").get<std::string>() << "\n"
            << "start: " << cell_text(start) << "  goal: " << cell_text(goal) << "\n"
            << "status: " << planners::status_name(res.status) << "\n";
  if (found) {
    std::cout << "cost: " << fmt(res.cost, 10) << "\n"
              << "path (" << res.path.size() << " cells):";
    for (const auto& s : res.path) std::cout << " " << cell_text(s.cell);
    std::cout << "\n";
  }
  std::cout << "expansions: " << res.stats.expansions << "\n"
            << "generated: " << res.stats.generated << "\n"
            << "time_ms: " << fmt(res.stats.time_ms, 4) << "\n";
  return 0;
}

po::options_description scen_options() {
  po::options_description opts("foresight scen");
  opts.add_options()("help,h", "this help")("scen", po::value<std::string>(),
                                            "MovingAI .scen file")(
      "map", po::value<std::string>(), "the map (default: found next to the scenario file)")(
      "planner", po::value<std::string>()->default_value("astar"), "a registered planner")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "planner parameter key=value (repeatable)")("json", "machine-readable output");
  return opts;
}

int cmd_scen(const std::vector<std::string>& args, const Plugins& plugins) {
  const po::options_description opts = scen_options();
  po::positional_options_description pos;
  pos.add("scen", 1);
  const auto vm = parse(args, opts, pos);
  if (vm.count("help")) {
    print_help(std::cout, opts, pos);
    return 0;
  }
  if (!vm.count("scen")) throw InputError("foresight scen", "missing the scenario file");
  const json pj = planner_spec(plugins, vm["planner"].as<std::string>(), sets_of(vm));
  const ScenReport r = run_scenario(plugins, vm["scen"].as<std::string>(), pj,
                                    vm.count("map") ? vm["map"].as<std::string>() : std::string());
  const double qps = r.seconds > 0 ? static_cast<double>(r.queries) / r.seconds : 0.0;
  const double eps = r.seconds > 0 ? static_cast<double>(r.expansions) / r.seconds : 0.0;
  if (vm.count("json")) {
    json list = json::array();
    for (const auto& m : r.first)
      list.push_back({{"line", m.line},
                      {"start", {m.start.x, m.start.y}},
                      {"goal", {m.goal.x, m.goal.y}},
                      {"expected", m.expected},
                      {"cost", m.cost},
                      {"status", m.status}});
    json out = {{"scen", r.scen},
                {"map", r.map},
                {"width", r.width},
                {"height", r.height},
                {"planner", pj},
                {"queries", r.queries},
                {"mismatches", r.mismatches},
                {"expansions", r.expansions},
                {"time_s", r.seconds},
                {"prepare_s", r.prepare_seconds},
                {"queries_per_s", qps},
                {"expansions_per_s", eps},
                {"first_mismatches", list}};
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "scen: " << r.scen << "\n"
              << "map: " << r.map << " (" << r.width << "x" << r.height << ", 8-connected)\n"
              << "planner: " << r.planner << "\n"
              << "queries: " << r.queries << "\n"
              << "mismatches: " << r.mismatches << "\n"
              << "expansions: " << r.expansions << "\n"
              << "time_s: " << fmt(r.seconds, 4) << "\n"
              << "prepare_s: " << fmt(r.prepare_seconds, 4) << "\n"
              << "queries_per_s: " << fmt(qps, 4) << "\n"
              << "expansions_per_s: " << fmt(eps, 4) << "\n";
    for (const auto& m : r.first)
      std::cout << "mismatch: line " << m.line << " " << cell_text(m.start) << " -> "
                << cell_text(m.goal) << ": " << m.status << ", cost " << fmt(m.cost, 10)
                << ", expected " << fmt(m.expected, 10) << "\n";
  }
  return r.mismatches == 0 ? 0 : 1;
}

}  // namespace foresight::experiments
