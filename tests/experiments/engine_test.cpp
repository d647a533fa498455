// The experiment engine at scale: variants, seeds that do not depend on the
// configuration's place, shards and merge, summaries of a database, resume
// after a real kill, GNU parallel, CSV and OMPL exports.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "core/error.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/results/recorder.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/episode/trial.hpp"

using namespace foresight;
using namespace foresight::experiments;
using namespace foresight::testing;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const std::string kTiny = source("tests/experiments/data/tiny.json");

Plugins& plugins() {
  static Plugins* p = [] {
    auto* q = new Plugins;
    register_builtin(*q);
    return q;
  }();
  return *p;
}

ExperimentSpec load_text(const std::string& text, const std::string& name = "exp") {
  const auto dir = fresh_dir("engine-" + name);
  const auto file = dir / (name + ".json");
  std::ofstream(file) << text;
  return load_experiment(file.string(), {}, plugins());
}

// The message of the InputError that loading `text` raises ("" if none).
std::string load_error(const std::string& text) {
  try {
    (void)load_text(text, "bad");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const std::string kBase = R"("trials": 2, "world": {"width": 16, "height": 12, "static_obstacles": 10,
  "dynamic_obstacles": {"count": 4}},
  "methods": [{"label": "A*"}, {"label": "UKF-A*", "estimator": "ukf", "risk": "arrival_time"}])";

// Everything of a row but its timings.
std::string row_text(const TrialResult& r) {
  std::ostringstream o;
  o.precision(17);
  o << r.config << ' ' << r.trial << ' ' << r.method << ' ' << r.seed << ' ' << r.success << ' ' << r.failure
    << ' ' << r.ticks << ' ' << r.path_length << ' ' << r.plans << ' ' << r.expansions_total << ' '
    << r.tracking_rmse << ' ' << r.min_clearance << ' ' << r.filter_faults << ' ' << r.measurements_rejected
    << ' ' << r.plan_times_ms.size();
  return o.str();
}

std::vector<std::string> rows_of(const fs::path& db) {
  std::vector<std::string> out;
  for (const auto& r : read_trials(db.string())) out.push_back(row_text(r));
  return out;
}

// summary.json without timings and without what says which part of the experiment it covers.
json comparable(const fs::path& summary) {
  json s = without_times(json::parse(slurp(summary)));
  s.erase("completeness");
  return s;
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

int count_lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// ---------------------------------------------------------------- variants

TEST(Variants, CombineWithTheSweepVariantSlowest) {
  const ExperimentSpec spec = load_text("{" + kBase + R"(,
    "variants": [{"label": "short", "set": {"/methods/1/risk/horizon": 2}},
                 {"label": "long", "set": {"/methods/1/risk/horizon": 9, "/episode/max_ticks": 50}}],
    "sweep": {"/world/dynamic_obstacles/count": [2, 6]}})");
  ASSERT_EQ(spec.configs.size(), 4u);
  EXPECT_EQ(spec.configs[0].label, "short, count=2");
  EXPECT_EQ(spec.configs[1].label, "short, count=6");
  EXPECT_EQ(spec.configs[3].label, "long, count=6");
  EXPECT_EQ(spec.configs[3].variant, "long");
  // The string shorthand "arrival_time" became an object with the horizon set.
  EXPECT_EQ(spec.configs[0].methods[1].risk["type"], "arrival_time");
  EXPECT_EQ(spec.configs[0].methods[1].risk["horizon"], 2);
  EXPECT_EQ(spec.configs[2].methods[1].risk["horizon"], 9);
  EXPECT_EQ(spec.configs[2].episode.max_ticks, 50);
  EXPECT_EQ(spec.configs[0].episode.max_ticks, 4 * (16 + 12));
  EXPECT_EQ(spec.configs[2].overrides["/methods/1/risk/horizon"], 9);
  EXPECT_EQ(spec.configs[2].overrides["/world/dynamic_obstacles/count"], 2);
}

