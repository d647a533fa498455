// Filter kernels: one predict + update per iteration (docs/performance.md).
//
// A 4-state target (px, py, vx, vy) moving at constant velocity with white
// noise acceleration (q = 0.01), dt = 1, measured every step: positions with
// r = 0.3, or range and bearing (0.1, 0.01 rad) from a sensor 30-50 cells
// away. 4096 measurements are drawn once; the filter cycles through them (the
// truth jumps back every 4096 steps, one large innovation in 4096).
//
// BM_Kf, BM_Ekf              : Kalman and extended Kalman filter, cv + position
// BM_Ukf/1, /0               : UKF, cv + position, linear shortcut on / off
//                              (on: the exact closed form; off: 9 sigma points)
// BM_UkfRangeBearing         : UKF, cv + range_bearing (always sigma points)
// BM_EkfRangeBearing
// BM_Aukf                    : adaptive UKF, cv + position (adapts Q and R)
// BM_Pf/N                    : bootstrap particle filter, N particles
// BM_PfForecast/N/sampled    : one obstacle's forecast (H = 5 ticks, the paper's
//                              horizon) by the pf bank with N particles, cv_bounce on
//                              a 50 x 50 grid, as a trial asks for it each tick:
//                              sampled = 1 draws the process noise (the old forecast),
//                              0 the closed-form moments (the default)
// BM_UkfThroughFilter        : the UKF through the run-time Track interface
//                              (one virtual call per step), as `track` runs it
// The typed kernels are the same code the estimator banks run per obstacle.
#include <benchmark/benchmark.h>

#include <vector>

#include <boost/random/normal_distribution.hpp>

#include "core/random.hpp"
#include "estimators/estimator.hpp"
#include "estimators/filters.hpp"
#include "experiments/spec/plugins.hpp"

namespace {

using namespace foresight;
using namespace foresight::estimators;

constexpr int kSteps = 4096;

struct Data {
  std::vector<Vec2d> position, range_bearing;
  RangeBearingMeasurement rb;
  Data() {
    Rng rng = make_rng(20261213);
    boost::random::normal_distribution<double> n01(0.0, 1.0);
    const Mat4 L = Eigen::LLT<Mat4>(white_noise_acceleration(0.01, 1.0)).matrixL();
    Vec4 x(30.0, 20.0, 0.3, -0.1);
    rb.range_std = 0.1;
    rb.bearing_std = 0.01;
    for (int k = 0; k < kSteps; ++k) {
      CvModel{0.01}.f(x, 1.0);
      x += L * draws<4>(n01, rng);
      position.push_back(x.head<2>() + 0.3 * Vec2d(n01(rng), n01(rng)));
      Vec2d z = rb.h<4>(x);
      range_bearing.push_back(Vec2d(z(0) + 0.1 * n01(rng), wrap_angle(z(1) + 0.01 * n01(rng))));
    }
  }
};

const Data& data() {
  static const Data d;
  return d;
}

template <class F>
void run(benchmark::State& state, const F& f, const std::vector<Vec2d>& z) {
  auto b = f.init(z[0]);
  size_t k = 1;
  for (auto _ : state) {
    f.predict(b, 1.0);
    f.update(b, z[k]);
    if (++k == z.size()) k = 0;
    benchmark::DoNotOptimize(&b);
  }
  state.SetItemsProcessed(state.iterations());
}

FilterSettings settings(bool shortcut = true) {
  FilterSettings s;
  s.linear_shortcut = shortcut;
  return s;
}

void BM_Kf(benchmark::State& state) {
  run(state, Kf<CvModel, PositionMeasurement>({0.01}, {0.3}, settings()), data().position);
}
BENCHMARK(BM_Kf);

void BM_Ekf(benchmark::State& state) {
  run(state, Ekf<CvModel, PositionMeasurement>({0.01}, {0.3}, settings()), data().position);
}
BENCHMARK(BM_Ekf);

void BM_Ukf(benchmark::State& state) {
  run(state, Ukf<CvModel, PositionMeasurement>({0.01}, {0.3}, settings(state.range(0) != 0)),
      data().position);
}
BENCHMARK(BM_Ukf)->Arg(1)->Arg(0);

void BM_UkfRangeBearing(benchmark::State& state) {
  run(state, Ukf<CvModel, RangeBearingMeasurement>({0.01}, data().rb, settings()),
      data().range_bearing);
}
BENCHMARK(BM_UkfRangeBearing);

void BM_EkfRangeBearing(benchmark::State& state) {
  run(state, Ekf<CvModel, RangeBearingMeasurement>({0.01}, data().rb, settings()),
      data().range_bearing);
}
BENCHMARK(BM_EkfRangeBearing);

void BM_Aukf(benchmark::State& state) {
  run(state, Aukf<CvModel, PositionMeasurement>({0.01}, {0.3}, settings()), data().position);
}
BENCHMARK(BM_Aukf);

void BM_Pf(benchmark::State& state) {
  FilterSettings s = settings();
  s.particles = static_cast<int>(state.range(0));
  run(state, Pf<CvModel, PositionMeasurement>({0.01}, {0.3}, s), data().position);
}
BENCHMARK(BM_Pf)->Arg(100)->Arg(500)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_PfForecast(benchmark::State& state) {
  static experiments::Plugins plugins;
  if (plugins.estimators.plugins().empty()) experiments::register_builtin(plugins);
  const json given = {{"type", "pf"},
                      {"particles", state.range(0)},
                      {"forecast", state.range(1) ? "sampled" : "moments"}};
  auto bank = plugins.estimators.make(resolve_plugin("estimator", given, Location{"bench", ""}, plugins.lookup()));
  bank->reset({50, 50, 1, 1.0, 0.3});
  const auto& z = data().position;
  for (int t = 0; t < 30; ++t)  // a settled track, away from the walls
    bank->step(t, std::vector<Measurement>{{0, Vec2(z[size_t(t)].x() - 5.0, z[size_t(t)].y())}}, nullptr);
  Forecast f;
  for (auto _ : state) {
    bank->forecast(5, f);
    benchmark::DoNotOptimize(f.mean(5, 0));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PfForecast)->Args({500, 0})->Args({500, 1})->Unit(benchmark::kMicrosecond);

void BM_UkfThroughFilter(benchmark::State& state) {
  static experiments::Plugins plugins;
  if (plugins.estimators.plugins().empty()) experiments::register_builtin(plugins);
  const json resolved = resolve_plugin("estimator", json{{"type", "ukf"}, {"motion", "cv"}, {"r", 0.3}},
                                       Location{"bench", ""}, plugins.lookup());
  auto f = make_track(plugins.estimators.make(resolved), TrackSetup{});
  const auto& z = data().position;
  f->start(z[0]);
  size_t k = 1;
  for (auto _ : state) {
    f->predict(1.0);
    f->update(z[k]);
    if (++k == z.size()) k = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_UkfThroughFilter);

}  // namespace
