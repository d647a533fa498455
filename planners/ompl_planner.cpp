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
#include <ompl/base/goals/GoalSampleableRegion.h>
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

// --- States and sampling from our own seeded engine ---------------------------

// Untimed states are RealVectorStateSpace(2) states; timed ones compound
// states (x, y) + (t), t in ticks after t0.
using RealState = ob::RealVectorStateSpace::StateType;
double* xy(ob::State* s) { return s->as<RealState>()->values; }
const double* xy(const ob::State* s) { return s->as<RealState>()->values; }
Vec2 pos(const ob::State* s) { return {xy(s)[0], xy(s)[1]}; }
double* txy(ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(0)->values; }
const double* txy(const ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(0)->values; }
double& ttime(ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(1)->values[0]; }
double ttime(const ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(1)->values[0]; }
Vec2 tpos(const ob::State* s) { return {txy(s)[0], txy(s)[1]}; }

/// Uniform in [a, b), or a when the interval is empty (Boost's distribution
/// would loop for ever on a == b).
double uniform(Rng& rng, double a, double b) {
  return a < b ? boost::random::uniform_real_distribution<double>(a, b)(rng) : a;
}

/// The sampling box: x, y and (timed) t. Timed samples are drawn in free
/// cells reachable from the start, at times t with d_s / v <= t <= T - d_g / v,
/// d_s and d_g the static grid distances (4-neighbour moves, less one for
/// the freedom inside cells) from the start and to the goal, v the speed:
/// only times at which the point can be reached and the goal still reached
/// within the window. A heuristic for sampling only; validity decides.
struct Box {
  int dims = 2;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  const Grid* grid = nullptr;
  const std::vector<int>* from_start = nullptr;
  const std::vector<int>* to_goal = nullptr;
  double speed = 1.0;
};

/// Uniform, near-uniform and Gaussian samples in the box, from a shared engine.
template <bool Timed>
class BoxSampler final : public ob::StateSampler {
 public:
  BoxSampler(const ob::StateSpace* space, Rng* rng, const Box* box)
      : ob::StateSampler(space), rng_(rng), box_(box) {}
  void sampleUniform(ob::State* s) override {
    for (int attempt = 0;; ++attempt) {
      for (int i = 0; i < box_->dims; ++i) at(s, i) = uniform(*rng_, box_->lo[i], box_->hi[i]);
      if constexpr (Timed) {
        if (attempt >= 16) return;  // give up the heuristic: a uniform sample
        const Cell c = cell_of(Vec2(at(s, 0), at(s, 1)));
        const auto i = static_cast<size_t>(box_->grid->index(c));
        const int ds = (*box_->from_start)[i], dg = (*box_->to_goal)[i];
        if (ds < 0 || dg < 0) continue;
        const double lo = std::max(ds - 1, 0) / box_->speed;
        const double hi = box_->hi[2] - std::max(dg - 1, 0) / box_->speed;
        if (lo > hi) continue;
        at(s, 2) = uniform(*rng_, lo, hi);
      }
      return;
    }
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double d) override {
    for (int i = 0; i < box_->dims; ++i) {
      const double c = at(const_cast<ob::State*>(near), i);
      const double a = std::max(box_->lo[i], c - d), b = std::min(box_->hi[i], c + d);
      at(s, i) = uniform(*rng_, a, b);
    }
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double sd) override {
    for (int i = 0; i < box_->dims; ++i) {
      const double c = at(const_cast<ob::State*>(mean), i);
      at(s, i) = std::clamp(boost::random::normal_distribution<double>(c, sd)(*rng_), box_->lo[i], box_->hi[i]);
    }
  }

 private:
  static double& at(ob::State* s, int i) {
    if constexpr (Timed) return i < 2 ? txy(s)[i] : ttime(s);
    else return xy(s)[i];
  }
  Rng* rng_;
  const Box* box_;
};

// --- Cell validity: static grid plus FCL discs -------------------------------

/// Visits the cells that segment a -> b passes through, in order, each sharing
/// a side with the previous one, as visit(cell, u) with u in [0, 1] the
/// parameter where the segment enters the cell (0 for the first). Where the
/// segment goes exactly through a cell corner the x-neighbour is visited, and
/// with `corners` the y-neighbour too (a check must see both; a chain takes
/// one). Stops when visit() returns false.
template <class F>
bool walk(const Vec2& a, const Vec2& b, bool corners, F&& visit) {
  Cell c = cell_of(a);
  const Cell e = cell_of(b);
  if (!visit(c, 0.0)) return false;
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
    double u = 0.0;
    if (mx && my) {
      u = std::clamp(std::min(tx, ty), 0.0, 1.0);
      if (!visit(Cell{c.x + sx, c.y}, u)) return false;
      if (corners && !visit(Cell{c.x, c.y + sy}, u)) return false;
      c.x += sx, c.y += sy, tx += ddx, ty += ddy;
    } else if (mx) {
      u = std::clamp(tx, 0.0, 1.0);
      c.x += sx, tx += ddx;
    } else {
      u = std::clamp(ty, 0.0, 1.0);
      c.y += sy, ty += ddy;
    }
    if (!visit(c, u)) return false;
  }
  return true;
}

