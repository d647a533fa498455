#include "planners/ompl_planner.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalState.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>

#include "core/error.hpp"
#include "core/random.hpp"
#include "core/timer.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace foresight::planners {

namespace {

// --- OMPL planners with a reachable RNG -------------------------------------

/// Re-seeds the planner's own RNG member (protected in OMPL, hence the subclass).
struct Reseedable {
  virtual ~Reseedable() = default;
  virtual void reseed(std::uint32_t s) = 0;
};

template <class P>
class Seeded final : public P, public Reseedable {
 public:
  explicit Seeded(const ob::SpaceInformationPtr& si) : P(si) {}
  void reseed(std::uint32_t s) override { this->rng_.setLocalSeed(s); }
};

template <class P>
ob::PlannerPtr make_seeded(const ob::SpaceInformationPtr& si, Reseedable** r) {
  auto p = std::make_shared<Seeded<P>>(si);
  if (r != nullptr) *r = p.get();
  return p;
}

ob::PlannerPtr make_ompl_planner(const std::string& name, const ob::SpaceInformationPtr& si,
                                 Reseedable** r) {
  if (name == "RRT") return make_seeded<og::RRT>(si, r);
  if (name == "RRTstar") return make_seeded<og::RRTstar>(si, r);
  if (name == "RRTConnect") return make_seeded<og::RRTConnect>(si, r);
  if (name == "PRM") return make_seeded<og::PRM>(si, r);
  throw std::logic_error("ompl: unknown algorithm " + name);
}

// --- Sampling from our own seeded engine ------------------------------------

double* xy(ob::State* s) { return s->as<ob::RealVectorStateSpace::StateType>()->values; }
const double* xy(const ob::State* s) {
  return s->as<ob::RealVectorStateSpace::StateType>()->values;
}
Vec2 pos(const ob::State* s) { return {xy(s)[0], xy(s)[1]}; }

/// Uniform, near-uniform and Gaussian samples in the 2-D box, from a shared engine.
class BoxSampler final : public ob::StateSampler {
 public:
  BoxSampler(const ob::StateSpace* space, Rng* rng) : ob::StateSampler(space), rng_(rng) {
    const auto& b = space->as<ob::RealVectorStateSpace>()->getBounds();
    for (int i = 0; i < 2; ++i) lo_[i] = b.low[static_cast<size_t>(i)], hi_[i] = b.high[static_cast<size_t>(i)];
  }
  void sampleUniform(ob::State* s) override {
    for (int i = 0; i < 2; ++i) xy(s)[i] = boost::random::uniform_real_distribution<double>(lo_[i], hi_[i])(*rng_);
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double d) override {
    for (int i = 0; i < 2; ++i) {
      const double a = std::max(lo_[i], xy(near)[i] - d), b = std::min(hi_[i], xy(near)[i] + d);
      xy(s)[i] = a < b ? boost::random::uniform_real_distribution<double>(a, b)(*rng_) : a;
    }
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double sd) override {
    for (int i = 0; i < 2; ++i)
      xy(s)[i] = std::clamp(boost::random::normal_distribution<double>(xy(mean)[i], sd)(*rng_), lo_[i], hi_[i]);
  }

 private:
  Rng* rng_;
  double lo_[2], hi_[2];
};

// --- Cell validity: static grid plus FCL discs -------------------------------

/// Visits the cells that segment a -> b passes through, in order, each sharing
/// a side with the previous one. Where the segment goes exactly through a
/// cell corner the x-neighbour is visited, and with `corners` the y-neighbour
/// too (a check must see both; a chain takes one). Stops when visit() returns false.
template <class F>
bool walk(const Vec2& a, const Vec2& b, bool corners, F&& visit) {
  Cell c = cell_of(a);
  const Cell e = cell_of(b);
  if (!visit(c)) return false;
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Parameter along the segment of the next vertical / horizontal cell border.
  double tx = dx != 0 ? (c.x + 0.5 * sx - a.x()) / dx : inf;
  double ty = dy != 0 ? (c.y + 0.5 * sy - a.y()) / dy : inf;
  const double ddx = dx != 0 ? 1.0 / std::abs(dx) : inf, ddy = dy != 0 ? 1.0 / std::abs(dy) : inf;
  while (!(c == e)) {
    // Only axes that still differ from the end cell move, so the loop ends
    // after |e - c|_1 cell changes whatever rounding does.
    bool mx = c.x != e.x, my = c.y != e.y;
    if (mx && my) {
      const double d = tx - ty;
      if (std::abs(d) > 1e-12) mx = d < 0, my = !mx;
    }
    if (mx && my) {
      if (!visit(Cell{c.x + sx, c.y})) return false;
      if (corners && !visit(Cell{c.x, c.y + sy})) return false;
      c.x += sx, c.y += sy, tx += ddx, ty += ddy;
    } else if (mx) {
      c.x += sx, tx += ddx;
    } else {
      c.y += sy, ty += ddy;
    }
    if (!visit(c)) return false;
  }
  return true;
}

bool on_pair(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data);

class Cells {
 public:
  struct Query {
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    bool hit = false;
  };

