#include "worlds/replay.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include <boost/random/uniform_int_distribution.hpp>

#include "core/error.hpp"
#include "core/input.hpp"

namespace foresight::worlds {

PedestrianRecording read_pedestrian_recording(const std::string& file, int frame_step) {
  // A regular file of bounded size (no FIFO, device or directory; core/input.hpp).
  std::istringstream in(read_input_file(file, kMaxCsvFileBytes, "scene file"));
  struct Row {
    double frame;
    Vec2 p;
    int line;
  };
  std::map<std::string, std::vector<Row>> by_id;  // rows per id, in file order
  std::string line;
  int n = 0;
  double first = std::numeric_limits<double>::infinity();
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::istringstream is(line);
    double frame, x, y;
    std::string id, extra;
    if (!(is >> frame >> id >> x >> y) || (is >> extra) || !std::isfinite(frame) ||
        !std::isfinite(x) || !std::isfinite(y))
      throw InputError(file + ":" + std::to_string(n), "expected 'frame id x y' with 4 numbers");
    auto& rows = by_id[id];
    if (!rows.empty() && frame < rows.back().frame)
      throw InputError(file + ":" + std::to_string(n), "frames of id " + id + " go backwards");
    rows.push_back({frame, Vec2(x, y), n});
    first = std::min(first, frame);
  }
  if (by_id.empty()) throw InputError(file, "no rows");
  PedestrianRecording rec;
  rec.min = Vec2::Constant(std::numeric_limits<double>::infinity());
  rec.max = -rec.min;
  for (const auto& [id, rows] : by_id)
    for (size_t i = 0; i < rows.size(); ++i) {
      const int step = static_cast<int>(std::lround((rows[i].frame - first) / frame_step));
      if (i == 0 || rows[i].frame - rows[i - 1].frame != frame_step ||
          step != rec.tracks.back().last() + 1)
        rec.tracks.push_back({step, {}});
      rec.tracks.back().p.push_back(rows[i].p);
      rec.min = rec.min.cwiseMin(rows[i].p);
      rec.max = rec.max.cwiseMax(rows[i].p);
      rec.steps = std::max(rec.steps, step + 1);
    }
  std::stable_sort(rec.tracks.begin(), rec.tracks.end(),
                   [](const PedestrianTrack& a, const PedestrianTrack& b) { return a.first < b.first; });
  return rec;
}

void ReplayMotion::set(Obstacle& o, const PedestrianTrack& t, int step) const {
  if (step < t.first || step > t.last()) {
    o.present = false;
    o.p = kParked;
    o.v = Vec2::Zero();
    return;
  }
  const auto i = static_cast<size_t>(step - t.first);
  o.present = true;
  o.p = to_cells(t.p[i]);
  if (t.p.size() < 2)
    o.v = Vec2::Zero();
  else if (i + 1 < t.p.size())
    o.v = (t.p[i + 1] - t.p[i]) / res_;
  else
    o.v = (t.p[i] - t.p[i - 1]) / res_;
}

void ReplayMotion::place(const Grid& grid, Cell, Cell, Rng&, std::vector<Obstacle>& out) const {
  out.assign(tracks_.size(), Obstacle{});
  step_to(grid, out, 0);
}

void ReplayMotion::step(const Grid&, std::vector<Obstacle>&) const {}

void ReplayMotion::step_to(const Grid&, std::vector<Obstacle>& obstacles, int tick) const {
  for (size_t i = 0; i < tracks_.size() && i < obstacles.size(); ++i)
    set(obstacles[i], rec_->tracks[static_cast<size_t>(tracks_[i])], t0_ + tick);
}

ParamSpecs PedestrianReplay::params() {
  return {
      param::path("file", "", "scene file, rows 'frame id x y' in metres (data/pedestrians/)"),
      param::integer("frame_step", 10, 1, 1e6, "frames between consecutive rows of a track (10; ETH's original 6)"),
      param::number("resolution", 0.5, 0.01, 100.0, "metres per cell (0.25-1)"),
      param::number("margin", 1.0, 0.0, 1e3, "metres added around the scene's bounding box"),
      param::number("free_radius", 1.0, 0.0, 1e3,
                    "a cell is free when a recorded position lies within this many metres of it"),
      param::number("start_x", 0.0, -1e6, 1e6, "robot start x, metres (the file's frame)"),
      param::number("start_y", 0.0, -1e6, 1e6, "robot start y, metres"),
      param::number("goal_x", 0.0, -1e6, 1e6, "goal x, metres"),
      param::number("goal_y", 0.0, -1e6, 1e6, "goal y, metres"),
      param::integer("duration", 200, 1, 1e6,
                     "steps of the recording a trial replays (at least the episode's max_ticks)"),
      param::integer("connectivity", 8, 4, 8, "4 or 8: moves allowed (diagonals never cut corners)"),
  };
}

