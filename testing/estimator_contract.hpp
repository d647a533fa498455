// The estimator contract (GoogleTest): what every estimator plugin promises
// (estimators/estimator.hpp), whatever its model. After reset() nothing is
// tracked (an oracle excepted once it has stepped); forecasts are filled for
// the requested shape, finite and symmetric positive semi-definite, mixtures
// with weights summing to 1 and matching moments; forecast() changes neither
// the belief nor later steps; non-finite and unknown measurements are
// rejected, counted, and change nothing; two steps at one tick equal one
// step with all the measurements; an estimator that needs no truth also
// runs as one track (make_track), as `foresight track` and the studies use it.
//
// Tolerance for symmetry and semi-definiteness, 1e-12 relative: covariances
// of a few cells^2 carry rounding of ~1e-16; a broken covariance (a sign, a
// missing term) is off by far more.
//
// Run it in one test source of a program linked with foresight::testing
// (in-tree: tests/estimators/contract_test.cpp, against every registered
// estimator; a plugin library: testing/plugins.hpp builds the cases):
//
//   using foresight::testing::EstimatorContract;  // (the macro takes a plain name)
//   INSTANTIATE_TEST_SUITE_P(Mine, EstimatorContract, ::testing::ValuesIn(cases),
//                            foresight::testing::EstimatorCase::name_of);
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <boost/random/normal_distribution.hpp>

#include "core/error.hpp"
#include "core/random.hpp"
#include "estimators/estimator.hpp"
#include "worlds/axis_bounce.hpp"
#include "worlds/gaussian_sensor.hpp"
#include "testing/plugin_case.hpp"
#include "worlds/world.hpp"

namespace foresight::testing {

/// One estimator under test (testing/plugin_case.hpp): its name and a maker
/// of fresh instances with its defaults.
using EstimatorCase = PluginCase<estimators::Estimator>;

using estimators::Estimator;
using estimators::EstimatorSetup;
using estimators::Outcome;
using estimators::Track;
using estimators::TrackEstimate;
using estimators::TrackSetup;
using estimators::make_track;

inline bool finite(const Vec2& v) { return v.allFinite(); }
inline bool finite(const Mat2& m) { return m.allFinite(); }

// Symmetric positive semi-definite, to rounding.
inline ::testing::AssertionResult spsd(const Mat2& c) {
  const double tol = 1e-12 * (1.0 + c.cwiseAbs().maxCoeff());
  if (std::abs(c(0, 1) - c(1, 0)) > tol)
    return ::testing::AssertionFailure() << "not symmetric: " << c(0, 1) << " vs " << c(1, 0);
  const double scale = 1.0 + c.cwiseAbs().maxCoeff();  // the determinant is of size scale^2
  if (c(0, 0) < -tol || c(1, 1) < -tol || c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0) < -tol * scale)
    return ::testing::AssertionFailure() << "not positive semi-definite:\n" << c;
  return ::testing::AssertionSuccess();
}

class EstimatorContract : public ::testing::TestWithParam<EstimatorCase> {
 protected:
  static constexpr int kW = 30, kH = 20, kCount = 6, kMaxHorizon = 8;
  static constexpr double kNoise = 0.3;

  EstimatorContract()
      : sensor_(Params(json{{"noise_std", kNoise}, {"range", 0.0}, {"detection_prob", 1.0}})) {}

  void SetUp() override {
    a_ = make();
    needs_truth_ = a_->capabilities().needs_truth;
    const Grid grid(kW, kH);
    auto motion = std::make_shared<worlds::AxisBounce>(kCount, 0.2, 1.0, false);
    Rng rng = make_rng(derive_seed(5, 0, 0, "world"));
    std::vector<worlds::Obstacle> obs;
    motion->place(grid, {1, 1}, {kW - 2, kH - 2}, rng, obs);
    world_ = std::make_unique<worlds::World>(grid, Cell{1, 1}, Cell{kW - 2, kH - 2}, motion,
                                             std::move(obs));
  }

  std::unique_ptr<Estimator> make() const { return GetParam().make(); }
  EstimatorSetup setup(int count = kCount) const { return {kW, kH, count, 1.0, kNoise}; }

  // This tick's measurements, without the ids listed in `untracked`.
  std::vector<Measurement> measure(std::vector<int> untracked = {kCount - 2, kCount - 1}) {
    std::vector<Measurement> z, out;
    sensor_.measure(*world_, world_->start(), sensor_rng_, z);
    for (const auto& m : z)
      if (std::find(untracked.begin(), untracked.end(), m.id) == untracked.end()) out.push_back(m);
    return out;
  }

  void step(Estimator& e, int tick, const std::vector<Measurement>& z) {
    if (needs_truth_) world_->truth_window(kMaxHorizon, truth_);
    e.step(tick, z, needs_truth_ ? &truth_ : nullptr);
  }

