// Sampling-based planners from OMPL 1.5 (Şucan, Moll & Kavraki, "The Open
// Motion Planning Library", IEEE RAM 19(4), 2012; doi:10.1109/MRA.2012.2205651)
// on the grid, with dynamic obstacles checked by FCL (Pan, Chitta & Manocha,
// ICRA 2012; doi:10.1109/ICRA.2012.6225337). Registered as planner `ompl`.
//
// Algorithms (`algorithm`): RRT (LaValle 1998), RRTstar (Karaman & Frazzoli,
// IJRR 30(7), 2011), RRTConnect (Kuffner & LaValle, ICRA 2000), PRM (Kavraki
// et al., IEEE TRA 12(4), 1996). OMPL's own parameters are set by name with
// `params`, a string "name=value,name=value" (e.g. "range=5,goal_bias=0.05");
// an unknown algorithm, an unknown OMPL parameter name or a value OMPL
// refuses is an InputError at the `params` pointer, raised when the
// experiment is resolved (`foresight validate`), before any trial runs.
//
// State space: RealVectorStateSpace(2) over [-0.5, W - 0.5] x [-0.5, H - 0.5]
// (cell centres are the integers, core/grid.hpp). Validity is a property of
// the cell a state lies in, because the path is executed on the grid: a cell
// is valid when it is inside the grid, not a static obstacle, and its centre
// is outside every predicted disc. The robot is a disc of `robot_radius`
// cells centred on the cell centre (0 = a point). The robot's own start cell
// is exempt from the dynamic test (it is there already), as A* does.
//  - Static cells: a grid lookup, O(1) and exact for square cells; an FCL box
//    per blocked cell would be slower and answer the same question.
//  - Dynamic obstacles: for every tracked obstacle i and every forecast tick
//    k = 0..H (RiskMap::forecast(); H is set by the method's risk model, so
//    `snapshot` gives the current estimates only and `swept` the whole
//    horizon), a disc centred on the predicted mean with radius
//    obstacle_radius + sqrt(gamma * lambda_max(C)), lambda_max the largest
//    eigenvalue of the 2x2 covariance (cells^2) and gamma the risk model's
//    own gate (RiskMap::gate(): chi2_quantile(gate_probability, 2) of swept,
//    arrival_time, timed), or chi2_quantile(gate_probability, 2) of this
//    planner when it sets one, or that of 0.95 when neither does (snapshot,
//    the probability models), capped at max_radius. Discs
//    are FCL spheres in the plane z = 0 (sphere-sphere is closed form;
//    FCL's cylinder-cylinder goes through GJK) held by an FCL
//    DynamicAABBTreeCollisionManager; objects and geometries are reused and
//    only moved, resized and refitted at each solve. The answer per cell is
//    cached for the solve (generation stamps, no clearing).
//  - Motions: exact. A segment is valid when every cell it passes through is
//    valid (a grid traversal in the manner of Amanatides & Woo, Eurographics
//    1987); a segment through a cell corner touches all four cells there, so
//    no motion slips between two diagonal blocked cells.
//
// Execution on the grid: the continuous solution is (optionally) shortened
// by a deterministic greedy shortcut (`simplify`), then rasterised: the
// cells every segment passes through, in order, form a 4-connected chain of
// valid cells (at a corner the x-neighbour is taken; both were checked).
// Loops are cut; on an 8-connected grid a pair of straight moves turning a
// corner becomes one diagonal when both orthogonal cells are valid (so a
// diagonal never cuts a corner). Steps are one tick apart, from t0. cost is
// the grid path's length (1 straight, sqrt 2 diagonal). Every returned cell
// is valid by construction, so the conversion never fails.
//
// Time-aware variant ("timed": true): a CompoundStateSpace of
// RealVectorStateSpace(2) and a time space (ticks after t0, over
// [0, time_window]). A state is valid when its cell is valid at tick
// floor(t) (one FCL manager per forecast tick; beyond the horizon the last
// tick). A custom MotionValidator rejects motions backwards in time or
// faster than `speed` (L1, cells per tick) and checks each cell passed
// through at every tick it is occupied plus one (grid lag, swaps). The goal
// is the goal cell at any time (a GoalSampleableRegion). Samples are drawn
// only where and when they can be reached from the start and still reach
// the goal in the window (static grid distances, a BFS each per call). The
// trajectory is scheduled on the grid one 4-neighbour move per tick,
// waiting until the trajectory has entered the next cell; every (cell,
// tick) is then checked again with the swap rule, and a schedule that
// fails is limit_reached, never a path. PRM is refused (its undirected
// roadmap could run backwards in time).
//
// Statuses: found; invalid_start / invalid_goal (outside the grid or a
// static cell); no_path when the goal is unreachable on the static grid
// (connected components of free cells, recomputed only when the grid's
// contents change) or, untimed, when the goal cell is inside a predicted disc;
// limit_reached when OMPL ran out of iterations or time (a sampling planner
// cannot prove that no path exists), for approximate solutions, and for an
// exception inside OMPL (caught here: failure is a status).
//
// Work bounds: stats.expansions counts evaluations of the termination
// condition, i.e. the planner's iterations (PRM also polls it from its
// solution thread). A solve stops at the first of: max_iterations, the
// episode's expansion limit, time_limit_ms, the episode's time limit.
// stats.generated counts motion checks.
//
// Reproducibility: seed(s) fixes the stream; every solve starts from a
// stream derived from (s, request.t0), so a trial's calls, and a repeated
// call, are reproducible whatever the number of worker threads. Our own
// state sampler (Boost.Random on a per-planner engine) replaces OMPL's, and
// the planner's RNG member (goal bias, PRM's bounces) is re-seeded with
// ompl::RNG::setLocalSeed; OMPL's global seed is never used. Not
// reproducible: PRM (it grows its roadmap in timed phases and checks for a
// solution in a second thread), and any run cut by a time limit. OMPL's
// default nearest-neighbour structure (GNAT) draws pivots from its own
// unseeded RNG, but its queries are exact, so only exact distance ties
// could differ.
//
// Parameters (typical values): algorithm (RRTConnect), params (""),
// max_iterations (20000), time_limit_ms (0 = none; 5-50 in experiments),
// simplify (true), gate_probability (0: the risk model's), obstacle_radius (0.5 cells),
// robot_radius (0: a point), max_radius (10 cells), log (false: OMPL quiet),
// timed (false), speed (1 cell per tick), time_window (0 = 2 (W + H) / speed).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "planners/planner.hpp"

