// Fuzz target: a results database (any bytes; the seeds are small valid
// databases with 512-byte pages) through what reads a database made
// elsewhere: merge (into a scratch output), the integrity checks, and the
// completeness of its rows. Each either succeeds or throws InputError.
#include <filesystem>

#include "experiments/results/recorder.hpp"
#include "experiments/results/results_io.hpp"
#include "fuzz.hpp"

using namespace foresight;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const std::string in = fuzz::write_file("in.db", reinterpret_cast<const char*>(data), size);
  const std::string out = (fuzz::scratch() / "out.db").string();
  std::error_code ec;
  for (const char* s : {"-wal", "-shm", "-journal"}) std::filesystem::remove(in + s, ec);
  fuzz::expect_input_error_or_success([&] {
    experiments::MergeOptions o;
    o.force = true;
    o.partial = true;
    experiments::merge_databases(out, {in}, o);
    (void)experiments::read_recorded_run(out);
  });
  fuzz::expect_input_error_or_success([&] { (void)experiments::read_trials(in); });
  return 0;
}
