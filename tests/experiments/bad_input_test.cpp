// Bad input through the real program: exit status 2, one line on stderr that
// names the file and where, and nothing written to the output directory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli.hpp"

using namespace foresight::testing;
namespace fs = std::filesystem;

namespace {

struct BadCase {
  std::string name;
  std::string args;      // after "run"; FILE stands for tests/bad_inputs/<name>.json
  std::string expected;  // a part of the one-line message
};

std::ostream& operator<<(std::ostream& o, const BadCase& c) { return o << c.name; }

const std::vector<BadCase> kCases = {
    {"malformed", "FILE", "malformed.json:4:25: malformed JSON: syntax error"},
    {"empty", "FILE", "empty.json:1:1: malformed JSON"},
    {"nan", "FILE", "nan.json:1:10: malformed JSON"},
    {"binary_junk", "FILE", "binary_junk.json:1:1: malformed JSON"},
    {"huge_number", "FILE", "huge_number.json:1:34: malformed JSON: number overflow"},
    {"not_an_object", "FILE", "not_an_object.json: /: an experiment file is a JSON object"},
    {"unknown_plugin", "FILE",
     "unknown_plugin.json: /methods/0/estimator: unknown estimator 'ukff' (did you mean 'ukf'?); registered: "},
    {"wrong_type", "FILE", "wrong_type.json: /world/width: expected an integer in [3, 65536] for 'width', got \"ten\""},
    {"too_many_static", "FILE",
     "too_many_static.json: /world/static_obstacles: 200 static obstacles do not fit: only 98 cells"},
    {"start_outside", "FILE", "start_outside.json: /world/start: start [10, 3] is outside the 10x10 grid"},
    {"no_path_map", "FILE", "no_path_map.json: /world: no map with a path from start to goal"},
    {"unknown_top_key", "FILE", "unknown_top_key.json: /trails: unknown key 'trails' (did you mean 'trials'?)"},
    {"unknown_nested_key", "FILE",
     "unknown_nested_key.json: /world/dynamic_obstacles/cuont: unknown key 'cuont' (did you mean 'count'?)"},
    {"speed_order", "FILE", "speed_order.json: /world/dynamic_obstacles/speed_min: speed_min is larger than speed_max"},
    {"no_methods", "FILE", "no_methods.json: /: missing \"methods\""},
    {"duplicate_label", "FILE", "duplicate_label.json: /methods/1/label: label \"A\" is used twice"},
    {"zero_trials", "FILE", "zero_trials.json: /trials: 'trials' = 0 is out of range [1, 1e+07]"},
    {"empty_sweep", "FILE", "empty_sweep.json: /sweep/~1world~1width: expected a non-empty list"},
    {"bad_variant", "FILE",
     "bad_variant.json: /variants/1/set/~1methods~11~1risk~1horizn: unknown key 'horizn' (did you mean 'horizon'?)"},
    {"bad_shard", "TINY --shard 4/3", "--shard: expected K/N with 1 <= K <= N, got '4/3'"},
    {"sweep_out_of_range", "FILE", "sweep_out_of_range.json: /world/width: 'width' = 2 is out of range"},
    {"unknown_metric", "FILE", "unknown_metric.json: /tables/0/metric: unknown metric 'speed'"},
    {"bad_connectivity", "FILE", "bad_connectivity.json: /world/connectivity: connectivity must be 4 or 8"},
    {"gate_out_of_range", "FILE", "gate_out_of_range.json: /methods/0/risk/gate_probability: 'gate_probability' = 1.5 is out of range"},
    {"kf_nonlinear", "FILE",
     "kf_nonlinear.json: /methods/0/estimator/motion: the kf needs a linear motion model (cv or rw), not cv_bounce"},
    {"range_bearing_in_trial", "FILE",
     "range_bearing_in_trial.json: /methods/0/estimator/measurement: trial sensors measure positions"},
    {"dstar_lite_timed", "FILE",
     "dstar_lite_timed.json: /methods/0/planner: planner 'dstar_lite' cannot use the timed risk model 'timed'"},
    {"sipp_untimed", "FILE",
     "sipp_untimed.json: /methods/1/planner: planner 'sipp' needs a timed risk model, 'swept' is not"},
    {"ompl_unknown_algorithm", "FILE",
     "ompl_unknown_algorithm.json: /methods/0/planner/algorithm: 'algorithm' = \"RRTStar\" is not one of RRT, RRTstar, RRTConnect, PRM (did you mean 'RRTstar'?)"},
    {"ompl_unknown_param", "FILE",
     "ompl_unknown_param.json: /methods/0/planner/params: unknown OMPL parameter 'rnage' of RRT (did you mean 'range'?)"},
    {"ompl_bad_param_value", "FILE",
     "ompl_bad_param_value.json: /methods/0/planner/params: OMPL refuses range = \"far\" for RRTConnect"},
    {"missing_file", "DIR/none.json", "none.json: cannot read: No such file or directory"},
    {"bad_set", "TINY --set world=3", "--set world=3: expected /json/pointer=value"},
    {"bad_trials", "TINY --trials 0", "--trials: expected a positive number of trials"},
    {"bad_jobs", "TINY --jobs 0", "--jobs: expected at least 1 job"},
    {"set_wrong_type", "TINY --set /world/width=true", "tiny.json: /world/width: expected an integer"},
    {"unknown_option", "TINY --frobnicate", "unrecognised option '--frobnicate'"},
    {"bad_map_world", "FILE", "bad_map_world.json: /world: "},
    {"missing_map_world", "FILE", "no_such_map.yaml: cannot read: No such file or directory"},
    {"map_start_blocked", "FILE", "map_start_blocked.json: /world: "},
};

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitsWithOneLineAndWritesNothing) {
  const BadCase& c = GetParam();
  const auto dir = fresh_dir("bad-" + c.name);
  std::string args = c.args;
  auto replace = [&](const std::string& from, const std::string& to) {
    if (auto p = args.find(from); p != std::string::npos) args.replace(p, from.size(), to);
  };
  replace("FILE", "'" + source("tests/bad_inputs/" + c.name + ".json") + "'");
  replace("DIR", dir.string());
  replace("TINY", "'" + source("tests/experiments/data/tiny.json") + "'");
  const auto out = dir / "out";
  const auto r = run_cli("run " + args + " --out '" + out.string() + "'", dir);
  EXPECT_EQ(r.status, 2) << r.err;
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("foresight: ", 0), 0u) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr(c.expected));
  EXPECT_FALSE(fs::exists(out)) << "the output directory was created";
  EXPECT_TRUE(r.out.empty());
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BadInput, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return info.param.name; });