  explicit Cells(const OmplSettings& s)
      : s_(s), robot_shape_(std::make_shared<fcl::Sphered>(std::max(s.robot_radius, 1e-9))),
        robot_(std::make_unique<fcl::CollisionObjectd>(robot_shape_)) {}

  /// Prepares a solve: the grid, the robot's start cell, the discs of the forecast.
  void begin(const Grid& g, Cell start, const Forecast* f) {
    grid_ = &g;
    start_ = g.index(start);
    if (stamp_.size() != static_cast<size_t>(g.size())) {
      stamp_.assign(static_cast<size_t>(g.size()), 0);
      ok_.assign(static_cast<size_t>(g.size()), 0);
      gen_ = 0;
    }
    if (++gen_ == 0) {  // wrapped: forget all stamps
      std::fill(stamp_.begin(), stamp_.end(), 0);
      gen_ = 1;
    }
    update_discs(f);
  }

  /// A cell the robot may stand in (see the header).
  bool valid(Cell c) {
    if (!grid_->in_bounds(c)) return false;
    const int i = grid_->index(c);
    if (grid_->blocked(i)) return false;
    if (active_ == 0 || i == start_) return true;
    const auto u = static_cast<size_t>(i);
    if (stamp_[u] != gen_) {
      stamp_[u] = gen_;
      ok_[u] = !hits_disc(c);
    }
    return ok_[u] != 0;
  }

  bool motion_valid(const Vec2& a, const Vec2& b) {
    return walk(a, b, true, [this](Cell c) { return valid(c); });
  }

  int active_discs() const { return active_; }

 private:
  void update_discs(const Forecast* f) {
    const int count = f ? f->count() : 0, ticks = f ? f->horizon() + 1 : 0;
    const size_t slots = static_cast<size_t>(count) * static_cast<size_t>(ticks);
    if (slots != discs_.size()) {  // (re)register once per change of size
      manager_.clear();
      while (discs_.size() < slots) {
        auto shape = std::make_shared<fcl::Sphered>(1.0);
        discs_.push_back({shape, std::make_unique<fcl::CollisionObjectd>(shape)});
      }
      discs_.resize(slots);
      for (auto& d : discs_) manager_.registerObject(d.object.get());
      manager_.setup();
    }
    active_ = 0;
    size_t slot = 0;
    for (int k = 0; k < ticks; ++k) {
      for (int i = 0; i < count; ++i, ++slot) {
        Disc& d = discs_[slot];
        double r = 1e-9;
        Vec2 m(-1e9, -1e9);  // parked far away: an untracked obstacle blocks nothing
        if (f->valid(i) && f->mean(k, i).allFinite()) {
          const Mat2& C = f->cov(k, i);
          const double a = C(0, 0), b = 0.5 * (C(0, 1) + C(1, 0)), c = C(1, 1);
          double lambda = 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
          if (!std::isfinite(lambda)) lambda = std::numeric_limits<double>::infinity();
          r = std::min(s_.obstacle_radius + std::sqrt(s_.gamma * std::max(lambda, 0.0)), s_.max_radius);
          r = std::max(r, 1e-9);
          m = f->mean(k, i);
          ++active_;
        }
        d.shape->radius = r;
        d.shape->computeLocalAABB();
        d.object->setTranslation(fcl::Vector3d(m.x(), m.y(), 0.0));
        d.object->computeAABB();
      }
    }
    if (slots > 0) manager_.update();
  }