TEST(Variants, BadVariantsNameTheirPointer) {
  auto with = [](const std::string& variants) { return load_error("{" + kBase + R"(, "variants": )" + variants + "}"); };
  EXPECT_THAT(with(R"([{"label": "a", "set": {}}, {"label": "b", "set": {}},
                       {"label": "c", "set": {"/methods/1/risk/horizn": 3}}])"),
              HasSubstr("bad.json: /variants/2/set/~1methods~11~1risk~1horizn: unknown key 'horizn' (did you mean 'horizon'?)"));
  EXPECT_THAT(with(R"([{"label": "a", "set": {"/world/width": "wide"}}])"),
              HasSubstr("/variants/0/set/~1world~1width: expected an integer"));
  EXPECT_THAT(with(R"([{"label": "a", "set": {}}, {"label": "a", "set": {}}])"),
              HasSubstr("/variants/1/label: label \"a\" is used twice"));
  EXPECT_THAT(with(R"([{"set": {}}])"), HasSubstr("/variants/0: a variant needs a \"label\""));
  EXPECT_THAT(with(R"([{"label": "a", "set": {"/methods/5/risk": "snapshot"}}])"),
              HasSubstr("/variants/0/set/~1methods~15~1risk: no such target: /methods is a list of 2"));
  EXPECT_THAT(with(R"([{"label": "a", "set": {"/world/width/x": 1}}])"),
              HasSubstr("/variants/0/set/~1world~1width~1x: no such target: /world/width is number"));
  EXPECT_THAT(with(R"([{"label": "a", "set": {"/seed": 4}}])"),
              HasSubstr("/variants/0/set/~1seed: 'seed' belongs to the experiment"));
  EXPECT_THAT(with(R"([{"label": "a", "set": {"/methods/0/estimator/type": "ukff"}}])"),
              HasSubstr("/variants/0/set/~1methods~10~1estimator~1type: unknown estimator 'ukff'"));
  EXPECT_THAT(with(R"([{"label": "a", "set": {"/wrld": {}}}])"),
              HasSubstr("/variants/0/set/~1wrld: unknown key 'wrld' (did you mean 'world'?)"));
  EXPECT_THAT(with(R"([{"label": "a", "sets": {}}])"), HasSubstr("/variants/0/sets: unknown key 'sets' (did you mean 'set'?)"));
  EXPECT_THAT(with(R"([])"), HasSubstr("/variants: expected a non-empty list"));
  EXPECT_THAT(with(R"([{"label": "a", "set": {"/a~2": 1}}])"), HasSubstr("/variants/0/set/~1a~02: not a JSON pointer"));
  // A sweep cannot change the experiment's own keys either (it would be ignored).
  EXPECT_THAT(load_error("{" + kBase + R"(, "sweep": {"/trials": [1, 2]}})"),
              HasSubstr("/sweep/~1trials: 'trials' belongs to the experiment; a sweep cannot change it"));
}

TEST(Variants, ValidateCountsConfigurationsAndTrials) {
  const auto dir = fresh_dir("variants-validate");
  std::ofstream(dir / "v.json") << "{" + kBase + R"(,
    "variants": [{"label": "a", "set": {}}, {"label": "b", "set": {"/methods/1/risk/horizon": 2}},
                 {"label": "c", "set": {"/sensor/noise_std": 0.1}}],
    "sweep": {"/world/dynamic_obstacles/count": [2, 6]}})";
  const auto r = run_cli("validate " + q(dir / "v.json"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("6 configuration(s) x 2 method(s) x 2 trial(s) = 24 runs, in 12 trials of every method (3 variant(s))"));
  EXPECT_THAT(r.out, HasSubstr("[5] c, count=6"));
  std::ofstream(dir / "bad.json") << "{" + kBase + R"(, "variants": [{"label": "a", "set": {"/methods/1/risk/horizn": 3}},
                                                       {"label": "a", "set": {}}]})";
  const auto b = run_cli("validate " + q(dir / "bad.json"), dir);
  EXPECT_EQ(b.status, 2);
  EXPECT_THAT(b.err, HasSubstr("/variants/1/label: label \"a\" is used twice"));
}

// ---------------------------------------------------------------- seeds

TEST(Seeds, AConfigurationsTrialsDoNotDependOnItsPlace) {
  // count=6 is configuration 1 of the first file and 2 of the second.
  const ExperimentSpec a = load_text("{" + kBase + R"(, "sweep": {"/world/dynamic_obstacles/count": [2, 6]}})", "a");
  const ExperimentSpec b = load_text("{" + kBase + R"(, "sweep": {"/world/dynamic_obstacles/count": [1, 2, 6]}})", "b");
  ASSERT_EQ(a.configs[1].label, b.configs[2].label);
  for (int trial = 0; trial < 2; ++trial)
    for (int m = 0; m < 2; ++m) {
      TrialResult x = run_trial(plugins(), a, 1, trial, m), y = run_trial(plugins(), b, 2, trial, m);
      y.config = x.config;
      EXPECT_EQ(row_text(x), row_text(y));
    }
  // Two variants that differ only in a method see the same worlds (paired across variants).
  const ExperimentSpec v = load_text("{" + kBase + R"(, "variants": [{"label": "h2", "set": {"/methods/1/risk/horizon": 2}},
                                                                   {"label": "h8", "set": {"/methods/1/risk/horizon": 8}},
                                                                   {"label": "noisy", "set": {"/sensor/noise_std": 0.9}},
                                                                   {"label": "big", "set": {"/world/width": 20}}]})", "v");
  EXPECT_EQ(run_trial(plugins(), v, 0, 1, 0).seed, run_trial(plugins(), v, 1, 1, 0).seed);
  EXPECT_EQ(row_text(run_trial(plugins(), v, 0, 1, 0)).substr(2), row_text(run_trial(plugins(), v, 1, 1, 0)).substr(2));
  // The sensor's noise changes the sensor stream, not the world; another world changes both.
  EXPECT_EQ(v.configs[0].world_key, v.configs[2].world_key);
  EXPECT_NE(v.configs[0].stream_key, v.configs[2].stream_key);
  EXPECT_NE(v.configs[0].world_key, v.configs[3].world_key);
  // Another experiment seed, other worlds.
  const ExperimentSpec s = load_text("{\"seed\": 9, " + kBase + "}", "s");
  EXPECT_NE(run_trial(plugins(), s, 0, 1, 0).seed, run_trial(plugins(), v, 0, 1, 0).seed);
}

// ---------------------------------------------------------------- shards, merge, summary