bool on_pair(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data);

/// Which cells the robot may stand in, per forecast tick (see the header).
/// Untimed: one layer holding the discs of every tick. Timed: layer k holds
/// tick k's discs; ticks beyond the horizon use the last layer.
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
  void begin(const Grid& g, Cell start, const Forecast* f, bool timed) {
    grid_ = &g;
    cells_ = g.size();
    start_ = g.index(start);
    const int ticks = f ? f->horizon() + 1 : 1;
    const int layers = timed ? ticks : 1;
    const size_t n = static_cast<size_t>(layers) * static_cast<size_t>(cells_);
    if (stamp_.size() != n) {
      stamp_.assign(n, 0);
      ok_.assign(n, 0);
      gen_ = 0;
    }
    if (++gen_ == 0) {  // wrapped: forget all stamps
      std::fill(stamp_.begin(), stamp_.end(), 0);
      gen_ = 1;
    }
    if (layers_.size() != static_cast<size_t>(layers)) layers_.resize(static_cast<size_t>(layers));
    last_ = layers - 1;
    const int count = f ? f->count() : 0;
    for (int l = 0; l < layers; ++l)
      update_layer(layers_[static_cast<size_t>(l)], f, count, timed ? l : 0, timed ? l + 1 : (f ? ticks : 0));
  }

  /// A cell the robot may stand in at tick k after t0 (k = 0: now).
  bool valid(Cell c, int k = 0) {
    if (!grid_->in_bounds(c)) return false;
    const int i = grid_->index(c);
    if (grid_->blocked(i)) return false;
    const int l = k < last_ ? k : last_;
    Layer& layer = layers_[static_cast<size_t>(l)];
    if (layer.active == 0 || (k == 0 && i == start_)) return true;
    const size_t u = static_cast<size_t>(l) * static_cast<size_t>(cells_) + static_cast<size_t>(i);
    if (stamp_[u] != gen_) {
      stamp_[u] = gen_;
      ok_[u] = !hits_disc(layer, c);
    }
    return ok_[u] != 0;
  }

  int last_layer() const { return last_; }

  /// Untimed motion: every cell the segment passes through is valid.
  bool motion_valid(const Vec2& a, const Vec2& b) {
    return walk(a, b, true, [this](Cell c, double) { return valid(c); });
  }

 private:
  struct Disc {
    std::shared_ptr<fcl::Sphered> shape;
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  struct Layer {
    std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager =
        std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
    std::vector<Disc> discs;
    int active = 0;
  };

  /// Layer = the discs of forecast ticks k0 .. k1 - 1 of every obstacle.
  void update_layer(Layer& layer, const Forecast* f, int count, int k0, int k1) {
    const size_t slots = static_cast<size_t>(count) * static_cast<size_t>(std::max(k1 - k0, 0));
    if (slots != layer.discs.size()) {  // (re)register once per change of size
      layer.manager->clear();
      while (layer.discs.size() < slots) {
        auto shape = std::make_shared<fcl::Sphered>(1.0);
        layer.discs.push_back({shape, std::make_unique<fcl::CollisionObjectd>(shape)});
      }
      layer.discs.resize(slots);
      for (auto& d : layer.discs) layer.manager->registerObject(d.object.get());
      layer.manager->setup();
    }
    layer.active = 0;
    size_t slot = 0;
    for (int k = k0; k < k1; ++k) {
      for (int i = 0; i < count; ++i, ++slot) {
        Disc& d = layer.discs[slot];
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
          ++layer.active;
        }
        d.shape->radius = r;
        d.shape->computeLocalAABB();
        d.object->setTranslation(fcl::Vector3d(m.x(), m.y(), 0.0));
        d.object->computeAABB();
      }
    }
    if (slots > 0) layer.manager->update();
  }

  bool hits_disc(Layer& layer, Cell c) {
    robot_->setTranslation(fcl::Vector3d(c.x, c.y, 0.0));
    robot_->computeAABB();
    query_.hit = false;
    layer.manager->collide(robot_.get(), &query_, on_pair);
    return query_.hit;
  }

  const OmplSettings& s_;
  const Grid* grid_ = nullptr;
  int cells_ = 0;
  int start_ = -1;
  int last_ = 0;
  std::vector<std::uint32_t> stamp_;
  std::vector<std::uint8_t> ok_;
  std::uint32_t gen_ = 0;
  std::vector<Layer> layers_;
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

/// Timed validity: the state's cell at its tick.
class TimedValidity final : public ob::StateValidityChecker {
 public:
  TimedValidity(const ob::SpaceInformationPtr& si, Cells* cells)
      : ob::StateValidityChecker(si), cells_(cells) {}
  bool isValid(const ob::State* s) const override {
    const double t = ttime(s);
    return t >= 0.0 && cells_->valid(cell_of(tpos(s)), static_cast<int>(std::floor(t)));
  }

