// Occupancy probability layers: cell masses against closed forms and Monte
// Carlo, the combination over obstacles, mixtures, truncation, the
// probability models (chance, risk_cost) and their beyond-the-horizon options.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include <Eigen/Cholesky>
#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/random.hpp"
#include "planners/risk_models.hpp"
#include "tables.hpp"

using namespace foresight;
using namespace foresight::planners;

namespace {

constexpr double kPi = 3.141592653589793;

Mat2 cov_of(double sx, double sy, double rho) {
  Mat2 c;
  c << sx * sx, rho * sx * sy, rho * sx * sy, sy * sy;
  return c;
}

std::unique_ptr<RiskModel> risk(const json& j) {
  const auto& t = foresight::testing::planner_tables();
  return t.risks.make(resolve_plugin("risk", j, {"t", ""}, t.lookup()));
}

TEST(NormalCdf, FastTableAgainstErfc) {
  double worst = 0.0;
  for (double z = -9.0; z <= 9.0; z += 1e-4) worst = std::max(worst, std::abs(normal_cdf_fast(z) - normal_cdf(z)));
  EXPECT_LT(worst, 3.5e-9);  // the bound stated in planners/risk.hpp
  EXPECT_GT(worst, 0.0);
}

TEST(BivariateNormal, ClosedForms) {
  // Quadrant probability: Phi2(0, 0; rho) = 1/4 + asin(rho) / (2 pi) (Sheppard).
  for (double rho : {-0.99, -0.7, -0.3, 0.0, 0.2, 0.5, 0.9, 0.999})
    EXPECT_NEAR(bivariate_normal_cdf(0.0, 0.0, rho), 0.25 + std::asin(rho) / (2 * kPi), 1e-14) << rho;
  // rho = 0: the product of the marginals; h = +inf: the other marginal.
  for (double h : {-2.5, -0.3, 0.0, 0.7, 3.0})
    for (double k : {-1.0, 0.4, 2.2}) {
      EXPECT_NEAR(bivariate_normal_cdf(h, k, 0.0), normal_cdf(h) * normal_cdf(k), 1e-14);
      EXPECT_NEAR(bivariate_normal_cdf(h, k, 0.6) + bivariate_normal_cdf(h, -k, -0.6), normal_cdf(h), 1e-14);
    }
  EXPECT_NEAR(bivariate_normal_cdf(INFINITY, 0.3, 0.5), normal_cdf(0.3), 1e-15);
  EXPECT_EQ(bivariate_normal_cdf(-INFINITY, 0.3, 0.5), 0.0);
  // rho -> 1: Phi2(h, k; rho) -> Phi(min(h, k)).
  EXPECT_NEAR(bivariate_normal_cdf(0.3, 1.1, 0.999999), normal_cdf(0.3), 1e-4);
}

TEST(CellMass, DiagonalIsAProductOfCdfDifferences) {
  const Vec2 m(3.2, -1.4);
  const Mat2 c = cov_of(0.4, 1.3, 0.0);
  for (int x = 1; x <= 5; ++x)
    for (int y = -4; y <= 1; ++y) {
      const double want = (normal_cdf((x + 0.5 - 3.2) / 0.4) - normal_cdf((x - 0.5 - 3.2) / 0.4)) *
                          (normal_cdf((y + 0.5 + 1.4) / 1.3) - normal_cdf((y - 0.5 + 1.4) / 1.3));
      EXPECT_NEAR(cell_mass(m, c, {x, y}), want, 1e-15);
    }
  // The whole plane holds mass 1; a point sits in its cell_of.
  EXPECT_NEAR(rect_mass(m, cov_of(0.7, 0.2, 0.8), -50, 50, -50, 50), 1.0, 1e-12);
  EXPECT_EQ(cell_mass(Vec2(2.5, 3.49), Mat2::Zero(), {3, 3}), 1.0);
  EXPECT_EQ(cell_mass(Vec2(2.5, 3.49), Mat2::Zero(), {2, 3}), 0.0);
}

// Monte Carlo with 10^6 seeded samples: every cell of a 7 x 7 window within
// 5 standard errors (sqrt(p (1 - p) / n)) plus the method's stated error.
// `mass` gives the method's mass of a cell (default: the exact cell_mass).
void against_monte_carlo(const Vec2& m, const Mat2& c, double extent, std::uint64_t seed,
                         const std::function<double(Cell)>& mass = {}) {
  constexpr int kN = 1000000, kR = 3;
  const Cell mc = cell_of(m);
  std::vector<int> hits((2 * kR + 1) * (2 * kR + 1), 0);
  Rng rng(seed);
  boost::random::normal_distribution<double> z;
  const Mat2 l = c.llt().matrixL();
  for (int s = 0; s < kN; ++s) {
    const Vec2 p = m + l * draws<2>(z, rng);
    // Cells whose widened square holds p (several when extent > 0).
    for (int dy = -kR; dy <= kR; ++dy)
      for (int dx = -kR; dx <= kR; ++dx) {
        const int x = mc.x + dx, y = mc.y + dy;
        if (p.x() >= x - 0.5 - extent && p.x() < x + 0.5 + extent && p.y() >= y - 0.5 - extent &&
            p.y() < y + 0.5 + extent)
          ++hits[static_cast<size_t>((dy + kR) * (2 * kR + 1) + dx + kR)];
      }
  }
  double total = 0.0;
  for (int dy = -kR; dy <= kR; ++dy)
    for (int dx = -kR; dx <= kR; ++dx) {
      const double mc_p = hits[static_cast<size_t>((dy + kR) * (2 * kR + 1) + dx + kR)] / double(kN);
      const Cell cell{mc.x + dx, mc.y + dy};
      const double p = mass ? mass(cell) : cell_mass(m, c, cell, extent);
      total += p;
      const double se = std::sqrt(std::max(p * (1 - p), 1e-12) / kN);
      EXPECT_NEAR(p, mc_p, 5 * se + 1e-6) << "cell " << dx << "," << dy << " rho "
                                          << c(0, 1) / std::sqrt(c(0, 0) * c(1, 1));
    }
  EXPECT_GT(total, 0.5);
}

TEST(CellMass, CorrelatedAgainstMonteCarlo) {
  against_monte_carlo(Vec2(10.3, 4.8), cov_of(0.8, 0.5, 0.7), 0.0, 1);
  against_monte_carlo(Vec2(-2.1, 0.45), cov_of(1.2, 0.9, -0.95), 0.0, 2);
  against_monte_carlo(Vec2(0.0, 0.0), cov_of(0.3, 0.3, 0.4), 0.0, 3);
}

TEST(CellMass, ExtentAgainstMonteCarlo) {
  against_monte_carlo(Vec2(1.2, 2.7), cov_of(0.6, 0.4, 0.0), 0.3, 4);
  against_monte_carlo(Vec2(1.2, 2.7), cov_of(0.6, 0.4, -0.5), 0.3, 5);
}

// Cramer's inequality, the premise of the Mehler series' tail bound
// (planners/risk.hpp): |He_m(z)| phi(z) <= k sqrt(m!) / sqrt(2 pi), k = 1.086435.
TEST(CellMass, HermiteFunctionsObeyCramersBound) {
  double closest = 0.0;
  for (double z = -12.0; z <= 12.0; z += 1e-3) {
    const double phi = std::exp(-0.5 * z * z) / std::sqrt(2 * kPi);
    double prev = 0.0, he = 1.0, fact = 1.0;  // He_{m-1}, He_m, m!
    for (int m = 0; m <= kSeriesTerms; ++m) {
      const double bound = 1.086435 * std::sqrt(fact) / std::sqrt(2 * kPi);
      ASSERT_LE(std::abs(he) * phi, bound) << "m " << m << " z " << z;
      closest = std::max(closest, std::abs(he) * phi / bound);
      const double next = z * he - m * prev;
      prev = he, he = next, fact *= m + 1;
    }
  }
  EXPECT_GT(closest, 0.9);  // the constant is nearly attained
}

// The layers' fast masses (rect_mass_fast: the tabulated-Phi product, the
// Mehler series, the exact path) against the exact rect_mass on seeded random
// Gaussians and cells, within the bounds the header states for each path.
TEST(CellMass, FastPathsWithinTheirBoundsOfTheExactMass) {
  Rng rng(11);
  boost::random::uniform_real_distribution<double> u(0.0, 1.0);
  const double rhos[] = {0.0, 3e-7, 9e-7, 1.5e-6, 1e-5, 1e-4, 1e-3, 0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.42, 0.45, 0.7, 0.95};
  double worst_series = 0.0, worst_diag = 0.0;
  int series = 0;
  for (double r0 : rhos)
    for (double sign : {1.0, -1.0})
      for (int trial = 0; trial < 200; ++trial) {
        const double sx = 0.05 + 3.0 * u(rng), sy = 0.05 + 3.0 * u(rng);
        const double rho = sign * r0 * (trial % 2 ? 1.0 : 0.97 + 0.03 * u(rng));
        const Mat2 c = cov_of(sx, sy, rho);
        const Vec2 m(10.0 * u(rng), 10.0 * u(rng));
        const double e = trial % 3 == 0 ? 0.25 : 0.0;
        // A cell within about 3 sigmas of the mean.
        const int x = static_cast<int>(std::floor(m.x() + (6.0 * u(rng) - 3.0) * sx + 0.5));
        const int y = static_cast<int>(std::floor(m.y() + (6.0 * u(rng) - 3.0) * sy + 0.5));
        const double x0 = x - 0.5 - e, x1 = x + 0.5 + e, y0 = y - 0.5 - e, y1 = y + 0.5 + e;
        const double exact = rect_mass(m, c, x0, x1, y0, y1);
        const double err = std::abs(rect_mass_fast(m, c, x0, x1, y0, y1) - exact);
        const double a = std::abs(rho);
        if (a < kDiagonalRho) {  // the product: fast Phi + treating rho as 0
          const double rho_term = a == 0.0 ? 0.0 : (2 / kPi) * a / std::sqrt(1 - a * a);
          ASSERT_LE(err, 1.5e-8 + rho_term + 1e-15) << rho << " " << sx << " " << sy;
          // (rect_mass itself treats |rho| < kDiagonalRho as 0: only the Phi error shows)
          worst_diag = std::max(worst_diag, err);
        } else if (a <= 0.42) {  // the series
          ASSERT_LE(err, 1.5e-8 + kSeriesTolerance) << rho << " " << sx << " " << sy << " at " << x << "," << y;
          worst_series = std::max(worst_series, err);
          ++series;
        } else if (a >= 0.43) {  // exact, the same function
          ASSERT_LE(err, 1e-12) << rho;
        }
      }
  EXPECT_GT(series, 2000);
  EXPECT_GT(worst_series, 0.0);  // it is not the exact path
  EXPECT_GT(worst_diag, 0.0);
  // The series alone, against exact with Phi exact too: within kSeriesTolerance
  // where the fast Phi's error cannot hide it (a cell at the mean, rho 0.4).
  const Mat2 c = cov_of(1.0, 1.0, 0.4);
  EXPECT_NEAR(rect_mass_fast(Vec2(0, 0), c, -0.5, 0.5, -0.5, 0.5), rect_mass(Vec2(0, 0), c, -0.5, 0.5, -0.5, 0.5),
              1.5e-8 + kSeriesTolerance);
}

TEST(CellMass, SeriesAgainstMonteCarlo) {
  for (const double rho : {0.3, -0.15}) {
    const Vec2 m(4.3, 2.2);
    const Mat2 c = cov_of(0.7, 0.5, rho);
    against_monte_carlo(m, c, 0.0, 6, [&](Cell q) {
      return rect_mass_fast(m, c, q.x - 0.5, q.x + 0.5, q.y - 0.5, q.y + 0.5);
    });
  }
}

// A layer stamped without truncation (1e-12) equals the exact masses within
// float storage (6e-8) and the fast paths' 1.6e-8, on every path and at the
// grid's edges (rows padded to pairs of cells).
TEST(ProbabilityLayer, StampWithoutTruncationEqualsExactMass) {
  Grid g(31, 12);
  RiskMap m;
  Rng rng(9);
  boost::random::uniform_real_distribution<double> pos(-1.0, 32.0), sd(0.02, 2.0), coin(0, 1);
  const double rhos[] = {0.0, 0.0, 5e-7, 0.02, 0.2, 0.4, -0.3, 0.8};
  for (int trial = 0; trial < 80; ++trial) {
    const Vec2 mean(pos(rng), pos(rng) * 0.4);
    const double rho = rhos[trial % 8];
    const Mat2 c = cov_of(sd(rng), sd(rng), rho);
    const double extent = coin(rng) < 0.3 ? 0.25 : 0.0;
    m.reset(g, 1);
    m.enable_probability();
    m.stamp_gaussian(mean, c, extent, 1e-12, 0);
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) {
        const double want = cell_mass(mean, c, {x, y}, extent);
        const double shortcut = std::abs(rho) < kDiagonalRho ? (2 / kPi) * std::abs(rho) : 0.0;
        ASSERT_NEAR(m.probability(g.index(x, y), 0), want, 8e-8 + shortcut)
            << trial << " rho " << rho << " at " << x << "," << y;
      }
  }
}

