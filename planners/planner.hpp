// The planner contract (after OMPL's Planner::solve).
//
// A planner is asked to go from the robot's cell at tick t0 to the goal,
// seeing the world only through a RiskMap, and answers with a status, a path
// of (cell, tick) steps starting at the start cell, and statistics. Work is
// bounded by a Termination (an expansion limit, a time limit, or both);
// tests bound by expansions, never by seconds. Search memory belongs to the
// planner and is reused between calls; clear() forgets search state but not
// settings.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "core/registry.hpp"
#include "planners/risk.hpp"

namespace foresight::planners {

enum class PlanStatus { found, no_path, invalid_start, invalid_goal, limit_reached };
const char* status_name(PlanStatus s);

/// A small value checked inside the search loop. <= 0 means "no limit".
struct Termination {
  long long max_expansions = 0;
  double max_time_ms = 0.0;
};

struct PlanRequest {
  Cell start;
  Cell goal;
  int t0 = 0;
};

struct PathStep {
  Cell cell;
  int tick = 0;
};

struct PlanStats {
  long long expansions = 0;  // nodes taken from the open list and expanded
  long long generated = 0;   // successors pushed to the open list
  double time_ms = 0.0;      // wall clock of solve()
};

struct PlanResult {
  PlanStatus status = PlanStatus::no_path;
  std::vector<PathStep> path;  // path[0] is the start at t0; empty unless found
  double cost = 0.0;           // path length (1 straight, sqrt 2 diagonal), plus
                               // wait_cost per tick waited for planners that wait
                               // (and the risk cost over a risk_cost map)
  double risk = 0.0;           // risk_bounded: the path's collision-risk bound
                               // (planners/risk_bounded.hpp); 0 for the others
  PlanStats stats;
};

/// What a planner can do; the runner refuses combinations that cannot work.
struct PlannerCapabilities {
  bool timed = false;        // reads layers by arrival tick (time-dependent blocking)
  bool needs_timed = false;  // searches in time: refuses an untimed (one-layer) risk model
  bool waits = false;        // may plan wait actions
  bool incremental = false;  // repairs its previous search
  bool anytime = false;
  bool continuous = false;
  // Reads layer k (but the final one) only at cells within Chebyshev
  // distance RiskMap::reach_of(k) = k + 1 of the start: the trial then lets
  // the risk model build each layer only there (RiskMap::set_reach). The
  // grid searches that read layer g at depth g (and a move's target cell one
  // layer early, for the swap check).
  bool reads_within_reach = false;
};

/// The opening the grid planners' solve() share: clears `out` (keeping its
/// capacity) and screens the request. Returns the final status when no search
/// is needed: invalid_start or invalid_goal (outside the grid or on a static
/// cell), or found with the one-step path [start at t0] when start = goal;
/// nullopt when the planner must search.
inline std::optional<PlanStatus> screen_request(const PlanRequest& req, const Grid& grid,
                                                PlanResult& out) {
  out.path.clear();
  out.cost = 0.0;
  out.risk = 0.0;
  out.stats = {};
  if (!grid.in_bounds(req.start) || grid.blocked(req.start)) return PlanStatus::invalid_start;
  if (!grid.in_bounds(req.goal) || grid.blocked(req.goal)) return PlanStatus::invalid_goal;
  if (req.start == req.goal) {
    out.path.push_back({req.start, req.t0});
    return PlanStatus::found;
  }
  return std::nullopt;
}

class Planner {
 public:
  virtual ~Planner() = default;
  virtual PlannerCapabilities capabilities() const = 0;
  /// Plans; fills `out` (its path's capacity is reused). Never throws.
  virtual void solve(const PlanRequest& request, const RiskMap& risk, const Termination& limit,
                     PlanResult& out) = 0;
  virtual void clear() {}
  /// Does now the work that depends only on the map (JPS+'s jump tables), so
  /// that it can be timed apart from the queries; solve() does it itself
  /// when it was not done. Most planners have none.
  virtual void prepare(const RiskMap& /*risk*/) {}
  /// Seeds a randomised planner (trial.cpp derives it from the trial's seed,
  /// stream "planner"); deterministic planners ignore it.
  virtual void seed(std::uint64_t /*s*/) {}
};

/// When to call the planner again (registry kind "replan").
class ReplanPolicy {
 public:
  virtual ~ReplanPolicy() = default;
  /// `remaining` is the current plan from the robot's cell on ([0] = robot);
  /// empty when there is none.
  virtual bool should_replan(const std::vector<PathStep>& remaining, size_t from,
                             const RiskMap& risk) const = 0;
};

/// Registers this folder's planners, risk models and replanning policies.
void register_plugins(Registry<Planner>& planners, Registry<RiskModel>& risks,
                      Registry<ReplanPolicy>& policies);

}  // namespace foresight::planners
