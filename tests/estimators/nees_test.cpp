// Seeded statistics of the UKF bank: the normalised estimation error squared
// NEES = (x^ - x)^T P^-1 (x^ - x) over the 4-dimensional state (px, py, vx,
// vy). For a consistent filter NEES ~ chi-square(4), mean 4; the mean of N
// independent NEES values lies in [chi2inv(0.025, 4N), chi2inv(0.975, 4N)] / N
// with probability 0.95 (Bar-Shalom, Li & Kirubarajan 2001, §5.4.2).
//
// Independence. Obstacles are independent (own start, speed and noise), the
// ticks of one obstacle are not: its errors are correlated in time. The mean
// of one obstacle's NEES over its ticks has a variance of at most that of a
// single chi-square(4) value (8), so the band computed for the number M of
// obstacles is a valid, conservative band for the mean over obstacles and
// ticks; the band for the M x T samples, as if independent, is printed for
// comparison (it is too narrow).
//
// The bank only shows positions (forecast); the full state comes from a
// shadow UkfCore run with the bank's resolved settings on the same
// measurements, checked against the bank's forecast at every tick.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <vector>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/random/normal_distribution.hpp>
#include <Eigen/Cholesky>
#include <gtest/gtest.h>

#include "core/random.hpp"
#include "estimators/estimator.hpp"
#include "estimators/models.hpp"
#include "tests/estimators/estimator_plugins.hpp"
#include "tests/worlds/plugins_fixture.hpp"
#include "worlds/world.hpp"

namespace foresight::estimators {
namespace {

struct Band {
  double lo, hi;
};

/// 95 % band of the mean of n independent chi-square(dof) values.
Band chi2_band(long n, int dof = 4) {
  const boost::math::chi_squared d(static_cast<double>(dof) * static_cast<double>(n));
  return {boost::math::quantile(d, 0.025) / double(n), boost::math::quantile(d, 0.975) / double(n)};
}

struct NeesStats {
  std::vector<double> obs_sum;  // per obstacle, over its "far" samples
  std::vector<long> obs_n;
  double far_sum = 0, near_sum = 0, all_sum = 0;
  long far_n = 0, near_n = 0, all_n = 0;
  std::vector<double> tick_mean;  // per evaluated tick, mean over the far samples
  std::vector<long> tick_n;
  long bank_mismatches = 0;
  long long faults = 0;

