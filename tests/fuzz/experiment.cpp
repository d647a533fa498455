// Fuzz target: an experiment file through `foresight validate` (every
// problem) and `foresight run`'s checks (load_experiment + check_runnable).
#include "experiments/spec/plugins.hpp"
#include "experiments/spec/spec.hpp"
#include "fuzz.hpp"

using namespace foresight;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const experiments::Plugins* plugins = &fuzz::builtin_plugins();
  const std::string file = fuzz::write_file("experiment.json", reinterpret_cast<const char*>(data), size);
  fuzz::expect_input_error_or_success([&] { (void)experiments::find_problems(file, {}, *plugins); });
  fuzz::expect_input_error_or_success([&] {
    const auto spec = experiments::load_experiment(file, {}, *plugins);
    experiments::check_runnable(spec, *plugins);
  });
  return 0;
}