struct ShardRuns {
  fs::path dir, whole, merged;
  std::vector<fs::path> shards;
};

// The tiny experiment whole (--jobs 1) and as three shards (--jobs 2), merged.
const ShardRuns& shard_runs() {
  static ShardRuns s = [] {
    ShardRuns r;
    r.dir = fresh_dir("shards");
    r.whole = r.dir / "whole";
    EXPECT_EQ(run_cli("run '" + kTiny + "' --out " + q(r.whole) + " --jobs 1 -q", r.dir).status, 0);
    std::string ins;
    for (int k = 1; k <= 3; ++k) {
      r.shards.push_back(r.dir / ("s" + std::to_string(k)));
      const auto c = run_cli("run '" + kTiny + "' --out " + q(r.shards.back()) + " --jobs 2 -q --shard " +
                                 std::to_string(k) + "/3",
                             r.dir);
      EXPECT_EQ(c.status, 0) << c.err;
      ins += " " + q(r.shards.back() / "results.db");
    }
    r.merged = r.dir / "merged";
    fs::create_directories(r.merged);
    const auto m = run_cli("merge " + q(r.merged / "results.db") + ins, r.dir);
    EXPECT_EQ(m.status, 0) << m.err;
    EXPECT_THAT(m.out, HasSubstr("24 rows from 3 database(s)"));
    return r;
  }();
  return s;
}

TEST(Shards, MergedShardsEqualTheWholeRun) {
  const auto& s = shard_runs();
  size_t rows = 0;
  for (const auto& d : s.shards) {
    const RecordedRun run = read_recorded_run((d / "results.db").string());
    rows += run.rows.size();
    EXPECT_GT(run.rows.size(), 0u);
    // All methods of a trial stay together.
    EXPECT_EQ(run.rows.size() % 3, 0u);
    const json sum = json::parse(slurp(d / "summary.json"));
    EXPECT_FALSE(sum["completeness"]["complete"].get<bool>());
    EXPECT_THAT(slurp(d / "summary.md"), HasSubstr("> Partial results: "));
  }
  EXPECT_EQ(rows, 24u);
  EXPECT_EQ(read_recorded_run((s.shards[1] / "results.db").string()).shard, "2/3");
  EXPECT_EQ(read_recorded_run((s.merged / "results.db").string()).shard, "merged: 1/3 + 2/3 + 3/3");
  EXPECT_EQ(rows_of(s.merged / "results.db"), rows_of(s.whole / "results.db"));
  // The summary of the merged database equals the whole run's.
  const auto r = run_cli("summary " + q(s.merged), s.dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_EQ(comparable(s.merged / "summary.json"), comparable(s.whole / "summary.json"));
  EXPECT_TRUE(json::parse(slurp(s.whole / "summary.json"))["completeness"]["complete"].get<bool>());
}

TEST(Shards, SummaryOfAPartialMergeSaysWhatIsMissing) {
  const auto& s = shard_runs();
  const auto dir = fresh_dir("partial");
  fs::create_directories(dir / "out");
  ASSERT_EQ(run_cli("merge " + q(dir / "out" / "results.db") + " " + q(s.shards[0] / "results.db") + " " +
                        q(s.shards[2] / "results.db"),
                    dir)
                .status,
            0);
  const auto r = run_cli("summary " + q(dir / "out"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("rows; missing: [config 0 trial 1]"));
  const json sum = json::parse(slurp(dir / "out" / "summary.json"));
  EXPECT_EQ(sum["completeness"]["trials_missing"], 3);
  EXPECT_EQ(sum["completeness"]["rows_present"], 15);
  EXPECT_THAT(r.out, HasSubstr("> Partial results: 15 of 24 rows; 3 trial(s) missing"));
}

TEST(Shards, MergeRefusesBadInputsAndWritesNothing) {
  const auto& s = shard_runs();
  const auto dir = fresh_dir("merge-bad");
  const auto out = dir / "out.db";
  // Another experiment (another seed: another digest).
  ASSERT_EQ(run_cli("run '" + kTiny + "' --out " + q(dir / "other") + " -q --set /seed=4 --shard 2/3", dir).status, 0);
  std::ofstream(dir / "junk.db") << "not a database, only text that is long enough to be read as a page";
  {
    sqlite3* db = nullptr;
    sqlite3_open((dir / "empty.db").c_str(), &db);
    sqlite3_exec(db, "CREATE TABLE t (x)", nullptr, nullptr, nullptr);
    sqlite3_close(db);
  }
  const std::string s1 = q(s.shards[0] / "results.db"), s2 = q(s.shards[1] / "results.db");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {s1 + " " + q(dir / "other" / "results.db"), "other/results.db: another experiment's results (digest "},
      {s1 + " " + s2 + " " + s1, "s1/results.db: overlaps "},
      {s1 + " " + q(dir / "junk.db"), "junk.db: not a foresight results database"},
      {q(dir / "empty.db") + " " + s1, "empty.db: not a foresight results database"},
      {s1 + " " + q(dir / "none.db"), "none.db: no such database file"},
  };
  for (const auto& [ins, expected] : cases) {
    const auto r = run_cli("merge " + q(out) + " " + ins, dir);
    EXPECT_EQ(r.status, 2) << ins;
    EXPECT_THAT(r.err, HasSubstr(expected));
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << ins;
  }
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find("out.db"), std::string::npos) << e.path();
  // An existing output needs --force.
  std::ofstream(out) << "x";
  EXPECT_EQ(run_cli("merge " + q(out) + " " + s1, dir).status, 2);
  EXPECT_EQ(run_cli("merge " + q(out) + " " + s1 + " --force", dir).status, 0);
  EXPECT_EQ(read_recorded_run(out.string()).rows.size(), read_recorded_run((s.shards[0] / "results.db").string()).rows.size());
}