  double far_mean() const { return far_sum / double(far_n); }
  /// Mean over obstacles of each obstacle's mean (the quantity the M-band is for).
  double obstacle_mean(long* m) const {
    double s = 0;
    long k = 0;
    for (size_t i = 0; i < obs_sum.size(); ++i)
      if (obs_n[i] > 0) {
        s += obs_sum[i] / double(obs_n[i]);
        ++k;
      }
    *m = k;
    return s / double(k);
  }
};

struct NeesRun {
  int ticks = 200;
  int burn_in = 30;           // ticks before NEES is counted (the prior fades)
  int quiet_after_bounce = 20;  // a sample is "far" this many ticks after a reflection ...
  double ticks_to_wall = 2.0;   // ... and when the next one is further ahead than this
};

// Runs the bank `ukf` (JSON) on `world` measured by `sensor`, one step per
// tick, and collects NEES of the shadow filter after each tick's update.
NeesStats run_nees(worlds::World& world, const worlds::Sensor& sensor, Rng& sensor_rng,
                   const json& ukf, const NeesRun& run) {
  testing::EstimatorPlugins plugins;
  const json resolved =
      resolve_plugin("estimator", ukf, Location{"test.json", ""}, plugins.lookup());
  const auto bank = plugins.estimators.make(resolved);
  const int M = static_cast<int>(world.obstacles().size());
  const int W = world.grid().width(), H = world.grid().height();
  bank->reset({W, H, M, 1.0, sensor.noise_std()});
  // The shadow filters: the same filter, one track each, through the single-track interface.
  const TrackSetup ctx{.dt = 1.0, .measurement_std = sensor.noise_std(), .max_x = double(W - 1),
                       .max_y = double(H - 1), .seed = 1};
  std::vector<std::unique_ptr<Track>> b;
  for (int i = 0; i < M; ++i) b.push_back(make_track(plugins.estimators.make(resolved), ctx));
  std::vector<int> last(static_cast<size_t>(M), -1);
  std::vector<int> bounced(static_cast<size_t>(M), std::numeric_limits<int>::min() / 2);
  NeesStats st;
  st.obs_sum.assign(static_cast<size_t>(M), 0.0);
  st.obs_n.assign(static_cast<size_t>(M), 0);
  std::vector<Measurement> z;
  Forecast f;
  for (int t = 0; t < run.ticks; ++t) {
    if (t > 0) {
      const std::vector<worlds::Obstacle> before = world.obstacles();
      world.step();
      // A reflection is the only way AxisBounce changes a velocity.
      for (int i = 0; i < M; ++i)
        if (world.obstacles()[size_t(i)].v != before[size_t(i)].v) bounced[size_t(i)] = t;
    }
    sensor.measure(world, world.start(), sensor_rng, z);
    bank->step(t, z, nullptr);
    for (const Measurement& m : z) {  // what UkfBank::step does, on the full state
      const auto i = static_cast<size_t>(m.id);
      if (last[i] < 0) {
        b[i]->start(m.z);
      } else {
        for (int k = last[i]; k < t; ++k) st.faults += b[i]->predict(1.0) != Outcome::ok;
        st.faults += b[i]->update(m.z) != Outcome::ok;
      }
      last[i] = t;
    }
    bank->forecast(0, f);
    for (int i = 0; i < M; ++i) {
      const auto ui = static_cast<size_t>(i);
      if (last[ui] != t) continue;  // not measured this tick (never, with detection 1)
      const TrackEstimate est = b[ui]->estimate();
      if ((f.mean(0, i) - est.x.head<2>()).cwiseAbs().maxCoeff() > 1e-12 ||
          (f.cov(0, i) - est.P.topLeftCorner<2, 2>()).cwiseAbs().maxCoeff() > 1e-12)
        ++st.bank_mismatches;
    }
    if (t < run.burn_in) continue;
    double tick_sum = 0;
    long tick_n = 0;
    for (int i = 0; i < M; ++i) {
      const auto ui = static_cast<size_t>(i);
      if (last[ui] != t) continue;
      const worlds::Obstacle& o = world.obstacles()[ui];
      const Vec4 truth(o.p.x(), o.p.y(), o.v.x(), o.v.y());
      const TrackEstimate est = b[ui]->estimate();
      const Vec4 e = est.x.head<4>() - truth;
      const Mat4 P = est.P.topLeftCorner<4, 4>();
      const double nees = e.dot(P.llt().solve(e));
      double to_wall = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 2; ++a) {
        if (o.v(a) == 0.0) continue;
        const double max = a == 0 ? W - 1 : H - 1;
        to_wall = std::min(to_wall, (o.v(a) > 0 ? max - o.p(a) : o.p(a)) / std::abs(o.v(a)));
      }
      st.all_sum += nees;
      ++st.all_n;
      if (bounced[ui] == t) {
        st.near_sum += nees;
        ++st.near_n;
      }
      if (t - bounced[ui] >= run.quiet_after_bounce && to_wall > run.ticks_to_wall) {
        st.far_sum += nees;
        ++st.far_n;
        st.obs_sum[ui] += nees;
        ++st.obs_n[ui];
        tick_sum += nees;
        ++tick_n;
      }
    }
    st.tick_mean.push_back(tick_n ? tick_sum / double(tick_n) : 0.0);
    st.tick_n.push_back(tick_n);
  }
  return st;
}

/// Fraction of evaluated ticks whose far-sample mean lies in its band.
double ticks_inside(const NeesStats& st) {
  int inside = 0, counted = 0;
  for (size_t k = 0; k < st.tick_mean.size(); ++k) {
    if (st.tick_n[k] < 10) continue;
    const Band b = chi2_band(st.tick_n[k]);
    inside += st.tick_mean[k] >= b.lo && st.tick_mean[k] <= b.hi;
    ++counted;
  }
  return double(inside) / double(counted);
}

void print(const char* name, const NeesStats& st) {
  long m = 0;
  const double om = st.obstacle_mean(&m);
  const Band bm = chi2_band(m), bn = chi2_band(st.far_n);
  std::cout << name << ": NEES far from walls " << st.far_mean() << " over " << st.far_n
            << " samples (band as if independent [" << bn.lo << ", " << bn.hi << "]); "
            << "mean of " << m << " obstacle means " << om << " (band [" << bm.lo << ", "
            << bm.hi << "]); at the tick of a reflection ";
  if (st.near_n > 0 && st.near_n < st.all_n)
    std::cout << st.near_sum / double(st.near_n) << " over " << st.near_n;
  else
    std::cout << "n/a";
  std::cout << "; all samples " << st.all_sum / double(st.all_n) << "; per-tick means inside "
            << "their band: " << 100.0 * ticks_inside(st) << " %; faults " << st.faults << "\n";
}

// ---- a truth that matches the filter's model ---------------------------

// Constant velocity with white-noise acceleration of density q (the filter's
// own model, drawn exactly from Q), no walls within reach: the bank is then a
// Kalman filter with the right model, and the initial velocity is drawn from
// the filter's prior N(0, v0^2), so NEES is chi-square(4) at every tick.
class WhiteNoiseMotion final : public worlds::ObstacleMotion {
 public:
  WhiteNoiseMotion(int count, double q, double v0, std::uint64_t seed)
      : count_(count), q_(q), v0_(v0), rng_(make_rng(seed)) {}
  int count() const override { return count_; }
  void place(const Grid& grid, Cell, Cell, Rng&, std::vector<worlds::Obstacle>& out) const override {
    out.clear();
    for (int i = 0; i < count_; ++i)
      out.push_back({Vec2(grid.width() / 2, grid.height() / 2), v0_ * draws<2>(n01_, rng_)});
  }
  void step(const Grid&, std::vector<worlds::Obstacle>& obstacles) const override {
    // Per axis, (dp, dv) ~ N(0, q [[1/3, 1/2], [1/2, 1]]) = L (n1, n2) with
    // L = sqrt(q) [[1/sqrt(3), 0], [sqrt(3)/2, 1/2]] (L L^T = the block above).
    const double s = std::sqrt(q_);
    for (auto& o : obstacles)
      for (int a = 0; a < 2; ++a) {
        const double n1 = n01_(rng_), n2 = n01_(rng_);
        o.p(a) += o.v(a) + s * n1 / std::sqrt(3.0);
        o.v(a) += s * (std::sqrt(3.0) / 2.0 * n1 + 0.5 * n2);
      }
  }

