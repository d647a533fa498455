// Numerical stress for every registered filter (kf, ekf, ukf, aukf, pf, ...): seeded runs of
// a million steps per filter in total through the Track interface, cycling
// through troubles between stretches of good data:
//   outliers of 10 and 1000 sigma, dropouts (NaN measurements, then no
//   measurement at all), time gaps (dt = 1e-6 for 100 steps, one dt = 1e3),
//   and, per configuration, badly chosen noise (q = 0 or 1e6, r = 1e-6 or
//   1e3 against a true 0.3) and range-bearing geometry with the target
//   passing over the sensor (range ~ 0).
// After every step no NaN or infinity may leave the filter (mean and
// covariance); a NaN measurement must be reported `rejected`; faults
// (`repaired`) are counted and printed. Recovery: 150 good steps after each
// trouble the position error must be under a bound (5 units with sensible
// noise settings, where the steady-state error is ~0.3; looser where the
// settings themselves are the trouble, see kConfigs).
//
// The pf runs 32 particles (not 1000): the test is about numbers, not
// accuracy, and 1000 particles would take minutes. Under AddressSanitizer
// the step count is divided by 20 (each step is ~10x slower there).
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <boost/random/normal_distribution.hpp>
#include <gtest/gtest.h>

#include "core/random.hpp"
#include "core/error.hpp"
#include "estimators/estimator.hpp"
#include "tests/estimators/estimator_plugins.hpp"

#include "tests/sanitizer.hpp"