  bool hits_disc(Cell c) {
    robot_->setTranslation(fcl::Vector3d(c.x, c.y, 0.0));
    robot_->computeAABB();
    query_.hit = false;
    manager_.collide(robot_.get(), &query_, on_pair);
    return query_.hit;
  }

  struct Disc {
    std::shared_ptr<fcl::Sphered> shape;
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  const OmplSettings& s_;
  const Grid* grid_ = nullptr;
  int start_ = -1;
  std::vector<std::uint32_t> stamp_;
  std::vector<std::uint8_t> ok_;
  std::uint32_t gen_ = 0;
  std::vector<Disc> discs_;
  int active_ = 0;
  fcl::DynamicAABBTreeCollisionManagerd manager_;
  std::shared_ptr<fcl::Sphered> robot_shape_;
  std::unique_ptr<fcl::CollisionObjectd> robot_;
  Query query_;
};

bool on_pair(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
  auto* q = static_cast<Cells::Query*>(data);
  q->result.clear();
  fcl::collide(a, b, q->request, q->result);
  if (q->result.isCollision()) q->hit = true;
  return q->hit;  // true ends the broad-phase query
}

class CellValidity final : public ob::StateValidityChecker {
 public:
  CellValidity(const ob::SpaceInformationPtr& si, Cells* cells)
      : ob::StateValidityChecker(si), cells_(cells) {}
  bool isValid(const ob::State* s) const override { return cells_->valid(cell_of(pos(s))); }

 private:
  Cells* cells_;
};

/// Exact motion check: every cell the segment passes through is valid.
class CellMotion final : public ob::MotionValidator {
 public:
  CellMotion(const ob::SpaceInformationPtr& si, Cells* cells, long long* checks)
      : ob::MotionValidator(si), cells_(cells), checks_(checks) {}
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    ++*checks_;
    const bool ok = cells_->motion_valid(pos(s1), pos(s2));
    ++(ok ? valid_ : invalid_);
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last) const override {
    if (checkMotion(s1, s2)) return true;
    // The valid prefixes of a segment are an interval [0, t*): bisect for t*.
    const Vec2 a = pos(s1), b = pos(s2);
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 30; ++it) {
      const double mid = 0.5 * (lo + hi);
      (cells_->motion_valid(a, a + mid * (b - a)) ? lo : hi) = mid;
    }
    if (last.first != nullptr) {
      const Vec2 p = a + lo * (b - a);
      xy(last.first)[0] = p.x(), xy(last.first)[1] = p.y();
    }
    last.second = lo;
    return false;
  }

 private:
  Cells* cells_;
  long long* checks_;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

}  // namespace

// --- Settings and validation ---------------------------------------------------

const std::vector<std::string>& ompl_algorithms() {
  static const std::vector<std::string> a = {"RRT", "RRTstar", "RRTConnect", "PRM"};
  return a;
}

ParamSpecs ompl_params() {
  return {
      param::choice("algorithm", "RRTConnect", ompl_algorithms(), "the OMPL geometric planner"),
      param::string("params", "",
                    "OMPL parameters by name, \"name=value,...\" (e.g. \"range=5,goal_bias=0.05\")"),
      param::integer("max_iterations", 20000, 1, 1e12,
                     "planner iterations per call (termination-condition checks)"),
      param::number("time_limit_ms", 0.0, 0.0, 1e9,
                    "wall clock per call, ms; 0 = none (the episode's limits apply too)"),
      param::boolean("simplify", true, "shorten the continuous path (greedy, deterministic) first"),
      param::number("gate_probability", 0.95, 1e-6, 1.0 - 1e-12,
                    "probability inside a predicted disc (chi-square, 2 dof)"),
      param::number("obstacle_radius", 0.5, 0.0, 100.0, "obstacle disc radius before growth, cells"),
      param::number("robot_radius", 0.0, 0.0, 100.0, "robot disc radius, cells (0: a point)"),
      param::number("max_radius", 10.0, 0.0, 1000.0, "largest predicted disc radius, cells"),
      param::boolean("log", false, "let OMPL print its messages (a process-wide setting)"),
  };
}