TEST(Shards, MergeCopiesEveryTableEvenOneTheFirstInputLacks) {
  const auto& s = shard_runs();
  const auto dir = fresh_dir("merge-tables");
  for (int k = 0; k < 2; ++k) fs::copy_file(s.shards[k] / "results.db", dir / ("in" + std::to_string(k) + ".db"));
  {
    // A table another part of the program may add, in the second input only.
    sqlite3* db = nullptr;
    sqlite3_open((dir / "in1.db").c_str(), &db);
    ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE later_table (config INTEGER, trial INTEGER, method INTEGER, tick INTEGER, "
                               "x INTEGER, PRIMARY KEY (config, trial, method, tick));"
                               "INSERT INTO later_table VALUES (0, 1, 0, 0, 5), (0, 1, 0, 1, 6);"
                               "ALTER TABLE trials ADD COLUMN extra TEXT; UPDATE trials SET extra = 'e';",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  ASSERT_EQ(run_cli("merge " + q(dir / "out.db") + " " + q(dir / "in0.db") + " " + q(dir / "in1.db"), dir).status, 0);
  sqlite3* db = nullptr;
  sqlite3_open((dir / "out.db").c_str(), &db);
  auto count = [&](const char* sql) {
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &st, nullptr), SQLITE_OK) << sql;
    long long n = -1;
    if (st && sqlite3_step(st) == SQLITE_ROW) n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
    return n;
  };
  EXPECT_EQ(count("SELECT sum(x) FROM later_table"), 11);
  EXPECT_EQ(count("SELECT count(*) FROM trials WHERE extra = 'e'"),
            static_cast<long long>(read_recorded_run((s.shards[1] / "results.db").string()).rows.size()));
  EXPECT_EQ(count("SELECT count(*) FROM configs"), 2);
  EXPECT_EQ(count("SELECT count(*) FROM methods"), 3);
  sqlite3_close(db);
}

TEST(Shards, ShardsRunFromOtherDirectoriesMerge) {
  // A map world's path resolves against the experiment file as it is named:
  // the digest uses the path as written in the file, so these two shards are
  // one experiment although one names the file relatively, the other absolutely.
  const auto dir = fresh_dir("shards-cwd");
  const std::string bin = FORESIGHT_BINARY;
  const std::string rel = "experiments/examples/movingai_moving_obstacles.json";
  const std::string one = "cd '" + std::string(FORESIGHT_SOURCE_DIR) + "' && '" + bin + "' run " + rel + " --out " +
                          q(dir / "s1") + " -q --trials 2 --shard 1/2 >/dev/null 2>&1";
  const std::string two = "cd " + q(dir) + " && '" + bin + "' run '" + source(rel) + "' --out s2 -q --trials 2 --shard 2/2 >/dev/null 2>&1";
  ASSERT_EQ(std::system(one.c_str()), 0);
  ASSERT_EQ(std::system(two.c_str()), 0);
  fs::create_directories(dir / "all");
  const auto m = run_cli("merge " + q(dir / "all" / "results.db") + " " + q(dir / "s1" / "results.db") + " " +
                             q(dir / "s2" / "results.db"),
                         dir);
  ASSERT_EQ(m.status, 0) << m.err;
  EXPECT_THAT(m.out, HasSubstr("8 rows from 2 database(s)"));
  const auto r = run_cli("summary " + q(dir / "all"), dir);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(json::parse(slurp(dir / "all" / "summary.json"))["completeness"]["complete"].get<bool>());
}

TEST(Shards, BadShardIsAnInputError) {
  const auto dir = fresh_dir("bad-shard");
  for (const char* bad : {"0/3", "4/3", "a/b", "3", "1/0", "1/3x"}) {
    const auto r = run_cli("run '" + kTiny + "' --out " + q(dir / "out") + " --shard " + bad, dir);
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_THAT(r.err, HasSubstr("--shard: expected K/N with 1 <= K <= N <= 2147483647, got '" + std::string(bad) + "'"));
    EXPECT_EQ(count_lines(r.err), 1);
    EXPECT_FALSE(fs::exists(dir / "out"));
  }
}