 private:
  int count_;
  double q_, v0_;
  mutable Rng rng_;  // the truth's own stream (a test double, not a plugin)
  mutable boost::random::normal_distribution<double> n01_{0.0, 1.0};
};

TEST(UkfNees, ConsistentWhenTheTruthIsTheFiltersModel) {
  const double q = 0.01, v0 = 0.5;
  const int M = 400;
  // 4000 x 4000 cells, all obstacles start in the middle: after 200 ticks the
  // position std is sqrt(v0^2 t^2 + q t^3 / 3) = 180 cells; the walls are 2000
  // away (11 sigma), so no sigma point ever nears one.
  auto motion = std::make_shared<WhiteNoiseMotion>(M, q, v0, 99);
  const Grid grid(4000, 4000);
  Rng unused = make_rng(0);
  std::vector<worlds::Obstacle> obs;
  motion->place(grid, {1, 1}, {3998, 3998}, unused, obs);
  worlds::World world(grid, {1, 1}, {3998, 3998}, motion, std::move(obs));
  worlds::testing::WorldPlugins wp;
  const auto sensor = wp.sensor(json{{"type", "gaussian_position"}, {"noise_std", 0.3}});
  Rng srng = make_rng(derive_seed(1, 0, 0, "sensor"));
  NeesRun run;
  run.burn_in = 1;  // the prior is the truth's distribution: consistent from the start
  // This truth changes its velocity every tick (the run would read that as a
  // reflection): every sample counts, the walls being out of reach.
  run.quiet_after_bounce = 0;
  const NeesStats st =
      run_nees(world, *sensor, srng, json{{"type", "ukf"}, {"q", q}, {"v0", v0}}, run);
  print("matched model", st);
  EXPECT_EQ(st.bank_mismatches, 0);
  EXPECT_EQ(st.faults, 0);
  ASSERT_EQ(st.far_n, long(M) * (run.ticks - run.burn_in));  // every sample is far from walls
  long m = 0;
  const double mean = st.obstacle_mean(&m);
  const Band band = chi2_band(m);
  EXPECT_GE(mean, band.lo);
  EXPECT_LE(mean, band.hi);
  // Each tick's mean over the M independent obstacles lies in its band with
  // probability 0.95; ticks are correlated, so allow some spread around 95 %.
  EXPECT_GE(ticks_inside(st), 0.85);
}

// ---- the paper's truth ---------------------------------------------------

// The paper's world: 100 x 100 cells, obstacles at constant speed in
// [0.2, 1] cells per tick along x or y, reflected at the border; positions
// measured every tick with noise 0.3.
//
// At a wall the true velocity flips within one tick (a discontinuity that no
// Gaussian describes): the UKF reflects each sigma point, so it follows the
// bounce as well as its spread allows, but when its position uncertainty is
// small and its mean lands on the other side of the wall from the truth it
// bounces one tick early or late, and its velocity is wrong by 2|v| for a
// tick. Measured with these seeds (1000 obstacles, ticks 30..199): with
// q = 0 (the truth's own process noise: none) NEES at the tick of a
// reflection averages 233 (other seeds: thousands; the velocity std has
// shrunk to ~1e-3, so one wrong tick weighs (2|v| / 1e-3)^2), against 4.08
// far from walls, and a wrong bounce leaves a bias that q = 0 never forgets.
// With the default q = 0.01, NEES at the reflection tick is 3.99 but the
// filter is conservative everywhere (2.18): see DefaultQIsConservative. So
// NEES is tested far from walls only: at least 20 ticks after the last
// reflection and more than 2 ticks before the next one.
struct PaperTruth {
  worlds::testing::WorldPlugins wp;
  std::unique_ptr<worlds::World> world;
  std::unique_ptr<worlds::Sensor> sensor;
  Rng sensor_rng = make_rng(derive_seed(2024, 0, 0, "sensor"));

