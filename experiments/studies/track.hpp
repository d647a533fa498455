// `foresight track`: a filter over recorded measurements (docs/experiments.md,
// docs/track.md).
//
// Input CSV with a header naming the columns t,id,x,y (positions) or
// t,id,range,bearing (from a sensor at --sensor X,Y), in any order, other
// columns ignored; rows sorted by t (seconds). One track of the estimator
// per id (any registered estimator, through estimators::make_track: the
// filters step any dt exactly; an estimator without a track of its own runs
// as a bank ticking by --dt or the file's shortest sampling interval),
// started at the id's first row, then predicted by the time since the id's
// previous row and updated. Track i draws from the stream
// derive_seed(--seed, 0, i, "track"). Output CSV, one row per
// input row: t,id,x,y,vx,vy,var_x,var_y (vx, vy empty for an estimator that
// reports positions only) and, with --predict K, x1,y1..xK,yK,
// the predicted mean positions k dt ahead (dt = --dt, or the id's last
// sampling interval; empty before an id has one).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/grid.hpp"
#include "experiments/spec/plugins.hpp"

namespace foresight::experiments {

struct TrackOptions {
  std::string estimator;
  std::string measurements;       // the CSV file
  std::vector<std::string> sets;  // k=v estimator parameters
  int predict = 0;
  double dt = 0.0;  // 0: each id's last sampling interval
  bool has_sensor = false;
  Vec2 sensor = Vec2::Zero();
  std::uint64_t seed = 1;  // the tracks' random streams (particle filters)
};

/// One measurement row.
struct MeasurementRow {
  int line = 0;
  double t = 0.0;
  std::string id;
  Vec2 z = Vec2::Zero();  // (x, y) or (range, bearing)
};

struct MeasurementFile {
  int header_line = 0;
  bool range_bearing = false;
  std::vector<MeasurementRow> rows;
};

/// Reads and checks a whole measurement CSV. Throws InputError at FILE:LINE.
MeasurementFile read_measurements(const std::string& file);

/// Runs the command; writes the estimates to `out` and a one-line summary to
/// `log`. Everything is checked before the first line is written. Throws InputError.
void run_track(const TrackOptions& o, const Plugins& plugins, std::ostream& out, std::ostream& log);

}  // namespace foresight::experiments
