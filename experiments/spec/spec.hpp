// Experiment files: parsing, validation and expansion into configurations.
//
// An experiment file is one JSON object (reference: docs/experiments.md):
// name, seed, trials, a world, a sensor, an episode section, a list of
// methods (label + estimator + risk + planner + replan), and optionally
// `variants` (named partial overrides), `zip` (pointers whose value lists
// move together), `sweep` (a Cartesian product over JSON pointers), `tables`
// (comparison tables to print) and `profiles` (named shrinkings, chosen with
// --profile NAME). Configurations are the product variants x zip x sweep
// axes, the variant slowest, the last sweep pointer fastest; each applies its
// overrides in that order (a later axis wins).
// Every configuration is resolved in full (every default filled in) and
// validated before anything runs; errors name the file and JSON pointer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/params.hpp"
#include "experiments/spec/plugins.hpp"

namespace foresight::experiments {

struct MethodSpec {
  std::string label;
  json estimator, risk, planner, replan;  // resolved plugin objects
};

struct EpisodeSpec {
  int max_ticks = 0;            // resolved: 4 (W + H) when the file says 0
  int max_no_path_ticks = 10;
  long long expansion_limit = 0;
  double time_limit_ms = 0.0;
  std::string on_no_path = "least_risk";  // stay | least_risk | retreat (experiments/episode/fallback.hpp)
  bool continue_after_collision = false;  // on_collision: "continue" counts collisions, "fail" ends the trial
  int warmup_ticks = 0;                   // ticks the robot observes at its start before it plans
};

struct ConfigSpec {
  int index = 0;
  std::string label;
  std::string variant;  // the variant's label, "" without variants
  // Random-stream keys (docs/experiments.md, "Seeds"): hashes of
  // the resolved world (world stream) and of the world and sensor (sensor,
  // estimator and planner streams), with paths as written in the file. They
  // stand where the first seeding scheme put the configuration index, so that adding a
  // configuration, a variant or a sweep value, or reordering them, changes
  // no other configuration's trials, and configurations that differ only
  // in their methods or episode see the same worlds and noise (paired).
  std::uint64_t world_key = 0;
  std::uint64_t stream_key = 0;
  json overrides = json::object();  // pointer -> value that made this configuration
  json world, sensor;
  EpisodeSpec episode;
  std::vector<MethodSpec> methods;
  json resolved;  // the whole configuration, every default filled in
};

struct TableSpec {
  std::string title;
  std::string metric;
  std::vector<int> configs;
  json paper = json::object();  // method label -> list of the paper's values (or null)
};

struct ExperimentSpec {
  std::string file;
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  int trials = 1;
  std::vector<ConfigSpec> configs;
  std::vector<std::string> methods;  // labels, the same in every configuration
  std::vector<TableSpec> tables;
  json source;         // the file's JSON with the command-line overrides applied
  std::string digest;  // hash of the seed, trials and resolved configurations (map paths as
                       // written in the file), for resume and merge checks
};

/// Command-line overrides: --profile NAME, --trials and --set /pointer=value,
/// applied in that order (the profile's own trials and sets first).
struct Overrides {
  int trials = 0;  // 0: as in the file
  std::vector<std::string> sets;
  std::string profile;  // "": none
};

/// Reads a JSON file; malformed JSON is an InputError at FILE:LINE:COL.
json read_json_file(const std::string& file);

/// The digest of a run's resolved configurations (for resume checks): a hash of
/// {seed, trials, configs}, 16 hex digits.
std::string config_digest(std::uint64_t seed, int trials, const json& resolved_configs);

/// Validates every entry of `doc`'s "profiles" ({name: {description, trials,
/// set: {"/json/pointer": value}}}) and applies the one called `name` ("" =
/// validate only): its sets, then its trials when > 0. Throws InputError.
void apply_profile(json& doc, const std::string& file, const std::string& name);

/// Applies one --set "/json/pointer=value" to `doc` (a bare word is a string). Throws InputError.
void apply_set(json& doc, const std::string& set);

/// Parses, overrides, expands and resolves an experiment. Throws InputError.
ExperimentSpec load_experiment(const std::string& file, const Overrides& overrides,
                               const Plugins& plugins);
/// The same from a parsed document (`file` names it in messages).
ExperimentSpec load_experiment(const std::string& file, json doc, const Overrides& overrides,
                               const Plugins& plugins);

/// Every problem of an experiment file, one message each (empty when it is
/// runnable): after a problem at a JSON pointer, that value is dropped (its
/// default applies) and checking goes on.
std::vector<std::string> find_problems(const std::string& file, const Overrides& overrides,
                                       const Plugins& plugins);

/// Bounds on what one planning call may hold (docs/reliability.md): forecast
/// obstacle-ticks, obstacles x (horizon + 1), 48 bytes each; and risk-map
/// cells x layers, one byte each.
inline constexpr long long kMaxForecastEntries = 1ll << 23;
/// Configurations a sweep may expand to (each is resolved and checked).
inline constexpr long long kMaxConfigurations = 10000;
/// Longest `--set /pointer=value` accepted, bytes.
inline constexpr size_t kMaxSetBytes = 65536;
inline constexpr long long kMaxRiskMapCells = 1ll << 28;
/// Memory budget of the filters' state in one trial (or one `track`): a
/// particle filter holds particles x tracked obstacles (or ids) particles of
/// about kParticleBytes each (4 doubles of state, a weight, the resampling
/// copy; measured: 53 bytes per particle with 200 000 ids of the default 1000).
inline constexpr double kFilterMemoryBudgetBytes = 2.0 * (1ll << 30);
inline constexpr double kParticleBytes = 64;
/// The message when `particles` x `tracks` exceeds the budget, else "".
std::string particle_budget_problem(long long particles, long long tracks, const char* what);

/// Builds every plugin of every configuration once, checks that each method's
/// planner can use its risk model and fits the memory bounds above, and
/// generates trial 0's world, so that an impossible world is reported before
/// anything is written. Throws InputError.
void check_runnable(const ExperimentSpec& spec, const Plugins& plugins);

/// The declared top-level keys (for docs): name -> spec, in file order.
ParamSpecs experiment_params();
ParamSpecs episode_params();
ParamSpecs method_params();
ParamSpecs profile_params();

/// Metrics a table may show (summary.json group keys).
const std::vector<std::string>& table_metrics();

}  // namespace foresight::experiments