// The layer's stamped masses against cell_mass (exact) on a grid.
TEST(ProbabilityLayer, StampEqualsExactMassWithinTheStatedErrors) {
  Grid g(30, 20);
  RiskMap m;
  Rng rng(7);
  boost::random::uniform_real_distribution<double> pos(-1.0, 31.0), sd(0.02, 3.0), rho(-0.97, 0.97), coin(0, 1);
  for (int trial = 0; trial < 60; ++trial) {
    const Vec2 mean(pos(rng), pos(rng) * 0.66);
    const Mat2 c = cov_of(sd(rng), sd(rng), coin(rng) < 0.4 ? 0.0 : rho(rng));
    const double extent = coin(rng) < 0.3 ? 0.25 : 0.0;
    constexpr double kTrunc = 1e-4;
    m.reset(g, 1);
    m.enable_probability();
    m.stamp_gaussian(mean, c, extent, kTrunc, 0);
    for (int y = 0; y < g.height(); ++y)
      for (int x = 0; x < g.width(); ++x) {
        const double want = cell_mass(mean, c, {x, y}, extent);
        // Float storage (6e-8 relative), the fast Phi (1.5e-8), truncation (kTrunc).
        ASSERT_NEAR(m.probability(g.index(x, y), 0), want, kTrunc + 2e-7)
            << trial << " at " << x << "," << y;
      }
  }
}

