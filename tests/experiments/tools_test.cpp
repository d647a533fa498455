// `foresight plan` and `foresight scen` (experiments/cli/tools.hpp) through the
// real program, and the scenario agreement suite: every registered planner
// that is not continuous, built through the registry with its default
// parameters, reproduces the optimal lengths of the MovingAI scenarios
// (static maps, 8-connected, no corner cutting).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli.hpp"
#include "experiments/spec/plugins.hpp"
#include "experiments/cli/tools.hpp"
#include "worlds/map_file.hpp"

using namespace foresight;
using namespace foresight::experiments;
using namespace foresight::testing;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const Plugins& plugins() {
  static Plugins p;
  static const bool registered = (register_builtin(p), true);
  (void)registered;
  return p;
}

TEST(Plan, JsonGivesCostPathAndStatistics) {
  const auto dir = fresh_dir("plan-json");
  const auto r = run_cli(
      "plan --map '" + source("tests/data/maps/tiny_crlf.map") + "' --start 1,0 --goal 3,0 --json",
      dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["status"], "found");
  EXPECT_NEAR(j["cost"].get<double>(), 8 + std::sqrt(2.0), 1e-12);
  ASSERT_EQ(j["path"].size(), 10u);
  EXPECT_EQ(j["path"].front(), json({1, 0}));
  EXPECT_EQ(j["path"].back(), json({3, 0}));
  EXPECT_EQ(j["planner"]["type"], "astar");
  EXPECT_GT(j["expansions"].get<long long>(), 0);
  EXPECT_GE(j["time_ms"].get<double>(), 0.0);
}

TEST(Plan, TextOutputAndNoPathIsAResult) {
  const auto dir = fresh_dir("plan-text");
  auto r = run_cli("plan --map '" + source("tests/data/maps/tiny.map") +
                       "' --start 0,0 --goal 4,3 --connectivity 4",
                   dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("status: found\n"));
  EXPECT_THAT(r.out, HasSubstr("cost: 7\n"));  // 4-connected: 4 + 3 moves
  EXPECT_THAT(r.out, HasSubstr("path (8 cells): (0,0) "));
  // On the ROS map (PNG) cells (1, 0) and (2, 0) are walled in.
  r = run_cli("plan --map '" + source("tests/data/maps/tiny_png.yaml") + "' --start 1,0 --goal 0,2",
              dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("status: no_path\n"));
}

TEST(Scen, CountsQueriesAndExitsZeroWhenAllMatch) {
  const auto dir = fresh_dir("scen-ok");
  const auto r = run_cli("scen '" + source("tests/data/maps/tiny.map.scen") + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("queries: 3\n"));
  EXPECT_THAT(r.out, HasSubstr("mismatches: 0\n"));
  EXPECT_THAT(r.out, HasSubstr("queries_per_s: "));
}

TEST(Scen, AMismatchExitsOne) {
  // Line 3 says 6.42 where the optimum is 5 + sqrt 2 = 6.4142: off by more than 0.005.
  const auto dir = fresh_dir("scen-wrong");
  const auto r = run_cli("scen '" + source("tests/data/maps/wrong.scen") + "' --map '" +
                             source("tests/data/maps/tiny.map") + "' --json",
                         dir);
  EXPECT_EQ(r.status, 1) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["queries"], 3);
  EXPECT_EQ(j["mismatches"], 1);
  ASSERT_EQ(j["first_mismatches"].size(), 1u);
  EXPECT_EQ(j["first_mismatches"][0]["line"], 3);
  EXPECT_NEAR(j["first_mismatches"][0]["cost"].get<double>(), 5 + std::sqrt(2.0), 1e-12);
}

TEST(Scen, ArenaCopyInTheRepository) {
  const auto dir = fresh_dir("scen-arena");
  const auto r = run_cli("scen '" + source("data/movingai/arena.map.scen") + "' --json", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["queries"], 160);
  EXPECT_EQ(j["mismatches"], 0);
  EXPECT_EQ(j["width"], 49);
  EXPECT_THAT(j["map"].get<std::string>(), HasSubstr("data/movingai/arena.map"));
}

// ---------------------------------------------------------------- agreement

