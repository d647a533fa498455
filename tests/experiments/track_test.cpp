// `foresight track` end to end (experiments/studies/track.hpp, docs/track.md):
// a known answer, the column rules, and bad CSVs (exit 2, FILE:LINE, no output).
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "cli.hpp"

using namespace foresight::testing;
namespace fs = std::filesystem;

namespace {

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// The KF two-step example of tests/estimators/filters_test.cpp (q = 0, r = 1,
// v0 = 1), rows one second apart: the estimates are thirds, and the
// one-step predictions x + v dt with dt the last interval (1 s).
TEST(Track, KnownAnswerOfTheKalmanFilter) {
  const auto dir = fresh_dir("track-known");
  const auto csv = write(dir, "m.csv", "t,id,x,y\n0,7,0,0\n1,7,2,-1\n2,7,3,-2\n");
  const auto r = run_cli("track --estimator kf --measurements '" + csv.string() +
                             "' --set q=0 --set r=1 --set v0=1 --predict 1",
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out,
            "t,id,x,y,vx,vy,var_x,var_y,x1,y1\n"
            "0,7,0,0,0,0,1,1,,\n"
            "1,7,1.333333333,-0.6666666667,0.6666666667,-0.3333333333,0.6666666667,0.6666666667,2,-1\n"
            "2,7,2.666666667,-1.666666667,1,-0.6666666667,0.6666666667,0.6666666667,3.666666667,"
            "-2.333333333\n");
  EXPECT_NE(r.err.find("3 rows, 1 ids, kf (cv, position)"), std::string::npos) << r.err;
}

// Any registered estimator runs: one without a single-track filter of its
// own (last_observation) runs as a bank of one ticking by the data's step,
// and reports positions only (empty velocity columns); the imm reports its
// whole state.
TEST(Track, AnyRegisteredEstimator) {
  const auto dir = fresh_dir("track-any");
  const auto csv = write(dir, "m.csv", "t,id,x,y\n0,a,1,2\n0.5,a,1.5,2\n1,a,2,2\n");
  auto r = run_cli("track --estimator last_observation --measurements '" + csv.string() + "' --predict 2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\n1,a,2,2,,,0.09,0.09,2,2,2,2\n"), std::string::npos) << r.out;
  r = run_cli("track --estimator imm --measurements '" + csv.string() + "' --predict 1", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("3 rows, 1 ids, imm (position)"), std::string::npos) << r.err;
}

// --seed sets the tracks' streams: the same seed repeats, another differs.
TEST(Track, SeedSetsTheStreams) {
  const auto dir = fresh_dir("track-seed");
  const auto csv = write(dir, "m.csv", "t,id,x,y\n0,a,1,2\n1,a,1.5,2\n2,a,2,2.1\n3,a,2.4,2\n");
  const std::string cmd = "track --estimator pf --set particles=50 --measurements '" + csv.string() + "'";
  const auto a = run_cli(cmd + " --seed 5", dir), b = run_cli(cmd + " --seed 5", dir),
             c = run_cli(cmd + " --seed 6", dir), d = run_cli(cmd, dir), e = run_cli(cmd + " --seed 1", dir);
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out, c.out);
  EXPECT_EQ(d.out, e.out);  // the default is 1
}

TEST(Track, OneFilterPerIdColumnsInAnyOrderAndFixedDt) {
  const auto dir = fresh_dir("track-ids");
  // Columns reordered, an extra column, CRLF, a comment and a blank line.
  const auto csv = write(dir, "m.csv",
                         "y,x,note,id,t\r\n# comment\r\n0,0,a,p,0\r\n\r\n5,5,b,q,0.5\r\n"
                         "0,1,c,p,1\r\n5,6,d,q,1.5\r\n");
  const auto r = run_cli("track --estimator ukf --measurements '" + csv.string() +
                             "' --predict 2 --dt 0.5",
                         dir);
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(r.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "t,id,x,y,vx,vy,var_x,var_y,x1,y1,x2,y2");
  int rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 11) << line;
  }
  EXPECT_EQ(rows, 4);
  EXPECT_NE(r.out.find("\n0,p,0,0,0,0,0.09,0.09,0,0,0,0\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n0.5,q,5,5,0,0,0.09,0.09,5,5,5,5\n"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("2 ids, ukf (cv, position)"), std::string::npos) << r.err;
}