  // Runs `ticks` ticks of world and measurements into every estimator of `es`.
  void run(std::vector<Estimator*> es, int ticks) {
    for (int k = 0; k < ticks; ++k, ++tick_) {
      if (tick_ > 0) world_->step();
      const auto z = measure();
      for (Estimator* e : es) step(*e, tick_, z);
    }
  }

  // A forecast whose entries are NaN until written, so that "filled" can be checked.
  static void poison(Forecast& f, int count, int horizon) {
    f.reset(0, count, horizon);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int k = 0; k <= horizon; ++k)
      for (int i = 0; i < count; ++i) {
        f.mean(k, i) = Vec2::Constant(nan);
        f.cov(k, i) = Mat2::Constant(nan);
      }
  }

  // Finite SPSD Gaussians; a mixture's weights are positive and sum to 1,
  // its terms are finite SPSD and its moments are mean(k, i), cov(k, i).
  void expect_well_formed(const Forecast& f, int count, int horizon) {
    ASSERT_EQ(f.count(), count);
    ASSERT_EQ(f.horizon(), horizon);
    for (int i = 0; i < count; ++i) {
      if (!f.valid(i)) continue;
      for (int k = 0; k <= horizon; ++k) {
        EXPECT_TRUE(finite(f.mean(k, i))) << "obstacle " << i << " tick +" << k;
        EXPECT_TRUE(finite(f.cov(k, i))) << "obstacle " << i << " tick +" << k;
        EXPECT_TRUE(spsd(f.cov(k, i))) << "obstacle " << i << " tick +" << k;
        const int n = f.components(k, i);
        ASSERT_GE(n, 1);
        ASSERT_LE(n, f.max_components());
        if (n == 1) continue;
        double sum = 0;
        Vec2 m = Vec2::Zero();
        for (int j = 0; j < n; ++j) {
          EXPECT_GE(f.weight(k, i, j), 0.0);
          EXPECT_TRUE(finite(f.mean(k, i, j)) && finite(f.cov(k, i, j)));
          EXPECT_TRUE(spsd(f.cov(k, i, j))) << "obstacle " << i << " tick +" << k << " term " << j;
          sum += f.weight(k, i, j);
          m += f.weight(k, i, j) * f.mean(k, i, j);
        }
        EXPECT_NEAR(sum, 1.0, 1e-12);
        Mat2 c = Mat2::Zero();
        for (int j = 0; j < n; ++j) {
          const Vec2 d = f.mean(k, i, j) - m;
          c += f.weight(k, i, j) * (f.cov(k, i, j) + d * d.transpose());
        }
        const double tol = 1e-9 * (1.0 + f.cov(k, i).cwiseAbs().maxCoeff());
        EXPECT_LT((m - f.mean(k, i)).cwiseAbs().maxCoeff(), tol) << "obstacle " << i << " tick +" << k;
        EXPECT_LT((c - f.cov(k, i)).cwiseAbs().maxCoeff(), tol) << "obstacle " << i << " tick +" << k;
      }
    }
  }

  static void expect_same(const Forecast& a, const Forecast& b) {
    ASSERT_EQ(a.count(), b.count());
    ASSERT_EQ(a.horizon(), b.horizon());
    for (int i = 0; i < a.count(); ++i) {
      ASSERT_EQ(a.valid(i), b.valid(i)) << "obstacle " << i;
      if (!a.valid(i)) continue;
      for (int k = 0; k <= a.horizon(); ++k) {
        EXPECT_EQ(a.mean(k, i), b.mean(k, i)) << "obstacle " << i << " tick +" << k;
        EXPECT_EQ(a.cov(k, i), b.cov(k, i)) << "obstacle " << i << " tick +" << k;
      }
    }
  }

  worlds::GaussianSensor sensor_;
  Rng sensor_rng_ = make_rng(derive_seed(5, 0, 0, "sensor"));
  std::unique_ptr<worlds::World> world_;
  TruthWindow truth_;
  std::unique_ptr<Estimator> a_;
  bool needs_truth_ = false;
  int tick_ = 0;
};

TEST_P(EstimatorContract, ForecastIsFilledFiniteAndSymmetricPositiveSemiDefinite) {
  a_->reset(setup());
  run({a_.get()}, 6);
  for (int horizon : {5, kMaxHorizon}) {
    Forecast f;
    poison(f, 2, 1);  // wrong shape before: forecast() must reshape
    poison(f, kCount, horizon);
    a_->forecast(horizon, f);
    expect_well_formed(f, kCount, horizon);
    int valid = 0;
    for (int i = 0; i < kCount; ++i) valid += f.valid(i);
    EXPECT_GE(valid, kCount - 2);
    // The current estimate is near the truth (noise 0.3: 2 cells is > 6 sigma).
    for (int i = 0; i < kCount; ++i)
      if (f.valid(i)) {
        EXPECT_LT((f.mean(0, i) - world_->obstacles()[size_t(i)].p).norm(), 2.0) << "obstacle " << i;
      }
  }
}

