#include "planners/astar.hpp"
#include "planners/dstar_lite.hpp"
#include "planners/jps.hpp"
#include "planners/ompl_planner.hpp"
#include "planners/replan.hpp"
#include "planners/risk_bounded.hpp"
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
  planners.add("risk_bounded",
               "space-time search for the cheapest path whose summed per-step occupancy probability "
               "stays <= bound (Boole; or the product form); labels (cost, risk) with dominance",
               {param::number("bound", 0.05, 0.0, 1.0, "collision-risk budget of the whole path, Delta"),
                param::choice("form", "boole", {"boole", "product"},
                              "sum of p <= bound, or 1 - prod(1 - p) <= bound"),
                wait_param()},
               [](const Params& p) {
                 return std::make_unique<RiskBounded>(
                     p.number("bound"),
                     p.string("form") == "product" ? RiskBounded::Form::product : RiskBounded::Form::boole,
                     p.number("wait_cost"));
               });
  planners.add("dstar_lite",
               "D* Lite on layer 0, repaired between calls (Koenig & Likhachev 2002, Fig. 4)",
               {param::number("restart_fraction", 0.005, 0.0, 1.0,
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
  timed.push_back(param::choice("beyond", "snapshot", {"last", "snapshot", "free"},
                                "beyond the horizon: the last forecast layer or the current estimates "
                                "(both for good, they may seal the map), or static cells only"));
  risks.add("timed",
            "layer k = the gates of tick t0+k, for planners that wait (space-time A*, SIPP)", timed,
            [](const Params& p) { return std::make_unique<TimedRisk>(p); });

  // Probability models (planners/risk_models.hpp).
  auto probability_params = [](ParamSpecs extra) {
    ParamSpecs p = {
        param::integer("horizon", 10, 0, 10000, "forecast ticks used, H"),
        param::number("truncation", 1e-4, 1e-12, 0.1,
                      "occupancy mass a cell may miss by stamping each Gaussian over m +- r sigma only"),
        param::number("extent", 0.0, 0.0, 100.0, "obstacle half-width, cells (0: a point)"),
        param::choice("beyond", "free", {"free", "snapshot", "last", "decay"},
                      "beyond the horizon: free; current probabilities once; the last layer for "
                      "beyond_ticks; decay to the static prior over beyond_ticks"),
        param::integer("beyond_ticks", 10, 1, 1000, "ticks of 'last' or 'decay' beyond the horizon"),
    };
    p.insert(p.end(), extra.begin(), extra.end());
    return p;
  };
  risks.add("chance",
            "occupancy probability per cell and tick from the forecast; cells with p > epsilon are "
            "blocked (per-cell chance constraint)",
            probability_params({param::number("epsilon", 0.05, 0.0, 1.0,
                                              "largest occupancy probability of a cell entered")}),
            [](const Params& p) {
              return std::make_unique<ProbabilityRisk>(p, ProbabilityRisk::Use::chance);
            });
  risks.add("risk_cost",
            "occupancy probability per cell and tick; planners add lambda * -log(1 - p) (or lambda * "
            "p) per tick in a cell to the path length",
            probability_params({param::number("lambda", 10.0, 0.0, 1e6, "cost of a certain collision, cells"),
                                param::choice("form", "log", {"log", "linear"},
                                              "-log(1 - p) (log P(no collision)) or p (expected collisions)")}),
            [](const Params& p) {
              return std::make_unique<ProbabilityRisk>(p, ProbabilityRisk::Use::cost);
            });

  risks.add("chance_cost",
            "both: cells with p > epsilon are blocked, and planners add lambda * -log(1 - p) (or "
            "lambda * p) per tick in the cells left",
            probability_params({param::number("epsilon", 0.05, 0.0, 1.0,
                                              "largest occupancy probability of a cell entered"),
                                param::number("lambda", 10.0, 0.0, 1e6, "cost of a certain collision, cells"),
                                param::choice("form", "log", {"log", "linear"},
                                              "-log(1 - p) (log P(no collision)) or p (expected collisions)")}),
            [](const Params& p) {
              return std::make_unique<ProbabilityRisk>(p, ProbabilityRisk::Use::chance_cost);
            });

  policies.add("every_tick", "plan at every tick", {},
               [](const Params&) { return std::make_unique<EveryTick>(); });
  policies.add("on_conflict", "plan when the next cells of the plan are predicted blocked",
               {param::integer("lookahead", 3, 1, 10000, "cells of the plan checked ahead")},
               [](const Params& p) { return std::make_unique<OnConflict>(int(p.integer("lookahead"))); });
}

}  // namespace foresight::planners
