// Known chi-square quantiles (R: qchisq(p, dof), 16 digits).
#include <gtest/gtest.h>

#include <cmath>

#include "core/chi2.hpp"

namespace foresight {
namespace {

TEST(Chi2, TwoDofIsClosedForm) {
  EXPECT_NEAR(chi2_quantile(0.95, 2), 5.991464547107979, 1e-12);
  EXPECT_NEAR(chi2_quantile(0.5, 2), 2 * std::log(2.0), 1e-12);
  EXPECT_NEAR(chi2_quantile(1 - 1e-6, 2), 27.631021115928547, 1e-9);  // the filters' gates
  EXPECT_EQ(chi2_quantile(0.0, 2), 0.0);
}

TEST(Chi2, OtherDegreesOfFreedom) {
  EXPECT_NEAR(chi2_quantile(0.95, 1), 3.841458820694124, 1e-9);
  EXPECT_NEAR(chi2_quantile(0.975, 4), 11.143286781877793, 1e-9);
  EXPECT_NEAR(chi2_quantile(0.025, 4), 0.4844185570879305, 1e-9);
  EXPECT_NEAR(chi2_quantile(0.99, 3), 11.344866730144373, 1e-9);
}

}  // namespace
}  // namespace foresight