TEST(BadInput, MapWorldErrorsNameTheMapFileAndLine) {
  const auto dir = fresh_dir("bad-map-world");
  auto r = run_cli("validate '" + source("tests/bad_inputs/bad_map_world.json") + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("tests/bad_inputs/unknown_char.map:6:2: unknown map character 'x'"));
  r = run_cli("validate '" + source("tests/bad_inputs/map_start_blocked.json") + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("tests/data/maps/tiny.map: start [2, 0] is a blocked cell"));
}

// Map, image and scenario files through `foresight plan` and `foresight scen`.
// ARGS: BAD stands for tests/bad_inputs/, DATA for tests/data/maps/.
const std::vector<BadCase> kMapCases = {
    {"map_wrong_height", "plan --map BAD/wrong_height.map --start 0,0 --goal 1,1",
     "wrong_height.map:9: more rows than the header's height 4"},
    {"map_short_row", "plan --map BAD/short_row.map --start 0,0 --goal 1,1",
     "short_row.map:6: row 1 has 2 characters, the header says width 3"},
    {"map_unknown_char", "plan --map BAD/unknown_char.map --start 0,0 --goal 1,1",
     "unknown_char.map:6:2: unknown map character 'x'"},
    {"map_truncated", "plan --map BAD/truncated.map --start 0,0 --goal 1,1",
     "truncated.map:7: truncated: the header says height 4, found 2 rows"},
    {"map_missing_header", "plan --map BAD/missing_header.map --start 0,0 --goal 1,1",
     "missing_header.map:3: missing header line 'height H' before 'map'"},
    {"yaml_bad_key", "plan --map BAD/bad_key.yaml --start 0,0 --goal 1,1",
     "bad_key.yaml:4:1: unknown key 'negte' (did you mean 'negate'?)"},
    {"yaml_malformed", "plan --map BAD/malformed.yaml --start 0,0 --goal 1,1",
     "malformed.yaml:3:7: malformed YAML"},
    {"yaml_missing_image", "plan --map BAD/missing_image.yaml --start 0,0 --goal 1,1",
     "missing_image.yaml:1:8: image '"},
    {"pgm_truncated", "plan --map BAD/truncated_image.yaml --start 0,0 --goal 1,1",
     "truncated.pgm:4: truncated: the pixel data has 7 bytes, 4x3 pixels need 12"},
    {"plan_start_outside", "plan --map DATA/tiny.map --start 5,0 --goal 1,1",
     "--start: (5,0) is outside the 5x4 map"},
    {"plan_bad_cell", "plan --map DATA/tiny.map --start 5 --goal 1,1", "--start: expected X,Y"},
    {"plan_missing_goal", "plan --map DATA/tiny.map --start 0,0", "missing --goal"},
    {"plan_unknown_planner", "plan --map DATA/tiny.map --start 0,0 --goal 1,1 --planner astr",
     "unknown planner 'astr' (did you mean 'astar'?)"},
    {"scen_bad_field", "scen BAD/bad_field.scen", "bad_field.scen:3: expected a non-negative integer start_y"},
    {"scen_no_map", "scen DATA/tiny.map.scen --map BAD/none.map", "none.map: cannot read"},
    {"scen_map_not_movingai", "scen DATA/tiny.map.scen --map DATA/tiny.pgm",
     "tiny.pgm:1: expected a header line"},
    {"scen_mixed_maps", "scen BAD/mixed_maps.scen --map DATA/tiny.map",
     "mixed_maps.scen:3: the query names the map 'other.map', the first query 'tiny.map'"},
    {"scen_map_size", "scen DATA/tiny.map.scen --map DATA/../../../data/movingai/arena.map",
     "tiny.map.scen:2: the query's map is 5x4"},
};

class BadMapInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadMapInput, ExitsWithOneLineNamingTheFile) {
  const BadCase& c = GetParam();
  const auto dir = fresh_dir("bad-" + c.name);
  std::string args = c.args;
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"BAD", source("tests/bad_inputs")},
                                 {"DATA", source("tests/data/maps")}})
    for (auto p = args.find(from); p != std::string::npos; p = args.find(from, p + to.size()))
      args.replace(p, from.size(), to);
  const auto r = run_cli(args, dir);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("foresight: ", 0), 0u) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr(c.expected));
  EXPECT_TRUE(r.out.empty()) << r.out;
}

INSTANTIATE_TEST_SUITE_P(Maps, BadMapInput, ::testing::ValuesIn(kMapCases),
                         [](const auto& info) { return info.param.name; });

TEST(BadOutput, OutIsAFile) {
  const auto dir = fresh_dir("bad-out-file");
  { std::ofstream(dir / "file") << "x"; }
  const auto r = run_cli("run '" + source("tests/experiments/data/tiny.json") + "' --out '" +
                             (dir / "file").string() + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("file: --out exists and is not a directory"));
  EXPECT_EQ(slurp(dir / "file"), "x");
}

TEST(BadOutput, OutCannotBeCreated) {
  const auto dir = fresh_dir("bad-out-create");
  { std::ofstream(dir / "file") << "x"; }
  const auto r = run_cli("run '" + source("tests/experiments/data/tiny.json") + "' --out '" +
                             (dir / "file" / "sub").string() + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("cannot create the results directory"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
}

}  // namespace
