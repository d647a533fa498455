// Known answers for the summary statistics.
#include <gtest/gtest.h>

#include <cmath>

#include "experiments/analysis/summary.hpp"

using foresight::experiments::median;

TEST(Median, OddEvenEmpty) {
  std::vector<float> odd = {5, 1, 3};
  EXPECT_EQ(median(odd), 3.0);
  std::vector<float> even = {4, 1, 3, 2};
  EXPECT_EQ(median(even), 2.5);
  std::vector<float> none;
  EXPECT_TRUE(std::isnan(median(none)));
}
