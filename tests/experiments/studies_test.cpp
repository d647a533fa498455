// The tracking and pedestrian studies end to end (experiments/studies/tracking.hpp,
// experiments/studies/pedestrians.hpp): known answers, pairing, the results database.
#include <sqlite3.h>

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "experiments/studies/tracking.hpp"

using namespace foresight::testing;
using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

long long count_rows(const fs::path& db, const std::string& table) {
  sqlite3* h = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  const std::string sql = "SELECT COUNT(*) FROM " + table;
  EXPECT_EQ(sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr), SQLITE_OK);
  long long n = -1;
  if (sqlite3_step(st) == SQLITE_ROW) n = sqlite3_column_int64(st, 0);
  sqlite3_finalize(st);
  sqlite3_close(h);
  return n;
}

const json* group(const json& summary, const std::string& config, const std::string& method) {
  for (const auto& g : summary["groups"])
    if (g["config"]["label"] == config && g["method"] == method) return &g;
  return nullptr;
}

TEST(TrackingStudy, RunsEveryApplicablePairAndRecordsEveryRun) {
  const auto dir = fresh_dir("tracking-study");
  const auto r = run_cli("run '" + source("tests/data/tracking_small.json") + "' --out '" +
                             (dir / "out").string() + "' --jobs 2 --quiet",
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const json s = json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(s["kind"], "tracking");
  // 2 scenarios x 3 filters, the KF not on the bounce (cv_bounce is not linear).
  const json* kf_bounce = group(s, "bounce", "KF");
  ASSERT_NE(kf_bounce, nullptr);
  EXPECT_NE(kf_bounce->at("not_applicable").get<std::string>().find("linear"), std::string::npos);
  EXPECT_EQ(count_rows(dir / "out" / "results.db", "tracking_runs"), 5 * 6);
  // On the linear scenario the UKF equals the KF exactly (same truth, same measurements).
  const json* kf = group(s, "linear", "KF");
  const json* ukf = group(s, "linear", "UKF");
  ASSERT_TRUE(kf && ukf);
  EXPECT_NEAR(kf->at("rmse_mean").get<double>(), ukf->at("rmse_mean").get<double>(), 1e-9);
  EXPECT_NEAR(kf->at("nees_mean").get<double>(), ukf->at("nees_mean").get<double>(), 1e-6);
  // Sanity of the scale: RMSE below that of the raw measurements (0.3 per
  // axis: sqrt(2) 0.3 in the plane), NEES near 4.
  EXPECT_LT(kf->at("rmse_mean").get<double>(), 0.3 * std::sqrt(2.0));
  EXPECT_GT(kf->at("nees_mean").get<double>(), 2.0);
  EXPECT_LT(kf->at("nees_mean").get<double>(), 6.0);
  for (const char* key : {"pred_rmse_1_mean", "pred_rmse_5_mean", "pred_rmse_10_mean",
                          "nees_in_band_mean", "step_us_median", "diverged", "diverged_rate_ci95"})
    EXPECT_TRUE(kf->contains(key)) << key;
  // Predictions get worse with the horizon.
  EXPECT_LT(kf->at("pred_rmse_1_mean").get<double>(), kf->at("pred_rmse_10_mean").get<double>());
  EXPECT_NE(slurp(dir / "out" / "summary.md").find("### bounce"), std::string::npos);
}

TEST(TrackingStudy, SameNumbersWhateverTheThreadCount) {
  const auto dir = fresh_dir("tracking-jobs");
  for (const char* jobs : {"1", "2"}) {
    const auto r = run_cli("run '" + source("tests/data/tracking_small.json") + "' --out '" +
                               (dir / jobs).string() + "' --jobs " + jobs + " --quiet",
                           dir);
    ASSERT_EQ(r.status, 0) << r.err;
  }
  json a = json::parse(slurp(dir / "1" / "summary.json")), b = json::parse(slurp(dir / "2" / "summary.json"));
  for (json* s : {&a, &b})
    for (auto& g : (*s)["groups"]) g.erase("step_us_median");  // timing is the only difference
  EXPECT_EQ(a["groups"], b["groups"]);
}

TEST(TrackingStudy, BadFilesExitTwo) {
  const auto dir = fresh_dir("tracking-bad");
  const std::string f = source("tests/data/tracking_small.json");
  for (const auto& [set, expected] :
       {std::pair{"/filters/0/estimator=oracle", "/filters/0/estimator/type: 'oracle' needs the true future"},
        std::pair{"/scenarios/0/filter/alpha=1", "/scenarios/0/filter/alpha: unknown filter model key"},
        std::pair{"/scenarios/1/motoin=cv", "/scenarios/1/motoin: unknown key 'motoin'"},
        std::pair{"/burn_in=35", "/burn_in: burn_in must leave"}}) {
    const auto r = run_cli("run '" + f + "' --out '" + (dir / "o").string() + "' --set '" + set + "'", dir);
    EXPECT_EQ(r.status, 2) << set;
    EXPECT_NE(r.err.find(expected), std::string::npos) << set << "\n" << r.err;
    EXPECT_FALSE(fs::exists(dir / "o" / "results.db")) << set;
  }
}

// The manoeuvring truth ("motion": "switch"): full speed or still, a turn
// only while turning, and the share of stopped steps that its Markov chain
// implies: starting straight, P(stopped at step t) = (1 - (1 - 3p/2)^t) / 3,
// 0.2922 on average over steps 1..100 at p = 0.05 (over 4000 runs the
// share's standard deviation is about 0.0033: the bound is 4.5 of them).
TEST(TrackingStudy, SwitchingTruthStopsTurnsAndGoesStraight) {
  foresight::experiments::Plugins plugins;
  foresight::experiments::register_builtin(plugins);
  json doc = json::parse(slurp(source("tests/data/tracking_small.json")));
  doc["steps"] = 100;
  doc["scenarios"] = json::array({json{{"label", "switch"}, {"motion", "switch"}, {"q", 0.0},
                                       {"speed_max", 1.0}, {"switch_p", 0.05},
                                       {"filter", {{"motion", "cv"}}}},
                                  json{{"label", "never"}, {"motion", "switch"}, {"q", 0.0},
                                       {"switch_p", 0.0}, {"filter", {{"motion", "cv"}}}}});
  const auto spec = foresight::experiments::load_tracking("switch.json", doc, 4000, plugins);
  int stopped = 0, steps = 0, turning = 0, straight = 0;
  for (int run = 0; run < 4000; ++run) {
    const auto t = foresight::experiments::simulate_truth(spec, 0, run);
    ASSERT_EQ(t.x.size(), 101u);
    EXPECT_NEAR(t.x[0].tail<2>().norm(), 1.0, 1e-12);  // starts at full speed
    for (size_t k = 1; k < t.x.size(); ++k) {
      const double speed = t.x[k].tail<2>().norm();
      ASSERT_TRUE(speed < 1e-12 || std::abs(speed - 1.0) < 1e-9) << run << " " << k << " " << speed;
      ++steps;
      if (speed < 1e-12) {
        ++stopped;
        EXPECT_EQ(t.x[k].head<2>(), t.x[k - 1].head<2>());  // still
        continue;
      }
      if (t.x[k - 1].tail<2>().norm() < 1e-12) continue;  // just resumed
      const double turn = std::abs(std::atan2(t.x[k - 1](2) * t.x[k](3) - t.x[k - 1](3) * t.x[k](2),
                                              t.x[k - 1].tail<2>().dot(t.x[k].tail<2>())));
      if (turn < 1e-12)
        ++straight;
      else {
        ++turning;
        EXPECT_GE(turn, 0.05 - 1e-9);  // the turn_min .. turn_max of tracking_small's defaults
        EXPECT_LE(turn, 0.2 + 1e-9);
      }
    }
  }
  const double share = double(stopped) / steps;
  EXPECT_NEAR(share, 0.2922, 0.015) << stopped << " of " << steps;
  EXPECT_GT(turning, steps / 5);
  EXPECT_GT(straight, steps / 5);
  // switch_p 0: a straight line at constant speed, as cv without noise.
  const auto t = foresight::experiments::simulate_truth(spec, 1, 0);
  for (size_t k = 1; k < t.x.size(); ++k)
    EXPECT_NEAR((t.x[k].head<2>() - t.x[0].head<2>() - double(k) * t.x[0].tail<2>()).norm(), 0.0, 1e-9);
}

// The same seed gives the same truth with every compiler: draws are taken one
// per statement (GCC evaluates a constructor's arguments right to left,
// clang left to right). The values were printed by the GCC build; the clang
// tree of tests/sanitize.sh runs this test too.
TEST(TrackingStudy, TruthIsTheSameOnEveryCompiler) {
  foresight::experiments::Plugins plugins;
  foresight::experiments::register_builtin(plugins);
  const json doc = json::parse(slurp(source("tests/data/tracking_small.json")));
  const auto spec = foresight::experiments::load_tracking("small.json", doc, 6, plugins);
  const auto t = foresight::experiments::simulate_truth(spec, 0, 0);
  const auto& x = t.x[3];
  const auto& z = t.z[3];
  EXPECT_DOUBLE_EQ(x(0), 1.7144458397456697);
  EXPECT_DOUBLE_EQ(x(1), 2.6822132828606167);
  EXPECT_DOUBLE_EQ(x(2), 0.53477167941934778);
  EXPECT_DOUBLE_EQ(x(3), 0.97674496236617714);
  EXPECT_DOUBLE_EQ(z(0), 1.6572952237372613);
  EXPECT_DOUBLE_EQ(z(1), 2.0540237887558526);
}

// Two walkers on straight lines at constant speed: the constant-velocity
// baseline and a KF that trusts its measurements predict them exactly. The
// second walker's missing frame 30 splits its track in two.
TEST(PedestrianStudy, StraightWalkersAreExactAndGapsSplitTracks) {
  const auto dir = fresh_dir("pedestrians");
  const auto r = run_cli("run '" + source("tests/data/pedestrians_small.json") + "' --out '" +
                             (dir / "out").string() + "' --quiet",
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const json s = json::parse(slurp(dir / "out" / "summary.json"));
  ASSERT_EQ(s["groups"].size(), 2u);
  // Windows of 3 + 2 rows: walker 1 has 6 rows (2 windows); walker 2 has
  // tracks of 3 and 4 rows (0 windows).
  for (const auto& g : s["groups"]) {
    EXPECT_EQ(g["windows"], 2) << g.dump();
    EXPECT_NEAR(g["ade_mean"].get<double>(), 0.0, g["method"] == "KF" ? 1e-3 : 1e-12) << g.dump();
    EXPECT_NEAR(g["fde_mean"].get<double>(), 0.0, g["method"] == "KF" ? 1e-3 : 1e-12) << g.dump();
  }
  EXPECT_EQ(s["groups"][0]["method"], "CV (last two)");
  EXPECT_EQ(count_rows(dir / "out" / "results.db", "pedestrian_scores"), 2);
}

TEST(PedestrianStudy, BadSceneFilesExitTwoWithTheLine) {
  const auto dir = fresh_dir("pedestrians-bad");
  std::ofstream(dir / "bad.txt") << "0\t1\t0\t0\n10\t1\tx\t0\n";
  const auto r = run_cli("validate '" + source("tests/data/pedestrians_small.json") + "' --set '/scenes/0/file=" +
                             (dir / "bad.txt").string() + "'",
                         dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("bad.txt:2: expected 'frame id x y' with 4 numbers"), std::string::npos) << r.err;
}

}  // namespace
