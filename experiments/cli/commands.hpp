// The commands of the `foresight` program, by group (one source each), and
// what they share: the parsing of an experiment file's or a results
// directory's command, loading an experiment or a study, a trial's indices.
// Private to experiments/cli/; the entry point is command_line.hpp.
//
// Every command takes its arguments after the command's name and returns the
// exit status: 0, 1 (a baseline check failed), 2 (bad input, thrown as
// InputError or Usage and printed as one line by run_command_line).
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <boost/program_options.hpp>

#include "experiments/spec/plugins.hpp"
#include "experiments/spec/spec.hpp"
#include "experiments/studies/pedestrians.hpp"
#include "experiments/studies/tracking.hpp"

namespace foresight::experiments::cli {

namespace po = boost::program_options;

/// More worker threads than this is a typing error, not a machine.
inline constexpr int kMaxJobs = 4096;

/// A command line that cannot be run as typed (exit 2, with a pointer to --help).
struct Usage : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// ---- shared by the commands (commands.cpp) ----
/// A message as one line: control characters from the input are escaped, so
/// stderr keeps one line per error.
std::string one_line(const std::string& message);
po::variables_map parse(const std::vector<std::string>& args, const po::options_description& opts,
                        const po::positional_options_description& pos);
/// Through a temporary file renamed at the end, removed on error and on SIGTERM.
void write_file_atomic(const std::filesystem::path& path, const std::string& text);
/// The options of a command on an experiment file (--profile, --trials, --set).
void experiment_options(po::options_description& opts);
Overrides overrides_of(const po::variables_map& vm);
const std::string& experiment_file(const po::variables_map& vm);
/// The experiment, loaded and checked as runnable.
ExperimentSpec load(const po::variables_map& vm, const Plugins& plugins);
/// Parses a command whose one positional argument is `positional` (an
/// option name); false when it printed its help.
bool parse_positional_command(const std::vector<std::string>& args, const po::options_description& opts,
                              const char* positional, po::variables_map& vm);
/// The same with the experiment file as the positional argument.
bool parse_experiment_command(const std::vector<std::string>& args, const po::options_description& opts,
                              po::variables_map& vm);

/// The studies that are not planning experiments, by their "kind".
struct Study {
  std::optional<TrackingSpec> tracking;
  std::optional<PedestrianSpec> pedestrians;
  bool any() const { return tracking || pedestrians; }
};
Study load_study(const po::variables_map& vm, const Plugins& plugins);

/// The summary (JSON) and summary.md of a results database (run_commands.cpp).
std::pair<json, std::string> summary_of(const ExperimentSpec& spec, const std::string& db);

/// The options of a command on a results directory.
po::options_description dir_options(const char* caption);
/// The results database of a results directory, which must exist.
std::string results_db(const std::string& dir);
/// --config: an index or a configuration label.
int config_index(const po::variables_map& vm, const ExperimentSpec& spec);
int trial_index(const po::variables_map& vm, const ExperimentSpec& spec);
int method_index(const ExperimentSpec& spec, const std::string& label, const char* option);
std::string result_text(const TrialResult& r);
/// The options replay and render share: DIR, --trial, --config.
void trial_options(po::options_description& opts);
/// The same with a results directory ("dir") as the positional argument.
bool parse_dir_command(const std::vector<std::string>& args, const po::options_description& opts,
                       po::variables_map& vm);
/// The results directory a command was given (a Usage error without one).
const std::string& dir_argument(const po::variables_map& vm);
/// One trial of a results directory: its database, experiment and indices.
struct RecordedTrial {
  std::string db;
  ExperimentSpec spec;
  int config = 0, trial = 0;
};
RecordedTrial recorded_trial(const po::variables_map& vm, const Plugins& plugins);

// ---- the commands, and their options (for help and shell completion) ----
po::options_description validate_options();  // run_commands.cpp
po::options_description run_options();
po::options_description merge_options();
po::options_description export_options();    // results_commands.cpp
po::options_description baseline_options();
po::options_description track_options();     // study_commands.cpp
po::options_description replay_options();    // trial_commands.cpp
po::options_description render_options();
po::options_description plot_options();
int cmd_list(const std::vector<std::string>& args, const Plugins& plugins);              // commands.cpp
int cmd_completion(const std::vector<std::string>& args, const Plugins& plugins);        // commands.cpp
int cmd_validate(const std::vector<std::string>& args, const Plugins& plugins);          // run_commands.cpp
int cmd_run(const std::vector<std::string>& args, const Plugins& plugins, const std::string& command);
int cmd_merge(const std::vector<std::string>& args);
int cmd_summary(const std::vector<std::string>& args, const Plugins& plugins);           // results_commands.cpp
int cmd_export(const std::vector<std::string>& args);
int cmd_baseline(const std::vector<std::string>& args);
int cmd_track(const std::vector<std::string>& args, const Plugins& plugins);             // study_commands.cpp
int cmd_replay(const std::vector<std::string>& args, const Plugins& plugins);            // trial_commands.cpp
int cmd_report(const std::vector<std::string>& args);
int cmd_render(const std::vector<std::string>& args, const Plugins& plugins);
int cmd_plot(const std::vector<std::string>& args);

}  // namespace foresight::experiments::cli