TEST(Shards, GnuParallelRunsThreeShards) {
  if (std::system("command -v parallel >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "GNU parallel is not installed (tests/packages.txt lists it; apt-get install parallel)";
  const auto& s = shard_runs();
  const auto dir = fresh_dir("parallel");
  const std::string cmd = "cd " + q(dir) + " && parallel --will-cite --halt now,fail=1 '" + FORESIGHT_BINARY +
                          "' run '" + kTiny + "' --out shard-{} --jobs 1 -q --shard {}/3 ::: 1 2 3 >log.txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "log.txt");
  fs::create_directories(dir / "all");
  ASSERT_EQ(run_cli("merge " + q(dir / "all" / "results.db") + " " + q(dir / "shard-1" / "results.db") + " " +
                        q(dir / "shard-2" / "results.db") + " " + q(dir / "shard-3" / "results.db"),
                    dir)
                .status,
            0);
  ASSERT_EQ(run_cli("summary " + q(dir / "all"), dir).status, 0);
  EXPECT_EQ(rows_of(dir / "all" / "results.db"), rows_of(s.whole / "results.db"));
  EXPECT_EQ(comparable(dir / "all" / "summary.json"), comparable(s.whole / "summary.json"));
}

// ---------------------------------------------------------------- resume

long long row_count(const fs::path& db) {
  sqlite3* h = nullptr;
  long long n = -1;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_busy_timeout(h, 1000);
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(h, "SELECT count(*) FROM trials", -1, &st, nullptr) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
      n = sqlite3_column_int64(st, 0);
    sqlite3_finalize(st);
  }
  sqlite3_close(h);
  return n;
}

TEST(Resume, AfterAKillTheResumedRunEqualsAnUninterruptedOne) {
  const auto dir = fresh_dir("resume");
  // About 200 rows of a few ms each: long enough to be killed in the middle.
  const std::string args = "run '" + kTiny + "' -q --trials 40 --set /world/width=80 --set /world/height=80 "
                           "--set /world/static_obstacles=600";
  const auto whole = run_cli(args + " --jobs 1 --out " + q(dir / "whole"), dir);
  ASSERT_EQ(whole.status, 0) << whole.err;
  const long long total = row_count(dir / "whole" / "results.db");
  ASSERT_EQ(total, 240);

  const fs::path out = dir / "killed";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string o = out.string();
    ::freopen("/dev/null", "w", stderr);
    execl(FORESIGHT_BINARY, FORESIGHT_BINARY, "run", kTiny.c_str(), "--jobs", "1", "-q", "--trials", "40",
          "--set", "/world/width=80", "--set", "/world/height=80", "--set", "/world/static_obstacles=600", "--out",
          o.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  long long seen = 0;
  for (int i = 0; i < 20000 && seen < 20; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (fs::exists(out / "results.db")) seen = std::max(seen, row_count(out / "results.db"));
  }
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before it was killed";
  const long long left = row_count(out / "results.db");
  EXPECT_GE(left, 20);
  EXPECT_LT(left, total);
  EXPECT_TRUE(fs::exists(out / "results.db-wal"));  // the committed rows are in the WAL
  EXPECT_FALSE(fs::exists(out / "summary.json"));

  // Without --resume or --force it refuses; with both too.
  EXPECT_EQ(run_cli(args + " --out " + q(out), dir).status, 2);
  const auto both = run_cli(args + " --out " + q(out) + " --resume --force", dir);
  EXPECT_EQ(both.status, 2);
  EXPECT_THAT(both.err, HasSubstr("--force and --resume exclude each other"));
  // Another content (another value) is refused.
  const auto changed = run_cli(args + " --set /sensor/noise_std=0.5 --out " + q(out) + " --resume", dir);
  EXPECT_EQ(changed.status, 2);
  EXPECT_THAT(changed.err, HasSubstr("results.db: was recorded for another experiment (digest "));
  EXPECT_EQ(row_count(out / "results.db"), left);

  const auto resumed = run_cli(args + " --out " + q(out) + " --resume --jobs 2", dir);
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(rows_of(out / "results.db"), rows_of(dir / "whole" / "results.db"));
  EXPECT_EQ(without_times(json::parse(slurp(out / "summary.json"))),
            without_times(json::parse(slurp(dir / "whole" / "summary.json"))));
  // Resuming a complete run runs nothing and changes nothing.
  ASSERT_EQ(run_cli(args + " --out " + q(out) + " --resume", dir).status, 0);
  EXPECT_EQ(row_count(out / "results.db"), total);
}

// ---------------------------------------------------------------- exports

// RFC 4180 records of `text`.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false, was_quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      EXPECT_TRUE(field.empty()) << "a quote inside an unquoted field";
      quoted = was_quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field);
      field.clear();
      was_quoted = false;
    } else if (c == '\r') {
      EXPECT_EQ(text[i + 1], '\n');
      rows.back().push_back(field);
      field.clear();
      was_quoted = false;
      rows.emplace_back();
      ++i;
    } else {
      EXPECT_NE(c, '\n') << "a bare LF";
      field += c;
    }
  }
  (void)was_quoted;
  EXPECT_TRUE(field.empty() && rows.back().empty()) << "the last record has no CRLF";
  rows.pop_back();
  return rows;
}