 private:
  Cells* cells_;
};

/// Timed motion check (see the header): forward in time, within the speed
/// limit (L1, cells per tick), every cell passed through valid at every tick
/// of its occupancy and one tick more.
class TimedMotion final : public ob::MotionValidator {
 public:
  TimedMotion(const ob::SpaceInformationPtr& si, Cells* cells, long long* checks, double speed)
      : ob::MotionValidator(si), cells_(cells), checks_(checks), speed_(speed) {}
  bool check(const Vec2& a, double ta, const Vec2& b, double tb) const {
    const double dt = tb - ta;
    const double l1 = std::abs(b.x() - a.x()) + std::abs(b.y() - a.y());
    if (!(dt >= 0.0) || l1 > speed_ * dt + 1e-9) return false;
    const int last = cells_->last_layer();
    auto occupied = [&](Cell c, double u0, double u1) {
      const int k0 = static_cast<int>(std::floor(ta + u0 * dt));
      const int k1 = static_cast<int>(std::floor(ta + u1 * dt)) + 1;
      const int hi = std::min(k1, std::max(k0, last) + 1);  // layers beyond the last are all alike
      for (int k = k0; k <= hi; ++k)
        if (!cells_->valid(c, k)) return false;
      return true;
    };
    Cell prev{};
    double u_prev = 0.0;
    bool have = false;
    const bool ok = walk(a, b, true, [&](Cell c, double u) {
      if (have && !occupied(prev, u_prev, u)) return false;
      prev = c, u_prev = u, have = true;
      return true;
    });
    return ok && occupied(prev, u_prev, 1.0);
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2) const override {
    ++*checks_;
    const bool ok = check(tpos(s1), ttime(s1), tpos(s2), ttime(s2));
    ++(ok ? valid_ : invalid_);
    return ok;
  }
  bool checkMotion(const ob::State* s1, const ob::State* s2,
                   std::pair<ob::State*, double>& last) const override {
    if (checkMotion(s1, s2)) return true;
    const Vec2 a = tpos(s1), b = tpos(s2);
    const double ta = ttime(s1), tb = ttime(s2);
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 30; ++it) {
      const double mid = 0.5 * (lo + hi);
      (check(a, ta, a + mid * (b - a), ta + mid * (tb - ta)) ? lo : hi) = mid;
    }
    if (last.first != nullptr) {
      const Vec2 p = a + lo * (b - a);
      txy(last.first)[0] = p.x(), txy(last.first)[1] = p.y();
      ttime(last.first) = ta + lo * (tb - ta);
    }
    last.second = lo;
    return false;
  }

 private:
  Cells* cells_;
  long long* checks_;
  double speed_;
};

/// The goal cell at any time: samples at the goal cell's centre, times
/// uniform between the earliest possible arrival and the window's end.
class TimedGoal final : public ob::GoalSampleableRegion {
 public:
  TimedGoal(const ob::SpaceInformationPtr& si, Rng* rng) : ob::GoalSampleableRegion(si), rng_(rng) {
    setThreshold(0.49);  // within the goal cell
  }
  void set(const Vec2& goal, double t_min, double t_max) {
    goal_ = goal, t_min_ = t_min, t_max_ = std::max(t_min, t_max);
  }
  double distanceGoal(const ob::State* s) const override { return (tpos(s) - goal_).norm(); }
  void sampleGoal(ob::State* s) const override {
    txy(s)[0] = goal_.x(), txy(s)[1] = goal_.y();
    ttime(s) = uniform(*rng_, t_min_, t_max_);
  }
  unsigned int maxSampleCount() const override { return std::numeric_limits<unsigned int>::max(); }

 private:
  Rng* rng_;
  Vec2 goal_ = Vec2::Zero();
  double t_min_ = 0.0, t_max_ = 0.0;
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
      param::boolean("timed", false,
                     "plan in (x, y, t): time only forward, the forecast's discs at each tick, waits"),
      param::number("speed", 1.0, 0.05, 1.0,
                    "timed: speed limit, cells per tick (L1: |dx| + |dy| <= speed * dt)"),
      param::integer("time_window", 0, 0, 1e7, "timed: ticks after t0 the plan may use; 0 = 2 (W + H) / speed"),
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
  if (resolved.at("timed").get<bool>() && resolved.at("algorithm").get<std::string>() == "PRM")
    input_error(at.child("algorithm"),
                "PRM cannot plan with \"timed\": its undirected roadmap could run backwards in time");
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
  s.gamma = chi2_quantile(p.number("gate_probability"), 2);
  s.obstacle_radius = p.number("obstacle_radius");
  s.robot_radius = p.number("robot_radius");
  s.max_radius = p.number("max_radius");
  s.log = p.boolean("log");
  s.timed = p.boolean("timed");
  s.speed = p.number("speed");
  s.time_window = p.integer("time_window");
  return s;
}

// --- The planner ---------------------------------------------------------------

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