TEST(ProbabilityLayer, CombinesObstaclesAsIndependent) {
  Grid g(5, 5);
  RiskMap m;
  m.reset(g, 2);
  m.enable_probability();
  const Mat2 a = cov_of(0.5, 0.5, 0.0), b = cov_of(0.7, 0.4, 0.3);
  m.stamp_gaussian(Vec2(2, 2), a, 0.0, 1e-12, 1);
  m.stamp_gaussian(Vec2(2.6, 1.5), b, 0.0, 1e-12, 1);
  for (int i = 0; i < g.size(); ++i) {
    const double pa = cell_mass(Vec2(2, 2), a, g.cell(i)), pb = cell_mass(Vec2(2.6, 1.5), b, g.cell(i));
    EXPECT_NEAR(m.probability(i, 1), 1 - (1 - pa) * (1 - pb), 3e-7);
    EXPECT_EQ(m.probability(i, 0), 0.0);
  }
}

TEST(ProbabilityLayer, MixtureIsTheWeightedSumOfItsComponents) {
  Grid g(12, 6);
  Forecast f;
  f.reset(0, 1, 0, 3);
  f.set_components(0, 0, 2);
  const Mat2 c0 = cov_of(0.4, 0.3, 0.0), c1 = cov_of(0.5, 0.6, -0.4);
  f.set_component(0, 0, 0, 0.3, Vec2(2.2, 3.0), c0);
  f.set_component(0, 0, 1, 0.7, Vec2(8.0, 2.5), c1);
  f.finish_mixture(0, 0);
  RiskMap m;
  m.reset(g, 1);
  m.enable_probability();
  m.stamp_obstacle(f, 0, 0, 0.0, 1e-10, 0);
  double total = 0.0;
  for (int i = 0; i < g.size(); ++i) {
    const double want = 0.3 * cell_mass(Vec2(2.2, 3.0), c0, g.cell(i)) + 0.7 * cell_mass(Vec2(8.0, 2.5), c1, g.cell(i));
    EXPECT_NEAR(m.probability(i, 0), want, 2e-7);
    total += m.probability(i, 0);
  }
  EXPECT_NEAR(total, 1.0, 1e-3);  // a little mass falls off the 6-row grid
}