TEST(Export, CsvIsTidyWithTypedAxesAndPlanCallsInALongTable) {
  const auto dir = fresh_dir("csv");
  std::ofstream(dir / "e.json") << R"({"name": "csv", "trials": 2, "world": {"width": 12, "height": 10,
    "dynamic_obstacles": {"count": 3}}, "methods": [{"label": "A*, \"plain\""}, {"label": "oracle", "estimator": "oracle"}],
    "variants": [{"label": "one", "set": {}}, {"label": "two, \"quoted\"", "set": {"/sensor/noise_std": 0.1}}],
    "sweep": {"/world/dynamic_obstacles/count": [3, 4]}})";
  ASSERT_EQ(run_cli("run " + q(dir / "e.json") + " --out " + q(dir / "out") + " -q", dir).status, 0);
  const auto r = run_cli("export " + q(dir / "out") + " --csv " + q(dir / "t.csv") + " --csv-calls " + q(dir / "c.csv"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = parse_csv(slurp(dir / "t.csv"));
  ASSERT_EQ(rows.size(), 1u + 2 * 2 * 2 * 2);
  const std::vector<std::string> header = rows[0];
  const std::vector<std::string> expected = {
      "config", "config_label", "variant", "count", "trial", "method", "estimator", "risk", "planner", "seed",
      "success", "failure", "ticks", "path_length", "plans", "planning_time_ms_total", "planning_time_ms_median",
      "expansions_total", "estimation_time_ms", "risk_time_ms", "tracking_rmse", "min_clearance", "filter_faults",
      "measurements_rejected", "plan_calls"};
  EXPECT_EQ(header, expected);
  const auto col = [&](const char* name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const auto db_rows = read_trials((dir / "out" / "results.db").string());
  long long calls = 0;
  for (size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), header.size());
    const TrialResult& t = db_rows[i - 1];
    calls += static_cast<long long>(t.plan_times_ms.size());
    EXPECT_EQ(rows[i][col("config")], std::to_string(t.config));
    EXPECT_EQ(rows[i][col("method")], t.method == 0 ? "A*, \"plain\"" : "oracle");
    EXPECT_EQ(rows[i][col("estimator")], t.method == 0 ? "last_observation" : "oracle");
    EXPECT_EQ(rows[i][col("planner")], "astar");
    EXPECT_EQ(rows[i][col("variant")], t.config < 2 ? "one" : "two, \"quoted\"");
    EXPECT_EQ(rows[i][col("count")], t.config % 2 == 0 ? "3" : "4");  // a number, not "count=3"
    EXPECT_EQ(rows[i][col("seed")], std::to_string(t.seed));          // unsigned decimal
    EXPECT_EQ(rows[i][col("seed")].find('-'), std::string::npos);
    EXPECT_EQ(rows[i][col("ticks")], std::to_string(t.ticks));
    EXPECT_EQ(rows[i][col("failure")], t.failure);
    EXPECT_EQ(rows[i][col("path_length")].empty(), !t.success);       // empty for failures
    EXPECT_EQ(rows[i][col("plan_calls")], std::to_string(t.plan_times_ms.size()));
  }
  const auto call_rows = parse_csv(slurp(dir / "c.csv"));
  ASSERT_EQ(call_rows.size(), 1u + static_cast<size_t>(calls));
  EXPECT_EQ(call_rows[0], (std::vector<std::string>{"config", "config_label", "trial", "method", "call", "time_ms"}));
  EXPECT_EQ(call_rows[1][4], "0");
  EXPECT_NEAR(std::stod(call_rows[1][5]), db_rows[0].plan_times_ms.at(0), 1e-6);
}

