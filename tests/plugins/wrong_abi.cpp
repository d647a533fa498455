// A plugin library built for another foresight: its ABI tag differs, so the
// loader must refuse it before calling its registration function.
#include <cstdlib>

#include "experiments/spec/plugins.hpp"

extern "C" __attribute__((visibility("default"))) const char* foresight_plugin_abi_v1() {
  return "foresight-plugin 0; foresight 0.0.1; cxx11-abi 1; eigen-align 16";
}
extern "C" __attribute__((visibility("default"))) void foresight_plugin_register_v1(foresight::experiments::Plugins&) {
  std::abort();  // never called
}
