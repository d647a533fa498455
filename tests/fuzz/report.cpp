// Fuzz target: a results directory for `foresight report`: the input up to
// its first NUL byte is summary.json, the rest one recorded episode (stored
// compressed in results.db as `run --record` stores it). make_report either
// writes a page or throws InputError.
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>

#include "experiments/episode/episode.hpp"
#include "experiments/report/report.hpp"
#include "experiments/results/episode_store.hpp"
#include "fuzz.hpp"

using namespace foresight;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const char* bytes = reinterpret_cast<const char*>(data);
  const char* nul = std::find(bytes, bytes + size, '\0');
  const auto dir = fuzz::scratch() / "report";
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(dir);
  fuzz::write_file("report/summary.json", bytes, static_cast<size_t>(nul - bytes));
  if (nul != bytes + size) {
    const std::string db = (dir / "results.db").string();
    sqlite3* h = nullptr;
    sqlite3_open(db.c_str(), &h);
    sqlite3_close(h);
    experiments::store_episode(db, {0, 0, 0}, std::string(nul + 1, bytes + size));
  }
  fuzz::expect_input_error_or_success([&] { (void)experiments::make_report(dir.string(), {}, nullptr); });
  return 0;
}
