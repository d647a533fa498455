// The trace hook of the trial runner: what a recorded episode keeps of each
// tick (experiments/episode/episode.hpp has the format). run_trial calls it only
// when it was given a trace, so an unrecorded trial allocates nothing for it.
#pragma once

#include <vector>

#include "core/forecast.hpp"
#include "core/measurement.hpp"
#include "experiments/episode/episode.hpp"
#include "planners/planner.hpp"
#include "worlds/world.hpp"

namespace foresight::experiments {

/// Starts `trace` afresh for `world` with forecast layers 0..horizon.
void trace_begin(EpisodeTrace& trace, const worlds::World& world, int horizon);

/// One tick, as the robot saw it before moving: the truth, the measurements,
/// the current estimates, the dynamic cells the risk map blocks (with their
/// first blocking layer) and, when it replanned, the planner's status and
/// the plan followed from the robot's cell on (current[at..]).
void trace_tick(EpisodeTrace& trace, int tick, Cell robot, const worlds::World& world,
                const std::vector<Measurement>& z, const Forecast& forecast,
                const planners::RiskMap& risk_map, bool replanned, const planners::PlanResult& plan,
                const std::vector<planners::PathStep>& current, size_t at);

/// After the last move: the robot and the true obstacles only.
void trace_end(EpisodeTrace& trace, int ticks, Cell robot, const worlds::World& world);

}  // namespace foresight::experiments