TEST(ProbabilityLayer, TruncationBoundHolds) {
  // A coarse truncation: no cell misses more than it.
  Grid g(40, 40);
  RiskMap m;
  m.reset(g, 1);
  m.enable_probability();
  const Vec2 mean(20.3, 19.6);
  const Mat2 c = cov_of(2.5, 1.5, 0.0);
  m.stamp_gaussian(mean, c, 0.0, 1e-2, 0);
  double worst = 0.0;
  int zero = 0;
  for (int i = 0; i < g.size(); ++i) {
    const double miss = cell_mass(mean, c, g.cell(i)) - m.probability(i, 0);
    worst = std::max(worst, miss);
    zero += m.probability(i, 0) == 0.0;
  }
  EXPECT_LE(worst, 1e-2);
  EXPECT_GT(zero, 100);  // it did truncate
}

Forecast one_obstacle(int horizon, Vec2 start, Vec2 step, double sd) {
  Forecast f;
  f.reset(0, 1, horizon);
  for (int k = 0; k <= horizon; ++k) {
    f.mean(k, 0) = start + k * step;
    f.cov(k, 0) = Mat2::Identity() * sd * sd;
  }
  return f;
}

TEST(ProbabilityModels, ChanceBlocksAboveEpsilonOnly) {
  Grid g(20, 9);
  RiskMap m;
  auto r = risk(json{{"type", "chance"}, {"horizon", 4}, {"epsilon", 0.05}});
  r->build(g, one_obstacle(4, Vec2(3, 4), Vec2(1, 0), 0.6), m);
  ASSERT_TRUE(m.has_probability());
  EXPECT_FALSE(m.has_cost());
  EXPECT_EQ(m.layers(), 6);
  int blocked = 0;
  for (int k = 0; k < m.layers(); ++k)
    for (int i = 0; i < g.size(); ++i) {
      const double p = m.probability(i, k);
      if (p > 0.05 + 1e-6) { EXPECT_TRUE(m.blocked(i, k)) << k << " " << i; }
      if (p < 0.05 - 1e-6) { EXPECT_FALSE(m.blocked(i, k)) << k << " " << i; }
      blocked += m.blocked(i, k);
    }
  EXPECT_GT(blocked, 10);
  EXPECT_EQ(m.dynamic_blocked(5), 0);  // beyond: free
  EXPECT_NEAR(m.probability(g.index(5, 4), 2), cell_mass(Vec2(5, 4), Mat2::Identity() * 0.36, {5, 4}), 1e-6);
}

