// Bad input through the real program: exit status 2, one line on stderr that
// names the file and where, and nothing written to the output directory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "cli.hpp"

using namespace foresight::testing;
namespace fs = std::filesystem;

namespace {

struct BadCase {
  std::string name;
  // The command line. BAD/ stands for tests/bad_inputs/, DATA/ for
  // tests/data/maps/, TINY for a small valid experiment, DIR for a fresh
  // scratch directory; `run` gets `--out DIR/out`, which must not appear.
  std::string args;
  std::string expected;  // a part of the one-line message: the file and where
};

std::ostream& operator<<(std::ostream& o, const BadCase& c) { return o << c.name; }

const std::vector<BadCase> kCases = {
    // Experiment JSON: syntax.
    {"malformed", "run BAD/malformed.json", "malformed.json:4:25: malformed JSON: syntax error"},
    {"truncated", "run BAD/truncated.json", "truncated.json:1:122: malformed JSON"},
    {"empty", "run BAD/empty.json", "empty.json:1:1: malformed JSON"},
    {"nan", "run BAD/nan.json", "nan.json:1:10: malformed JSON"},
    {"infinity", "run BAD/infinity.json", "infinity.json:1:72: malformed JSON"},
    {"binary_junk", "run BAD/binary_junk.json", "binary_junk.json:1:1: malformed JSON"},
    {"huge_number", "run BAD/huge_number.json", "huge_number.json:1:34: malformed JSON: number overflow"},
    {"not_an_object", "validate BAD/not_an_object.json", "not_an_object.json: /: an experiment file is a JSON object"},
    // Experiment JSON: keys, types, ranges, plugins.
    {"unknown_plugin", "run BAD/unknown_plugin.json",
     "unknown_plugin.json: /methods/0/estimator: unknown estimator 'ukff' (did you mean 'ukf'?); registered: "},
    {"wrong_type", "run BAD/wrong_type.json",
     "wrong_type.json: /world/width: expected an integer in [3, 65536] for 'width', got \"ten\""},
    {"unknown_top_key", "run BAD/unknown_top_key.json", "unknown_top_key.json: /trails: unknown key 'trails' (did you mean 'trials'?)"},
    {"unknown_nested_key", "run BAD/unknown_nested_key.json",
     "unknown_nested_key.json: /world/dynamic_obstacles/cuont: unknown key 'cuont' (did you mean 'count'?)"},
    {"newline_key", "run BAD/newline_key.json", "newline_key.json: /bad\\nkey: unknown key 'bad\\nkey'"},
    {"negative_count", "run BAD/negative_count.json", "negative_count.json: /world/dynamic_obstacles/count: 'count' = -5 is out of range"},
    {"no_methods", "run BAD/no_methods.json", "no_methods.json: /: missing \"methods\""},
    {"duplicate_label", "run BAD/duplicate_label.json", "duplicate_label.json: /methods/1/label: label \"A\" is used twice"},
    {"zero_trials", "run BAD/zero_trials.json", "zero_trials.json: /trials: 'trials' = 0 is out of range [1, 1e+07]"},
    {"empty_sweep", "run BAD/empty_sweep.json", "empty_sweep.json: /sweep/~1world~1width: expected a non-empty list"},
    {"bad_variant", "run BAD/bad_variant.json",
     "bad_variant.json: /variants/1/set/~1methods~11~1risk~1horizn: unknown key 'horizn' (did you mean 'horizon'?)"},
    {"bad_shard", "run TINY --shard 4/3", "--shard: expected K/N with 1 <= K <= N <= 2147483647, got '4/3'"},
    {"resume_and_force", "run TINY --resume --force", "--resume: --force and --resume exclude each other"},
    {"bad_record", "run TINY --record -1", "--record: expected a number of trials >= 0"},
    {"unknown_profile", "run TINY --profile cj", "tiny.json: /profiles: no profile 'cj'"},
    {"sweep_out_of_range", "run BAD/sweep_out_of_range.json", "sweep_out_of_range.json: /world/width: 'width' = 2 is out of range"},
    {"unknown_metric", "run BAD/unknown_metric.json", "unknown_metric.json: /tables/0/metric: unknown metric 'speed'"},
    {"bad_connectivity", "run BAD/bad_connectivity.json", "bad_connectivity.json: /world/connectivity: connectivity must be 4 or 8"},
    {"gate_out_of_range", "run BAD/gate_out_of_range.json",
     "gate_out_of_range.json: /methods/0/risk/gate_probability: 'gate_probability' = 1.5 is out of range"},
    {"kf_nonlinear", "run BAD/kf_nonlinear.json",
     "kf_nonlinear.json: /methods/0/estimator/motion: the kf needs a linear motion model (cv or rw), not cv_bounce"},
    {"range_bearing_in_trial", "run BAD/range_bearing_in_trial.json",
     "range_bearing_in_trial.json: /methods/0/estimator/measurement: the sensor measures positions; "
     "this estimator expects range and bearing"},
    {"position_filter_range_bearing_sensor", "run BAD/position_filter_range_bearing_sensor.json",
     "position_filter_range_bearing_sensor.json: /methods/0/estimator/measurement: the range_bearing "
     "sensor measures range and bearing; this estimator expects positions"},
    {"replay_start_outside", "run BAD/replay_start_outside.json",
     "biwi_hotel.txt: start (cell [209, 23]) is outside the 21x35 scene grid"},
    {"dstar_lite_timed", "run BAD/dstar_lite_timed.json",
     "dstar_lite_timed.json: /methods/0/planner: planner 'dstar_lite' cannot use the timed risk model 'timed'"},
    {"sipp_untimed", "run BAD/sipp_untimed.json",
     "sipp_untimed.json: /methods/1/planner: planner 'sipp' needs a timed risk model, 'swept' is not"},
    {"ompl_unknown_algorithm", "run BAD/ompl_unknown_algorithm.json",
     "ompl_unknown_algorithm.json: /methods/0/planner/algorithm: 'algorithm' = \"RRTStar\" is not one of RRT, RRTstar, RRTConnect, PRM (did you mean 'RRTstar'?)"},
    {"ompl_unknown_param", "run BAD/ompl_unknown_param.json",
     "ompl_unknown_param.json: /methods/0/planner/params: unknown OMPL parameter 'rnage' of RRT (did you mean 'range'?)"},
    {"ompl_bad_param_value", "run BAD/ompl_bad_param_value.json",
     "ompl_bad_param_value.json: /methods/0/planner/params: OMPL refuses range = \"far\" for RRTConnect"},
    // Experiment JSON: impossible or too large worlds.
    {"too_many_static", "run BAD/too_many_static.json",
     "too_many_static.json: /world/static_obstacles: 200 static obstacles do not fit: only 98 cells"},
    {"start_outside", "run BAD/start_outside.json", "start_outside.json: /world/start: start [10, 3] is outside the 10x10 grid"},
    {"no_path_map", "run BAD/no_path_map.json", "no_path_map.json: /world: no map with a path from start to goal"},
    {"speed_order", "run BAD/speed_order.json", "speed_order.json: /world/dynamic_obstacles/speed_min: speed_min is larger than speed_max"},
    {"too_many_configurations", "run BAD/too_many_configurations.json",
     "too_many_configurations.json: /sweep: more than 10000 configurations"},
    {"huge_world", "run BAD/huge_world.json", "huge_world.json: /world: grid of 65536x65536 = 4294967296 cells is too large"},
    {"bad_map_world", "run BAD/bad_map_world.json", "unknown_char.map:6:2: unknown map character 'x'"},
    {"missing_map_world", "run BAD/missing_map_world.json", "no_such_map.yaml: cannot read: No such file or directory"},
    {"map_start_blocked", "run BAD/map_start_blocked.json", "tiny.map: start [2, 0] is a blocked cell"},
    // Strict JSON, printable labels, budgets (issue 16).
    {"duplicate_key", "run BAD/duplicate_key.json",
     "duplicate_key.json:6:3: duplicate key \"trials\" at /trials (first given at line 3, column 3)"},
    {"overridden_wrong_type", "run BAD/overridden_wrong_type.json",
     "overridden_wrong_type.json: /world/width: expected an integer in [3, 65536] for 'width', got \"wide\""},
    {"label_control", "run BAD/label_control.json",
     "label_control.json: /methods/0/label: the label \"A\\u0000x\" holds a control character"},
    {"label_whitespace", "run BAD/label_whitespace.json",
     "label_whitespace.json: /methods/1/label: label \"UKF  A*\" is the same as \"UKF A*\" once white space is collapsed"},
    {"pf_budget", "run BAD/pf_budget.json",
     "pf_budget.json: /methods/0/estimator/particles: a particle filter of 100000 particles x 20000 obstacles needs about"},
    {"experiment_device", "validate /dev/zero", "/dev/zero: is a character device, not a regular file"},
    {"experiment_directory", "run BAD/.", "bad_inputs/.: is a directory, not a regular file"},
    {"shard_overflow", "run TINY --shard 1/4294967297",
     "--shard: expected K/N with 1 <= K <= N <= 2147483647, got '1/4294967297'"},
    {"set_overflow", "run TINY --set /world/width=1e400", "--set /world/width=1e400: the number is out of range"},
    {"set_far_index", "validate TINY --set /methods/100000000/label=z",
     "index 100000000 is beyond the end of /methods (3 entries)"},
    {"set_invalid_utf8", "run TINY --set \"/name=$(printf '\\377')\"", "the value is not valid UTF-8"},
    {"jobs_too_many", "run TINY --jobs 100000", "--jobs: expected at most 4096 jobs"},
    {"track_dt_huge", "track --estimator ukf --measurements BAD/../fuzz/corpus/measurements/two_ids.csv --dt 1e308 --predict 2",
     "--dt: expected a time step in [0, 1e6] s, got 1e+308"},
    {"track_predict_huge", "track --estimator ukf --measurements BAD/../fuzz/corpus/measurements/two_ids.csv --predict 100000000",
     "--predict: expected K <= 10000, got 100000000"},
    {"map_directory", "plan --map DATA/. --start 0,0 --goal 1,1", "maps/.: is a directory, not a regular file"},
    {"yaml_image_directory", "plan --map BAD/image_is_directory.yaml --start 0,0 --goal 1,1",
     "' is a directory, not a regular file"},
    // Experiment command lines.
    {"missing_file", "run DIR/none.json", "none.json: cannot read: No such file or directory"},
    {"bad_set", "run TINY --set world=3", "--set world=3: expected /json/pointer=value"},
    {"set_wrong_type", "run TINY --set /world/width=true", "tiny.json: /world/width: expected an integer"},
    {"set_unknown_pointer", "validate TINY --set /world/widht=3", "tiny.json: /world/widht: unknown key 'widht'"},
    {"bad_trials", "run TINY --trials 0", "--trials: expected a positive number of trials"},
    {"bad_jobs", "run TINY --jobs 0", "--jobs: expected at least 1 job"},
    {"unknown_option", "run TINY --frobnicate", "unrecognised option '--frobnicate'"},
    {"unknown_command", "frobnicate TINY", "unknown command 'frobnicate'"},
    // MovingAI maps (foresight plan).
    {"map_wrong_height", "plan --map BAD/wrong_height.map --start 0,0 --goal 1,1",
     "wrong_height.map:9: more rows than the header's height 4"},
    {"map_short_row", "plan --map BAD/short_row.map --start 0,0 --goal 1,1",
     "short_row.map:6: row 1 has 2 characters, the header says width 3"},
    {"map_unknown_char", "plan --map BAD/unknown_char.map --start 0,0 --goal 1,1",
     "unknown_char.map:6:2: unknown map character 'x'"},
    {"map_truncated", "plan --map BAD/truncated.map --start 0,0 --goal 1,1",
     "truncated.map:7: truncated: the header says height 4, found 2 rows"},
    {"map_truncated_big", "plan --map BAD/truncated_big.map --start 0,0 --goal 1,1",
     "truncated_big.map:4: truncated: the header says 4096x4096, the file has"},
    {"map_huge_header", "plan --map BAD/huge_header.map --start 0,0 --goal 1,1",
     "huge_header.map:4: map of 65536x65536 cells is too large"},
    {"map_missing_header", "plan --map BAD/missing_header.map --start 0,0 --goal 1,1",
     "missing_header.map:3: missing header line 'height H' before 'map'"},
    // ROS map_server YAML and images.
    {"yaml_bad_key", "plan --map BAD/bad_key.yaml --start 0,0 --goal 1,1",
     "bad_key.yaml:4:1: unknown key 'negte' (did you mean 'negate'?)"},
    {"yaml_malformed", "plan --map BAD/malformed.yaml --start 0,0 --goal 1,1", "malformed.yaml:3:7: malformed YAML"},
    {"yaml_missing_image", "plan --map BAD/missing_image.yaml --start 0,0 --goal 1,1", "missing_image.yaml:1:8: image '"},
    {"yaml_negative_resolution", "plan --map BAD/negative_resolution.yaml --start 0,0 --goal 1,1",
     "negative_resolution.yaml:2:13: 'resolution' must be positive"},
    {"pgm_truncated", "plan --map BAD/truncated_image.yaml --start 0,0 --goal 1,1",
     "truncated.pgm:4: truncated: the pixel data has 7 bytes, 4x3 pixels need 12"},
    {"pgm_huge", "plan --map BAD/huge_image.yaml --start 0,0 --goal 1,1",
     "huge.pgm:3: image of 65536x65536 pixels is too large"},
    // Single queries (foresight plan).
    {"plan_start_outside", "plan --map DATA/tiny.map --start 5,0 --goal 1,1", "--start: (5,0) is outside the 5x4 map"},
    {"plan_bad_cell", "plan --map DATA/tiny.map --start 5 --goal 1,1", "--start: expected X,Y"},
    {"plan_bad_cell_text", "plan --map DATA/tiny.map --start 0,0 --goal 1,y", "--goal: expected X,Y"},
    {"plan_missing_goal", "plan --map DATA/tiny.map --start 0,0", "missing --goal"},
    {"plan_missing_map", "plan --map DIR/none.map --start 0,0 --goal 1,1", "none.map: cannot read"},
    {"plan_unknown_planner", "plan --map DATA/tiny.map --start 0,0 --goal 1,1 --planner astr",
     "unknown planner 'astr' (did you mean 'astar'?)"},
    // MovingAI scenarios (foresight scen).
    {"scen_bad_field", "scen BAD/bad_field.scen", "bad_field.scen:3: expected a non-negative integer start_y"},
    {"scen_outside", "scen BAD/outside.scen --map DATA/tiny.map", "outside.scen:2: start or goal outside the 5x4 map"},
    {"scen_no_map", "scen DATA/tiny.map.scen --map BAD/none.map", "none.map: cannot read"},
    {"scen_map_not_movingai", "scen DATA/tiny.map.scen --map DATA/tiny.pgm", "tiny.pgm:1: expected a header line"},
    {"scen_mixed_maps", "scen BAD/mixed_maps.scen --map DATA/tiny.map",
     "mixed_maps.scen:3: the query names the map 'other.map', the first query 'tiny.map'"},
    {"scen_map_size", "scen DATA/tiny.map.scen --map DATA/../../../data/movingai/arena.map",
     "tiny.map.scen:2: the query's map is 5x4"},
    // Measurement CSVs (foresight track).
    {"csv_text_in_number", "track --estimator ukf --measurements BAD/text_in_number.csv",
     "text_in_number.csv:3: column 'y': 'two' is not a number"},
    {"csv_unsorted_time", "track --estimator ukf --measurements BAD/unsorted_time.csv",
     "unsorted_time.csv:4: time 1 is before the previous row's 2"},
    {"csv_duplicate_time", "track --estimator ukf --measurements BAD/duplicate_time.csv",
     "duplicate_time.csv:5: id 'a' has a second row at t = 1 (line 3)"},
    {"csv_empty", "track --estimator kf --measurements BAD/empty.csv", "empty.csv:1: no header line"},
    {"csv_nan_time", "track --estimator ekf --measurements BAD/nan_time.csv", "nan_time.csv:3: column 't': the time must be finite"},
    {"csv_inf_time", "track --estimator pf --measurements BAD/inf_time.csv", "inf_time.csv:3: column 't': the time must be finite"},
    {"csv_huge_measurement", "track --estimator ukf --measurements BAD/huge_measurement.csv",
     "huge_measurement.csv:3: column 'x': 1e+300 is out of range [-1e9, 1e9]"},
    {"csv_missing_column", "track --estimator aukf --measurements BAD/missing_column.csv",
     "missing_column.csv:1: the header needs the columns t,id,x,y; missing: y"},
    {"csv_short_row", "track --estimator ukf --measurements BAD/short_row.csv", "short_row.csv:3: expected 4 columns, found 3"},
    {"csv_range_bearing_no_sensor", "track --estimator ekf --measurements BAD/range_bearing_no_sensor.csv",
     "range_bearing_no_sensor.csv:1: range and bearing measurements need --sensor X,Y"},
    {"csv_missing_file", "track --estimator ukf --measurements DIR/none.csv", "none.csv: cannot read the measurement file"},
    {"track_bad_predict", "track --estimator ukf --measurements BAD/empty.csv --predict -1",
     "--predict: expected K >= 0"},
    {"track_bad_set", "track --estimator ukf --measurements BAD/../fuzz/corpus/measurements/two_ids.csv --set q", "--set q: expected key=value"},
};

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitsTwoWithOneLineNamingTheFileAndWritesNothing) {
  const BadCase& c = GetParam();
  const auto dir = fresh_dir("bad-" + c.name);
  const auto out = dir / "out";
  std::string args = c.args;
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"BAD/", source("tests/bad_inputs/")},
        {"DATA/", source("tests/data/maps/")},
        {"TINY", source("tests/experiments/data/tiny.json")},
        {"DIR/", dir.string() + "/"}})
    for (auto p = args.find(from); p != std::string::npos; p = args.find(from, p + to.size()))
      args.replace(p, from.size(), to);
  if (args.rfind("run ", 0) == 0) args += " --out '" + out.string() + "'";
  const auto r = run_cli(args, dir);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.err;  // -1 for a signal
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_EQ(r.err.rfind("foresight: ", 0), 0u) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr(c.expected));
  EXPECT_FALSE(fs::exists(out)) << "the output directory was created";
  EXPECT_TRUE(r.out.empty()) << r.out;
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BadInput, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return info.param.name; });

TEST(BadInput, CatalogueCoversEveryInputKind) {
  std::set<std::string> names, commands;
  for (const auto& c : kCases) {
    names.insert(c.name);
    commands.insert(c.args.substr(0, c.args.find(' ')));
  }
  EXPECT_EQ(names.size(), kCases.size()) << "case names must be distinct";
  EXPECT_GE(kCases.size(), 40u);
  for (const char* cmd : {"run", "validate", "plan", "scen", "track"}) EXPECT_TRUE(commands.count(cmd)) << cmd;
}

TEST(BadInput, ValidateListsEveryProblemOnePerLine) {
  const auto dir = fresh_dir("bad-validate");
  const auto r = run_cli("validate '" + source("tests/bad_inputs/newline_key.json") + "'", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("/bad\\nkey"));
}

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
