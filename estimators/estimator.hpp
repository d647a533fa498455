// The estimator bank: one filter per obstacle id (DESIGN.md §1).
//
// An Estimator tracks `count` obstacles with known ids. Each tick it is
// stepped once: every tracked filter predicts to the tick, then the
// measurements of the tick update their filters. forecast() rolls a copy of
// every belief forward k = 1..H ticks without measurements and writes the
// predicted position mean and covariance per obstacle and tick, k = 0 being
// the current estimate. Beliefs are plain values; the bank is a value too.
//
// Filters never throw in their step: numerical trouble (a covariance that
// lost positive definiteness, a rejected non-finite measurement) is repaired
// where possible and counted in status().
#pragma once

#include <cstdint>
#include <span>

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
};

/// Registers this folder's estimators.
void register_plugins(Registry<Estimator>& estimators);

}  // namespace foresight::estimators
