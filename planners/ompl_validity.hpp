// Validity on the grid for the OMPL planner (planners/ompl_planner.hpp,
// "State space" and "Motions"): state access, the seeded box sampler, the
// exact grid traversal of a segment, the cells the robot may stand in (static
// grid + FCL discs of the forecast, per tick) and the untimed validity and
// motion checkers. Private to the ompl_* sources.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>

#include "core/grid.hpp"
#include "core/random.hpp"
#include "planners/ompl_planner.hpp"
#include "planners/risk.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace foresight::planners::ompl_detail {

// --- States and sampling from our own seeded engine ---------------------------

// Untimed states are RealVectorStateSpace(2) states; timed ones compound
// states (x, y) + (t), t in ticks after t0.
using RealState = ob::RealVectorStateSpace::StateType;
inline double* xy(ob::State* s) { return s->as<RealState>()->values; }
inline const double* xy(const ob::State* s) { return s->as<RealState>()->values; }
inline Vec2 pos(const ob::State* s) { return {xy(s)[0], xy(s)[1]}; }
inline double* txy(ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(0)->values; }
inline const double* txy(const ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(0)->values; }
inline double& ttime(ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(1)->values[0]; }
inline double ttime(const ob::State* s) { return s->as<ob::CompoundState>()->as<RealState>(1)->values[0]; }
inline Vec2 tpos(const ob::State* s) { return {txy(s)[0], txy(s)[1]}; }

/// Uniform in [a, b), or a when the interval is empty (Boost's distribution
/// would loop for ever on a == b).
inline double uniform(Rng& rng, double a, double b) {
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
inline bool walk(const Vec2& a, const Vec2& b, bool corners, F&& visit) {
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

inline bool on_pair(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data);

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

inline bool on_pair(fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data) {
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


}  // namespace foresight::planners::ompl_detail
