// The tracking and pedestrian studies end to end (experiments/studies/tracking.hpp,
// experiments/studies/pedestrians.hpp): known answers, pairing, the results database.
#include <sqlite3.h>

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"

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