TEST(Track, RangeBearingNeedsASensorAndUsesIt) {
  const auto dir = fresh_dir("track-rb");
  // A target at (3, 4) seen from (0, 0): range 5, bearing atan2(4, 3).
  const auto csv = write(dir, "m.csv", "t,id,range,bearing\n0,1,5,0.927295218\n1,1,5,0.927295218\n");
  const auto bad = run_cli("track --estimator ekf --measurements '" + csv.string() + "'", dir);
  EXPECT_EQ(bad.status, 2);
  EXPECT_TRUE(bad.out.empty());
  EXPECT_NE(bad.err.find("need --sensor X,Y"), std::string::npos) << bad.err;
  const auto r = run_cli("track --estimator ekf --measurements '" + csv.string() + "' --sensor 0,0", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\n0,1,3,4,0,0,"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("ekf (cv, range_bearing)"), std::string::npos) << r.err;
}

TEST(Track, NonFiniteMeasurementsAreRejectedAndCounted) {
  const auto dir = fresh_dir("track-nan");
  const auto csv = write(dir, "m.csv", "t,id,x,y\n0,1,0,0\n1,1,nan,0\n2,1,2,0\n");
  const auto r = run_cli("track --estimator pf --measurements '" + csv.string() + "'", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("1 measurements rejected"), std::string::npos) << r.err;
}

struct BadCsv {
  std::string name, text, expected;
};

class TrackBadCsv : public ::testing::TestWithParam<BadCsv> {};

TEST_P(TrackBadCsv, ExitTwoWithTheLineAndNoOutput) {
  const BadCsv& c = GetParam();
  const auto dir = fresh_dir("track-bad-" + c.name);
  const auto csv = write(dir, c.name + ".csv", c.text);
  const auto r = run_cli("track --estimator ukf --measurements '" + csv.string() + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(c.name + ".csv" + c.expected), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    Catalogue, TrackBadCsv,
    ::testing::Values(
        BadCsv{"missing_column", "t,id,x\n0,a,1\n", ":1: the header needs the columns t,id,x,y; missing: y"},
        BadCsv{"text_in_number", "t,id,x,y\n0,a,1,2\n1,a,one,2\n", ":3: column 'x': 'one' is not a number"},
        BadCsv{"unsorted_time", "t,id,x,y\n0,a,1,2\n2,a,1,2\n1,a,1,2\n",
               ":4: time 1 is before the previous row's 2 (rows must be sorted by t)"},
        BadCsv{"short_row", "t,id,x,y\n0,a,1,2\n1,a,1\n", ":3: expected 4 columns, found 3"},
        BadCsv{"empty_file", "", ":1: no header line"},
        BadCsv{"infinite_time", "t,id,x,y\n0,a,1,2\ninf,a,1,2\n", ":3: column 't': the time must be finite"}),
    [](const auto& info) { return info.param.name; });

TEST(Track, BadOptionsExitTwo) {
  const auto dir = fresh_dir("track-opts");
  const auto csv = write(dir, "m.csv", "t,id,x,y\n0,a,1,2\n");
  const std::string m = " --measurements '" + csv.string() + "'";
  for (const auto& [args, expected] :
       {std::pair{"track --estimator ukf" + m + " --set q=abc", "/q: expected a number"},
        std::pair{"track --estimator ukf" + m + " --set motion=cv_bounce", "cv_bounce needs the walls"},
        std::pair{"track --estimator oracle" + m, "needs the true future"},
        std::pair{"track --estimator kf" + m + " --set motion=ct", "the kf needs a linear motion model"},
        std::pair{"track --estimator ukf" + m + " --sensor 1", "--sensor: expected X,Y"},
        std::pair{"track --measurements '" + csv.string() + "'", "missing --estimator"},
        std::pair{"track --estimator ukf --measurements '" + (dir / "none.csv").string() + "'",
                  "cannot read the measurement file"}}) {
    const auto r = run_cli(args, dir);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_TRUE(r.out.empty()) << args;
    EXPECT_NE(r.err.find(expected), std::string::npos) << args << "\n" << r.err;
  }
}

}  // namespace