OmplParamList parse_ompl_params(const std::string& text, const Location& at) {
  OmplParamList out;
  size_t from = 0;
  while (from <= text.size()) {
    size_t to = text.find(',', from);
    if (to == std::string::npos) to = text.size();
    const std::string item = trim(text.substr(from, to - from));
    from = to + 1;
    if (item.empty()) {
      if (to == text.size()) break;
      input_error(at, "empty entry in OMPL parameters \"" + text + "\"; expected name=value,...");
    }
    const auto eq = item.find('=');
    if (eq == std::string::npos)
      input_error(at, "OMPL parameter \"" + item + "\" is not name=value");
    const std::string name = trim(item.substr(0, eq)), value = trim(item.substr(eq + 1));
    if (name.empty() || value.empty())
      input_error(at, "OMPL parameter \"" + item + "\" is not name=value");
    out.emplace_back(name, value);
  }
  return out;
}

void check_ompl_params(const json& resolved, const Location& at) {
  const Location here = at.child("params");
  const OmplParamList list = parse_ompl_params(resolved.at("params").get<std::string>(), here);
  if (list.empty()) return;
  const std::string algorithm = resolved.at("algorithm").get<std::string>();
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  space->setBounds(0.0, 1.0);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  const ob::PlannerPtr planner = make_ompl_planner(algorithm, si, nullptr);
  std::vector<std::string> names;
  planner->params().getParamNames(names);
  for (const auto& [name, value] : list) {
    if (!planner->params().hasParam(name)) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      const std::string hint = nearest(name, names);
      input_error(here, "unknown OMPL parameter '" + name + "' of " + algorithm +
                            (hint.empty() ? "" : " (did you mean '" + hint + "'?)") + "; known: " + known);
    }
    bool ok = false;
    try {
      ok = planner->params().setParam(name, value);
    } catch (const std::exception&) {
      ok = false;
    }
    if (!ok) input_error(here, "OMPL refuses " + name + " = \"" + value + "\" for " + algorithm);
  }
}

OmplSettings OmplSettings::from(const Params& p) {
  OmplSettings s;
  s.algorithm = p.string("algorithm");
  s.params = parse_ompl_params(p.string("params"), {});
  s.max_iterations = p.integer("max_iterations");
  s.time_limit_ms = p.number("time_limit_ms");
  s.simplify = p.boolean("simplify");
  s.gamma = chi2_2dof(p.number("gate_probability"));
  s.obstacle_radius = p.number("obstacle_radius");
  s.robot_radius = p.number("robot_radius");
  s.max_radius = p.number("max_radius");
  s.log = p.boolean("log");
  return s;
}

// --- The planner ---------------------------------------------------------------

struct OmplPlanner::Impl {
  explicit Impl(OmplSettings s) : settings(std::move(s)), cells(settings) {
    ompl::msg::setLogLevel(settings.log ? ompl::msg::LOG_INFO : ompl::msg::LOG_NONE);
  }

  /// Builds the OMPL problem for a W x H grid (again only when the size changes).
  void build(int w, int h) {
    width = w, height = h;
    auto rv = std::make_shared<ob::RealVectorStateSpace>(2);
    ob::RealVectorBounds bounds(2);
    // cell_of rounds half up: keep the upper border inside the last cell.
    bounds.setLow(0, -0.5), bounds.setHigh(0, w - 0.5 - 1e-9);
    bounds.setLow(1, -0.5), bounds.setHigh(1, h - 0.5 - 1e-9);
    rv->setBounds(bounds);
    space = rv;
    space->setStateSamplerAllocator(
        [this](const ob::StateSpace* sp) { return std::make_shared<BoxSampler>(sp, &rng); });
    si = std::make_shared<ob::SpaceInformation>(space);
    si->setStateValidityChecker(std::make_shared<CellValidity>(si, &cells));
    si->setMotionValidator(std::make_shared<CellMotion>(si, &cells, &motion_checks));
    si->setup();
    pdef = std::make_shared<ob::ProblemDefinition>(si);
    goal = std::make_shared<ob::GoalState>(si);
    goal->setThreshold(0.49);  // within the goal cell
    pdef->setGoal(goal);
    start_state = si->allocState();
    goal_state = si->allocState();
    planner = make_ompl_planner(settings.algorithm, si, &reseedable);
    for (const auto& [name, value] : settings.params) planner->params().setParam(name, value);
    planner->setProblemDefinition(pdef);
    planner->setup();
  }

