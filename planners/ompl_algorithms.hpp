// The OMPL geometric planners the `ompl` plugin offers (planners/ompl_planner.hpp),
// made so that their own RNG member can be re-seeded: OMPL keeps it protected,
// hence a subclass per algorithm. Private to the ompl_* sources.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include <ompl/base/SpaceInformation.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>

namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace foresight::planners::ompl_detail {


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
inline ob::PlannerPtr make_seeded(const ob::SpaceInformationPtr& si, Reseedable** r) {
  auto p = std::make_shared<Seeded<P>>(si);
  if (r != nullptr) *r = p.get();
  return p;
}

inline ob::PlannerPtr make_ompl_planner(const std::string& name, const ob::SpaceInformationPtr& si,
                                 Reseedable** r) {
  if (name == "RRT") return make_seeded<og::RRT>(si, r);
  if (name == "RRTstar") return make_seeded<og::RRTstar>(si, r);
  if (name == "RRTConnect") return make_seeded<og::RRTConnect>(si, r);
  if (name == "PRM") return make_seeded<og::PRM>(si, r);
  throw std::logic_error("ompl: unknown algorithm " + name);
}

}  // namespace foresight::planners::ompl_detail
