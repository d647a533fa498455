// The plugin library's one registration function (experiments/spec/plugin.hpp).
#include "experiments/spec/plugin.hpp"

#include "alpha_beta.hpp"
#include "greedy.hpp"
#include "register.hpp"

namespace lab {

void register_plugins(foresight::experiments::Plugins& p) {
  namespace param = foresight::param;
  p.estimators.add("alpha_beta", "alpha-beta tracker bank (fixed-gain constant velocity; examples/plugin)",
                   {param::number("alpha", 0.5, 0.01, 1.0, "position gain"),
                    param::number("beta", 0.1, 0.001, 1.0, "velocity gain")},
                   [](const foresight::Params& q) { return std::make_unique<AlphaBeta>(q.number("alpha"), q.number("beta")); });
  p.planners.add("greedy", "greedy best-first search: fast, not optimal (examples/plugin)", {},
                 [](const foresight::Params&) { return std::make_unique<Greedy>(); });
}

}  // namespace lab

FORESIGHT_PLUGIN(lab::register_plugins)
