// Limits through the real program, each in its own process with its peak
// resident memory measured (wait4's ru_maxrss) and held under a bound
// (docs/reliability.md, where the measured figures are): `foresight plan` on
// 1x1, 1xN, all-blocked and 4096x4096 maps; `foresight run` with risk
// horizons 0 and 10 000 and with 100 000 dynamic obstacles; and the
// validation errors for what would need absurd memory (a forecast of
// 100 000 obstacles x 10 001 ticks, a timed risk map of 4096x4096 cells x
// 102 layers, a world wider than the map limit or narrower than 3).
// Under AddressSanitizer the bounds are 4x (shadow memory, quarantine).
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli.hpp"

#include "tests/sanitizer.hpp"

using namespace foresight::testing;
namespace fs = std::filesystem;

namespace {

#ifdef FORESIGHT_ASAN
constexpr long kScale = 4;
#else
constexpr long kScale = 1;
#endif

struct Measured {
  int status = -1;  // exit status, -1 for a signal
  long peak_mb = 0;
  std::string out, err;
};

// Runs foresight with `args` (no shell), stdout and stderr to files in `dir`.
Measured run_measured(const std::vector<std::string>& args, const fs::path& dir) {
  const auto out = dir / "stdout.txt", err = dir / "stderr.txt";
  std::vector<std::string> argv_s = {FORESIGHT_BINARY};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    ::dup2(o, 1);
    ::dup2(e, 2);
    ::dup2(in, 0);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  Measured m;
  int st = 0;
  rusage ru{};
  if (::wait4(pid, &st, 0, &ru) == pid) {
    m.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    m.peak_mb = ru.ru_maxrss / 1024;  // kilobytes on Linux
  }
  m.out = slurp(out);
  m.err = slurp(err);
  return m;
}

fs::path write_map(const fs::path& dir, const std::string& name, int w, int h, char fill) {
  const auto p = dir / name;
  std::ofstream f(p);
  f << "type octile\nheight " << h << "\nwidth " << w << "\nmap\n";
  const std::string row(static_cast<size_t>(w), fill);
  for (int y = 0; y < h; ++y) f << row << "\n";
  return p;
}

void report(const std::string& what, const Measured& m) {
  std::printf("limits: %s: exit %d, peak RSS %ld MB\n", what.c_str(), m.status, m.peak_mb);
  ::testing::Test::RecordProperty("peak_rss_mb", std::to_string(m.peak_mb));
}

TEST(Limits, PlanOnTinyMaps) {
  const auto dir = fresh_dir("limits-tiny");
  const auto one = write_map(dir, "one.map", 1, 1, '.');
  const auto row = write_map(dir, "row.map", 1000, 1, '.');
  const auto col = write_map(dir, "col.map", 1, 1000, '.');
  const auto blocked = write_map(dir, "blocked.map", 50, 50, '@');
  for (const char* planner : {"astar", "spacetime_astar", "sipp", "dstar_lite", "ompl"}) {
    auto m = run_measured({"plan", "--map", one.string(), "--start", "0,0", "--goal", "0,0", "--planner", planner}, dir);
    report(std::string("plan 1x1 start = goal ") + planner, m);
    EXPECT_EQ(m.status, 0) << m.err;
    EXPECT_THAT(m.out, ::testing::HasSubstr("status: found"));
    EXPECT_THAT(m.out, ::testing::HasSubstr("cost: 0"));
    EXPECT_LT(m.peak_mb, 200 * kScale);
    for (const auto& [map, goal] : {std::pair{row, "999,0"}, std::pair{col, "0,999"}}) {
      m = run_measured({"plan", "--map", map.string(), "--start", "0,0", "--goal", goal, "--planner", planner}, dir);
      report(std::string("plan 1xN ") + planner, m);
      EXPECT_EQ(m.status, 0) << m.err;
      EXPECT_THAT(m.out, ::testing::HasSubstr("status: "));
      if (std::string(planner) != "ompl") {
        EXPECT_THAT(m.out, ::testing::HasSubstr("cost: 999"));
      }
      EXPECT_LT(m.peak_mb, 200 * kScale);
    }
    m = run_measured({"plan", "--map", blocked.string(), "--start", "0,0", "--goal", "49,49", "--planner", planner}, dir);
    report(std::string("plan all blocked ") + planner, m);
    EXPECT_EQ(m.status, 0) << m.err;
    EXPECT_THAT(m.out, ::testing::HasSubstr("status: invalid_start"));
  }
}

// The largest map foresight accepts; peak memory per planner.
TEST(Limits, PlanOnTheLargestMap) {
  const auto dir = fresh_dir("limits-large");
  const auto big = write_map(dir, "big.map", 4096, 4096, '.');
  for (const char* planner : {"astar", "spacetime_astar", "sipp", "dstar_lite"}) {
    const auto m =
        run_measured({"plan", "--map", big.string(), "--start", "0,0", "--goal", "4095,4095", "--planner", planner}, dir);
    report(std::string("plan 4096x4096 ") + planner, m);
    EXPECT_EQ(m.status, 0) << m.err;
    EXPECT_THAT(m.out, ::testing::HasSubstr("status: found"));
    EXPECT_LT(m.peak_mb, 2048 * kScale);
  }
  // One cell more is refused, before anything is allocated.
  const auto over = write_map(dir, "over.map", 4097, 4096, '.');
  const auto m = run_measured({"plan", "--map", over.string(), "--start", "0,0", "--goal", "1,1"}, dir);
  EXPECT_EQ(m.status, 2);
  EXPECT_THAT(m.err, ::testing::HasSubstr("over.map:4: map of 4097x4096 cells is too large: at most 16777216"));
}

std::string experiment(const std::string& world, const std::string& method) {
  return R"({"name": "limits", "seed": 1, "trials": 1, "episode": {"max_ticks": 60},
  "world": )" + world + R"(, "sensor": {"noise_std": 0.3}, "methods": [)" + method + "]}";
}

