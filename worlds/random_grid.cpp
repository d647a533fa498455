#include "worlds/random_grid.hpp"

#include <boost/random/uniform_int_distribution.hpp>

#include "core/error.hpp"

namespace foresight::worlds {

namespace {
Cell default_start(const Params&) { return {1, 1}; }
Cell default_goal(int w, int h) { return {w - 2, h - 2}; }

Cell cell_or(const json& j, Cell def) {
  if (j.is_null()) return def;
  return {j.at(0).get<int>(), j.at(1).get<int>()};
}
}  // namespace

ParamSpecs RandomGrid::params() {
  return {
      param::integer("width", 100, 3, 65536, "grid width W, cells"),
      param::integer("height", 100, 3, 65536, "grid height H, cells"),
      param::integer("static_obstacles", 0, 0, 4.3e9, "static cells, placed uniformly at random"),
      param::cell("start", "robot start cell; default [1, 1]"),
      param::cell("goal", "goal cell; default [W-2, H-2]"),
      param::integer("connectivity", 4, 4, 8, "4 or 8: moves allowed (diagonals never cut corners)"),
      param::boolean("require_path", true,
                     "redraw the static map until start and goal are connected"),
      param::integer("max_redraws", 1000, 1, 1e6, "redraws before giving up (an input error)"),
      dynamic_obstacles_param(),
  };
}

void RandomGrid::check(const json& r, const Location& at) {
  const long long w = r.at("width"), h = r.at("height");
  const long long conn = r.at("connectivity");
  if (conn != 4 && conn != 8) input_error(at.child("connectivity"), "connectivity must be 4 or 8");
  if (w * h > kMaxCells)
    input_error(at, "grid of " + std::to_string(w) + "x" + std::to_string(h) + " = " + std::to_string(w * h) +
                        " cells is too large: at most " + std::to_string(kMaxCells) + " (4096x4096)");
  const Cell s = cell_or(r.at("start"), {1, 1});
  const Cell g = cell_or(r.at("goal"), default_goal(int(w), int(h)));
  auto inside = [&](Cell c) { return c.x >= 0 && c.y >= 0 && c.x < w && c.y < h; };
  if (!inside(s))
    input_error(at.child("start"), "start [" + std::to_string(s.x) + ", " + std::to_string(s.y) +
                                       "] is outside the " + std::to_string(w) + "x" +
                                       std::to_string(h) + " grid");
  if (!inside(g))
    input_error(at.child("goal"), "goal [" + std::to_string(g.x) + ", " + std::to_string(g.y) +
                                      "] is outside the " + std::to_string(w) + "x" +
                                      std::to_string(h) + " grid");
  const long long free_cells = w * h - (s == g ? 1 : 2);
  const long long n = r.at("static_obstacles");
  if (n > free_cells)
    input_error(at.child("static_obstacles"),
                std::to_string(n) + " static obstacles do not fit: only " +
                    std::to_string(free_cells) + " cells are not start or goal");
  const json& dyn = r.at("dynamic_obstacles");
  if (dyn.contains("count") && dyn.at("count").get<long long>() > 0) {
    long long room = free_cells;
    if (dyn.value("bounce_on_static", false)) room -= n;
    if (room <= 0)
      input_error(at.child("dynamic_obstacles").child("count"),
                  "no free cell is left to place dynamic obstacles on");
  }
}

RandomGrid::RandomGrid(const Params& p, std::shared_ptr<const ObstacleMotion> motion)
    : width_(int(p.integer("width"))), height_(int(p.integer("height"))),
      static_count_(int(p.integer("static_obstacles"))),
      max_redraws_(int(p.integer("max_redraws"))),
      start_(cell_or(p.at("start"), default_start(p))),
      goal_(cell_or(p.at("goal"), default_goal(width_, height_))),
      conn_(p.integer("connectivity") == 8 ? Connectivity::eight : Connectivity::four),
      require_path_(p.boolean("require_path")), motion_(std::move(motion)) {}

World RandomGrid::generate(Rng& rng) const {
  Grid grid(width_, height_, conn_);
  std::vector<int> cells;
  for (int attempt = 0;; ++attempt) {
    grid = Grid(width_, height_, conn_);
    cells.clear();
    for (int i = 0; i < grid.size(); ++i) {
      const Cell c = grid.cell(i);
      if (!(c == start_) && !(c == goal_)) cells.push_back(i);
    }
    // Partial Fisher-Yates: the first static_count_ entries are a uniform sample.
    for (int k = 0; k < static_count_; ++k) {
      boost::random::uniform_int_distribution<size_t> pick(static_cast<size_t>(k),
                                                           cells.size() - 1);
      std::swap(cells[static_cast<size_t>(k)], cells[pick(rng)]);
      grid.set_blocked(grid.cell(cells[static_cast<size_t>(k)]), true);
    }
    if (!require_path_ || connected(grid, start_, goal_)) break;
    if (attempt + 1 >= max_redraws_)
      throw InputError("", "no map with a path from start to goal in " +
                               std::to_string(max_redraws_) + " draws: too many static obstacles");
  }
  return populate(std::move(grid), start_, goal_, motion_, rng);
}

}  // namespace foresight::worlds
