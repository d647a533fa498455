#include "planners/ompl_planner.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/util/Console.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "core/timer.hpp"
#include "planners/ompl_algorithms.hpp"
#include "planners/ompl_timed.hpp"
#include "planners/ompl_validity.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace foresight::planners {

using namespace ompl_detail;  // the planner's own pieces (ompl_*.hpp)


struct OmplPlanner::Impl {
  explicit Impl(OmplSettings s) : settings(std::move(s)), cells(settings) {
    ompl::msg::setLogLevel(settings.log ? ompl::msg::LOG_INFO : ompl::msg::LOG_NONE);
  }

  /// Builds the OMPL problem for a W x H grid (again only when the size changes).
  void build(int w, int h) {
    width = height = -1;  // until the build succeeds
    auto plane = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    // cell_of rounds half up: keep the upper border inside the last cell.
    bounds.setLow(0, -0.5), bounds.setHigh(0, w - 0.5 - 1e-9);
    bounds.setLow(1, -0.5), bounds.setHigh(1, h - 0.5 - 1e-9);
    plane->setBounds(bounds);
    box.dims = settings.timed ? 3 : 2;
    box.lo[0] = bounds.low[0], box.hi[0] = bounds.high[0];
    box.lo[1] = bounds.low[1], box.hi[1] = bounds.high[1];
    if (settings.timed) {
      window = settings.time_window > 0 ? static_cast<double>(settings.time_window)
                                        : std::ceil(2.0 * (w + h) / settings.speed);
      auto time = std::make_shared<ob::RealVectorStateSpace>(1);
      time->setBounds(0.0, window);
      box.lo[2] = 0.0, box.hi[2] = window;
      auto compound = std::make_shared<ob::CompoundStateSpace>();
      compound->addSubspace(plane, 1.0);
      compound->addSubspace(time, 1.0);
      compound->lock();
      space = compound;
      space->setStateSamplerAllocator([this](const ob::StateSpace* sp) {
        return std::make_shared<BoxSampler<true>>(sp, &rng, &box);
      });
    } else {
      space = plane;
      space->setStateSamplerAllocator([this](const ob::StateSpace* sp) {
        return std::make_shared<BoxSampler<false>>(sp, &rng, &box);
      });
    }
    si = std::make_shared<ob::SpaceInformation>(space);
    if (settings.timed) {
      si->setStateValidityChecker(std::make_shared<TimedValidity>(si, &cells));
      auto mv = std::make_shared<TimedMotion>(si, &cells, &motion_checks, settings.speed);
      timed_motion = mv.get();
      si->setMotionValidator(mv);
    } else {
      si->setStateValidityChecker(std::make_shared<CellValidity>(si, &cells));
      si->setMotionValidator(std::make_shared<CellMotion>(si, &cells, &motion_checks));
    }
    si->setup();
    pdef = std::make_shared<ob::ProblemDefinition>(si);
    if (settings.timed) {
      timed_goal = std::make_shared<TimedGoal>(si, &rng);
      pdef->setGoal(timed_goal);
    } else {
      goal = std::make_shared<ob::GoalState>(si);
      goal->setThreshold(0.49);  // within the goal cell
      pdef->setGoal(goal);
      goal_state = si->allocState();
    }
    start_state = si->allocState();
    planner = make_ompl_planner(settings.algorithm, si, &reseedable);
    for (const auto& [name, value] : settings.params) planner->params().setParam(name, value);
    planner->setProblemDefinition(pdef);
    planner->setup();
    width = w, height = h;
  }

  void free_states() {
    if (si && start_state) si->freeState(start_state);
    if (si && goal_state) si->freeState(goal_state);
    start_state = goal_state = nullptr;
  }

