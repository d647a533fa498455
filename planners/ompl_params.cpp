// The `ompl` plugin's parameters: declarations, the "name=value,..." list of
// OMPL's own parameters and its check against the algorithm (at validate
// time), and the settings of one planner (planners/ompl_planner.hpp).
#include "planners/ompl_planner.hpp"

#include <exception>
#include <memory>
#include <string>
#include <vector>

#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/util/Console.h>

#include "core/chi2.hpp"
#include "core/error.hpp"
#include "planners/ompl_algorithms.hpp"

namespace ob = ompl::base;

namespace foresight::planners {

using ompl_detail::make_ompl_planner;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

}  // namespace

// --- Settings and validation ---------------------------------------------------

const std::vector<std::string>& ompl_algorithms() {
  static const std::vector<std::string> a = {"RRT", "RRTstar", "RRTConnect", "PRM"};
  return a;
}

ParamSpecs ompl_params() {
  return {
      param::choice("algorithm", "RRTConnect", ompl_algorithms(), "the OMPL geometric planner"),
      param::string("params", "",
                    "OMPL parameters by name, \"name=value,...\" (e.g. \"range=5,goal_bias=0.05\")"),
      param::integer("max_iterations", 20000, 1, 1e12,
                     "planner iterations per call (termination-condition checks)"),
      param::number("time_limit_ms", 0.0, 0.0, 1e9,
                    "wall clock per call, ms; 0 = none (the episode's limits apply too)"),
      param::boolean("simplify", true, "shorten the continuous path (greedy, deterministic) first"),
      param::number("gate_probability", 0.95, 1e-6, 1.0 - 1e-12,
                    "probability inside a predicted disc (chi-square, 2 dof)"),
      param::number("obstacle_radius", 0.5, 0.0, 100.0, "obstacle disc radius before growth, cells"),
      param::number("robot_radius", 0.0, 0.0, 100.0, "robot disc radius, cells (0: a point)"),
      param::number("max_radius", 10.0, 0.0, 1000.0, "largest predicted disc radius, cells"),
      param::boolean("log", false, "let OMPL print its messages (a process-wide setting)"),
      param::boolean("timed", false,
                     "plan in (x, y, t): time only forward, the forecast's discs at each tick, waits"),
      param::number("speed", 1.0, 0.05, 1.0,
                    "timed: speed limit, cells per tick (L1: |dx| + |dy| <= speed * dt)"),
      param::integer("time_window", 0, 0, 1e7, "timed: ticks after t0 the plan may use; 0 = 2 (W + H) / speed"),
  };
}

OmplParamList parse_ompl_params(const std::string& text, const Location& at) {
  OmplParamList out;
  size_t from = 0;
  while (from <= text.size()) {
    size_t to = text.find(',', from);
    if (to == std::string::npos) to = text.size();
    const std::string item = trim(text.substr(from, to - from));
    from = to + 1;
    if (item.empty()) {
      if (to == text.size()) break;
      input_error(at, "empty entry in OMPL parameters \"" + text + "\"; expected name=value,...");
    }
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      input_error(at, "OMPL parameter \"" + item + "\" is not name=value");
    const std::string name = trim(item.substr(0, eq)), value = trim(item.substr(eq + 1));
    if (name.empty() || value.empty())
      input_error(at, "OMPL parameter \"" + item + "\" is not name=value");
    out.emplace_back(name, value);
  }
  return out;
}

void check_ompl_params(const json& resolved, const Location& at) {
  if (resolved.at("timed").get<bool>() && resolved.at("algorithm").get<std::string>() == "PRM")
    input_error(at.child("algorithm"),
                "PRM cannot plan with \"timed\": its undirected roadmap could run backwards in time");
  const Location here = at.child("params");
  const OmplParamList list = parse_ompl_params(resolved.at("params").get<std::string>(), here);
  if (list.empty()) return;
  const std::string algorithm = resolved.at("algorithm").get<std::string>();
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  space->setBounds(0.0, 1.0);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  const ob::PlannerPtr planner = make_ompl_planner(algorithm, si, nullptr);
  std::vector<std::string> names;
  planner->params().getParamNames(names);
  for (const auto& [name, value] : list) {
    if (!planner->params().hasParam(name)) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      const std::string hint = nearest(name, names);
      input_error(here, "unknown OMPL parameter '" + name + "' of " + algorithm +
                            (hint.empty() ? "" : " (did you mean '" + hint + "'?)") + "; known: " + known);
    }
    bool ok = false;
    try {
      ok = planner->params().setParam(name, value);
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) input_error(here, "OMPL refuses " + name + " = \"" + value + "\" for " + algorithm);
  }
}

OmplSettings OmplSettings::from(const Params& p) {
  OmplSettings s;
  s.algorithm = p.string("algorithm");
  s.params = parse_ompl_params(p.string("params"), {});
  s.max_iterations = p.integer("max_iterations");
  s.time_limit_ms = p.number("time_limit_ms");
  s.simplify = p.boolean("simplify");
  s.gamma = chi2_quantile(p.number("gate_probability"), 2);
  s.obstacle_radius = p.number("obstacle_radius");
  s.robot_radius = p.number("robot_radius");
  s.max_radius = p.number("max_radius");
  s.log = p.boolean("log");
  s.timed = p.boolean("timed");
  s.speed = p.number("speed");
  s.time_window = p.integer("time_window");
  return s;
}

// --- The planner ---------------------------------------------------------------

}  // namespace foresight::planners
