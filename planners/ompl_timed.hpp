// The time-aware OMPL space's checkers (planners/ompl_planner.hpp,
// "Time-aware variant"): a state's cell at its tick, motions only forward in
// time and within the speed limit, and the goal cell at any time. Private
// to the ompl_* sources.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/goals/GoalSampleableRegion.h>

#include "planners/ompl_validity.hpp"

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace foresight::planners::ompl_detail {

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


}  // namespace foresight::planners::ompl_detail
