// Calibration of a plan's risk against the truth (issue: risk that means
// what it says).
//
// A plan found at tick t0 is checked against the true future of the
// obstacles over its forecast window, ticks t0 + 1 .. t0 + H (H the risk
// model's horizon): it "collides" when, had the robot followed it, some step
// a -> b (a wait when a == b) at tick t would have met an obstacle by the
// executor's rule (experiments/episode/executor.hpp: b == d_i, or a == d_i
// and b == c_i). The obstacles do not react to the robot, so this
// counterfactual is exact. Its predicted counterpart is the plan's risk by
// Boole's bound over the same steps, sum_t p(b_t, t - t0), read from the
// risk map's probability layers (NaN on a map without them).
//
// The runner checks a plan only when its window does not overlap the
// previous checked one (a check at t0, the next at t0 + H + 1 or later), so
// that the checks of a trial are nearly independent Bernoulli draws; the
// realised frequency hits / checks then carries a Wilson interval
// (experiments/analysis/summary.hpp) to set against the requested bound.
#pragma once

#include <vector>

#include "core/measurement.hpp"
#include "planners/planner.hpp"

namespace foresight::experiments {

/// The robot's cell at tick t on `path` (its steps' ticks ascending; the last
/// cell once the path has ended, the first before it starts).
Cell cell_at(const std::vector<planners::PathStep>& path, int t);

/// Whether following `path` from tick truth.t0 would have collided with the
/// true obstacles within truth.horizon ticks (or until the path reaches its
/// end, the goal, where the trial ends).
bool plan_collides(const std::vector<planners::PathStep>& path, const TruthWindow& truth);

/// Boole's bound on the path's collision probability over ticks t0 + 1 ..
/// t0 + horizon: the summed occupancy probability of its cells (NaN when
/// `risk` has no probability layers).
double plan_risk(const std::vector<planners::PathStep>& path, const planners::RiskMap& risk, int t0,
                 int horizon);

}  // namespace foresight::experiments
