// Plugin libraries through the real program (experiments/spec/plugin_loader.hpp):
// the example's estimator and planner run in trials when loaded by --plugin
// or by an experiment's "plugins"; results record the library and its
// SHA-256; a library of another ABI, one that is not a plugin, one that
// re-registers a name and a missing file are refused with exit 2 and one line.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli.hpp"
#include "experiments/spec/plugin_loader.hpp"

namespace {

namespace fs = std::filesystem;
using foresight::testing::fresh_dir;
using foresight::testing::run_cli;
using foresight::testing::source;

std::string q(const std::string& s) { return "'" + s + "'"; }

bool one_line(const std::string& err) {
  return !err.empty() && err.find('\n') == err.size() - 1;
}

std::string scalar(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* st = nullptr;
  std::string out = "<none>";
  if (sqlite3_prepare_v2(h, sql.c_str(), -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW) {
    const unsigned char* t = sqlite3_column_text(st, 0);
    out = t ? reinterpret_cast<const char*>(t) : "";
  }
  sqlite3_finalize(st);
  sqlite3_close(h);
  return out;
}

TEST(Plugins, ListShowsTheLibrarysPlugins) {
  const auto d = fresh_dir("plugin-list");
  const auto r = run_cli(std::string("list --plugin ") + q(LAB_PLUGIN), d);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("alpha_beta"), std::string::npos);
  EXPECT_NE(r.out.find("greedy"), std::string::npos);
  const auto without = run_cli("list", d);
  EXPECT_EQ(without.out.find("alpha_beta"), std::string::npos);
}

TEST(Plugins, ExperimentRunsThePluginsAndRecordsTheLibrary) {
  const auto d = fresh_dir("plugin-run");
  const auto r = run_cli("run " + q(source("examples/plugin/experiment.json")) + " --profile ci --plugin " +
                             q(LAB_PLUGIN) + " --out " + q((d / "out").string()) + " -q",
                         d);
  ASSERT_EQ(r.status, 0) << r.err;
  const fs::path db = d / "out" / "results.db";
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM trials"), "12");  // 3 trials x 4 methods
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM plugins"), "1");
  EXPECT_EQ(scalar(db, "SELECT path FROM plugins"), fs::canonical(LAB_PLUGIN).string());
  EXPECT_EQ(scalar(db, "SELECT sha256 FROM plugins"), foresight::experiments::file_sha256(LAB_PLUGIN));
  EXPECT_EQ(scalar(db, "SELECT sha256 FROM plugins").size(), 64u);
  // Every method ran (a trial row per method and trial, success or a failure reason).
  EXPECT_EQ(scalar(db, "SELECT COUNT(DISTINCT method) FROM trials"), "4");
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM trials WHERE success = 0 AND (failure IS NULL OR failure = '')"), "0");
  // summary and replay find the library again from the results.
  const auto s = run_cli("summary " + q((d / "out").string()), d);
  EXPECT_EQ(s.status, 0) << s.err;
  const auto rp = run_cli("replay " + q((d / "out").string()) + " --trial 0 --method 'alpha-beta greedy'", d);
  EXPECT_EQ(rp.status, 0) << rp.err << rp.out;
}

TEST(Plugins, AnExperimentFileNamesItsLibraries) {
  const auto d = fresh_dir("plugin-key");
  auto doc = nlohmann::json::parse(foresight::testing::slurp(source("examples/plugin/experiment.json")));
  // Relative to the experiment file's directory.
  fs::copy_file(LAB_PLUGIN, d / "lab.so");
  doc["plugins"] = {"lab.so"};
  doc["trials"] = 2;
  std::ofstream(d / "exp.json") << doc.dump(1);
  const auto v = run_cli("validate " + q((d / "exp.json").string()), d);
  ASSERT_EQ(v.status, 0) << v.err;
  const auto r = run_cli("run " + q((d / "exp.json").string()) + " --out " + q((d / "out").string()) + " -q", d);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(scalar(d / "out" / "results.db", "SELECT COUNT(*) FROM trials"), "8");
  doc["plugins"] = {"missing.so"};
  std::ofstream(d / "bad.json") << doc.dump(1);
  const auto bad = run_cli("validate " + q((d / "bad.json").string()), d);
  EXPECT_EQ(bad.status, 2);
  EXPECT_TRUE(one_line(bad.err)) << bad.err;
  EXPECT_NE(bad.err.find("/plugins/0"), std::string::npos) << bad.err;
  doc["plugins"] = "lab.so";
  std::ofstream(d / "bad2.json") << doc.dump(1);
  const auto bad2 = run_cli("validate " + q((d / "bad2.json").string()), d);
  EXPECT_EQ(bad2.status, 2);
  EXPECT_NE(bad2.err.find("/plugins"), std::string::npos) << bad2.err;
}

TEST(Plugins, ResumeRefusesAChangedLibrary) {
  const auto d = fresh_dir("plugin-resume");
  fs::copy_file(LAB_PLUGIN, d / "lab.so");
  const std::string exp = q(source("examples/plugin/experiment.json"));
  const std::string out = q((d / "out").string());
  ASSERT_EQ(run_cli("run " + exp + " --profile ci --plugin " + q((d / "lab.so").string()) + " --out " + out + " -q", d).status, 0);
  // Another build of the library: same path, other bytes.
  std::ofstream(d / "lab.so", std::ios::app) << "x";
  const auto r = run_cli("run " + exp + " --profile ci --plugin " + q((d / "lab.so").string()) + " --out " + out +
                             " --resume -q",
                         d);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_NE(r.err.find("another build of the plugin library"), std::string::npos) << r.err;
}

struct Refused {
  const char* library;
  const char* says;
};

class RefusedLibraries : public ::testing::TestWithParam<Refused> {};

TEST_P(RefusedLibraries, ExitTwoWithOneLine) {
  const auto d = fresh_dir("plugin-refused");
  const auto r = run_cli(std::string("list --plugin ") + q(GetParam().library), d);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_TRUE(one_line(r.err)) << r.err;
  EXPECT_NE(r.err.find(GetParam().says), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(Plugins, RefusedLibraries,
                         ::testing::Values(Refused{WRONG_ABI_PLUGIN, "built for another foresight"},
                                           Refused{NOT_A_PLUGIN, "not a foresight plugin library"},
                                           Refused{DUPLICATE_PLUGIN, "registered twice"},
                                           Refused{"/nonexistent/lib.so", "no such plugin library"},
                                           Refused{"/etc/hostname", "cannot load the plugin library"},
                                           Refused{"/dev/null", "character device"}));

}  // namespace
