// The filters kf, ekf, ukf, aukf and pf (kf.hpp ... pf.hpp) as registered
// estimators.
//
// Each is registered with a motion model (`motion`: cv, cv_bounce, ct, rw)
// and a measurement model (`measurement`: position, range_bearing) chosen by
// name (models.hpp). A combination that cannot work is refused when the
// experiment file is resolved, naming the JSON pointer: the kf needs linear
// models (cv or rw with position), the ekf a motion model with a Jacobian
// (all of ours have one). Each typed combination is built once per reset
// (bank.hpp); steps are then direct (non-virtual) calls inside the typed
// bank. The same estimators run experiment trials (a bank of one filter per
// obstacle; cv_bounce's walls are the grid's, r is the sensor's unless set)
// and, through make_track (estimator.hpp), `foresight track` and the studies
// (one track, dt from the data, the whole state reported).
#pragma once

#include <utility>

#include "core/params.hpp"
#include "core/registry.hpp"
#include "estimators/bank.hpp"
#include "estimators/estimator.hpp"
#include "estimators/models.hpp"

namespace foresight::estimators {

/// The measurement model's parameters, shared by every filter: measurement
/// (position, range_bearing), r, range_std, bearing_std, sensor_x, sensor_y.
ParamSpecs measurement_params();

/// Calls visit(Z) with the measurement model the parameters name (r = 0:
/// the context's, i.e. the sensor's in trials; a trial's range_bearing sensor
/// gives its station and noise).
template <class Visit>
auto with_measurement(const Params& p, const FilterContext& c, Visit&& visit) {
  if (p.string("measurement") == "range_bearing") {
    RangeBearingMeasurement z;
    z.sensor = c.sensor_given ? c.sensor : Vec2d(p.number("sensor_x"), p.number("sensor_y"));
    z.range_std = c.sensor_given ? c.range_std : p.number("range_std");
    z.bearing_std = c.sensor_given ? c.bearing_std : p.number("bearing_std");
    return visit(z);
  }
  return visit(PositionMeasurement{p.number("r") > 0.0 ? p.number("r") : c.r});
}

/// Registers kf, ekf, ukf, aukf and pf as estimators.
void register_filters(Registry<Estimator>& estimators);

}  // namespace foresight::estimators
