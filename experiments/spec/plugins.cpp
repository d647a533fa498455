#include "experiments/spec/plugins.hpp"

namespace foresight::experiments {

void register_builtin(Plugins& p) {
  worlds::register_plugins(p.worlds, p.motions, p.sensors);
  estimators::register_plugins(p.estimators);
  planners::register_plugins(p.planners, p.risks, p.policies);
}

}  // namespace foresight::experiments
