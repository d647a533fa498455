// A plugin that registers a planner under a built-in's name: refused.
#include "experiments/spec/plugin.hpp"

namespace {
void register_duplicate(foresight::experiments::Plugins& p) {
  p.planners.add("astar", "a second astar", {}, [](const foresight::Params&) { return nullptr; });
}
}  // namespace

FORESIGHT_PLUGIN(register_duplicate)
