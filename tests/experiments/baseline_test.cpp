// The summary's statistics, --profile and `foresight baseline`, through the real program.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <set>

#include "cli.hpp"

using namespace foresight::testing;
using json = nlohmann::json;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const std::string kTiny = source("tests/experiments/data/tiny.json");

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

void write(const fs::path& p, const json& j) {
  std::ofstream(p) << j.dump(1) << "\n";
}

json run_tiny(const fs::path& dir, const std::string& name, const std::string& extra = "") {
  const auto r = run_cli("run '" + kTiny + "' -q --jobs 2 --out " + q(dir / name) + " " + extra, dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return json::parse(slurp(dir / name / "summary.json"));
}

TEST(SummaryStatistics, IntervalsAndPairedComparisons) {
  const auto dir = fresh_dir("stats-summary");
  const json s = run_tiny(dir, "out");
  for (const auto& g : s["groups"]) {
    for (const char* m : {"path_length_mean", "planning_time_ms_mean", "planning_time_ms_total_mean",
                          "plans_mean", "expansions_mean", "tracking_rmse_mean", "ticks_mean"}) {
      const std::string key = std::string(m) + "_ci95";
      ASSERT_TRUE(g.contains(key)) << key;
      if (g[m].is_null()) {
        EXPECT_TRUE(g[key].is_null()) << key;
        continue;
      }
      ASSERT_TRUE(g[key].is_array()) << key;
      // A percentile interval of a ratio of sums holds the full-sample value.
      EXPECT_LE(g[key][0].get<double>(), g[m].get<double>() + 1e-9) << key;
      EXPECT_GE(g[key][1].get<double>(), g[m].get<double>() - 1e-9) << key;
    }
  }
  // 2 configurations x 3 pairs of 3 methods.
  ASSERT_EQ(s["comparisons"].size(), 6u);
  const json& c = s["comparisons"][0];
  EXPECT_EQ(c["config"], 0);
  EXPECT_EQ(c["a"], "A*");
  EXPECT_EQ(c["b"], "UKF-A*");
  for (const char* k : {"n", "a_only", "b_only", "p", "p_holm", "odds_ratio"})
    EXPECT_TRUE(c["failure"].contains(k)) << k;
  EXPECT_EQ(c["failure"]["n"], 4);
  for (const char* test : {"planning_time_ms", "path_length"})
    for (const char* k : {"n", "median_diff", "statistic", "p", "p_holm", "rank_biserial"})
      EXPECT_TRUE(c[test].contains(k)) << test << "/" << k;
  for (const auto& x : s["comparisons"])
    for (const char* test : {"failure", "planning_time_ms", "path_length"})
      if (x[test]["p"].is_number()) {
        EXPECT_GE(x[test]["p_holm"].get<double>(), x[test]["p"].get<double>());
      }
  // The intervals and tests are seeded: a second run gives the same numbers
  // (the planning-time test aside, which reads the wall clock).
  const json again = run_tiny(dir, "again");
  for (size_t i = 0; i < s["groups"].size(); ++i)
    for (const char* k : {"path_length_mean_ci95", "ticks_mean_ci95", "expansions_mean_ci95"})
      EXPECT_EQ(s["groups"][i][k], again["groups"][i][k]) << k;
  for (size_t i = 0; i < s["comparisons"].size(); ++i) {
    EXPECT_EQ(s["comparisons"][i]["failure"], again["comparisons"][i]["failure"]);
    EXPECT_EQ(s["comparisons"][i]["path_length"], again["comparisons"][i]["path_length"]);
  }
  const std::string md = slurp(dir / "out" / "summary.md");
  EXPECT_THAT(md, HasSubstr("bootstrap 95 % interval"));
}

TEST(Profile, AppliesItsTrialsAndSets) {
  const auto dir = fresh_dir("profile");
  json doc = json::parse(slurp(kTiny));
  doc["profiles"] = {{"ci", {{"description", "small"}, {"trials", 2}, {"set", {{"/world/width", 12}}}}},
                     {"other", {{"set", {{"/seed", 9}}}}}};
  write(dir / "p.json", doc);
  auto r = run_cli("validate " + q(dir / "p.json") + " --profile ci", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("x 2 trial(s)"));
  r = run_cli("run " + q(dir / "p.json") + " --profile ci -q --out " + q(dir / "out"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const json s = json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(s["trials"], 2);
  EXPECT_EQ(s["groups"][0]["trials"], 2);
  // The command line's --trials and --set come after the profile.
  r = run_cli("validate " + q(dir / "p.json") + " --profile ci --trials 3", dir);
  EXPECT_THAT(r.out, HasSubstr("x 3 trial(s)"));
  // Without --profile the file runs as written.
  r = run_cli("validate " + q(dir / "p.json"), dir);
  EXPECT_THAT(r.out, HasSubstr("x 4 trial(s)"));
}

TEST(Profile, BadProfilesAreInputErrors) {
  const auto dir = fresh_dir("profile-bad");
  json doc = json::parse(slurp(kTiny));
  doc["profiles"] = {{"ci", {{"trials", 2}}}};
  write(dir / "p.json", doc);
  auto r = run_cli("run " + q(dir / "p.json") + " --profile cj --out " + q(dir / "out"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("p.json: /profiles: no profile 'cj' (did you mean 'ci'?); declared: ci"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  r = run_cli("run '" + kTiny + "' --profile ci --out " + q(dir / "out"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("tiny.json: /profiles: no profile 'ci': the file declares no profiles"));
  doc["profiles"] = {{"ci", {{"trails", 2}}}};
  write(dir / "p.json", doc);
  r = run_cli("validate " + q(dir / "p.json"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("p.json: /profiles/ci/trails: unknown key 'trails' (did you mean 'trials'?)"));
  doc["profiles"] = {{"ci", {{"set", {{"world/width", 12}}}}}};
  write(dir / "p.json", doc);
  r = run_cli("validate " + q(dir / "p.json"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("p.json: /profiles/ci/set/world~1width: a profile's set key is a JSON pointer"));
  doc["profiles"] = {{"ci", {{"set", {{"/world/width", 1}}}}}};
  write(dir / "p.json", doc);
  r = run_cli("validate " + q(dir / "p.json") + " --profile ci", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("p.json: /world/width: 'width' = 1 is out of range"));
  // Tracking and pedestrian studies have no profiles.
  r = run_cli("validate '" + source("experiments/paper/filter_selection.json") + "' --profile ci", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--profile ci: profiles apply to planning experiments"));
}

TEST(Baseline, CheckPassesUnchangedFailsOutsideAndUpdateRewrites) {
  const auto dir = fresh_dir("baseline");
  run_tiny(dir, "first");
  const auto base = dir / "baseline.json";
  auto r = run_cli("baseline update " + q(base) + " " + q(dir / "first"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const json b = json::parse(slurp(base));
  EXPECT_EQ(b["format"], "foresight-baseline 1");
  ASSERT_EQ(b["experiments"].size(), 1u);
  const json& e = b["experiments"][0];
  EXPECT_EQ(e["experiment"], "tiny-test");
  ASSERT_EQ(e["groups"].size(), 6u);
  const json& g0 = e["groups"][0];
  EXPECT_EQ(g0["config"], "count=2");
  EXPECT_EQ(g0["method"], "A*");
  for (const char* m : {"failure_rate", "path_length_mean", "plans_mean", "expansions_mean",
                        "tracking_rmse_mean", "ticks_mean"})
    EXPECT_TRUE(g0["metrics"].contains(m)) << m;
  EXPECT_FALSE(g0["metrics"].contains("planning_time_ms_mean"));  // wall clock never enters

  // An unchanged program, run again, reproduces every value.
  run_tiny(dir, "second");
  r = run_cli("baseline check " + q(base) + " " + q(dir / "second"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("ok: 1 run(s), 36 metrics inside their baseline intervals"));

  // Push one metric out of its interval in a copy: the new value is 5 below it.
  json edited = b;
  json& ticks = edited["experiments"][0]["groups"][0]["metrics"]["ticks_mean"];
  const double v = ticks["value"].get<double>();
  ticks["ci95"] = {v + 5, v + 6};
  const auto copy = dir / "edited.json";
  write(copy, edited);
  r = run_cli("baseline check " + q(copy) + " " + q(dir / "second"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr((dir / "second" / "summary.json").string() +
                               ": experiment 'tiny-test', configuration 'count=2', method 'A*': ticks_mean = "));
  EXPECT_THAT(r.err, HasSubstr("is outside the baseline's 95 % interval ["));
  EXPECT_THAT(r.err, HasSubstr("by 5 below"));
  EXPECT_THAT(r.err, HasSubstr("1 difference(s)"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 2) << r.err;

  // Update rewrites it on purpose: the copy becomes the baseline of the run again.
  r = run_cli("baseline update " + q(copy) + " " + q(dir / "second"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(slurp(copy)), b);
  EXPECT_EQ(run_cli("baseline check " + q(copy) + " " + q(dir / "second"), dir).status, 0);

  // A group the baseline lacks is a difference too.
  json fewer = b;
  fewer["experiments"][0]["groups"].erase(5);
  write(copy, fewer);
  r = run_cli("baseline check " + q(copy) + " " + q(dir / "second"), dir);
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("configuration 'count=6', method 'oracle': in this run but not in the baseline"));
}

TEST(Baseline, BadInputIsExitTwo) {
  const auto dir = fresh_dir("baseline-bad");
  auto r = run_cli("baseline check " + q(dir / "none.json") + " " + q(dir), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("no summary.json in this results directory"));
  run_tiny(dir, "run");
  write(dir / "b.json", json{{"experiments", json::array()}});
  r = run_cli("baseline check " + q(dir / "b.json") + " " + q(dir / "run"), dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("b.json: /format: expected \"foresight-baseline 1\""));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = run_cli("baseline frob " + q(dir / "b.json") + " " + q(dir / "run"), dir);
  EXPECT_EQ(r.status, 2);
}

TEST(Ablations, EveryFileValidatesAndIsInTheBaseline) {
  const auto dir = fresh_dir("ablations");
  const json b = json::parse(slurp(source("experiments/ablations/baseline.json")));
  std::set<std::string> in_baseline;
  for (const auto& e : b["experiments"]) in_baseline.insert(e["experiment"].get<std::string>());
  int files = 0;
  for (const auto& f : fs::directory_iterator(source("experiments/ablations"))) {
    if (f.path().extension() != ".json" || f.path().filename() == "baseline.json") continue;
    ++files;
    for (const char* extra : {"", " --profile ci"}) {
      const auto r = run_cli("validate " + q(f.path()) + extra, dir);
      EXPECT_EQ(r.status, 0) << f.path() << extra << ": " << r.err;
    }
    const json doc = json::parse(slurp(f.path()));
    EXPECT_TRUE(in_baseline.count(doc["name"].get<std::string>())) << f.path();
  }
  EXPECT_EQ(files, 11);
  EXPECT_EQ(in_baseline.size(), 11u);
}

}  // namespace