TEST(Export, StudiesExportTheirRowsAndRefuseCallsAndOmpl) {
  const auto dir = fresh_dir("csv-study");
  std::ofstream(dir / "t.json") << R"({"kind": "tracking", "name": "t", "trials": 2, "steps": 30,
    "scenarios": [{"label": "cv", "motion": "cv", "filter": {"motion": "cv"}}], "filters": [{"label": "KF", "estimator": "kf"}]})";
  auto r = run_cli("run " + q(dir / "t.json") + " --out " + q(dir / "out") + " -q", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "");  // -q: no tables either
  r = run_cli("export " + q(dir / "out") + " --csv " + q(dir / "t.csv"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = parse_csv(slurp(dir / "t.csv"));
  ASSERT_EQ(rows.size(), 3u);  // header and two runs
  EXPECT_EQ(rows[0][0], "scenario");
  EXPECT_EQ(rows[0][1], "scenario_label");
  EXPECT_EQ(rows[1][1], "cv");
  EXPECT_NE(std::find(rows[0].begin(), rows[0].end(), "filter_label"), rows[0].end());
  for (const char* what : {"--csv-calls", "--ompl"}) {
    r = run_cli("export " + q(dir / "out") + " --csv " + q(dir / "again.csv") + " " + what + " " + q(dir / "x"), dir);
    EXPECT_EQ(r.status, 2) << what;
    EXPECT_THAT(r.err, HasSubstr("tracking study")) << what;
    EXPECT_FALSE(fs::exists(dir / "x")) << what;
    EXPECT_FALSE(fs::exists(dir / "again.csv")) << what;  // nothing written
  }
}

// Checks `log` against the benchmark logfile grammar of
// ompl.kavrakilab.org/benchmark.html ("The benchmark logfile format"), with
// ENUM run properties as OMPL's own Benchmark writes them. Returns the
// number of runs per planner.
int progress_samples = 0;  // progress samples seen by check_ompl_log, all logs
std::map<std::string, int> check_ompl_log(const std::string& log) {
  std::istringstream in(log);
  std::string line;
  auto next = [&]() {
    EXPECT_TRUE(static_cast<bool>(std::getline(in, line))) << "the log ends early";
    return line;
  };
  auto ends = [](const std::string& s, const std::string& suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  auto no_space = [](const std::string& s) { return !s.empty() && s.find_first_of(" \t") == std::string::npos; };
  auto leading_int = [](const std::string& s) {
    size_t used = 0;
    const long v = std::stol(s, &used);
    EXPECT_EQ(s[used], ' ') << s;
    return static_cast<int>(v);
  };
  auto is_num = [](const std::string& s) {
    if (s.empty()) return false;
    char* end = nullptr;
    std::strtod(s.c_str(), &end);
    return *end == '\0';
  };
  next();
  if (line.find(" version ") != std::string::npos) {  // [version]
    EXPECT_TRUE(no_space(line.substr(0, line.find(" version ")))) << line;
    EXPECT_TRUE(no_space(line.substr(line.find(" version ") + 9))) << line;
    next();
  }
  EXPECT_EQ(line.rfind("Experiment ", 0), 0u) << line;
  EXPECT_TRUE(no_space(line.substr(11))) << line;
  next();
  if (ends(line, " experiment properties")) {
    const int n = leading_int(line);
    for (int i = 0; i < n; ++i) {
      next();
      const auto eq = line.find(" = ");
      EXPECT_NE(eq, std::string::npos) << line;
      if (eq == std::string::npos) continue;
      const std::string type = line.substr(line.rfind(' ', eq - 1) + 1, eq - line.rfind(' ', eq - 1) - 1);
      EXPECT_TRUE(type == "BOOLEAN" || type == "INTEGER" || type == "REAL") << line;
      EXPECT_TRUE(is_num(line.substr(eq + 3))) << line;
    }
    next();
  }
  EXPECT_EQ(line.rfind("Running on ", 0), 0u) << line;
  EXPECT_EQ(next().rfind("Starting at ", 0), 0u) << line;
  EXPECT_EQ(next(), "<<<|");
  while (next() != "|>>>") {
  }
  next();
  if (line == "<<<|") {  // [cpuinfo]
    while (next() != "|>>>") {
    }
    next();
  }
  EXPECT_TRUE(ends(line, " is the random seed")) << line;
  EXPECT_TRUE(is_num(line.substr(0, line.find(' '))));
  EXPECT_TRUE(ends(next(), " seconds per run")) << line;
  EXPECT_TRUE(ends(next(), " MB per run")) << line;
  next();
  if (ends(line, " runs per planner")) next();
  EXPECT_TRUE(ends(line, " seconds spent to collect the data")) << line;
  EXPECT_TRUE(is_num(line.substr(0, line.find(' '))));
  next();
  std::map<std::string, int> enum_sizes;
  if (ends(line, " enum type") || ends(line, " enum types")) {
    const int n = leading_int(line);
    for (int i = 0; i < n; ++i) {
      next();
      std::vector<std::string> parts;
      std::stringstream ss(line);
      for (std::string p; std::getline(ss, p, '|');) parts.push_back(p);
      EXPECT_GE(parts.size(), 2u) << line;
      for (const auto& p : parts) EXPECT_TRUE(no_space(p)) << line;
      enum_sizes[parts[0]] = static_cast<int>(parts.size()) - 1;
    }
    next();
  }
  EXPECT_TRUE(ends(line, " planners")) << line;
  const int planners = leading_int(line);
  std::map<std::string, int> runs;
  for (int p = 0; p < planners; ++p) {
    const std::string name = next();
    EXPECT_TRUE(no_space(name)) << name;
    next();
    EXPECT_TRUE(ends(line, " common properties")) << line;
    const int common = leading_int(line);
    for (int i = 0; i < common; ++i) {
      next();
      const auto eq = line.find(" = ");
      EXPECT_NE(eq, std::string::npos) << line;
      EXPECT_TRUE(no_space(line.substr(eq + 3))) << line;
    }
    next();
    EXPECT_TRUE(ends(line, " properties for each run")) << line;
    const int props = leading_int(line);
    std::vector<std::string> types, names;
    for (int i = 0; i < props; ++i) {
      next();
      const auto sp = line.rfind(' ');
      names.push_back(line.substr(0, sp));
      types.push_back(line.substr(sp + 1));
      EXPECT_TRUE(types.back() == "BOOLEAN" || types.back() == "INTEGER" || types.back() == "REAL" ||
                  (types.back() == "ENUM" && enum_sizes.count(names.back())))
          << line;
    }
    next();
    EXPECT_TRUE(ends(line, " runs")) << line;
    const int n = leading_int(line);
    runs[name] = n;
    for (int r = 0; r < n; ++r) {
      next();
      EXPECT_TRUE(ends(line, "; ")) << line;
      std::vector<std::string> values;
      for (size_t at = 0; at < line.size();) {
        const auto semi = line.find("; ", at);
        values.push_back(line.substr(at, semi - at));
        at = semi + 2;
      }
      EXPECT_EQ(values.size(), types.size()) << line;
      if (values.size() != types.size()) continue;
      for (size_t i = 0; i < values.size(); ++i) {
        const std::string& v = values[i];
        if (v.empty() || v == "nan" || v == "inf") continue;
        EXPECT_TRUE(is_num(v)) << names[i] << " = " << v;
        if (types[i] == "BOOLEAN") {
          EXPECT_TRUE(v == "0" || v == "1") << v;
        }
        if (types[i] == "INTEGER" || types[i] == "ENUM") {
          EXPECT_EQ(v.find_first_not_of("-0123456789"), std::string::npos) << v;
        }
        if (types[i] == "ENUM") {
          EXPECT_LT(std::stoi(v), enum_sizes[names[i]]) << v;
        }
      }
    }
    // The progress block: properties (the first is "time REAL"), then per run its samples "v,v,;".
    next();
    EXPECT_TRUE(ends(line, " progress properties for each run")) << line;
    const int np = leading_int(line);
    EXPECT_EQ(next(), "time REAL");
    for (int i = 1; i < np; ++i) EXPECT_TRUE(ends(next(), " REAL")) << line;
    next();
    EXPECT_EQ(leading_int(line), n) << line;
    for (int r = 0; r < n; ++r) {
      next();
      for (size_t at = 0; at < line.size();) {
        const auto semi = line.find(';', at);
        EXPECT_NE(semi, std::string::npos) << line;
        if (semi == std::string::npos) break;
        const std::string sample = line.substr(at, semi - at);
        int commas = 0;
        for (char ch : sample) commas += ch == ',';
        EXPECT_EQ(commas, np) << sample;
        at = semi + 1;
      }
      progress_samples += static_cast<int>(std::count(line.begin(), line.end(), ';'));
    }
    EXPECT_EQ(next(), ".");
  }
  EXPECT_FALSE(static_cast<bool>(std::getline(in, line))) << "more after the last planner: " << line;
  return runs;
}

TEST(Export, OmplLogsFollowTheBenchmarkLogGrammar) {
  const auto& s = shard_runs();
  const auto dir = fresh_dir("ompl");
  const auto r = run_cli("export " + q(s.whole) + " --ompl " + q(dir / "logs"), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::exists(dir / "logs" / "config-0.log"));
  ASSERT_TRUE(fs::exists(dir / "logs" / "config-1.log"));
  for (const char* f : {"config-0.log", "config-1.log"}) {
    const std::string log = slurp(dir / "logs" / f);
    const auto runs = check_ompl_log(log);
    EXPECT_EQ(runs, (std::map<std::string, int>{{"A*", 4}, {"UKF-A*", 4}, {"oracle", 4}})) << f;
    EXPECT_THAT(log, HasSubstr("\nExperiment tiny-test/count="));
    EXPECT_THAT(log, HasSubstr("\noutcome|success|collision|no_path|timeout|invalid_world\n"));
  }
  // One progress sample per planning call.
  long long calls = 0;
  for (const auto& row : read_trials((s.whole / "results.db").string())) calls += static_cast<long long>(row.plan_times_ms.size());
  EXPECT_EQ(progress_samples, calls);
}

TEST(Export, OmplBenchmarkStatisticsReadsOurLogs) {
  const char* env = std::getenv("OMPL_BENCHMARK_STATISTICS");
  std::string script = env ? env : "";
  if (script.empty() && std::system("command -v ompl_benchmark_statistics >/dev/null 2>&1") == 0)
    script = "ompl_benchmark_statistics";
  if (script.empty())
    GTEST_SKIP() << "ompl_benchmark_statistics is not installed (Debian package ompl-demos; or set "
                    "OMPL_BENCHMARK_STATISTICS to the script)";
  const auto& s = shard_runs();
  const auto dir = fresh_dir("ompl-stats");
  ASSERT_EQ(run_cli("export " + q(s.whole) + " --ompl " + q(dir / "logs"), dir).status, 0);
  const std::string cmd = "cd " + q(dir) + " && python3 '" + script + "' -d bench.db logs/config-0.log logs/config-1.log >log.txt 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "log.txt");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2((dir / "bench.db").c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  auto scalar = [&](const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sql << ": " << sqlite3_errmsg(db);
    double v = NAN;
    if (st && sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_double(st, 0);
    sqlite3_finalize(st);
    return v;
  };
  EXPECT_EQ(scalar("SELECT count(*) FROM experiments"), 2);
  EXPECT_EQ(scalar("SELECT count(*) FROM plannerConfigs"), 3);  // the same methods in both configurations
  EXPECT_EQ(scalar("SELECT count(*) FROM runs"), 24);
  // Its runs hold our rows: successes, path lengths, ticks, expansions.
  const auto rows = read_trials((s.whole / "results.db").string());
  double successes = 0, ticks = 0, expansions = 0, length = 0;
  for (const auto& r : rows) {
    successes += r.success;
    ticks += r.ticks;
    expansions += static_cast<double>(r.expansions_total);
    if (r.success) length += r.path_length;
  }
  EXPECT_EQ(scalar("SELECT sum(solved) FROM runs"), successes);
  EXPECT_EQ(scalar("SELECT sum(ticks) FROM runs"), ticks);
  EXPECT_EQ(scalar("SELECT sum(expansions) FROM runs"), expansions);
  EXPECT_NEAR(scalar("SELECT sum(solution_length) FROM runs"), length, 1e-6);
  EXPECT_EQ(scalar("SELECT count(*) FROM enums WHERE name = 'outcome'"), 5);
  EXPECT_EQ(scalar("SELECT count(*) FROM runs WHERE outcome = 0"), successes);
  sqlite3_close(db);
}

}  // namespace