  void free_states() {
    if (si && start_state) si->freeState(start_state), si->freeState(goal_state);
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

  /// The solution as grid steps; false when it does not end in the goal cell.
  bool rasterise(const og::PathGeometric& path, const Grid& g, const PlanRequest& req,
                 PlanResult& out) {
    pts.clear();
    for (size_t i = 0; i < path.getStateCount(); ++i) pts.push_back(pos(path.getState(i)));
    pts.front() = Vec2(req.start.x, req.start.y);
    if (settings.simplify && pts.size() > 2) {  // greedy: from each point, the farthest visible one
      size_t keep = 1;
      for (size_t i = 0; i + 1 < pts.size();) {
        size_t j = pts.size() - 1;
        while (j > i + 1 && !cells.motion_valid(pts[i], pts[j])) --j;
        pts[keep++] = pts[j];
        i = j;
      }
      pts.resize(keep);
    }
    // 4-connected chain of the cells passed through, loops cut.
    chain.clear();
    if (index_of.size() != static_cast<size_t>(g.size())) index_of.assign(static_cast<size_t>(g.size()), -1);
    auto push = [&](Cell c) {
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
    push(req.start);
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

  OmplSettings settings;
  Cells cells;
  std::uint64_t seed = 0;
  Rng rng;
  int width = -1, height = -1;
  ob::StateSpacePtr space;
  ob::SpaceInformationPtr si;
  ob::ProblemDefinitionPtr pdef;
  std::shared_ptr<ob::GoalState> goal;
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
  // Path conversion.
  std::vector<Vec2, Eigen::aligned_allocator<Vec2>> pts;
  std::vector<Cell> chain;
  std::vector<int> index_of;
};

OmplPlanner::OmplPlanner(OmplSettings s) : impl_(std::make_unique<Impl>(std::move(s))) {}

OmplPlanner::~OmplPlanner() {
  if (impl_) impl_->free_states();
}

PlannerCapabilities OmplPlanner::capabilities() const {
  return {.anytime = impl_->settings.algorithm == "RRTstar", .continuous = true};
}

void OmplPlanner::seed(std::uint64_t s) { impl_->seed = s; }

void OmplPlanner::clear() {
  if (impl_->planner) impl_->planner->clear();
}

void OmplPlanner::solve(const PlanRequest& req, const RiskMap& risk, const Termination& limit,
                        PlanResult& out) {
  Stopwatch clock;
  Impl& m = *impl_;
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
  m.cells.begin(g, req.start, risk.forecast());
  if (!m.cells.valid(req.goal)) return finish(PlanStatus::no_path);

  try {
    if (g.width() != m.width || g.height() != m.height) {
      m.free_states();
      m.build(g.width(), g.height());
    }
    // Every solve starts from a stream derived from (seed, t0).
    const std::uint64_t s = splitmix64(m.seed ^ splitmix64(static_cast<std::uint64_t>(req.t0)));
    m.rng.seed(s);
    m.reseedable->reseed(static_cast<std::uint32_t>(s >> 32) | 1u);
    xy(m.start_state)[0] = req.start.x, xy(m.start_state)[1] = req.start.y;
    xy(m.goal_state)[0] = req.goal.x, xy(m.goal_state)[1] = req.goal.y;
    m.planner->clear();
    m.pdef->clearSolutionPaths();
    m.pdef->clearStartStates();
    m.pdef->addStartState(m.start_state);
    m.goal->setState(m.goal_state);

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
    if (st == ob::PlannerStatus::INVALID_GOAL) return finish(PlanStatus::no_path);
    if (st != ob::PlannerStatus::EXACT_SOLUTION || !m.pdef->hasExactSolution())
      return finish(PlanStatus::limit_reached);
    const auto* path = m.pdef->getSolutionPath()->as<og::PathGeometric>();
    if (path == nullptr || path->getStateCount() == 0 || !m.rasterise(*path, g, req, out))
      return finish(PlanStatus::limit_reached);
    return finish(PlanStatus::found);
  } catch (const std::exception&) {
    return finish(PlanStatus::limit_reached);  // OMPL threw: a failure, reported as a status
  }
}

}  // namespace foresight::planners