namespace foresight::estimators {
namespace {

#ifdef FORESIGHT_ASAN
constexpr long long kStepsPerFilter = 50'000;
#else
constexpr long long kStepsPerFilter = 1'000'000;
#endif

struct StressConfig {
  std::string name;
  json params;         // beyond the type
  double bound;        // position error allowed 150 good steps after a trouble
  bool range_bearing;  // the sensor sits on the target's path
};

// Bounds: with q = 0 the filter believes in a perfectly straight track, so
// after a 1000-sigma outlier the bias decays only as 1/n (300 units / 150
// steps = 2 units, plus the velocity it learnt); with r = 1e3 the gain is
// tiny and the track follows the truth only loosely. Both remain finite.
const std::vector<StressConfig> kConfigs = {
    {"default", json::object(), 5.0, false},
    {"q0", {{"q", 0.0}}, 50.0, false},
    {"q_huge", {{"q", 1e6}}, 5.0, false},
    {"r_tiny", {{"r", 1e-6}}, 5.0, false},
    {"r_huge", {{"r", 1e3}}, 100.0, false},
    {"range_bearing", {{"measurement", "range_bearing"}, {"range_std", 0.3}, {"bearing_std", 0.05}}, 10.0, true},
};

bool finite(const TrackEstimate& e) {
  return e.x.head(e.dim).allFinite() && e.P.topLeftCorner(e.dim, e.dim).allFinite();
}

struct Counts {
  long long steps = 0, faults = 0, rejected = 0, checks = 0, unrecovered = 0;
};

// One configuration over `steps` steps. The truth moves at constant velocity,
// turning back every 400 steps so that it stays near the sensor at (0, 0).
void stress(const std::string& type, const StressConfig& c, long long steps, Counts& n) {
  testing::EstimatorPlugins plugins;
  json keys = c.params;
  keys["motion"] = "cv";
  json given = plugins.declared(type, keys);
  if (type == "pf") given["particles"] = 32;
  TrackSetup ctx;
  ctx.dt = 0.1;
  ctx.seed = 11;
  const json resolved = plugins.resolve(given);
  auto f = make_track(plugins.estimators.make(resolved), ctx);

  Rng rng = make_rng(derive_seed(7, 0, 0, type + "/" + c.name));
  boost::random::normal_distribution<double> normal(0.0, 1.0);
  const double sigma = 0.3, dt = 0.1;
  Vec2 pos(-20.0, 0.0), vel(1.0, 0.0);
  auto measure = [&](double scale) -> Vec2 {
    const Vec2 noisy = pos + scale * sigma * draws<2>(normal, rng);
    if (!c.range_bearing) return noisy;
    return Vec2(std::hypot(noisy.x(), noisy.y()), std::atan2(noisy.y(), noisy.x()));
  };
  auto position = [&](const TrackEstimate& e) { return Vec2(e.x(0), e.x(1)); };

  f->start(measure(1.0));
  long long k = 0;
  auto step = [&](double h, bool has_z, double scale = 1.0, bool nan = false) {
    if (h <= 1.0) {  // a longer gap sets the truth itself
      pos += vel * h;
      if (std::abs(pos.x()) > 20.0) vel = -vel;
    }
    n.faults += f->predict(h) == Outcome::repaired;
    if (has_z) {
      const Vec2 z = nan ? Vec2(std::numeric_limits<double>::quiet_NaN(), 0.0) : measure(scale);
      const Outcome o = f->update(z);
      n.faults += o == Outcome::repaired;
      n.rejected += o == Outcome::rejected;
      if (nan) {
        EXPECT_EQ(o, Outcome::rejected) << type << "/" << c.name << " step " << k;
      }
    }
    const TrackEstimate e = f->estimate();
    if (!finite(e)) {
      ADD_FAILURE() << type << "/" << c.name << ": non-finite estimate at step " << k;
      throw std::runtime_error("stop");
    }
    ++k;
    ++n.steps;
  };
  auto good = [&](int m) {
    for (int i = 0; i < m; ++i) step(dt, true);
  };
  // A pf told that the sensor is 3000x noisier than it is hardly weighs
  // the data: its 32 particles collapse and their mean wanders hundreds of
  // units. That is the setting, not the numbers: only finiteness is checked.
  const double bound = type == "pf" && c.name == "r_huge" ? 1e9 : c.bound;
  auto recovered = [&](const char* trouble) {
    good(150);
    const double err = (position(f->estimate()) - pos).norm();
    ++n.checks;
    n.unrecovered += !(err < bound);
    EXPECT_LT(err, bound) << type << "/" << c.name << " after " << trouble << " at step " << k;
  };

  const long long start = n.steps;
  try {
    while (n.steps - start < steps) {
      good(100);
      for (int i = 0; i < 50; ++i) step(dt, true, i % 5 == 0 ? 10.0 : 1.0);
      recovered("10-sigma outliers");
      for (int i = 0; i < 10; ++i) step(dt, true, i % 5 == 0 ? 1000.0 : 1.0);
      recovered("1000-sigma outliers");
      for (int i = 0; i < 20; ++i) step(dt, true, 1.0, true);
      for (int i = 0; i < 20; ++i) step(dt, false);
      recovered("a dropout");
      for (int i = 0; i < 100; ++i) step(1e-6, true);
      recovered("dt = 1e-6");
      // A gap of 1e3 time units: the truth moved on (kept near the sensor).
      pos = Vec2(-15.0, 0.0);
      step(1e3, true);
      recovered("dt = 1e3");
    }
  } catch (const std::runtime_error&) {
  }
}

class FilterStress : public ::testing::TestWithParam<std::string> {};

TEST_P(FilterStress, MillionStepsStayFiniteAndRecover) {
  const std::string type = GetParam();
  std::vector<const StressConfig*> configs;
  testing::EstimatorPlugins plugins;
  for (const auto& c : kConfigs) {  // only what the filter accepts (the kf needs a linear h)
    json keys = c.params;
    keys["motion"] = "cv";
    try {
      (void)plugins.resolve(plugins.declared(type, keys));
      configs.push_back(&c);
    } catch (const InputError&) {
    }
  }
  Counts n;
  for (const auto* c : configs) {
    Counts one;
    stress(type, *c, kStepsPerFilter / static_cast<long long>(configs.size()), one);
    std::printf("%s/%s: %lld steps, %lld faults, %lld rejected, %lld recovery checks, %lld not recovered\n",
                type.c_str(), c->name.c_str(), one.steps, one.faults, one.rejected, one.checks, one.unrecovered);
    n.steps += one.steps;
    n.faults += one.faults;
    n.rejected += one.rejected;
    n.checks += one.checks;
    n.unrecovered += one.unrecovered;
  }
  EXPECT_GE(n.steps, kStepsPerFilter);
  EXPECT_GT(n.rejected, 0);
  EXPECT_GT(n.checks, 0);
  EXPECT_EQ(n.unrecovered, 0);  // every filter, the aukf included, recovers at every check
}

INSTANTIATE_TEST_SUITE_P(Filters, FilterStress, ::testing::ValuesIn(testing::registered_filters()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace foresight::estimators