  explicit PaperTruth(int count) {
    const auto gen = wp.world(json{{"type", "random_grid"},
                                   {"width", 100},
                                   {"height", 100},
                                   {"dynamic_obstacles", {{"type", "axis_bounce"}, {"count", count}}}});
    Rng rng = make_rng(derive_seed(2024, 0, 0, "world"));
    world = std::make_unique<worlds::World>(gen->generate(rng));
    sensor = wp.sensor(json{{"type", "gaussian_position"}, {"noise_std", 0.3}});
  }
};

TEST(UkfNees, PaperTruthFarFromWallsWithMatchedProcessNoise) {
  PaperTruth p(1000);
  const NeesStats st = run_nees(*p.world, *p.sensor, p.sensor_rng,
                                json{{"type", "ukf"}, {"q", 0.0}}, NeesRun{});
  print("paper truth, q = 0", st);
  EXPECT_EQ(st.bank_mismatches, 0);
  long m = 0;
  const double mean = st.obstacle_mean(&m);
  ASSERT_GT(m, 900);  // nearly every obstacle has far-from-wall samples
  const Band band = chi2_band(m);
  EXPECT_GE(mean, band.lo);
  EXPECT_LE(mean, band.hi);
}

// The default q = 0.01 models a random acceleration the paper's obstacles do
// not have. A steady-state filter with q > 0 on a truth of constant velocity
// reports about twice the covariance of its actual error (in the scalar
// random-walk analogue the ratio tends to 2 as q -> 0), so NEES is about
// half the dimension: conservative, below the band, by a factor near 2.
TEST(UkfNees, DefaultQIsConservativeOnThePaperTruth) {
  PaperTruth p(1000);
  const NeesStats st =
      run_nees(*p.world, *p.sensor, p.sensor_rng, json{{"type", "ukf"}}, NeesRun{});
  print("paper truth, default q = 0.01", st);
  EXPECT_EQ(st.bank_mismatches, 0);
  EXPECT_EQ(st.faults, 0);
  long m = 0;
  const double mean = st.obstacle_mean(&m);
  EXPECT_LT(mean, chi2_band(m).lo);
  EXPECT_GT(mean, 1.5);
  EXPECT_LT(mean, 3.0);
}

}  // namespace
}  // namespace foresight::estimators