TEST_P(EstimatorContract, UntrackedIdsAreInvalid) {
  a_->reset(setup());
  Forecast f;
  a_->forecast(3, f);
  ASSERT_EQ(f.count(), kCount);
  // Before the first step nothing is known, not even by an oracle.
  for (int i = 0; i < kCount; ++i) EXPECT_FALSE(f.valid(i)) << "before any step, " << i;
  run({a_.get()}, 4);  // ids kCount-2 and kCount-1 are never measured
  a_->forecast(3, f);
  for (int i = 0; i < kCount - 2; ++i) EXPECT_TRUE(f.valid(i)) << "measured obstacle " << i;
  // An oracle knows the unmeasured obstacles too, from the truth.
  EXPECT_EQ(f.valid(kCount - 2), needs_truth_);
  EXPECT_EQ(f.valid(kCount - 1), needs_truth_);
}

TEST_P(EstimatorContract, ResetForgetsEverything) {
  a_->reset(setup());
  run({a_.get()}, 3);
  a_->reset(setup(3));
  Forecast f;
  a_->forecast(2, f);
  EXPECT_EQ(f.count(), 3);
  EXPECT_EQ(f.horizon(), 2);
  EXPECT_EQ(a_->status().rejected, 0);
  EXPECT_EQ(a_->status().faults, 0);
  if (!needs_truth_) {
    for (int i = 0; i < 3; ++i) EXPECT_FALSE(f.valid(i)) << "obstacle " << i;
  }
}

// Bad measurements change nothing: B sees the same good measurements as A,
// A also gets NaN, infinite and unknown-id ones (one of them for an obstacle
// not tracked yet, which must stay untracked).
TEST_P(EstimatorContract, RejectsNonFiniteAndUnknownMeasurements) {
  auto b = make();
  a_->reset(setup());
  b->reset(setup());
  run({a_.get(), b.get()}, 4);
  world_->step();
  const auto z = measure();
  ASSERT_FALSE(z.empty());
  std::vector<Measurement> bad = z;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  bad.insert(bad.begin(), {0, Vec2(nan, 3.0)});
  bad.push_back({1, Vec2(4.0, inf)});
  bad.push_back({kCount - 1, Vec2(-inf, nan)});  // untracked id, non-finite
  bad.push_back({-1, Vec2(5.0, 5.0)});
  bad.push_back({kCount, Vec2(5.0, 5.0)});
  bad.push_back({1 << 30, Vec2(5.0, 5.0)});
  step(*a_, tick_, bad);
  step(*b, tick_, z);
  Forecast fa, fb;
  a_->forecast(4, fa);
  b->forecast(4, fb);
  expect_same(fa, fb);
  expect_well_formed(fa, kCount, 4);
  if (!needs_truth_) {
    EXPECT_FALSE(fa.valid(kCount - 1)) << "a non-finite measurement started a track";
  }
  // Every estimator counts each rejection, the oracle too (it checks the
  // measurements it does not use).
  EXPECT_EQ(a_->status().rejected - b->status().rejected, 6);
  EXPECT_EQ(a_->status().faults, b->status().faults);
}

TEST_P(EstimatorContract, ForecastZeroIsTheCurrentEstimate) {
  a_->reset(setup());
  run({a_.get()}, 5);
  Forecast f0, f5;
  poison(f0, kCount, 0);
  a_->forecast(0, f0);
  expect_well_formed(f0, kCount, 0);
  a_->forecast(5, f5);
  for (int i = 0; i < kCount; ++i) {
    ASSERT_EQ(f0.valid(i), f5.valid(i));
    if (!f0.valid(i)) continue;
    EXPECT_EQ(f0.mean(0, i), f5.mean(0, i));
    EXPECT_EQ(f0.cov(0, i), f5.cov(0, i));
  }
}

// forecast() rolls copies: calling it changes neither the belief nor later steps.
TEST_P(EstimatorContract, ForecastDoesNotChangeTheBelief) {
  auto b = make();
  a_->reset(setup());
  b->reset(setup());
  Forecast scratch;
  for (int k = 0; k < 5; ++k, ++tick_) {
    if (tick_ > 0) world_->step();
    const auto z = measure();
    step(*a_, tick_, z);
    step(*b, tick_, z);
    a_->forecast(kMaxHorizon, scratch);  // only A forecasts in between
  }
  Forecast fa, fb;
  a_->forecast(kMaxHorizon, fa);
  b->forecast(kMaxHorizon, fb);
  expect_same(fa, fb);
}

