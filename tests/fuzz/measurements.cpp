// Fuzz target: a measurement CSV through `foresight track` (the reader, then
// a UKF with 3-step predictions over the rows). No estimate may be NaN.
#include <sstream>

#include "experiments/spec/plugins.hpp"
#include "experiments/studies/track.hpp"
#include "fuzz.hpp"

using namespace foresight;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  const experiments::Plugins* plugins = &fuzz::builtin_plugins();
  const std::string file = fuzz::write_file("m.csv", reinterpret_cast<const char*>(data), size);
  fuzz::expect_input_error_or_success([&] {
    const auto mf = experiments::read_measurements(file);
    for (size_t i = 1; i < mf.rows.size(); ++i)
      if (!(mf.rows[i].t >= mf.rows[i - 1].t)) std::abort();
  });
  for (const char* estimator : {"ukf", "pf"}) {
    fuzz::expect_input_error_or_success([&] {
      experiments::TrackOptions o;
      o.estimator = estimator;
      o.measurements = file;
      o.predict = 3;
      o.has_sensor = true;  // used only by range-bearing files
      if (o.estimator == "pf") o.sets = {"particles=50"};
      std::ostringstream out, log;
      experiments::run_track(o, *plugins, out, log);
      std::istringstream lines(out.str());
      std::string line, cell;
      std::getline(lines, line);  // the header
      while (std::getline(lines, line)) {
        std::istringstream cells(line);
        for (int c = 0; std::getline(cells, cell, ','); ++c)  // column 1 is the id, as written
          if (c != 1 && (cell.find("nan") != std::string::npos || cell.find("inf") != std::string::npos))
            std::abort();
      }
    });
  }
  return 0;
}
