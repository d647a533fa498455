#include "experiments/version.hpp"

#include "foresight_version.hpp"

namespace foresight::experiments {

std::string version_string() { return FORESIGHT_VERSION; }

}  // namespace foresight::experiments