Measured run_experiment(const fs::path& dir, const std::string& name, const std::string& text,
                        const std::string& command = "run") {
  const auto file = dir / (name + ".json");
  std::ofstream(file) << text;
  std::vector<std::string> args = {command, file.string()};
  if (command == "run") args.insert(args.end(), {"--out", (dir / name).string()});
  auto m = run_measured(args, dir);
  report(command + " " + name, m);
  return m;
}

TEST(Limits, RunWithHorizonsZeroAndTenThousand) {
  const auto dir = fresh_dir("limits-horizon");
  const std::string world = R"({"type": "random_grid", "width": 12, "height": 12, "dynamic_obstacles": {"count": 4}})";
  auto m = run_experiment(dir, "h0", experiment(world, R"({"label": "UKF-A*", "estimator": "ukf",
      "risk": {"type": "arrival_time", "horizon": 0}})"));
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(fs::exists(dir / "h0" / "summary.json"));
  EXPECT_LT(m.peak_mb, 200 * kScale);
  m = run_experiment(dir, "h10000", experiment(world, R"({"label": "ST-A*", "estimator": "kf",
      "risk": {"type": "timed", "horizon": 10000}, "planner": "spacetime_astar"})"));
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(fs::exists(dir / "h10000" / "summary.json"));
  EXPECT_LT(m.peak_mb, 400 * kScale);
}

TEST(Limits, RunWithAHundredThousandObstacles) {
  const auto dir = fresh_dir("limits-crowd");
  const std::string world =
      R"({"type": "random_grid", "width": 400, "height": 400, "dynamic_obstacles": {"count": 100000}})";
  const auto m = run_experiment(dir, "crowd", experiment(world, R"({"label": "A*", "estimator": "last_observation",
      "risk": "snapshot"}, {"label": "KF-A*", "estimator": "kf", "risk": {"type": "arrival_time", "horizon": 3}})"));
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_TRUE(fs::exists(dir / "crowd" / "summary.json"));
  EXPECT_LT(m.peak_mb, 600 * kScale);
}

TEST(Limits, ValidationRefusesWhatWouldNeedAbsurdMemory) {
  const auto dir = fresh_dir("limits-refused");
  auto m = run_experiment(dir, "forecast",
                          experiment(R"({"width": 400, "height": 400, "dynamic_obstacles": {"count": 100000}})",
                                     R"({"label": "T", "risk": {"type": "timed", "horizon": 10000},
                                         "planner": "spacetime_astar"})"),
                          "validate");
  EXPECT_EQ(m.status, 2);
  EXPECT_THAT(m.err, ::testing::HasSubstr(
                         "forecast.json: /methods/0/risk/horizon: a forecast of 100000 obstacles x 10001 ticks is too large"));
  EXPECT_LT(m.peak_mb, 200 * kScale);
  m = run_experiment(dir, "riskmap",
                     experiment(R"({"width": 4096, "height": 4096, "dynamic_obstacles": {"count": 10}})",
                                R"({"label": "T", "risk": {"type": "timed", "horizon": 100}, "planner": "sipp"})"),
                     "validate");
  EXPECT_EQ(m.status, 2);
  EXPECT_THAT(m.err, ::testing::HasSubstr("riskmap.json: /methods/0/risk/horizon: a risk map of 16777216 cells x 102 layers is too large"));
  m = run_experiment(dir, "wide", experiment(R"({"width": 8192, "height": 4096})", R"({"label": "A"})"), "validate");
  EXPECT_EQ(m.status, 2);
  EXPECT_THAT(m.err, ::testing::HasSubstr("wide.json: /world: grid of 8192x4096 = 33554432 cells is too large"));
  m = run_experiment(dir, "narrow", experiment(R"({"width": 1, "height": 100})", R"({"label": "A"})"), "validate");
  EXPECT_EQ(m.status, 2);
  EXPECT_THAT(m.err, ::testing::HasSubstr("narrow.json: /world/width: 'width' = 1 is out of range [3, 65536]"));
}

}  // namespace
