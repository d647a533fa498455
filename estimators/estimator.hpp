// The estimator bank: one filter per obstacle id (docs/architecture.md, "The pipeline").
//
// An Estimator tracks `count` obstacles with known ids. Each tick it is
// stepped once: every tracked filter predicts to the tick, then the
// measurements of the tick update their filters. forecast() rolls a copy of
// every belief forward k = 1..H ticks without measurements and writes the
// predicted position mean and covariance per obstacle and tick, k = 0 being
// the current estimate. Beliefs are plain values; the bank is a value too.
//
// step() may be called again at the same tick: the second call applies more
// measurements of that tick (ticks never decrease).
//
// Filters never throw in their step: numerical trouble (a covariance that
// lost positive definiteness, a rejected non-finite measurement) is repaired
// where possible and counted in status().
//
// One track at a time. `foresight track` and the studies run an estimator
// on one target's measurements with dt from the data, through `Track`
// (below): make_track(estimator, setup) gives the
// estimator's own single-track filter when it has one (single_track(); the
// built-in filters step any dt exactly and report their whole state), and
// otherwise runs the estimator itself as a bank of one obstacle stepped in
// ticks of setup.dt. So every registered estimator, a plugin's included,
// works there.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include <Eigen/Core>

#include "core/forecast.hpp"
#include "core/measurement.hpp"
#include "core/registry.hpp"

namespace foresight::estimators {

/// What an estimator knows of the trial before it starts.
struct EstimatorSetup {
  int width = 0;              // grid width, cells: positions lie in [0, width-1]
  int height = 0;             // grid height, cells
  int count = 0;              // obstacles, ids 0..count-1
  double dt = 1.0;            // seconds per tick
  double measurement_std = 0.3;  // sensor position noise per axis, cells
  std::uint64_t seed = 1;        // the trial's estimator stream (particle filters)
  SensorModel sensor{};          // what the measurements are (kind, noise, station)
};

/// What a filter bank can do and needs.
struct EstimatorCapabilities {
  bool needs_truth = false;  // reads the true future (oracle): gets a TruthWindow each step
  bool position_measurements = true;        // takes position measurements (gaussian_position)
  bool range_bearing_measurements = false;  // takes range-bearing measurements (range_bearing sensor)
  bool full_state = false;   // its tracks report (p, v) or more (TrackEstimate::dim >= 4)
};

/// How one step of one track went (never an exception).
enum class Outcome { ok, repaired, rejected };

/// The mean and covariance of a track; the state's first `dim` entries are
/// used: 2 (p: an estimator that reports positions only), 4 (p, v) or 5 (p, v, w).
struct TrackEstimate {
  int dim = 4;
  Eigen::Matrix<double, 5, 1> x = Eigen::Matrix<double, 5, 1>::Zero();
  Eigen::Matrix<double, 5, 5> P = Eigen::Matrix<double, 5, 5>::Identity();
};

/// What one track knows before it starts.
struct TrackSetup {
  double dt = 1.0;               // nominal step, time units (a bank's tick)
  double measurement_std = 0.3;  // position noise std per axis, where the estimator takes it
  double max_x = -1.0, max_y = -1.0;  // walls at 0 and max (cv_bounce); < 0: open space
  std::uint64_t seed = 1;        // the track's random stream (particle filters)
};

/// One track, stepped with dt from the data.
class Track {
 public:
  virtual ~Track() = default;
  virtual bool started() const = 0;
  /// Starts the track at its first measurement (a non-finite one: rejected, not started).
  virtual Outcome start(const Vec2& z) = 0;
  virtual Outcome predict(double dt) = 0;
  virtual Outcome update(const Vec2& z) = 0;
  virtual TrackEstimate estimate() const = 0;
  /// Position mean and covariance k dt ahead, k = 1..K, without measurements
  /// (from a copy: the track is unchanged).
  virtual void predict_positions(int K, double dt, Vec2* means, Mat2* covs) const = 0;
};

/// Counters of trouble, reported as results (never exceptions).
struct EstimatorStatus {
  long long faults = 0;    // covariance repairs (failed Cholesky, lost symmetry or definiteness)
  long long rejected = 0;  // measurements rejected (NaN, infinite, unknown id)
};

class Estimator {
 public:
  virtual ~Estimator() = default;
  virtual EstimatorCapabilities capabilities() const { return {}; }
  /// Forgets every track; the next step starts from the setup.
  virtual void reset(const EstimatorSetup& setup) = 0;
  /// Advances to `tick` and applies the tick's measurements. `truth` is
  /// non-null only for estimators that need it; its horizon is at least the
  /// horizon of the next forecast() call.
  virtual void step(int tick, std::span<const Measurement> measurements,
                    const TruthWindow* truth) = 0;
  /// Fills `out` for ticks 0..horizon of every obstacle (invalid when untracked).
  virtual void forecast(int horizon, Forecast& out) const = 0;
  virtual EstimatorStatus status() const { return {}; }
  /// This estimator's own single-track filter, for make_track; nullptr (the
  /// default): make_track runs the bank itself, one obstacle in ticks of dt.
  /// Throws InputError when the estimator cannot run in that setup.
  virtual std::unique_ptr<Track> single_track(const TrackSetup& setup) const {
    (void)setup;
    return nullptr;
  }
};

/// One track of `e` (an estimator built for this track alone, which the
/// track then owns). Throws InputError (an estimator that needs the truth,
/// or one that cannot run in `setup`).
std::unique_ptr<Track> make_track(std::unique_ptr<Estimator> e, const TrackSetup& setup);

/// Registers this folder's estimators.
void register_plugins(Registry<Estimator>& estimators);

}  // namespace foresight::estimators