namespace foresight::planners {

/// OMPL parameters by name, in the order given.
using OmplParamList = std::vector<std::pair<std::string, std::string>>;

struct OmplSettings {
  std::string algorithm = "RRTConnect";
  OmplParamList params;
  long long max_iterations = 20000;
  double time_limit_ms = 0.0;
  bool simplify = true;
  double gamma = 0.0;  // chi2_quantile(gate_probability, 2); 0: the risk model's (RiskMap::gate)
  double obstacle_radius = 0.5;
  double robot_radius = 0.0;
  double max_radius = 10.0;
  bool log = false;
  bool timed = false;         // plan in (x, y, t)
  double speed = 1.0;         // timed: cells per tick, L1
  long long time_window = 0;  // timed: ticks after t0; 0 = 2 (W + H) / speed
  static OmplSettings from(const Params& p);
};

/// The algorithms the plugin offers.
const std::vector<std::string>& ompl_algorithms();
/// The declarations of the `ompl` plugin.
ParamSpecs ompl_params();
/// ParamCheck of the `ompl` plugin: the OMPL parameter names and values; PRM is not timed.
void check_ompl_params(const json& resolved, const Location& at);
/// Parses "name=value,name=value" (spaces around tokens ignored); throws InputError at `at`.
OmplParamList parse_ompl_params(const std::string& text, const Location& at);

class OmplPlanner final : public Planner {
 public:
  explicit OmplPlanner(OmplSettings s);
  ~OmplPlanner() override;
  PlannerCapabilities capabilities() const override;
  void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
             PlanResult& out) override;
  void clear() override;
  void seed(std::uint64_t s) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace foresight::planners
