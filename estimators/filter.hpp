// The filters behind one run-time interface, and their registration.
//
// Each of kf, ekf, ukf, aukf and pf (filters.hpp) is a registered estimator
// with a motion model (`motion`: cv, cv_bounce, ct, rw) and a measurement
// model (`measurement`: position, range_bearing) chosen by name (models.hpp).
// A combination that cannot work is refused when the experiment file is
// resolved, naming the JSON pointer: the kf needs linear models (cv or rw
// with position), the ekf a motion model with a Jacobian (all of ours have
// one). The same filters serve three callers:
//   - experiment trials, as a bank of one filter per obstacle (an Estimator;
//     cv_bounce's walls are the grid's, r is the sensor's unless set);
//   - `foresight track` and the filter-selection study, one track at a time
//     through `Filter`, with dt from the data.
// Every typed combination is built once per call of a factory; steps are
// then direct (non-virtual) calls inside the typed bank.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "core/grid.hpp"
#include "core/params.hpp"
#include "estimators/estimator.hpp"
#include "estimators/filters.hpp"

namespace foresight::estimators {

/// What a filter needs from where it runs.
struct FilterContext {
  double max_x = -1.0, max_y = -1.0;  // cv_bounce's walls at 0 and max (< 0: none known)
  double r = 0.3;                   // position noise std when the parameter r is 0
  std::uint64_t seed = 1;           // the particle filter's stream
  // Trials with a range_bearing sensor: its station and noise replace the
  // estimator's sensor_x, sensor_y, range_std and bearing_std.
  bool sensor_given = false;
  Vec2 sensor = Vec2::Zero();
  double range_std = 0.1, bearing_std = 0.01;
};

/// The mean and covariance of a track; the state's first `dim` entries are used.
struct TrackEstimate {
  int dim = 4;
  Eigen::Matrix<double, 5, 1> x = Eigen::Matrix<double, 5, 1>::Zero();
  Eigen::Matrix<double, 5, 5> P = Eigen::Matrix<double, 5, 5>::Identity();
};

/// One track, one filter.
class Filter {
 public:
  virtual ~Filter() = default;
  virtual int dim() const = 0;
  virtual bool started() const = 0;
  /// Starts the track at a measurement (position from it, velocity 0).
  virtual void start(const Vec2& z) = 0;
  virtual Outcome predict(double dt) = 0;
  virtual Outcome update(const Vec2& z) = 0;
  virtual TrackEstimate estimate() const = 0;
  /// Position mean and covariance k dt ahead, k = 1..K, without measurements
  /// (from a copy: the track is unchanged; the pf draws from its stream).
  virtual void predict_positions(int K, double dt, Vec2* means, Mat2* covs) const = 0;
};

/// Builds filter `type` ("kf", "ekf", "ukf", "aukf", "pf") from its resolved
/// parameters. Throws InputError for a combination that cannot run here
/// (cv_bounce without walls).
std::unique_ptr<Filter> make_filter(const std::string& type, const Params& p,
                                    const FilterContext& c);

/// The registered names of the filters.
const std::vector<std::string>& filter_names();

/// Registers kf, ekf, ukf, aukf and pf as estimators.
void register_filters(Registry<Estimator>& estimators);

}  // namespace foresight::estimators