TEST(ProbabilityModels, RiskCostReadsMinusLogOfTheFreeProbability) {
  Grid g(20, 9);
  RiskMap m;
  auto r = risk(json{{"type", "risk_cost"}, {"horizon", 3}, {"lambda", 10.0}});
  r->build(g, one_obstacle(3, Vec2(3, 4), Vec2(1, 0), 0.5), m);
  ASSERT_TRUE(m.has_cost());
  EXPECT_EQ(m.dynamic_blocked(1), 0);
  const int c = g.index(4, 4);
  EXPECT_NEAR(m.cost(c, 1), -10.0 * std::log(1.0 - m.probability(c, 1)), 1e-9);
  EXPECT_GT(m.cost(c, 1), 1.0);
  EXPECT_EQ(m.cost(g.index(15, 0), 1), 0.0);
  auto lin = risk(json{{"type", "risk_cost"}, {"horizon", 3}, {"lambda", 10.0}, {"form", "linear"}});
  lin->build(g, one_obstacle(3, Vec2(3, 4), Vec2(1, 0), 0.5), m);
  EXPECT_NEAR(m.cost(c, 1), 10.0 * m.probability(c, 1), 1e-9);
}

// chance_cost blocks exactly what chance blocks and costs exactly what
// risk_cost costs (with the same epsilon and lambda).
TEST(ProbabilityModels, ChanceCostIsChanceAndRiskCostAtOnce) {
  Grid g(20, 9);
  RiskMap a, b, both;
  const Forecast f = one_obstacle(4, Vec2(3, 4), Vec2(1, 0), 0.6);
  risk(json{{"type", "chance"}, {"horizon", 4}, {"epsilon", 0.05}})->build(g, f, a);
  risk(json{{"type", "risk_cost"}, {"horizon", 4}, {"lambda", 7.0}})->build(g, f, b);
  risk(json{{"type", "chance_cost"}, {"horizon", 4}, {"epsilon", 0.05}, {"lambda", 7.0}})->build(g, f, both);
  ASSERT_TRUE(both.has_cost());
  int blocked = 0, costed = 0;
  for (int k = 0; k < both.layers(); ++k)
    for (int i = 0; i < g.size(); ++i) {
      EXPECT_EQ(both.blocked(i, k), a.blocked(i, k));
      EXPECT_EQ(both.cost(i, k), b.cost(i, k));
      blocked += both.blocked(i, k);
      costed += !both.blocked(i, k) && both.cost(i, k) > 0.0;
    }
  EXPECT_GT(blocked, 10);
  EXPECT_GT(costed, 10);  // cells below epsilon that still cost something
}