TEST_P(EstimatorContract, EmptyMeasurementListsAreFine) {
  a_->reset(setup());
  step(*a_, 0, {});
  Forecast f;
  a_->forecast(3, f);
  expect_well_formed(f, kCount, 3);
  run({a_.get()}, 3);
  for (int k = 0; k < 4; ++k, ++tick_) {  // ticks with no measurement at all
    world_->step();
    step(*a_, tick_, {});
  }
  poison(f, kCount, 3);
  a_->forecast(3, f);
  expect_well_formed(f, kCount, 3);
  if (!needs_truth_) {
    for (int i = 0; i < kCount - 2; ++i) EXPECT_TRUE(f.valid(i)) << "track " << i << " was lost";
  }
  EXPECT_EQ(a_->status().rejected, 0);
}

// A tick's measurements given in two steps at that tick are the same as one
// step with all of them (the contract of step(), estimator.hpp).
TEST_P(EstimatorContract, ASecondStepAtTheSameTickAddsMeasurements) {
  auto b = make();
  a_->reset(setup());
  b->reset(setup());
  for (int k = 0; k < 5; ++k, ++tick_) {
    if (tick_ > 0) world_->step();
    const auto z = measure();
    step(*b, tick_, z);
    const size_t half = z.size() / 2;
    step(*a_, tick_, std::vector<Measurement>(z.begin(), z.begin() + static_cast<long>(half)));
    step(*a_, tick_, std::vector<Measurement>(z.begin() + static_cast<long>(half), z.end()));
  }
  Forecast fa, fb;
  a_->forecast(kMaxHorizon, fa);
  b->forecast(kMaxHorizon, fb);
  expect_same(fa, fb);
}

// Every estimator that runs on measurements alone runs as one track
// (make_track: its own single-track filter, or its bank ticking by dt).
TEST_P(EstimatorContract, RunsAsOneTrack) {
  if (needs_truth_) {
    EXPECT_THROW(make_track(make(), TrackSetup{}), InputError);
    return;
  }
  TrackSetup s;
  s.max_x = kW - 1;
  s.max_y = kH - 1;
  s.measurement_std = kNoise;
  auto t = make_track(make(), s);
  ASSERT_FALSE(t->started());
  EXPECT_EQ(t->start(Vec2(std::nan(""), 1.0)), Outcome::rejected);
  EXPECT_FALSE(t->started());
  const Vec2 p0(5.0, 6.0), v(0.5, 0.0);
  EXPECT_EQ(t->start(p0), Outcome::ok);
  EXPECT_TRUE(t->started());
  Rng rng = make_rng(3);
  boost::random::normal_distribution<double> n01(0.0, 1.0);
  for (int k = 1; k <= 20; ++k) {
    EXPECT_NE(t->predict(1.0), Outcome::rejected);
    const double nx = n01(rng), ny = n01(rng);  // in this order on every compiler
    EXPECT_NE(t->update(p0 + k * v + kNoise * Vec2(nx, ny)), Outcome::rejected);
  }
  EXPECT_EQ(t->update(Vec2(std::nan(""), 0.0)), Outcome::rejected);
  const TrackEstimate e = t->estimate();
  ASSERT_GE(e.dim, 2);
  EXPECT_TRUE(e.x.head(e.dim).allFinite());
  EXPECT_LT((e.x.head<2>() - (p0 + 20 * v)).norm(), 1.5);
  EXPECT_EQ(e.dim >= 4, make()->capabilities().full_state);
  Vec2 means[3];
  Mat2 covs[3];
  t->predict_positions(3, 1.0, means, covs);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(finite(means[k]) && finite(covs[k]));
    EXPECT_TRUE(spsd(covs[k]));
  }
  // Predictions come from a copy: the estimate is unchanged.
  const TrackEstimate again = t->estimate();
  EXPECT_EQ(again.x, e.x);
  EXPECT_EQ(again.P, e.P);
}

TEST_P(EstimatorContract, NoObstacles) {
  a_->reset(setup(0));
  world_ = std::make_unique<worlds::World>(Grid(kW, kH), Cell{1, 1}, Cell{kW - 2, kH - 2},
                                           nullptr, std::vector<worlds::Obstacle>{});
  step(*a_, 0, {});
  step(*a_, 1, {});
  Forecast f;
  a_->forecast(3, f);
  EXPECT_EQ(f.count(), 0);
  EXPECT_EQ(f.horizon(), 3);
}

// A program may run only some of the contracts of the headers it includes.
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(EstimatorContract);

}  // namespace foresight::testing