void PedestrianReplay::check(const json& r, const Location& at) {
  if (r.at("file").get<std::string>().empty()) input_error(at.child("file"), "a scene file is required");
  const long long conn = r.at("connectivity");
  if (conn != 4 && conn != 8) input_error(at.child("connectivity"), "connectivity must be 4 or 8");
}

PedestrianReplay::PedestrianReplay(const Params& p)
    : res_(p.number("resolution")), duration_(static_cast<int>(p.integer("duration"))) {
  const std::string file = p.string("file");
  rec_ = std::make_shared<const PedestrianRecording>(
      read_pedestrian_recording(file, static_cast<int>(p.integer("frame_step"))));
  const double margin = p.number("margin"), radius = p.number("free_radius");
  origin_ = rec_->min - Vec2::Constant(margin);
  const Vec2 span = (rec_->max - rec_->min + Vec2::Constant(2 * margin)) / res_;
  const long long w = static_cast<long long>(std::ceil(span.x())) + 1,
                  h = static_cast<long long>(std::ceil(span.y())) + 1;
  if (w * h > kMaxCells)
    throw InputError(file, "the scene is " + std::to_string(w) + "x" + std::to_string(h) +
                               " cells at this resolution: too large (a coarser resolution)");
  grid_ = Grid(static_cast<int>(w), static_cast<int>(h),
               p.integer("connectivity") == 8 ? Connectivity::eight : Connectivity::four);
  std::vector<std::uint8_t> free(static_cast<size_t>(w * h), 0);
  const double rc = radius / res_;
  const int reach = static_cast<int>(std::ceil(rc));
  for (const auto& t : rec_->tracks)
    for (const Vec2& m : t.p) {
      const Vec2 c = to_cells(m);
      const Cell cc = cell_of(c);
      for (int dy = -reach; dy <= reach; ++dy)
        for (int dx = -reach; dx <= reach; ++dx) {
          const Cell n{cc.x + dx, cc.y + dy};
          if (!grid_.in_bounds(n) || (Vec2(n.x, n.y) - c).norm() > rc) continue;
          free[static_cast<size_t>(grid_.index(n))] = 1;
        }
    }
  for (int i = 0; i < grid_.size(); ++i) grid_.set_blocked(grid_.cell(i), free[static_cast<size_t>(i)] == 0);
  start_ = cell_of(to_cells(Vec2(p.number("start_x"), p.number("start_y"))));
  goal_ = cell_of(to_cells(Vec2(p.number("goal_x"), p.number("goal_y"))));
  const std::string size = std::to_string(w) + "x" + std::to_string(h);
  for (const auto& [name, c] : {std::pair{"start", start_}, std::pair{"goal", goal_}}) {
    const std::string cell = "[" + std::to_string(c.x) + ", " + std::to_string(c.y) + "]";
    if (!grid_.in_bounds(c))
      throw InputError(file, std::string(name) + " (cell " + cell + ") is outside the " + size + " scene grid");
    if (grid_.blocked(c))
      throw InputError(file, std::string(name) + " (cell " + cell + ") is not in the scene's free area");
  }
  if (!connected(grid_, start_, goal_)) throw InputError(file, "no path joins start and goal in the free area");
}

World PedestrianReplay::generate(Rng& rng) const {
  const int last = std::max(0, rec_->steps - duration_);
  boost::random::uniform_int_distribution<int> pick(0, last);
  const int t0 = pick(rng);
  std::vector<int> sel;
  for (size_t i = 0; i < rec_->tracks.size(); ++i) {
    const auto& t = rec_->tracks[i];
    if (t.last() >= t0 && t.first <= t0 + duration_) sel.push_back(static_cast<int>(i));
  }
  auto motion = std::make_shared<const ReplayMotion>(rec_, std::move(sel), t0, origin_, res_);
  std::vector<Obstacle> obstacles;
  Rng unused = rng;
  motion->place(grid_, start_, goal_, unused, obstacles);
  return World(grid_, start_, goal_, std::move(motion), std::move(obstacles));
}

}  // namespace foresight::worlds