TEST(ProbabilityModels, BeyondTheHorizonNeverSeals) {
  // A static obstacle wall forecast across a corridor: every option must leave
  // the final (clamped) layer free of dynamic blocking.
  Grid g(7, 3);
  Forecast f;
  f.reset(0, 3, 2);
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k <= 2; ++k) {
      f.mean(k, i) = Vec2(3, i);
      f.cov(k, i) = Mat2::Identity() * 0.01;
    }
  RiskMap m;
  for (const char* beyond : {"free", "snapshot", "last", "decay"}) {
    auto r = risk(json{{"type", "chance"}, {"horizon", 2}, {"epsilon", 0.01}, {"beyond", beyond}, {"beyond_ticks", 4}});
    r->build(g, f, m);
    const int wall = g.index(3, 1);
    EXPECT_TRUE(m.blocked(wall, 2)) << beyond;
    EXPECT_EQ(m.dynamic_blocked(m.layers() - 1), 0) << beyond;
    EXPECT_FALSE(m.blocked(wall, 1000)) << beyond;
    const std::string b = beyond;
    if (b == "free") { EXPECT_EQ(m.layers(), 4); }
    if (b == "snapshot") {
      EXPECT_EQ(m.layers(), 5);
      EXPECT_TRUE(m.blocked(wall, 3));
      EXPECT_FALSE(m.blocked(wall, 4));
    }
    if (b == "last") {
      EXPECT_EQ(m.layers(), 8);
      EXPECT_TRUE(m.blocked(wall, 6));
      EXPECT_EQ(m.probability(wall, 6), m.probability(wall, 2));
    }
    if (b == "decay") {
      const double prior = 1.0 - std::pow(1.0 - 1.0 / 21.0, 3.0);
      EXPECT_NEAR(m.probability(wall, 7), prior, 1e-6);
      EXPECT_NEAR(m.probability(g.index(0, 0), 7), prior, 1e-6);
      EXPECT_GT(m.probability(wall, 3), m.probability(wall, 5));
      EXPECT_GT(m.probability(wall, 6), prior);
    }
  }
  // The gate model's new "free" option too.
  auto timed = risk(json{{"type", "timed"}, {"horizon", 2}, {"beyond", "free"}});
  timed->build(g, f, m);
  EXPECT_EQ(m.dynamic_blocked(m.layers() - 1), 0);
  EXPECT_GT(m.dynamic_blocked(2), 0);
}

