// Registers the example's plugins (alpha_beta, greedy) into a Plugins: the
// plugin library calls it when loaded, the example's tests call it directly.
#pragma once

#include "experiments/spec/plugins.hpp"

namespace lab {

void register_plugins(foresight::experiments::Plugins& p);

}  // namespace lab