// A full MovingAI set, when $FORESIGHT_DATA names a copy (its movingai/
// folder; docs/maps.md, data location rule); empty otherwise.
fs::path shared_movingai() {
  if (const char* d = std::getenv("FORESIGHT_DATA")) return fs::path(d) / "movingai";
  return {};
}

// At most this many queries per file from the shared set and the in-repo
// benchmark maps (data/movingai/*/: every k-th query from the first, so
// every bucket of lengths is sampled); the other in-repo files run in full.
constexpr size_t kSharedQueries = 100;

struct AgreementCase {
  std::string planner;
  std::string scen;  // empty: the shared folder is absent
  size_t every = 1;
  std::string name;
};

std::ostream& operator<<(std::ostream& o, const AgreementCase& c) { return o << c.name; }

std::string ident(std::string s) {
  for (auto& ch : s)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return s;
}

std::vector<AgreementCase> agreement_cases() {
  std::vector<std::pair<std::string, size_t>> files = {
      {source("tests/data/maps/tiny.map.scen"), 1},
      {source("data/movingai/arena.map.scen"), 1},
      {source("data/movingai/room-32-32-4-even-1.scen"), 1}};
  for (const char* bench : {"data/movingai/bg512/AR0011SR.map.scen", "data/movingai/room/8room_000.map.scen",
                            "data/movingai/street/Berlin_1_256.map.scen"}) {
    const size_t n = worlds::read_scenario(source(bench)).queries.size();
    files.push_back({source(bench), (n + kSharedQueries - 1) / kSharedQueries});
  }
  std::vector<std::string> shared;
  std::error_code ec;
  if (!shared_movingai().empty() && fs::is_directory(shared_movingai(), ec))
    for (const auto& e : fs::recursive_directory_iterator(shared_movingai(), ec))
      if (e.path().extension() == ".scen") shared.push_back(e.path().string());
  std::sort(shared.begin(), shared.end());
  for (const auto& s : shared) {
    const size_t n = worlds::read_scenario(s).queries.size();
    files.push_back({s, (n + kSharedQueries - 1) / kSharedQueries});
  }
  std::vector<AgreementCase> out;
  for (const auto* info : plugins().planners.plugins()) {
    const json pj = planner_spec(plugins(), info->name, {});
    if (plugins().planners.make(pj)->capabilities().continuous) continue;
    for (const auto& [f, every] : files) {
      const bool is_shared = !shared_movingai().empty() && f.rfind(shared_movingai().string(), 0) == 0;
      out.push_back({info->name, f, every,
                     ident(info->name + "_" + (is_shared ? "shared_" : "repo_") +
                           fs::path(f).parent_path().filename().string() + "_" +
                           fs::path(f).filename().string())});
    }
    if (shared.empty()) out.push_back({info->name, "", 1, ident(info->name + "_shared_absent")});
  }
  return out;
}

class ScenAgreement : public ::testing::TestWithParam<AgreementCase> {};

TEST_P(ScenAgreement, OptimalLengthsOnStaticMaps) {
  const AgreementCase& c = GetParam();
  if (c.scen.empty())
    GTEST_SKIP() << "no full MovingAI set (set FORESIGHT_DATA to a folder holding movingai/); "
                    "the in-repository files still ran";
  const json pj = planner_spec(plugins(), c.planner, {});
  const ScenReport r = run_scenario(plugins(), c.scen, pj, {}, c.every);
  const size_t total = worlds::read_scenario(c.scen).queries.size();
  EXPECT_EQ(r.queries, static_cast<long long>((total + c.every - 1) / c.every));
  EXPECT_GT(r.expansions, 0);
  EXPECT_EQ(r.mismatches, 0) << c.planner << " on " << c.scen;
  for (const auto& m : r.first)
    ADD_FAILURE() << "line " << m.line << ": (" << m.start.x << "," << m.start.y << ") -> ("
                  << m.goal.x << "," << m.goal.y << "): " << m.status << ", cost " << m.cost
                  << ", expected " << m.expected;
}

INSTANTIATE_TEST_SUITE_P(EveryGridPlanner, ScenAgreement, ::testing::ValuesIn(agreement_cases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