// A map built within a robot's reach (RiskMap::set_reach) is, bit for bit,
// the full map at every cell the robot can be in at each layer's tick
// (Chebyshev distance <= k + 1 for layer k, everywhere for the final layer),
// for every beyond-the-horizon option, on forecasts of Gaussians (diagonal,
// correlated, points) and mixtures; and it does leave obstacles out.
TEST(ProbabilityModels, ReachLimitedBuildIsExactWithinReach) {
  Grid g(40, 30);
  Rng rng = make_rng(77);
  boost::random::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < g.size(); ++i) g.set_blocked(g.cell(i), u(rng) < 0.1);
  const int H = 5, n = 80;
  Forecast f;
  f.reset(3, n, H, 3);
  auto random_cov = [&](int k) {
    const double sx = k == 0 && u(rng) < 0.2 ? 0.0 : 0.2 + 1.5 * u(rng), sy = sx == 0.0 ? 0.0 : 0.2 + 1.5 * u(rng);
    const double rho = u(rng) < 0.5 ? 0.0 : 1.8 * u(rng) - 0.9;
    return cov_of(sx, sy, rho);
  };
  for (int i = 0; i < n; ++i) {
    const Vec2 start(40 * u(rng), 30 * u(rng)), v(2 * u(rng) - 1, 2 * u(rng) - 1);
    const bool mixture = i % 4 == 0;
    for (int k = 0; k <= H; ++k) {
      f.mean(k, i) = start + k * v;
      f.cov(k, i) = random_cov(k);
      if (!mixture) continue;
      f.set_components(k, i, 2);
      f.set_component(k, i, 0, 0.4, f.mean(k, i), f.cov(k, i));
      f.set_component(k, i, 1, 0.6, start - k * v, random_cov(k));
      f.finish_mixture(k, i);
    }
    f.set_valid(i, i % 13 != 0);
  }
  long long compared = 0, differ_outside = 0;
  for (const json& spec :
       {json{{"type", "chance"}, {"horizon", H}, {"beyond", "free"}},
        json{{"type", "chance"}, {"horizon", H}, {"beyond", "snapshot"}},
        json{{"type", "chance"}, {"horizon", H}, {"beyond", "last"}, {"beyond_ticks", 4}},
        json{{"type", "risk_cost"}, {"horizon", H}, {"beyond", "decay"}, {"beyond_ticks", 3}},
        json{{"type", "chance"}, {"horizon", 2}, {"beyond", "last"}, {"beyond_ticks", 3}}}) {
    const auto model = risk(spec);
    RiskMap full, near;
    model->build(g, f, full);
    for (const Cell origin : {Cell{0, 0}, Cell{20, 15}, Cell{39, 7}, Cell{11, 29}}) {
      near.set_reach(origin);
      model->build(g, f, near);
      ASSERT_TRUE(near.has_reach());
      ASSERT_EQ(near.layers(), full.layers());
      const int final_layer = full.layers() - 1;
      for (int k = 0; k <= final_layer; ++k) {
        const float* a = full.free_probability(k);
        const float* b = near.free_probability(k);
        for (int c = 0; c < g.size(); ++c) {
          const Cell cell = g.cell(c);
          const int d = std::max(std::abs(cell.x - origin.x), std::abs(cell.y - origin.y));
          if (k < final_layer && d > RiskMap::reach_of(k)) {
            differ_outside += a[c] != b[c];
            continue;
          }
          ++compared;
          ASSERT_EQ(a[c], b[c]) << spec << " origin " << origin.x << "," << origin.y << " layer " << k << " cell " << c;
          ASSERT_EQ(full.blocked(c, k), near.blocked(c, k)) << spec << " layer " << k << " cell " << c;
          ASSERT_EQ(full.cost(c, k), near.cost(c, k));
        }
      }
    }
  }
  EXPECT_GT(compared, 10000);
  EXPECT_GT(differ_outside, 1000);  // the reach did leave obstacles out
}

TEST(ProbabilityModels, AnOracleForecastIsCertain) {
  Grid g(6, 6);
  RiskMap m;
  Forecast f;
  f.reset(0, 1, 1);
  f.mean(0, 0) = Vec2(2.2, 3.4);
  f.mean(1, 0) = Vec2(3.0, 3.4);
  f.cov(0, 0) = f.cov(1, 0) = Mat2::Zero();
  risk(json{{"type", "chance"}, {"horizon", 1}})->build(g, f, m);
  EXPECT_EQ(m.probability(g.index(2, 3), 0), 1.0);
  EXPECT_EQ(m.probability(g.index(3, 3), 1), 1.0);
  EXPECT_EQ(m.dynamic_blocked(1), 1);
}

}  // namespace
