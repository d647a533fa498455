// Chi-square quantiles: the gates of the risk models and filters (the
// squared Mahalanobis distance d² = (x - μ)ᵀ Σ⁻¹ (x - μ) of a Gaussian in
// `dof` dimensions is chi-square distributed with `dof` degrees of freedom),
// the covariance ellipses of the figures and the NEES bands of the studies.
//
//   chi2_quantile(p, dof) = F⁻¹(p), F the chi-square CDF with `dof` degrees
//   of freedom (Abramowitz & Stegun 26.4); for 2 dof in closed form,
//   -2 ln(1 - p) (F(x) = 1 - exp(-x/2)), otherwise Boost.Math's inverse
//   of the regularised incomplete gamma function P(dof/2, x/2).
//
// p: the probability mass inside the gate, in [0, 1) (typical 0.95, 0.99,
// 1 - 1e-6); dof >= 1 (2 for positions in the plane, 4 for (p, v)).
#pragma once

#include <cmath>

#include <boost/math/distributions/chi_squared.hpp>

namespace foresight {

/// The p-quantile of the chi-square distribution with 2 degrees of freedom: -2 ln(1 - p).
inline double chi2_quantile_2dof(double p) { return -2.0 * std::log1p(-p); }

/// The p-quantile of the chi-square distribution with `dof` degrees of freedom.
inline double chi2_quantile(double p, int dof) {
  if (dof == 2) return chi2_quantile_2dof(p);
  return boost::math::quantile(boost::math::chi_squared(dof), p);
}

}  // namespace foresight
