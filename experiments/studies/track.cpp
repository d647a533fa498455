#include "experiments/studies/track.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <ostream>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/input.hpp"
#include "core/random.hpp"
#include "estimators/estimator.hpp"
#include "experiments/spec/spec.hpp"

namespace foresight::experiments {

namespace {

std::string trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return std::string(s.substr(b, e - b));
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  size_t b = 0;
  for (;;) {
    const size_t c = line.find(',', b);
    out.push_back(trim(std::string_view(line).substr(b, c == std::string::npos ? c : c - b)));
    if (c == std::string::npos) return out;
    b = c + 1;
  }
}

double number(const std::string& file, int line, const std::string& column, const std::string& s) {
  double v = 0.0;
  const char* end = s.data() + s.size();
  const auto [p, ec] = std::from_chars(s.data(), end, v);
  if (s.empty() || ec != std::errc() || p != end)
    throw InputError(file + ":" + std::to_string(line),
                     "column '" + column + "': '" + s + "' is not a number");
  return v;
}

constexpr double kMaxMagnitude = 1e9;  // of a time or a measurement
constexpr size_t kMaxIds = 1000000;     // distinct ids in one file
constexpr size_t kMaxIdBytes = 256;
constexpr int kMaxPredict = 10000;      // predicted positions per row
constexpr double kMaxDt = 1e6;          // prediction step, s

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

MeasurementFile read_measurements(const std::string& file) {
  // A regular file of at most 256 MiB (a FIFO once hung here), rows of at most 4 KiB.
  std::istringstream in(read_input_file(file, kMaxCsvFileBytes, "measurement file"));
  MeasurementFile mf;
  std::string line;
  int n = 0;
  int ct = -1, cid = -1, ca = -1, cb = -1;
  size_t columns = 0;
  std::map<std::string, std::pair<double, int>> last_of;  // id -> time and line of its last row
  while (std::getline(in, line)) {
    ++n;
    if (line.size() > kMaxCsvLineBytes)
      throw InputError(file + ":" + std::to_string(n), "a row of " + std::to_string(line.size()) +
                                                          " bytes, more than the limit of " +
                                                          std::to_string(kMaxCsvLineBytes));
    if (n == 1 && line.rfind("\xef\xbb\xbf", 0) == 0) line.erase(0, 3);  // a UTF-8 byte order mark
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const auto cells = split(t);
    if (ct < 0) {  // the header
      auto find = [&](const char* name) {
        for (size_t i = 0; i < cells.size(); ++i)
          if (cells[i] == name) return static_cast<int>(i);
        return -1;
      };
      ct = find("t");
      cid = find("id");
      mf.range_bearing = find("range") >= 0 || find("bearing") >= 0;
      ca = find(mf.range_bearing ? "range" : "x");
      cb = find(mf.range_bearing ? "bearing" : "y");
      if (ct < 0 || cid < 0 || ca < 0 || cb < 0) {
        const char* need = mf.range_bearing ? "t,id,range,bearing" : "t,id,x,y";
        std::string missing;
        for (const auto& [c, name] :
             {std::pair{ct, "t"}, std::pair{cid, "id"},
              std::pair{ca, mf.range_bearing ? "range" : "x"},
              std::pair{cb, mf.range_bearing ? "bearing" : "y"}})
          if (c < 0) missing += std::string(missing.empty() ? "" : ", ") + name;
        throw InputError(file + ":" + std::to_string(n), std::string("the header needs the columns ") +
                                                             need + "; missing: " + missing);
      }
      columns = cells.size();
      mf.header_line = n;
      continue;
    }
    const std::string where = file + ":" + std::to_string(n);
    if (cells.size() != columns)
      throw InputError(where, "expected " + std::to_string(columns) + " columns, found " +
                                  std::to_string(cells.size()));
    MeasurementRow r;
    r.line = n;
    r.t = number(file, n, "t", cells[size_t(ct)]);
    if (!std::isfinite(r.t)) throw InputError(where, "column 't': the time must be finite");
    // Beyond 1e9 (as the sensor position's range) the filters' squares overflow.
    if (std::abs(r.t) > kMaxMagnitude)
      throw InputError(where, "column 't': " + fmt(r.t) + " is out of range [-1e9, 1e9]");
    r.id = cells[size_t(cid)];
    if (r.id.empty()) throw InputError(where, "column 'id' is empty");
    if (r.id.size() > kMaxIdBytes)
      throw InputError(where, "column 'id': longer than " + std::to_string(kMaxIdBytes) + " bytes");
    r.z = Vec2(number(file, n, mf.range_bearing ? "range" : "x", cells[size_t(ca)]),
               number(file, n, mf.range_bearing ? "bearing" : "y", cells[size_t(cb)]));
    for (int k = 0; k < 2; ++k)  // nan and inf are dropouts, rejected by the filter
      if (std::isfinite(r.z(k)) && std::abs(r.z(k)) > kMaxMagnitude)
        throw InputError(where, "column '" + std::string(mf.range_bearing ? (k ? "bearing" : "range") : (k ? "y" : "x")) +
                                    "': " + fmt(r.z(k)) + " is out of range [-1e9, 1e9]");
    if (!mf.rows.empty() && r.t < mf.rows.back().t)
      throw InputError(where, "time " + fmt(r.t) + " is before the previous row's " +
                                  fmt(mf.rows.back().t) + " (rows must be sorted by t)");
    // Sorted rows: a repeated (t, id) is the id's previous row.
    auto [prev, first] = last_of.try_emplace(r.id, r.t, r.line);
    if (!first && prev->second.first == r.t)
      throw InputError(where, "id '" + r.id + "' has a second row at t = " + fmt(r.t) + " (line " +
                                  std::to_string(prev->second.second) + ")");
    prev->second = {r.t, r.line};
    if (first && last_of.size() > kMaxIds)
      throw InputError(where, "more than " + std::to_string(kMaxIds) + " ids");
    mf.rows.push_back(std::move(r));
  }
  if (ct < 0) throw InputError(file + ":" + std::to_string(std::max(n, 1)), "no header line");
  return mf;
}

void run_track(const TrackOptions& o, const Plugins& plugins, std::ostream& out, std::ostream& log) {
  if (o.predict < 0) throw InputError("--predict", "expected K >= 0");
  if (o.predict > kMaxPredict)
    throw InputError("--predict", "expected K <= " + std::to_string(kMaxPredict) + ", got " + std::to_string(o.predict));
  // Beyond 1e6 s the predicted positions overflow to inf (--dt 1e308 printed inf).
  if (o.dt < 0.0 || !std::isfinite(o.dt) || o.dt > kMaxDt)
    throw InputError("--dt", "expected a time step in [0, 1e6] s, got " + fmt(o.dt));
  const MeasurementFile mf = read_measurements(o.measurements);
  if (mf.range_bearing && !o.has_sensor)
    throw InputError(o.measurements + ":" + std::to_string(mf.header_line),
                     "range and bearing measurements need --sensor X,Y");

  // The estimator: cv and position (or range_bearing) where it has those keys, unless --set says otherwise.
  json given = {{"type", o.estimator}};
  for (const auto& s : o.sets) {
    const size_t eq = s.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError("--set " + s, "expected key=value");
    const std::string key = s.substr(0, eq), text = s.substr(eq + 1);
    json value = json::parse(text, nullptr, false);
    given[key] = value.is_discarded() ? json(text) : value;
  }
  const PluginInfo* plugin = plugins.estimators.find(o.estimator);
  if (plugin == nullptr) {
    std::string list;
    for (const PluginInfo* p : plugins.estimators.plugins()) list += (list.empty() ? "" : ", ") + p->name;
    throw InputError("--estimator", "unknown estimator '" + o.estimator + "'; registered: " + list);
  }
  auto declares = [&](const char* key) {
    for (const auto& spec : plugin->params)
      if (spec.name == key) return true;
    return false;
  };
  if (!given.contains("motion") && declares("motion")) given["motion"] = "cv";
  if (mf.range_bearing && declares("measurement")) {
    given["measurement"] = "range_bearing";
    given["sensor_x"] = o.sensor.x();
    given["sensor_y"] = o.sensor.y();
  }
  const json resolved =
      resolve_plugin("estimator", given, Location{"--estimator/--set", ""}, plugins.lookup());
  const std::string type = resolved.at("type").get<std::string>();
  // The nominal step (an estimator run as a bank ticks by it): --dt, or the
  // file's shortest sampling interval of one id.
  double nominal = o.dt;
  if (!(nominal > 0.0)) {
    std::map<std::string, double> last;
    for (const auto& r : mf.rows) {
      auto [it, first] = last.try_emplace(r.id, r.t);
      const double step = r.t - it->second;
      if (!first && step > 0.0 && (!(nominal > 0.0) || step < nominal)) nominal = step;
      it->second = r.t;
    }
    if (!(nominal > 0.0)) nominal = 1.0;
  }
  auto build = [&](std::uint64_t seed) {
    estimators::TrackSetup setup;
    setup.dt = nominal;
    setup.seed = seed;
    try {
      auto e = plugins.estimators.make(resolved);
      const bool positions = e->capabilities().position_measurements;
      if (positions == mf.range_bearing)
        throw InputError("--estimator", "'" + type + "' takes " +
                                            (positions ? "positions" : "range and bearing") +
                                            ", the file has " +
                                            (mf.range_bearing ? "range and bearing" : "positions"));
      return estimators::make_track(std::move(e), setup);
    } catch (const InputError& e) {
      // Name the estimator (a cv_bounce without walls, an oracle).
      if (std::string(e.what()).find("--estimator") != std::string::npos) throw;
      throw InputError("--estimator", "'" + type + "' cannot run as a track: " + e.what());
    }
  };
  (void)build(derive_seed(o.seed, 0, 0, "track"));  // refuses what cannot run before any output

  if (type == "pf") {
    std::set<std::string> ids;
    for (const auto& r : mf.rows) ids.insert(r.id);
    const std::string why =
        particle_budget_problem(resolved.at("particles").get<long long>(), static_cast<long long>(ids.size()), "ids");
    if (!why.empty()) throw InputError(o.measurements, why);
  }
  struct Track {
    std::unique_ptr<estimators::Track> f;
    double last_t = 0.0;
    double interval = 0.0;  // the last sampling interval, 0 before there is one
  };
  std::map<std::string, Track> tracks;
  std::ostringstream text;  // written at the end: nothing half-written on a late error
  text << "t,id,x,y,vx,vy,var_x,var_y";
  for (int k = 1; k <= o.predict; ++k) text << ",x" << k << ",y" << k;
  text << "\n";
  std::vector<Vec2> means(static_cast<size_t>(o.predict));
  std::vector<Mat2> covs(static_cast<size_t>(o.predict));
  long long rejected = 0, faults = 0;
  for (const auto& r : mf.rows) {
    Track& tr = tracks[r.id];
    if (!tr.f) tr.f = build(derive_seed(o.seed, 0, tracks.size(), "track"));
    if (!tr.f->started()) {
      if (!r.z.allFinite()) {
        ++rejected;
        continue;  // no estimate yet: no output row
      }
      tr.f->start(r.z);
      tr.last_t = r.t;
    } else {
      const double dt = r.t - tr.last_t;
      if (dt > 0.0) {
        faults += tr.f->predict(dt) == estimators::Outcome::repaired;
        tr.interval = dt;
        tr.last_t = r.t;
      }
      const auto u = tr.f->update(r.z);
      rejected += u == estimators::Outcome::rejected;
      faults += u == estimators::Outcome::repaired;
    }
    const auto e = tr.f->estimate();
    // An estimator that reports positions only leaves the velocity columns empty.
    text << fmt(r.t) << "," << r.id << "," << fmt(e.x(0)) << "," << fmt(e.x(1)) << ","
         << (e.dim >= 4 ? fmt(e.x(2)) : "") << "," << (e.dim >= 4 ? fmt(e.x(3)) : "") << ","
         << fmt(e.P(0, 0)) << "," << fmt(e.P(1, 1));
    const double pdt = o.dt > 0.0 ? o.dt : tr.interval;
    if (o.predict > 0 && pdt > 0.0) {
      tr.f->predict_positions(o.predict, pdt, means.data(), covs.data());
      for (const Vec2& m : means) text << "," << fmt(m.x()) << "," << fmt(m.y());
    } else {
      for (int k = 0; k < o.predict; ++k) text << ",,";
    }
    text << "\n";
  }
  out << text.str();
  std::string models;
  for (const char* k : {"motion", "measurement"})
    if (resolved.contains(k)) models += (models.empty() ? "" : ", ") + resolved.at(k).get<std::string>();
  log << "foresight track: " << mf.rows.size() << " rows, " << tracks.size() << " ids, " << type
      << (models.empty() ? "" : " (" + models + ")") << ", " << rejected
      << " measurements rejected, " << faults << " filter faults\n";
}

}  // namespace foresight::experiments