  /// Connected components of the free cells (4-neighbours), when the grid changed.
  void update_components(const Grid& g) {
    if (g.width() == comp_w && static_cast<int>(comp_grid.size()) == g.size() && comp_grid == g.data())
      return;
    comp_w = g.width();
    comp_grid = g.data();
    component.assign(static_cast<size_t>(g.size()), -1);
    int label = 0;
    for (int s = 0; s < g.size(); ++s) {
      if (g.blocked(s) || component[static_cast<size_t>(s)] >= 0) continue;
      queue.clear();
      queue.push_back(s);
      component[static_cast<size_t>(s)] = label;
      for (size_t q = 0; q < queue.size(); ++q) {
        const Cell c = g.cell(queue[q]);
        const Cell nb[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
        for (const Cell n : nb) {
          if (!g.free(n) || component[static_cast<size_t>(g.index(n))] >= 0) continue;
          component[static_cast<size_t>(g.index(n))] = label;
          queue.push_back(g.index(n));
        }
      }
      ++label;
    }
  }

  /// 4-neighbour BFS distances from `from` over the static grid (-1: unreachable).
  void distances(const Grid& g, Cell from, std::vector<int>& d) {
    d.assign(static_cast<size_t>(g.size()), -1);
    queue.clear();
    queue.push_back(g.index(from));
    d[static_cast<size_t>(g.index(from))] = 0;
    for (size_t q = 0; q < queue.size(); ++q) {
      const Cell c = g.cell(queue[q]);
      const int dc = d[static_cast<size_t>(queue[q])];
      const Cell nb[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
      for (const Cell n : nb) {
        if (!g.free(n) || d[static_cast<size_t>(g.index(n))] >= 0) continue;
        d[static_cast<size_t>(g.index(n))] = dc + 1;
        queue.push_back(g.index(n));
      }
    }
  }

  bool motion(size_t i, size_t j) {
    return settings.timed ? timed_motion->check(pts[i], times[i], pts[j], times[j])
                          : cells.motion_valid(pts[i], pts[j]);
  }

  /// The continuous solution's points (and times), greedily shortened when asked:
  /// from each point, the farthest later point reachable by one valid motion.
  void collect(const og::PathGeometric& path, const PlanRequest& req) {
    pts.clear();
    times.clear();
    for (size_t i = 0; i < path.getStateCount(); ++i) {
      const ob::State* st = path.getState(i);
      pts.push_back(settings.timed ? tpos(st) : pos(st));
      times.push_back(settings.timed ? ttime(st) : 0.0);
    }
    pts.front() = Vec2(req.start.x, req.start.y);
    if (!settings.simplify || pts.size() <= 2) return;
    size_t keep = 1;
    for (size_t i = 0; i + 1 < pts.size();) {
      size_t j = pts.size() - 1;
      while (j > i + 1 && !motion(i, j)) --j;
      pts[keep] = pts[j], times[keep] = times[j], ++keep;
      i = j;
    }
    pts.resize(keep);
    times.resize(keep);
  }

  /// Untimed: the solution as grid steps; false when it does not end in the goal cell.
  bool rasterise(const Grid& g, const PlanRequest& req, PlanResult& out) {
    // 4-connected chain of the cells passed through, loops cut.
    chain.clear();
    if (index_of.size() != static_cast<size_t>(g.size())) index_of.assign(static_cast<size_t>(g.size()), -1);
    auto push = [&](Cell c, double) {
      if (!chain.empty() && chain.back() == c) return true;
      int& at = index_of[static_cast<size_t>(g.index(c))];
      if (at >= 0) {  // back to a cell already on the chain: cut the loop
        while (static_cast<int>(chain.size()) > at + 1) {
          index_of[static_cast<size_t>(g.index(chain.back()))] = -1;
          chain.pop_back();
        }
        return true;
      }
      at = static_cast<int>(chain.size());
      chain.push_back(c);
      return true;
    };
    push(req.start, 0.0);
    for (size_t i = 0; i + 1 < pts.size(); ++i) walk(pts[i], pts[i + 1], false, push);
    for (const Cell c : chain) index_of[static_cast<size_t>(g.index(c))] = -1;
    if (!(chain.back() == req.goal)) return false;
    // Steps; on 8-connected grids two straight moves round a corner become a diagonal.
    const bool eight = g.connectivity() == Connectivity::eight;
    out.path.clear();
    out.path.push_back({chain[0], req.t0});
    for (size_t i = 1; i < chain.size(); ++i) {
      const Cell a = out.path.back().cell;
      if (eight && i + 1 < chain.size()) {
        const Cell b = chain[i], c = chain[i + 1];
        if (std::abs(c.x - a.x) == 1 && std::abs(c.y - a.y) == 1) {
          const Cell other = b.x == a.x ? Cell{c.x, a.y} : Cell{a.x, c.y};
          if (cells.valid(other)) {
            out.path.push_back({c, out.path.back().tick + 1});
            ++i;
            continue;
          }
        }
      }
      out.path.push_back({chain[i], out.path.back().tick + 1});
    }
    out.cost = 0.0;
    for (size_t i = 1; i < out.path.size(); ++i) out.cost += move_cost(out.path[i - 1].cell, out.path[i].cell);
    return true;
  }

  /// Timed: cells in order with the time the trajectory enters each; the
  /// robot takes the next cell at the first tick at or after that time (one
  /// move per tick, waiting otherwise), then every (cell, tick) is checked
  /// again with the swap rule. false when the schedule fails that check or
  /// does not end in the goal cell (never a path that was not checked).
  bool schedule(const Grid& g, const PlanRequest& req, PlanResult& out) {
    chain.clear();
    entry.clear();
    chain.push_back(req.start);
    entry.push_back(0.0);
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      const double ta = times[i], dt = times[i + 1] - times[i];
      walk(pts[i], pts[i + 1], false, [&](Cell c, double u) {
        if (!(chain.back() == c)) chain.push_back(c), entry.push_back(ta + u * dt);
        return true;
      });
    }
    if (!(chain.back() == req.goal)) return false;
    out.path.clear();
    out.path.push_back({chain[0], req.t0});
    int k = 0;  // ticks after t0
    for (size_t i = 1; i < chain.size(); ++i) {
      const int at = std::max(k + 1, static_cast<int>(std::ceil(entry[i] - 1e-9)));
      while (k + 1 < at) out.path.push_back({chain[i - 1], req.t0 + ++k});  // wait
      out.path.push_back({chain[i], req.t0 + ++k});
    }
    out.cost = 0.0;
    for (size_t j = 1; j < out.path.size(); ++j) {
      const Cell a = out.path[j - 1].cell, b = out.path[j].cell;
      const int kj = static_cast<int>(j);
      if (!cells.valid(b, kj)) return false;
      if (!(a == b)) {
        if (!cells.valid(b, kj - 1)) return false;  // an obstacle leaving b for a: a swap
        out.cost += move_cost(a, b);
      }
    }
    (void)g;
    return true;
  }

  OmplSettings settings;
  Cells cells;
  std::uint64_t seed = 0;
  Rng rng;
  Box box;
  double window = 0.0;
  int width = -1, height = -1;
  ob::StateSpacePtr space;
  ob::SpaceInformationPtr si;
  ob::ProblemDefinitionPtr pdef;
  std::shared_ptr<ob::GoalState> goal;
  std::shared_ptr<TimedGoal> timed_goal;
  TimedMotion* timed_motion = nullptr;
  ob::PlannerPtr planner;
  Reseedable* reseedable = nullptr;
  ob::State* start_state = nullptr;
  ob::State* goal_state = nullptr;
  long long motion_checks = 0;
  std::atomic<long long> evaluations{0};
  // Static reachability.
  int comp_w = -1;
  std::vector<std::uint8_t> comp_grid;
  std::vector<int> component;
  std::vector<int> queue;
  std::vector<int> from_start, to_goal;  // timed: static grid distances, for sampling
  // Path conversion.
  std::vector<Vec2, Eigen::aligned_allocator<Vec2>> pts;
  std::vector<double> times, entry;
  std::vector<Cell> chain;
  std::vector<int> index_of;
};

OmplPlanner::OmplPlanner(OmplSettings s) : impl_(std::make_unique<Impl>(std::move(s))) {}

OmplPlanner::~OmplPlanner() {
  if (impl_) impl_->free_states();
}

PlannerCapabilities OmplPlanner::capabilities() const {
  const bool timed = impl_->settings.timed;
  return {.timed = timed, .waits = timed, .anytime = impl_->settings.algorithm == "RRTstar",
          .continuous = true};
}

void OmplPlanner::seed(std::uint64_t s) { impl_->seed = s; }

void OmplPlanner::clear() {
  if (impl_->planner) impl_->planner->clear();
}

void OmplPlanner::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                        PlanResult& out) {
  Stopwatch clock;
  Impl& m = *impl_;
  const bool timed = m.settings.timed;
  out.path.clear();
  out.cost = 0.0;
  out.stats = {};
  auto finish = [&](PlanStatus st) {
    out.status = st;
    if (st != PlanStatus::found) out.path.clear(), out.cost = 0.0;
    out.stats.time_ms = clock.elapsed_ms();
  };
  const Grid& g = risk.grid();
  if (!g.free(req.start)) return finish(PlanStatus::invalid_start);
  if (!g.free(req.goal)) return finish(PlanStatus::invalid_goal);
  if (req.start == req.goal) {
    out.path.push_back({req.start, req.t0});
    return finish(PlanStatus::found);
  }
  m.update_components(g);
  if (m.component[static_cast<size_t>(g.index(req.start))] !=
      m.component[static_cast<size_t>(g.index(req.goal))])
    return finish(PlanStatus::no_path);
  m.cells.begin(g, req.start, risk.forecast(), timed);
  if (!timed && !m.cells.valid(req.goal)) return finish(PlanStatus::no_path);

  try {
    if (g.width() != m.width || g.height() != m.height) {
      m.free_states();
      m.build(g.width(), g.height());
    }
    // Every solve starts from a stream derived from (seed, t0).
    const std::uint64_t s = splitmix64(m.seed ^ splitmix64(static_cast<std::uint64_t>(req.t0)));
    m.rng.seed(s);
    m.reseedable->reseed(static_cast<std::uint32_t>(s >> 32) | 1u);
    m.planner->clear();
    m.pdef->clearSolutionPaths();
    m.pdef->clearStartStates();
    if (timed) {
      txy(m.start_state)[0] = req.start.x, txy(m.start_state)[1] = req.start.y;
      ttime(m.start_state) = 0.0;
      m.distances(g, req.start, m.from_start);
      m.distances(g, req.goal, m.to_goal);
      m.box.grid = &g, m.box.from_start = &m.from_start, m.box.to_goal = &m.to_goal;
      m.box.speed = m.settings.speed;
      const double earliest = std::max(m.from_start[static_cast<size_t>(g.index(req.goal))] - 1, 0);
      m.timed_goal->set(Vec2(req.goal.x, req.goal.y), earliest / m.settings.speed, m.window);
    } else {
      xy(m.start_state)[0] = req.start.x, xy(m.start_state)[1] = req.start.y;
      xy(m.goal_state)[0] = req.goal.x, xy(m.goal_state)[1] = req.goal.y;
      m.goal->setState(m.goal_state);
    }
    m.pdef->addStartState(m.start_state);

    long long max_it = m.settings.max_iterations;
    if (limit.max_expansions > 0) max_it = std::min(max_it, limit.max_expansions);
    double max_ms = m.settings.time_limit_ms;
    if (limit.max_time_ms > 0 && (max_ms <= 0 || limit.max_time_ms < max_ms)) max_ms = limit.max_time_ms;
    m.evaluations = 0;
    m.motion_checks = 0;
    const ob::PlannerTerminationCondition ptc([&m, &clock, max_it, max_ms] {
      if (m.evaluations.load(std::memory_order_relaxed) >= max_it) return true;
      m.evaluations.fetch_add(1, std::memory_order_relaxed);
      return max_ms > 0 && clock.elapsed_ms() >= max_ms;
    });
    const ob::PlannerStatus st = m.planner->solve(ptc);
    out.stats.expansions = std::min(m.evaluations.load(), max_it);
    out.stats.generated = m.motion_checks;
    if (st == ob::PlannerStatus::INVALID_START) return finish(PlanStatus::invalid_start);
    if (st != ob::PlannerStatus::EXACT_SOLUTION || !m.pdef->hasExactSolution())
      return finish(PlanStatus::limit_reached);
    const auto* path = m.pdef->getSolutionPath()->as<og::PathGeometric>();
    if (path == nullptr || path->getStateCount() == 0) return finish(PlanStatus::limit_reached);
    m.collect(*path, req);
    if (!(timed ? m.schedule(g, req, out) : m.rasterise(g, req, out)))
      return finish(PlanStatus::limit_reached);
    return finish(PlanStatus::found);
  } catch (const std::exception&) {
    return finish(PlanStatus::limit_reached);  // OMPL threw: a failure, reported as a status
  }
}

}  // namespace foresight::planners
