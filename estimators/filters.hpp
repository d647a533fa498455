// Every filter of this folder, one header each (the math and references are
// on each class):
//   kf.hpp    Kalman filter, linear models only
//   ekf.hpp   extended Kalman filter, analytic Jacobians
//   ukf.hpp   unscented Kalman filter (sigma_points.hpp)
//   aukf.hpp  adaptive UKF, Q and R from the innovations
//   pf.hpp    bootstrap particle filter
// and what they share (filter_common.hpp: Outcome, FilterSettings, the track
// start, covariance checks).
#pragma once

#include "estimators/aukf.hpp"
#include "estimators/ekf.hpp"
#include "estimators/kf.hpp"
#include "estimators/pf.hpp"
#include "estimators/ukf.hpp"
