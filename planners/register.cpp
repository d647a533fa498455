#include "planners/astar.hpp"
#include "planners/dstar_lite.hpp"
#include "planners/jps.hpp"
#include "planners/ompl_planner.hpp"
#include "planners/replan.hpp"
#include "planners/risk_models.hpp"
#include "planners/sipp.hpp"
#include "planners/spacetime_astar.hpp"

namespace foresight::planners {

namespace {
ParamSpecs gate_params(int horizon) {
  return {
      param::integer("horizon", horizon, 0, 10000, "forecast ticks used, H"),
      param::number("gate_probability", 0.95, 1e-6, 1.0 - 1e-12,
                    "probability mass inside the Mahalanobis gate (chi-square, 2 dof)"),
      param::integer("max_radius", 10, 0, 1000, "largest gate half-width, cells"),
  };
}
ParamSpec wait_param() {
  return param::number("wait_cost", 1.0, 0.0, 1e6,
                       "cost of one tick of waiting; a move costs its length (1 or sqrt 2)");
}
}  // namespace

void register_plugins(Registry<Planner>& planners, Registry<RiskModel>& risks,
                      Registry<ReplanPolicy>& policies) {
  planners.add("astar", "A* with Manhattan/octile heuristic, ties to larger g (paper 2.1)", {},
               [](const Params&) { return std::make_unique<AStar>(); });
  planners.add("jps",
               "jump point search, block-based jumps, on layer 0; 8-connected, no corner cutting "
               "(Harabor & Grastien 2011, 2014); A* when 4-connected",
               {}, [](const Params&) { return std::make_unique<Jps>(false); });
  planners.add("jps_plus",
               "JPS+: jump distances pre-computed per cell and direction for a map that does not "
               "change (rebuilt when layer 0 changes); A* when 4-connected",
               {}, [](const Params&) { return std::make_unique<Jps>(true); });
  planners.add("spacetime_astar",
               "A* over (cell, tick) with waits; vertex and swap conflicts from timed layers",
               {wait_param()},
               [](const Params& p) { return std::make_unique<SpaceTimeAStar>(p.number("wait_cost")); });
  planners.add("sipp", "Safe Interval Path Planning over timed layers (Phillips & Likhachev 2011)",
               {wait_param()},
               [](const Params& p) { return std::make_unique<Sipp>(p.number("wait_cost")); });
  planners.add("dstar_lite",
               "D* Lite on layer 0, repaired between calls (Koenig & Likhachev 2002, Fig. 4)",
               {param::number("restart_fraction", 0.02, 0.0, 1.0,
                              "search afresh instead of repairing when more than this share of "
                              "the cells changed since the last call")},
               [](const Params& p) { return std::make_unique<DStarLite>(p.number("restart_fraction")); });
  planners.add("ompl",
               "OMPL sampling planner (RRT, RRTstar, RRTConnect, PRM) in the plane or, timed, in "
               "(x, y, t); FCL discs for predicted obstacles; executed as grid moves",
               ompl_params(),
               [](const Params& p) { return std::make_unique<OmplPlanner>(OmplSettings::from(p)); },
               check_ompl_params);

  risks.add("snapshot", "current estimated cells are blocked (the classic A* baseline)", {},
            [](const Params&) { return std::make_unique<SnapshotRisk>(); });
  risks.add("swept", "cells inside a gate of any predicted position over the horizon are blocked",
            gate_params(10), [](const Params& p) { return std::make_unique<SweptRisk>(p); });
  ParamSpecs arrival = gate_params(10);
  arrival.push_back(param::boolean("swap_guard", true,
                                   "layer g also holds tick g-1's gates (avoids swaps)"));
  arrival.push_back(param::choice("beyond", "free", {"free", "last"},
                                  "beyond the horizon: no dynamic obstacles, or the last layer"));
  risks.add("arrival_time",
            "a cell reached after g moves is judged against the forecast at t0+g (paper's UKF-A*)",
            arrival, [](const Params& p) { return std::make_unique<ArrivalTimeRisk>(p); });

  ParamSpecs timed = gate_params(10);
  timed.push_back(param::choice("beyond", "snapshot", {"last", "snapshot"},
                                "beyond the horizon: the last forecast layer, or the current estimates"));
  risks.add("timed",
            "layer k = the gates of tick t0+k, for planners that wait (space-time A*, SIPP)", timed,
            [](const Params& p) { return std::make_unique<TimedRisk>(p); });

  policies.add("every_tick", "plan at every tick", {},
               [](const Params&) { return std::make_unique<EveryTick>(); });
  policies.add("on_conflict", "plan when the next cells of the plan are predicted blocked",
               {param::integer("lookahead", 3, 1, 10000, "cells of the plan checked ahead")},
               [](const Params& p) { return std::make_unique<OnConflict>(int(p.integer("lookahead"))); });
}

}  // namespace foresight::planners
