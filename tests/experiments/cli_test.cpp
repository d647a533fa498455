// End-to-end runs of the real program: summaries, determinism, overwrite rules.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "experiments/results/recorder.hpp"

using namespace foresight::testing;
using json = nlohmann::json;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const std::string kTiny = source("tests/experiments/data/tiny.json");

json run_summary(const std::string& name, const std::string& extra) {
  const auto dir = fresh_dir(name);
  const auto r = run_cli("run '" + kTiny + "' --out '" + (dir / "out").string() + "' " + extra, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return json::parse(slurp(dir / "out" / "summary.json"));
}

TEST(Cli, RunWritesDatabaseAndSummaries) {
  const auto dir = fresh_dir("e2e");
  const auto out = dir / "out";
  const auto r = run_cli("run '" + kTiny + "' --out '" + out.string() + "' --jobs 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(out / "results.db"));
  ASSERT_TRUE(fs::exists(out / "summary.md"));
  const json s = json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(s["experiment"], "tiny-test");
  EXPECT_EQ(s["seed"], 3);
  EXPECT_TRUE(s.contains("version"));
  ASSERT_EQ(s["groups"].size(), 6u);  // 2 configurations x 3 methods
  for (const auto& g : s["groups"]) {
    for (const char* key :
         {"config", "method", "trials", "successes", "failure_rate", "failure_rate_ci95", "failures",
          "path_length_mean", "path_length_std", "planning_time_ms_mean", "planning_time_ms_median",
          "plans_mean", "planning_time_ms_total_mean", "expansions_mean", "tracking_rmse_mean"})
      EXPECT_TRUE(g.contains(key)) << key;
    EXPECT_EQ(g["trials"], 4);
    long long failures = 0;
    for (auto& [reason, n] : g["failures"].items()) failures += n.get<long long>();
    EXPECT_EQ(g["successes"].get<long long>() + failures, 4);
    EXPECT_NEAR(g["failure_rate"].get<double>(), failures / 4.0, 1e-12);
    const auto ci = g["failure_rate_ci95"];
    EXPECT_LE(ci[0].get<double>(), g["failure_rate"].get<double>());
    EXPECT_GE(ci[1].get<double>(), g["failure_rate"].get<double>());
    EXPECT_GT(g["plans_mean"].get<double>(), 0.0);
  }
  // The oracle's estimates are the truth.
  EXPECT_LT(s["groups"][2]["tracking_rmse_mean"].get<double>(), 1e-9);
  // The config label and overrides are recorded.
  EXPECT_EQ(s["groups"][0]["config"]["label"], "count=2");
  EXPECT_EQ(s["groups"][0]["config"]["overrides"]["/world/dynamic_obstacles/count"], 2);
  // One row per trial and method.
  const auto rows = foresight::experiments::read_trials((out / "results.db").string());
  EXPECT_EQ(rows.size(), 24u);
  for (const auto& row : rows) {
    EXPECT_EQ(row.success, row.failure.empty());
    EXPECT_EQ(static_cast<long long>(row.plan_times_ms.size()), row.plans);
  }
  // The printed tables include the paper column.
  EXPECT_THAT(r.out, HasSubstr("| configuration | A* | A* (paper) | UKF-A* | oracle |"));
  EXPECT_THAT(r.out, HasSubstr("### count=6"));
  EXPECT_THAT(r.err, HasSubstr("progress: 24/24 runs"));
}

TEST(Cli, JobsDoNotChangeResults) {
  const json a = run_summary("jobs1", "--jobs 1");
  const json b = run_summary("jobs2", "--jobs 2");
  EXPECT_EQ(without_times(a), without_times(b));
}

TEST(Cli, SameSeedSameSummaryOtherSeedOtherResults) {
  const json a = run_summary("seed-a", "--jobs 2");
  const json b = run_summary("seed-b", "--jobs 2");
  EXPECT_EQ(without_times(a), without_times(b));
  const json c = run_summary("seed-c", "--jobs 2 --set /seed=4");
  EXPECT_NE(without_times(a)["groups"], without_times(c)["groups"]);
}

TEST(Cli, OverridesFromTheCommandLine) {
  const json s = run_summary("override", "--trials 2 --set /world/width=12 --set /methods/1/estimator/q=0.1");
  EXPECT_EQ(s["trials"], 2);
  EXPECT_EQ(s["groups"][0]["trials"], 2);
}

TEST(Cli, RefusesToOverwriteWithoutForce) {
  const auto dir = fresh_dir("overwrite");
  const std::string out = (dir / "out").string();
  ASSERT_EQ(run_cli("run '" + kTiny + "' --out '" + out + "' --trials 1 -q", dir).status, 0);
  const auto before = slurp(dir / "out" / "summary.json");
  const auto r = run_cli("run '" + kTiny + "' --out '" + out + "' --trials 2 -q", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("results.db: a results database is already there; pass --force"));
  EXPECT_EQ(slurp(dir / "out" / "summary.json"), before);
  EXPECT_EQ(run_cli("run '" + kTiny + "' --out '" + out + "' --trials 2 -q --force", dir).status, 0);
  EXPECT_EQ(json::parse(slurp(dir / "out" / "summary.json"))["trials"], 2);
}

TEST(Cli, ValidateCountsRuns) {
  const auto dir = fresh_dir("validate");
  const auto r = run_cli("validate '" + kTiny + "'", dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("2 configuration(s) x 3 method(s) x 4 trial(s) = 24 runs"));
}

TEST(Cli, ValidateListsEveryProblem) {
  const auto dir = fresh_dir("validate-many");
  const auto r = run_cli("validate '" + source("tests/experiments/data/many_problems.json") + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty());
  for (const char* p : {"/trails: unknown key", "/world/width: expected an integer",
                        "/world/height: 'height' = 2 is out of range",
                        "/world/dynamic_obstacles/cuont: unknown key 'cuont' (did you mean 'count'?)",
                        "/methods/0/estimator: unknown estimator 'ukff'",
                        "/methods/0/risk/horizon: 'horizon' = -1 is out of range"})
    EXPECT_THAT(r.err, HasSubstr(p));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 6) << r.err;
}

TEST(Cli, ShippedExperimentFilesValidate) {
  const auto dir = fresh_dir("shipped");
  int files = 0;
  for (const char* sub : {"experiments/paper", "experiments/examples"}) {
    for (const auto& e : fs::directory_iterator(source(sub))) {
      if (e.path().extension() != ".json") continue;
      ++files;
      const auto r = run_cli("validate '" + e.path().string() + "'", dir);
      EXPECT_EQ(r.status, 0) << e.path() << ": " << r.err;
    }
  }
  EXPECT_GE(files, 2);
}

TEST(Cli, ListShowsEveryKind) {
  const auto dir = fresh_dir("list");
  const auto r = run_cli("list --json", dir);
  ASSERT_EQ(r.status, 0);
  const json j = json::parse(r.out);
  for (const char* kind : {"world", "motion", "sensor", "estimator", "risk", "planner", "replan"})
    EXPECT_TRUE(j.contains(kind)) << kind;
  bool ukf = false;
  for (const auto& e : j["estimator"])
    if (e["name"] == "ukf") {
      ukf = true;
      EXPECT_EQ(e["params"][0]["name"], "motion");
      EXPECT_EQ(e["params"][0]["type"], "string");
      EXPECT_EQ(e["params"][2]["name"], "q");
      EXPECT_EQ(e["params"][2]["type"], "number");
    }
  EXPECT_TRUE(ukf);
}

TEST(Cli, DocsReferenceMatchesTheRegistry) {
  // docs/experiments.md holds `foresight list --markdown` between two markers.
  const auto dir = fresh_dir("docs");
  const auto r = run_cli("list --markdown", dir);
  ASSERT_EQ(r.status, 0);
  const std::string doc = slurp(source("docs/experiments.md"));
  const std::string begin = "<!-- BEGIN GENERATED: foresight list --markdown -->\n";
  const std::string end = "<!-- END GENERATED -->";
  const auto b = doc.find(begin), e = doc.find(end);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(doc.substr(b + begin.size(), e - b - begin.size()), r.out)
      << "docs/experiments.md is stale: regenerate it with tests/update-docs.sh";
}

}  // namespace

TEST(Cli, RecordedExperimentLoadsAgainWithTheSameDigest) {
  const auto dir = fresh_dir("recorded");
  const auto out = dir / "out";
  const auto r = run_cli("run '" + kTiny + "' --out '" + out.string() + "' --jobs 1 --trials 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  foresight::experiments::Plugins plugins;
  foresight::experiments::register_builtin(plugins);
  const auto spec = foresight::experiments::load_recorded_experiment((out / "results.db").string(), plugins);
  const json s = json::parse(slurp(out / "summary.json"));
  EXPECT_EQ(spec.digest, s["digest"].get<std::string>());
  EXPECT_EQ(spec.trials, 2);  // the --trials override is part of the record
  EXPECT_EQ(spec.configs.size(), 2u);
  EXPECT_THROW(foresight::experiments::load_recorded_experiment((dir / "none.db").string(), plugins),
               foresight::InputError);
}
