// Known answers for the summary statistics.
#include <gtest/gtest.h>

#include <cmath>

#include "experiments/summary.hpp"

using foresight::experiments::median;
using foresight::experiments::wilson95;

TEST(Wilson, KnownIntervals) {
  // Hand-computed with z = 1.959964: centre (p + z^2/2n) / (1 + z^2/n),
  // half-width z sqrt(p(1-p)/n + z^2/4n^2) / (1 + z^2/n).
  auto [lo, hi] = wilson95(5, 10);
  EXPECT_NEAR(lo, 0.236593, 1e-6);
  EXPECT_NEAR(hi, 0.763407, 1e-6);
  std::tie(lo, hi) = wilson95(0, 10);
  EXPECT_NEAR(lo, 0.0, 1e-12);
  EXPECT_NEAR(hi, 0.277533, 1e-6);
  std::tie(lo, hi) = wilson95(100, 100);
  EXPECT_NEAR(lo, 0.963007, 1e-6);
  EXPECT_NEAR(hi, 1.0, 1e-12);
  std::tie(lo, hi) = wilson95(0, 0);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);
}

TEST(Median, OddEvenEmpty) {
  std::vector<float> odd = {5, 1, 3};
  EXPECT_EQ(median(odd), 3.0);
  std::vector<float> even = {4, 1, 3, 2};
  EXPECT_EQ(median(even), 2.5);
  std::vector<float> none;
  EXPECT_TRUE(std::isnan(median(none)));
}
